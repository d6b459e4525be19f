//===- DeltaLightTest.cpp - delta lights against closed forms ---------------===//
//
// A diffuse plane of albedo a at z = 0 seen from above by an orthographic
// camera over [-1, 1]^2, lit by one delta light; the plane reflects
// a / pi of the irradiance, and with one bounce the render is exact but for
// where in its pixel each sample lands:
//
// - spot at height h over the origin, pointing down, intensity I, beam
//   width b and cutoff c: E(r) = I f(theta) cos^3 theta / h^2 with
//   tan theta = r / h, f = 1 inside b, falling linearly in theta to 0 at c
//   (Mitsuba's falloff_curve); each pixel against a 16 x 16 quadrature of
//   E over its footprint;
// - directional with irradiance E along d: E (-d . n) everywhere (also
//   through `direct` with 4 emitter samples, which averages them);
// - directionalarea: a rectangle emitting by it renders as when it does
//   not emit (delta in direction: unseen, as in Mitsuba's path tracer).
//
// On every backend; bad parameters are located errors.
//
//===----------------------------------------------------------------------===//

#include "support/render_support.h"

#include <luisa/render/base/scene_node.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

constexpr double pi = std::numbers::pi;
constexpr uint32_t view = 32;

std::string plane_under(const std::string &emitter, uint32_t spp) {
  return R"(<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="2"/></integrator>
  <sensor type="orthographic">
    <transform name="to_world"><lookat origin="0, 0, 3" target="0, 0, 0" up="0, 1, 0"/></transform>
    <sampler type="independent"><integer name="sample_count" value=")" +
         std::to_string(spp) + R"("/></sampler>
    <film type="hdrfilm"><integer name="width" value=")" + std::to_string(view) +
         R"("/><integer name="height" value=")" + std::to_string(view) + R"("/>
      <rfilter type="box"/></film>
  </sensor>
  <shape type="rectangle"><transform name="to_world"><scale value="10"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
  )" + emitter + R"(
</scene>)";
}

double spot_falloff(double theta, double beam, double cutoff) {
  if (theta >= cutoff)
    return 0.0;
  if (theta <= beam)
    return 1.0;
  return (cutoff - theta) / (cutoff - beam);
}

} // namespace

TEST(DeltaLights, SpotFallOffIsMitsubas) {
  const double albedo = 0.5, I = 2.0, h = 1.0;
  const double beam = 15.0 * pi / 180.0, cutoff = 35.0 * pi / 180.0;
  std::string spot = R"(<emitter type="spot"><rgb name="intensity" value="2"/>
      <float name="cutoff_angle" value="35"/><float name="beam_width" value="15"/>
      <transform name="to_world"><lookat origin="0, 0, 1" target="0, 0, 0" up="0, 1, 0"/></transform></emitter>)";
  double peak = albedo / pi * I / (h * h);
  for (Device *device : devices()) {
    std::unique_ptr<Scene> scene = scene_from(plane_under(spot, 256));
    RenderResult result = render_scene(*device, *scene);
    double worst = 0.0, lit = 0.0;
    for (uint32_t py = 0; py < view; ++py)
      for (uint32_t px = 0; px < view; ++px) {
        double expected = 0.0;
        for (int sy = 0; sy < 16; ++sy)
          for (int sx = 0; sx < 16; ++sx) {
            double x = -1.0 + 2.0 * (px + (sx + 0.5) / 16) / view, y = -1.0 + 2.0 * (py + (sy + 0.5) / 16) / view;
            double r = std::hypot(x, y), theta = std::atan2(r, h), c = std::cos(theta);
            expected += albedo / pi * I * spot_falloff(theta, beam, cutoff) * c * c * c / (h * h) / 256.0;
          }
        double got = result.pixels[(py * view + px) * 3 + 1];
        worst = std::max(worst, std::abs(got - expected) / peak);
        lit += got;
      }
    std::printf("[ measured ] spot on %s: largest difference %.4f of the peak, image sum %.3f\n",
                std::string(device->backend_name()).c_str(), worst, lit);
    // The noise is that of where 256 samples land in a pixel: 0.0077 of the
    // peak at worst. Power, measured by scaling the model's angles: 2 %
    // (a cutoff of 35.7 degrees for 35) is off by 0.025, 5 % by 0.055; a
    // falloff of the wrong shape or unit is off by tenths.
    EXPECT_LT(worst, 0.015) << device->backend_name();
    EXPECT_GT(lit, 10.0 * peak);
  }
}

TEST(DeltaLights, DirectionalIrradianceIsEverywhereTheSame) {
  const double albedo = 0.5, E = 3.0, cos_theta = 2.0 / std::sqrt(5.0);
  std::string light = R"(<emitter type="directional"><rgb name="irradiance" value="3"/>
      <vector name="direction" x="1" y="0" z="-2"/></emitter>)";
  double expected = albedo / pi * E * cos_theta;
  for (Device *device : devices()) {
    std::unique_ptr<Scene> scene = scene_from(plane_under(light, 4));
    RenderResult result = render_scene(*device, *scene);
    double worst = 0.0;
    for (size_t i = 0; i < result.pixel_count(); ++i)
      worst = std::max(worst, std::abs(result.pixels[i * 3] - expected) / expected);
    std::printf("[ measured ] directional on %s: largest relative difference %.2e\n",
                std::string(device->backend_name()).c_str(), worst);
    EXPECT_LT(worst, 1e-4) << device->backend_name();
  }
  // direct with 4 light samples per shading point averages them (Mitsuba's
  // weighs a delta light's samples by 1 each: 4 times too bright).
  std::string direct = plane_under(light, 4);
  direct.replace(direct.find(R"(<integrator type="path"><integer name="max_depth" value="2"/></integrator>)"),
                 std::string(R"(<integrator type="path"><integer name="max_depth" value="2"/></integrator>)").size(),
                 R"(<integrator type="direct"><integer name="emitter_samples" value="4"/></integrator>)");
  std::unique_ptr<Scene> direct_scene = scene_from(direct);
  RenderResult direct_result = render_scene(cpu(), *direct_scene);
  EXPECT_NEAR(direct_result.pixels[0], expected, 1e-4 * expected) << "direct, 4 emitter samples";
  // to_world's +z is the direction.
  std::unique_ptr<Scene> scene = scene_from(plane_under(R"(<emitter type="directional">
      <rgb name="irradiance" value="3"/><transform name="to_world">
      <lookat origin="0, 0, 0" target="1, 0, -2" up="0, 0, 1"/></transform></emitter>)", 4));
  RenderResult result = render_scene(cpu(), *scene);
  EXPECT_NEAR(result.pixels[0], expected, 1e-4 * expected);
}

TEST(DeltaLights, BadParametersAreLocatedErrors) {
  struct Bad {
    std::string emitter, message;
  } cases[] = {
      {R"(<emitter type="spot"><float name="cutoff_angle" value="100"/></emitter>)", "cutoff_angle must lie in (0, 90]"},
      {R"(<emitter type="spot"><float name="cutoff_angle" value="20"/><float name="beam_width" value="30"/></emitter>)",
       "beam_width must lie in [0, cutoff_angle]"},
      {R"(<emitter type="spot"><rgb name="intensity" value="-1"/></emitter>)", "must be finite and not negative"},
      {R"(<emitter type="directional"><vector name="direction" x="0" y="0" z="0"/></emitter>)",
       "direction must not be zero"},
      {R"(<emitter type="directional"><rgb name="irradiance" value="-2"/></emitter>)",
       "must be finite and not negative"},
      {R"(<emitter type="directional"><vector name="direction" x="0" y="0" z="-1"/>
          <transform name="to_world"><translate x="1"/></transform></emitter>)",
       "either 'direction' or 'to_world'"},
  };
  for (const Bad &bad : cases) {
    try {
      std::unique_ptr<Scene> scene = scene_from(plane_under(bad.emitter, 1));
      ADD_FAILURE() << "accepted: " << bad.emitter;
    } catch (const SceneError &e) {
      std::string what = e.what();
      EXPECT_NE(what.find(bad.message), std::string::npos) << what;
      // The emitter's element is on line 11 of plane_under's scene.
      EXPECT_EQ(e.location().line, 11u) << "not located: " << what;
    }
  }
}

TEST(DeltaLights, DirectionalAreaIsUnseenByUnidirectionalIntegratorsAsInMitsuba) {
  // A point light over the plane and a small rectangle between them; the
  // rectangle emitting by directionalarea renders exactly as when it does
  // not emit (Mitsuba's path tracer: eval and sample_direction are zero).
  // With light selection by power (it has none) the sample streams are the
  // same; uniform selection spends half the light samples on it, as
  // Mitsuba's does, which changes the noise but not the expectation.
  auto scene_with = [](const std::string &emitter) {
    return plane_under(R"(<emitter type="point"><point name="position" x="0" y="0" z="2"/>
        <rgb name="intensity" value="3"/></emitter>
      <shape type="rectangle"><transform name="to_world"><scale value="0.3"/>
        <rotate x="1" angle="180"/><translate z="1"/></transform>)" + emitter + "</shape>",
                       16);
  };
  std::unique_ptr<Scene> with = scene_from(scene_with(R"(<emitter type="directionalarea">
      <rgb name="radiance" value="5"/></emitter>)"));
  std::unique_ptr<Scene> without = scene_from(scene_with(""));
  for (Device *device : devices()) {
    RenderOptions options;
    options.light_sampler = "power";
    RenderResult a = render_scene(*device, *with, options), b = render_scene(*device, *without, options);
    ASSERT_EQ(a.pixels.size(), b.pixels.size());
    size_t different = 0;
    double lit = 0.0;
    for (size_t i = 0; i < a.pixels.size(); ++i) {
      different += a.pixels[i] != b.pixels[i];
      lit += b.pixels[i];
    }
    EXPECT_EQ(different, 0u) << device->backend_name();
    EXPECT_GT(lit, 1.0) << "the point light must light the plane";
  }
  for (const char *bad : {R"(<emitter type="directionalarea"/>)"}) {
    EXPECT_THROW((void)scene_from(plane_under(bad, 1)), SceneError);
  }
  try {
    (void)scene_from(plane_under(R"(<shape type="rectangle"><emitter type="directionalarea">
        <transform name="to_world"><translate x="1"/></transform></emitter></shape>)", 1));
    ADD_FAILURE() << "a directionalarea with its own to_world was accepted";
  } catch (const SceneError &e) {
    EXPECT_NE(std::string{e.what()}.find("takes its place from its shape"), std::string::npos) << e.what();
  }
}

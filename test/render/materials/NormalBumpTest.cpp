//===- NormalBumpTest.cpp - normalmap and bumpmap ---------------------------===//
//
// normalmap and bumpmap shade their nested BSDF in a perturbed frame, so
// their values are known from the nested model's: a diffuse BSDF under a
// normal map whose texel is the tilted normal n' is a / pi max(0, n' . wo)
// wherever wi and wo lie above both surfaces, and black elsewhere; under a
// bump map whose height is a ramp of slope g along u (a two-texel EXR, the
// probe at its centre), n' = normalize(-g scale, 0, 1). A flat map
// ((0.5, 0.5, 1) or a constant height) is the nested BSDF itself. Both
// also pass the harness's chi-square, consistency, furnace and robustness
// tests on every backend (the full set on cpu).
//
//===----------------------------------------------------------------------===//

#include "materials/bsdf_harness.h"
#include "materials/probe_cache.h"
#include "support/render_support.h"

#include <luisa/core/math.h>
#include <luisa/render/image_io.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <random>
#include <unistd.h>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

constexpr double pi = std::numbers::pi;

const std::string diffuse = R"(<bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf>)";

/// Mitsuba 3.9's two switches of normalmap and bumpmap (both on by default).
struct Options {
  bool flip = true, shadowing = true;
  [[nodiscard]] std::string xml() const {
    return std::string{"<boolean name=\"flip_invalid_normals\" value=\""} + (flip ? "true" : "false") +
           "\"/><boolean name=\"use_shadowing_function\" value=\"" + (shadowing ? "true" : "false") + "\"/>";
  }
};

/// A normal map of one texel holding n (raw: the value is the encoding).
std::string normal_map(float3 n, Options options = {}) {
  float3 e{0.5f * n.x + 0.5f, 0.5f * n.y + 0.5f, 0.5f * n.z + 0.5f};
  char rgb[96];
  std::snprintf(rgb, sizeof rgb, "%.9g, %.9g, %.9g", e.x, e.y, e.z);
  return std::string{R"(<bsdf type="normalmap"><rgb name="normalmap" value=")"} + rgb + "\"/>" +
         options.xml() + diffuse + "</bsdf>";
}

/// A height ramp from 0 to 1 across u (two texels: bilinear between their
/// centres at u = 0.25 and 0.75, slope 2).
const std::filesystem::path &ramp_file() {
  static const std::filesystem::path path = [] {
    std::filesystem::path p =
        std::filesystem::temp_directory_path() / ("luisa-bump-ramp-" + std::to_string(::getpid()) + ".exr");
    save_exr(p, uint2{2, 1}, {float4{0.f, 0.f, 0.f, 1.f}, float4{1.f, 1.f, 1.f, 1.f}});
    return p;
  }();
  return path;
}

std::string bump_map(double scale, Options options = {}) {
  char text[64];
  std::snprintf(text, sizeof text, "%.9g", scale);
  return std::string{R"(<bsdf type="bumpmap"><texture type="bitmap"><string name="filename" value=")"} +
         ramp_file().string() + R"("/></texture><float name="scale" value=")" + text + "\"/>" +
         options.xml() + diffuse + "</bsdf>";
}

std::vector<float3> random_directions(size_t n, uint64_t seed) {
  std::mt19937_64 rng{seed};
  UnitUniform<double> u;
  std::vector<float3> v(n);
  for (float3 &d : v)
    d = direction_from_cos_theta(float(1.0 - 2.0 * u(rng)), float(2.0 * pi * u(rng)));
  return v;
}

/// The largest difference of the probe's evaluate from Mitsuba 3.9's model
/// of a diffuse under the normal n, over random pairs: n mirrored to
/// (-x, -y, z) where wi sees it from behind (flip), then a / pi n . wo where
/// wi and wo are above n and wo on the same side of both surfaces, times
/// Estevez et al.'s 2 / (1 + sqrt(1 + min(tan^2 theta_n / 8, 1) tan^2
/// theta_o)) (shadowing).
double worst_against_tilted_lambert(BsdfProbe &probe, float3 normal, Options options = {}) {
  std::vector<float3> wi = random_directions(1 << 14, 3), wo = random_directions(1 << 14, 4);
  std::vector<BsdfProbe::Eval> evals = probe.evaluate(wi, wo);
  auto tan2 = [](double cos) { return std::max(1.0 - cos * cos, 0.0) / (cos * cos); };
  double worst = 0.0;
  for (size_t i = 0; i < wi.size(); ++i) {
    float3 n = normal;
    if (options.flip && wi[i].z * dot(n, wi[i]) <= 0.0)
      n = float3{-n.x, -n.y, n.z};
    double ni = dot(n, wi[i]), no = dot(n, wo[i]);
    bool sides = wo[i].z * no > 0.0 && ni > 0.0 && no > 0.0;
    double expected = sides ? 0.6 / pi * no : 0.0;
    if (options.shadowing && sides)
      expected *= 2.0 / (1.0 + std::sqrt(1.0 + std::min(tan2(n.z) / 8.0, 1.0) * tan2(wo[i].z)));
    worst = std::max(worst, std::abs(double(evals[i].f.y) - expected));
  }
  return worst;
}

} // namespace

TEST(NormalAndBumpMaps, FlatMapsAreTheNestedBsdf) {
  for (const std::string &xml : {normal_map(float3{0.f, 0.f, 1.f}), bump_map(0.0)}) {
    BsdfProbe &probe = cached_probe(cpu(), {"flat", xml});
    double worst = worst_against_tilted_lambert(probe, float3{0.f, 0.f, 1.f});
    EXPECT_LT(worst, 1e-6) << xml;
  }
}

TEST(NormalAndBumpMaps, ValuesAreTheNestedBsdfInThePerturbedFrame) {
  float3 tilted = normalize(float3{0.3f, -0.4f, 1.f});
  float3 ramp_normal = normalize(float3{-0.5f, 0.f, 1.f});
  struct Case {
    std::string name, xml;
    float3 normal;
    Options options;
  } cases[] = {
      {"normalmap (0.3, -0.4, 1)", normal_map(tilted), tilted, {}},
      {"normalmap (0.3, -0.4, 1), no flip", normal_map(tilted, {false, true}), tilted, {false, true}},
      {"normalmap (0.3, -0.4, 1), no shadowing", normal_map(tilted, {true, false}), tilted, {true, false}},
      // A ramp of slope 2 scaled by 0.25: dh/du = 0.5.
      {"bumpmap slope 0.5", bump_map(0.25), ramp_normal, {}},
      {"bumpmap slope 0.5, neither", bump_map(0.25, {false, false}), ramp_normal, {false, false}},
  };
  for (Device *device : devices())
    for (const Case &c : cases) {
      if (device != &cpu() && !(c.options.flip && c.options.shadowing))
        continue; // the switches are host-side: the cpu covers them
      BsdfProbe &probe = cached_probe(*device, {c.name, c.xml});
      double worst = worst_against_tilted_lambert(probe, c.normal, c.options);
      std::printf("[ measured ] %s on %s: largest difference from the tilted Lambert %.2e\n", c.name.c_str(),
                  std::string(device->backend_name()).c_str(), worst);
      // The bump map's normal comes from a central difference in float32.
      EXPECT_LT(worst, c.name.starts_with("bump") ? 2e-3 : 1e-5) << c.name << " on " << device->backend_name();
    }
}

TEST(NormalAndBumpMaps, SamplingFitsThePdfOnEveryBackend) {
  std::vector<BsdfUnderTest> bsdfs = {{"normalmap (0.3, -0.4, 1)", normal_map(normalize(float3{0.3f, -0.4f, 1.f}))},
                                      {"normalmap (0.9, 0, 0.2)", normal_map(normalize(float3{0.9f, 0.f, 0.2f}))},
                                      {"bumpmap slope 0.5", bump_map(0.25)}};
  std::vector<float> cosines = {1.f, 0.5f, 0.05f};
  int tests = 0;
  for (Device *device : devices())
    tests += int(full_grid(*device) ? bsdfs.size() * cosines.size() - 1 : 1);
  for (Device *device : devices())
    for (size_t b = 0; b < bsdfs.size(); ++b)
      for (float cos_theta : cosines) {
        if (!full_grid(*device) && (b != 0 || cos_theta != 0.5f))
          continue;
        // The bump tilts its normal to -x, away from wi at grazing
        // incidence (azimuth 0.7): wi is below the perturbed surface there
        // and nothing is sampled, which would pass vacuously.
        if (bsdfs[b].name.starts_with("bump") && cos_theta < 0.1f)
          continue;
        BsdfProbe &probe = cached_probe(*device, bsdfs[b]);
        // 2^20 samples: at 2^19 the bump's lobe (peaked on the histogram's
        // phi = +-pi seam) gave p 3e-4 against 9e-4, at 2^18, 2^20 and 2^21
        // p 0.24, 0.07 and 0.66: no deviation that grows with the samples.
        constexpr size_t samples = size_t(1) << 20;
        ChiSquareResult r = chi_square(probe, direction_from_cos_theta(cos_theta), samples, tests);
        std::printf("[ measured ] %s on %s\n", r.summary.c_str(), std::string(device->backend_name()).c_str());
        EXPECT_TRUE(r.passed) << r.summary;
        EXPECT_GT(r.histogram_samples, samples / 4) << r.summary;
        EXPECT_TRUE(smooth_fraction_agrees(r, samples)) << r.summary;
      }
}

TEST(NormalAndBumpMaps, ConsistentBoundedAndFinite) {
  std::vector<BsdfUnderTest> bsdfs = {{"normalmap (0.9, 0, 0.2)", normal_map(normalize(float3{0.9f, 0.f, 0.2f}))},
                                      {"normalmap degenerate", normal_map(float3{-1.f, -1.f, -1.f})},
                                      {"bumpmap slope 0.5", bump_map(0.25)},
                                      {"bumpmap slope 1e4", bump_map(5e3)}};
  for (Device *device : devices())
    for (size_t b = 0; b < bsdfs.size(); ++b) {
      if (!full_grid(*device) && b != 0)
        continue;
      BsdfProbe &probe = cached_probe(*device, bsdfs[b]);
      ConsistencyResult c = consistency(probe, 1 << 15);
      EXPECT_TRUE(c.passed) << c.summary;
      for (float mu : {1.f, 0.3f}) {
        Albedo a = albedo(probe, direction_from_cos_theta(mu), size_t(1) << 16);
        EXPECT_LE(a.mean[1], 0.6 + 4.0 * a.standard_error[1] + 1e-4) << bsdfs[b].name << ", cos " << mu;
      }
      RobustnessResult r = robustness(probe, full_grid(*device) ? 1000000 : 200000);
      std::printf("[ measured ] %s; %s on %s\n", c.summary.c_str(), r.summary.c_str(),
                  std::string(device->backend_name()).c_str());
      EXPECT_TRUE(r.passed()) << r.summary;
    }
}

TEST(NormalAndBumpMaps, BadNestingIsAnError) {
  for (const char *xml : {R"(<bsdf type="normalmap"><rgb name="normalmap" value="0.5, 0.5, 1"/></bsdf>)",
                          R"(<bsdf type="bumpmap"><bsdf type="diffuse"/></bsdf>)"}) {
    EXPECT_THROW(BsdfProbe(cpu(), {"bad", xml}), SceneError) << xml;
  }
}

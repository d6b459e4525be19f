//===- CameraTest.cpp - ray generation of the sensors -----------------------------===//
//
// Rays generated in a kernel against Mitsuba's camera models computed on the
// host in double precision: perspective frusta for every fov_axis and a
// principal point offset, a thin lens whose rays through one film point all
// meet on the plane of focus, and orthographic rays.
//
//===----------------------------------------------------------------------===//

#include "support/render_support.h"

#include <luisa/core/math.h>

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

struct GeneratedRay {
  float3 origin, direction;
  float t_max;
};

/// Rays for film positions `films` and aperture samples `apertures`.
std::vector<GeneratedRay> generate(const Camera &camera, const std::vector<float2> &films,
                                   const std::vector<float2> &apertures) {
  size_t n = films.size();
  Buffer<float2> film_buffer = cpu().create_buffer<float2>(n);
  Buffer<float2> aperture_buffer = cpu().create_buffer<float2>(n);
  Buffer<float4> out = cpu().create_buffer<float4>(2 * n);
  Kernel1D k = [&] {
    UInt i = dispatch_id().x;
    device::CameraRay ray = camera.generate_ray(film_buffer->read(i), aperture_buffer->read(i));
    out->write(2u * i, make_float4(ray.ray.origin, ray.ray.t_max));
    out->write(2u * i + 1u, make_float4(ray.ray.direction, ray.weight));
  };
  auto shader = cpu().compile(k);
  std::vector<float4> host(2 * n);
  Stream stream = cpu().create_stream();
  stream << film_buffer.copy_from(films.data()) << aperture_buffer.copy_from(apertures.data())
         << shader().dispatch(n) << out.copy_to(host.data()) << synchronize();
  std::vector<GeneratedRay> rays;
  for (size_t i = 0; i < n; ++i) {
    EXPECT_EQ(host[2 * i + 1].w, 1.f); // the weight
    rays.push_back({float3{host[2 * i].x, host[2 * i].y, host[2 * i].z},
                    float3{host[2 * i + 1].x, host[2 * i + 1].y, host[2 * i + 1].z}, host[2 * i].w});
  }
  return rays;
}

std::string sensor(const std::string &type, const std::string &body, int width, int height) {
  return R"(<scene version="3.0.0"><sensor type=")" + type + R"(">)" + body +
         R"(<film type="hdrfilm"><integer name="width" value=")" + std::to_string(width) +
         R"("/><integer name="height" value=")" + std::to_string(height) +
         R"("/></film></sensor></scene>)";
}

} // namespace

TEST(Camera, PerspectiveFrustaMatchMitsuba) {
  const double pi = std::numbers::pi;
  struct Case {
    const char *axis;
    int width, height;
  } cases[] = {{"x", 64, 32}, {"y", 64, 32}, {"smaller", 32, 64}, {"larger", 32, 64},
               {"diagonal", 48, 36}};
  std::vector<float2> films = {{0.5f, 0.5f}, {0.f, 0.f}, {1.f, 0.f}, {0.25f, 0.75f}, {1.f, 1.f}};
  std::vector<float2> apertures(films.size(), float2{0.5f, 0.5f});
  for (const Case &c : cases) {
    std::string body = std::string(R"(<float name="fov" value="50"/><string name="fov_axis" value=")") +
                       c.axis + R"("/><float name="principal_point_offset_x" value="0.1"/>
      <transform name="to_world"><lookat origin="1, 2, 3" target="1, 2, 4" up="0, 1, 0"/></transform>)";
    std::unique_ptr<Scene> scene = scene_from(sensor("perspective", body, c.width, c.height));
    std::vector<GeneratedRay> rays = generate(*scene->camera(), films, apertures);
    // Mitsuba's fov rules, by hand.
    double aspect = double(c.width) / c.height, t = std::tan(0.5 * 50.0 * pi / 180.0), tan_x = t;
    std::string axis = c.axis;
    if (axis == "smaller")
      axis = aspect > 1 ? "y" : "x";
    if (axis == "larger")
      axis = aspect > 1 ? "x" : "y";
    if (axis == "y")
      tan_x = t * aspect;
    if (axis == "diagonal")
      tan_x = t / std::sqrt(1.0 + 1.0 / (aspect * aspect));
    for (size_t i = 0; i < films.size(); ++i) {
      double fx = films[i].x + 0.1, fy = films[i].y;
      // Camera space +x is the image's left; the lookat makes it world +x.
      double3 d = normalize(double3{(1.0 - 2.0 * fx) * tan_x, (1.0 - 2.0 * fy) * tan_x / aspect, 1.0});
      EXPECT_NEAR(rays[i].direction.x, d.x, 1e-5) << c.axis << " ray " << i;
      EXPECT_NEAR(rays[i].direction.y, d.y, 1e-5) << c.axis << " ray " << i;
      EXPECT_NEAR(rays[i].direction.z, d.z, 1e-5) << c.axis << " ray " << i;
      // The ray starts on the near plane (z = 0.01 in camera space).
      EXPECT_NEAR(rays[i].origin.z, 3.0 + 0.01, 1e-5);
      EXPECT_NEAR(rays[i].origin.x, 1.0 + d.x * 0.01 / d.z, 1e-5);
    }
  }
}

TEST(Camera, ThinLensRaysMeetOnThePlaneOfFocus) {
  std::string body = R"(<float name="fov" value="40"/><float name="aperture_radius" value="0.2"/>
    <float name="focus_distance" value="7"/>
    <transform name="to_world"><lookat origin="0, 0, 0" target="0, 0, -1" up="0, 1, 0"/></transform>)";
  std::unique_ptr<Scene> scene = scene_from(sensor("thinlens", body, 32, 32));
  std::vector<float2> films, apertures;
  for (int i = 0; i < 64; ++i) {
    films.push_back(float2{0.3f, 0.6f});
    apertures.push_back(float2{(i % 8 + 0.5f) / 8.f, (i / 8 + 0.5f) / 8.f});
  }
  std::vector<GeneratedRay> rays = generate(*scene->camera(), films, apertures);
  // Each ray's point on the plane z = -7 (focus distance along -z).
  float3 first{};
  double spread = 0.0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const GeneratedRay &r = rays[i];
    double t = (-7.0 - r.origin.z) / r.direction.z;
    float3 p{float(r.origin.x + t * r.direction.x), float(r.origin.y + t * r.direction.y), -7.f};
    if (i == 0)
      first = p;
    spread = std::max(spread, double(length(float3{p.x - first.x, p.y - first.y, 0.f})));
    // The origins lie on the lens (near-clip offset aside).
    EXPECT_LT(std::hypot(r.origin.x, r.origin.y), 0.21);
  }
  EXPECT_LT(spread, 1e-4);
}

TEST(Camera, OrthographicRaysAreParallel) {
  std::string body = R"(<transform name="to_world"><scale x="2" y="2"/>
    <lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>)";
  std::unique_ptr<Scene> scene = scene_from(sensor("orthographic", body, 40, 20));
  std::vector<float2> films = {{0.5f, 0.5f}, {0.f, 0.f}, {1.f, 1.f}};
  std::vector<GeneratedRay> rays = generate(*scene->camera(), films, std::vector<float2>(3));
  for (const GeneratedRay &r : rays) {
    EXPECT_NEAR(r.direction.x, 0.f, 1e-6);
    EXPECT_NEAR(r.direction.z, -1.f, 1e-6);
  }
  // The film spans camera x in [-2, 2] (to_world's scale), y in [-1, 1]; the
  // camera's +x (image left) is world -x after the lookat.
  EXPECT_NEAR(rays[0].origin.x, 0.f, 1e-5);
  EXPECT_NEAR(std::abs(rays[1].origin.x), 2.f, 1e-5);
  EXPECT_NEAR(std::abs(rays[1].origin.y), 1.f, 1e-5);
  EXPECT_NEAR(rays[1].origin.x, -rays[2].origin.x, 1e-5);
}

//===- AnalyticShapeTest.cpp - spheres, disks and cylinders on every backend -===//
//
// The analytic shapes are intersected exactly: seen by an orthographic camera
// an emitting sphere, a tilted disk and a cylinder cover each pixel by the
// fraction of its area inside their outline (a circle, an ellipse, a
// rectangle), which every backend must reproduce within binomial noise. As
// area lights they are sampled by area: direct lighting of a diffuse plane
// below a disk and a sphere matches the closed-form irradiance.
//
//===----------------------------------------------------------------------===//

#include "support/render_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

std::string view(const std::string &shape, int spp, int size) {
  return R"(<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="1"/></integrator>
  <sensor type="orthographic">
    <sampler type="independent"><integer name="sample_count" value=")" +
         std::to_string(spp) + R"("/></sampler>
    <film type="hdrfilm"><integer name="width" value=")" + std::to_string(size) +
         R"("/><integer name="height" value=")" + std::to_string(size) + R"("/>
      <rfilter type="box"/></film>
  </sensor>
  )" + shape + R"(
</scene>)";
}

struct Outline {
  const char *name;
  std::string shape;
  std::function<bool(double, double)> inside; // camera-space x, y
};

} // namespace

TEST(AnalyticShape, SilhouettesCoverPixelsExactlyOnEveryBackend) {
  const Outline outlines[] = {
      {"sphere", R"(<shape type="sphere"><point name="center" x="0.1" y="-0.05" z="5"/>
         <float name="radius" value="0.7"/><emitter type="area"/></shape>)",
       [](double x, double y) { return (x - 0.1) * (x - 0.1) + (y + 0.05) * (y + 0.05) < 0.49; }},
      {"disk", R"(<shape type="disk"><transform name="to_world"><scale value="0.8"/>
         <rotate x="1" angle="120"/><translate z="4"/></transform><emitter type="area"/></shape>)",
       [](double x, double y) { return x * x / 0.64 + y * y / (0.16) < 1.0; }},
      {"cylinder", R"(<shape type="cylinder"><point name="p0" x="0" y="-0.6" z="5"/>
         <point name="p1" x="0" y="0.6" z="5"/><float name="radius" value="0.3"/>
         <emitter type="area"/></shape>)",
       [](double x, double y) { return std::abs(x) < 0.3 && std::abs(y) < 0.6; }},
  };
  constexpr int size = 24, spp = 256;
  for (const Outline &outline : outlines) {
    for (Device *device : devices()) {
      std::unique_ptr<Scene> scene = scene_from(view(outline.shape, spp, size));
      RenderResult result = render_scene(*device, *scene);
      int outliers = 0, edge_pixels = 0;
      for (int py = 0; py < size; ++py)
        for (int px = 0; px < size; ++px) {
          // The fraction of the pixel inside the outline (camera-space x is
          // 1 - 2 fx, y is 1 - 2 fy).
          const int sub = 32;
          int in = 0;
          for (int sy = 0; sy < sub; ++sy)
            for (int sx = 0; sx < sub; ++sx) {
              double fx = (px + (sx + 0.5) / sub) / size, fy = (py + (sy + 0.5) / sub) / size;
              in += outline.inside(1.0 - 2.0 * fx, 1.0 - 2.0 * fy);
            }
          double p = double(in) / (sub * sub);
          double value = result.pixels[(size_t(py) * size + px) * 3];
          double sigma = std::sqrt(std::max(p * (1.0 - p), 1e-3) / spp) + 2.0 / (sub * sub);
          edge_pixels += p > 0.0 && p < 1.0;
          if (std::abs(value - p) > 5.0 * sigma) {
            ++outliers;
            ADD_FAILURE() << outline.name << " on " << device->backend_name() << ": pixel (" << px
                          << ", " << py << ") covered " << value << ", expected " << p;
          }
        }
      std::printf("[ measured ] %s on %s: %d pixels on the outline, %d outside 5 sigma\n",
                  outline.name, std::string(device->backend_name()).c_str(), edge_pixels, outliers);
      EXPECT_GT(edge_pixels, 20);
    }
  }
}

TEST(AnalyticShape, AreaLightsMatchTheirIrradiance) {
  // A diffuse plane at z = 0 facing +z, seen from above through a tiny
  // orthographic window around the origin; above it a disk of radius R at
  // height h facing down (irradiance pi L R^2 / (h^2 + R^2)) or a sphere of
  // radius R at distance d (irradiance pi L R^2 / d^2). The plane reflects
  // albedo / pi of it.
  const double albedo = 0.5, L = 3.0, R = 0.5, h = 2.0;
  struct Light {
    const char *name;
    std::string shape;
    double expected;
  } lights[] = {
      {"disk", R"(<shape type="disk"><transform name="to_world"><scale value="0.5"/>
         <rotate x="1" angle="180"/><translate z="2"/></transform>
         <emitter type="area"><rgb name="radiance" value="3"/></emitter></shape>)",
       albedo * L * R * R / (h * h + R * R)},
      {"sphere", R"(<shape type="sphere"><point name="center" x="0" y="0" z="2"/>
         <float name="radius" value="0.5"/>
         <emitter type="area"><rgb name="radiance" value="3"/></emitter></shape>)",
       albedo * L * R * R / (h * h)},
  };
  for (const Light &light : lights) {
    for (Device *device : devices()) {
      std::string xml = R"(<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="2"/></integrator>
  <sensor type="orthographic">
    <transform name="to_world"><scale value="0.001"/><lookat origin="0, 0, 1" target="0, 0, 0" up="0, 1, 0"/></transform>
    <sampler type="independent"><integer name="sample_count" value="4096"/></sampler>
    <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/>
      <rfilter type="box"/></film>
  </sensor>
  <shape type="rectangle"><transform name="to_world"><scale value="10"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
  )" + light.shape + R"(
</scene>)";
      std::unique_ptr<Scene> scene = scene_from(xml);
      RenderResult result = render_scene(*device, *scene);
      double sum = 0.0, variance = 0.0;
      for (size_t i = 0; i < result.pixel_count(); ++i) {
        sum += result.pixels[i * 3];
        variance += result.variance[i * 3] / result.spp;
      }
      double mean = sum / result.pixel_count();
      double se = std::sqrt(variance) / result.pixel_count();
      std::printf("[ measured ] %s light on %s: %.5f, expected %.5f (z %.2f)\n", light.name,
                  std::string(device->backend_name()).c_str(), mean, light.expected,
                  (mean - light.expected) / se);
      EXPECT_LT(std::abs(mean - light.expected), 4.0 * se + 1e-4) << light.name;
    }
  }
}

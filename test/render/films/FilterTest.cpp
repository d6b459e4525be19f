//===- FilterTest.cpp - the film's reconstruction filters ----------------------===//
//
// Every filter splats its samples as Mitsuba's ImageBlock does: an image of
// one constant emitter is exactly that constant for every filter (the
// weights divide out), and a vertical edge between an emitter and black is
// the step convolved with the filter, normalized by the filter's integral
// over the image (written out independently of the plugins here).
//
//===----------------------------------------------------------------------===//

#include "support/render_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

using namespace luisa;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

/// An orthographic view of x, y in [-1, 1] x [-1/4, 1/4] (32x8 pixels) and an
/// emitter of radiance 1 covering x in [lo, hi] (image x decreases with
/// world x: camera-space +x is the image's left).
std::string edge_scene(const std::string &filter, double lo, double hi, int spp) {
  double centre = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  return R"(<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="1"/></integrator>
  <sensor type="orthographic">
    <sampler type="independent"><integer name="sample_count" value=")" +
         std::to_string(spp) + R"("/></sampler>
    <film type="hdrfilm">
      <integer name="width" value="32"/><integer name="height" value="8"/>
      )" + filter + R"(
    </film>
  </sensor>
  <shape type="rectangle">
    <transform name="to_world">
      <rotate y="1" angle="180"/>
      <scale x=")" + std::to_string(half) + R"(" y="10"/>
      <translate x=")" + std::to_string(centre) + R"(" z="1"/>
    </transform>
    <emitter type="area"/>
  </shape>
</scene>)";
}

struct FilterCase {
  const char *xml;
  double radius;
  std::function<double(double)> f;
};

std::vector<FilterCase> filter_cases() {
  auto gaussian = [](double x) {
    double s = 0.5, r = 2.0;
    return std::max(0.0, std::exp(-x * x / (2 * s * s)) - std::exp(-r * r / (2 * s * s)));
  };
  auto mitchell = [](double x) {
    double b = 1.0 / 3.0, c = 1.0 / 3.0;
    x = std::abs(x);
    if (x >= 2.0)
      return 0.0;
    if (x < 1.0)
      return ((12 - 9 * b - 6 * c) * x * x * x + (-18 + 12 * b + 6 * c) * x * x + (6 - 2 * b)) / 6;
    return ((-b - 6 * c) * x * x * x + (6 * b + 30 * c) * x * x + (-12 * b - 48 * c) * x +
            (8 * b + 24 * c)) / 6;
  };
  auto lanczos = [](double x) {
    x = std::abs(x);
    if (x < 1e-9)
      return 1.0;
    if (x > 3.0)
      return 0.0;
    double a = std::numbers::pi * x;
    return std::sin(a) * std::sin(a / 3.0) / (a * (a / 3.0));
  };
  return {
      {R"(<rfilter type="box"/>)", 0.5, [](double x) { return x >= -0.5 && x < 0.5 ? 1.0 : 0.0; }},
      {R"(<rfilter type="tent"/>)", 1.0, [](double x) { return std::max(0.0, 1.0 - std::abs(x)); }},
      {R"(<rfilter type="tent"><float name="radius" value="2"/></rfilter>)", 2.0,
       [](double x) { return std::max(0.0, 1.0 - std::abs(x) / 2.0); }},
      {R"(<rfilter type="gaussian"/>)", 2.0, gaussian},
      {R"(<rfilter type="mitchell"/>)", 2.0, mitchell},
      {R"(<rfilter type="lanczos"/>)", 3.0, lanczos},
  };
}

} // namespace

TEST(Filter, AConstantImageStaysConstantUnderEveryFilter) {
  for (const FilterCase &c : filter_cases()) {
    std::unique_ptr<Scene> scene = scene_from(edge_scene(c.xml, -5.0, 5.0, 4));
    RenderResult result = render_scene(cpu(), *scene);
    for (size_t i = 0; i < result.pixel_count(); ++i)
      ASSERT_NEAR(result.pixels[i * 3], 1.f, 2e-5f) << c.xml << " pixel " << i;
  }
}

TEST(Filter, AnEdgeIsTheStepConvolvedWithTheFilter) {
  for (const FilterCase &c : filter_cases()) {
    std::unique_ptr<Scene> scene = scene_from(edge_scene(c.xml, 0.0, 5.0, 1024));
    RenderResult result = render_scene(cpu(), *scene);
    double worst = 0.0;
    for (uint32_t x = 0; x < 32; ++x) {
      // The rows are alike: their mean halves the noise thrice.
      double value = 0.0;
      for (uint32_t y = 0; y < 8; ++y)
        value += result.pixels[(size_t(y) * 32 + x) * 3] / 8.0;
      // Samples are uniform over [0, 32); the emitter covers [0, 16).
      double centre = x + 0.5, lit = 0.0, all = 0.0;
      const int steps = 4096;
      for (int k = 0; k < steps; ++k) {
        double s = centre - c.radius + (k + 0.5) * (2.0 * c.radius) / steps;
        if (s < 0.0 || s >= 32.0)
          continue;
        double w = c.f(centre - s);
        all += w;
        lit += s < 16.0 ? w : 0.0;
      }
      double expected = lit / all;
      worst = std::max(worst, std::abs(value - expected));
      EXPECT_NEAR(value, expected, 0.03) << c.xml << " column " << x;
    }
    std::printf("[ measured ] %s: largest difference from the convolved step %.4f\n", c.xml, worst);
  }
}

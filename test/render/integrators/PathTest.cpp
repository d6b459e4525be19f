//===- PathTest.cpp - the path tracer against closed forms and other renderers ---===//
//
// The bundled Cornell box (renderer/scenes/cornell-box.xml) rendered by the
// `path` integrator against: Lambert's closed form for direct lighting of
// the back wall; the first-light renderer's compiled-in box (an image it
// rendered, test/render/data); Blender's Cycles reading the same scene file;
// and itself on the other backends. Each comparison prints its power: the
// smallest uniform and structured biases it would have caught.
//
//===----------------------------------------------------------------------===//

#include "support/render_support.h"

#include <luisa/render/image_io.h>
#include <luisa/render/loaders/mesh_loaders.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <unistd.h>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

using d3 = std::array<double, 3>;
d3 operator-(d3 a, d3 b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
d3 operator+(d3 a, d3 b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
d3 operator*(d3 a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double dot(d3 a, d3 b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
d3 cross(d3 a, d3 b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
d3 normalize(d3 a) { return a * (1.0 / std::sqrt(dot(a, a))); }

/// Lambert's point-to-polygon form factor for a receiver at `x` with
/// normal `n` and an unoccluded convex polygon.
double form_factor(d3 x, d3 n, const std::vector<d3> &polygon) {
  double sum = 0.0;
  for (size_t i = 0; i < polygon.size(); ++i) {
    d3 a = normalize(polygon[i] - x), b = normalize(polygon[(i + 1) % polygon.size()] - x);
    double angle = std::acos(std::clamp(dot(a, b), -1.0, 1.0));
    sum += angle * dot(n, normalize(cross(a, b)));
  }
  return std::abs(sum) / (2.0 * std::numbers::pi);
}

void print_power(const char *what, const ImageStats &a, const ImageStats &b) {
  Power pixel = measure_power(a, b, [](const ImageStats &x, const ImageStats &y) {
    return two_sample_pixel_test(x, y).passed;
  });
  Power mean = measure_power(a, b, [](const ImageStats &x, const ImageStats &y) {
    return image_mean_test(x, y).passed;
  });
  std::printf("[ measured ] %s: per-pixel test %s; image mean test %s\n", what,
              pixel.summary().c_str(), mean.summary().c_str());
}

} // namespace

TEST(PathIntegrator, DirectLightingMatchesLambertsFormula) {
  // Mitsuba's max_depth 2 is direct lighting: next-event estimation and BSDF
  // sampling of the light, combined by MIS.
  SceneParameter parameters[] = {{"max_depth", "2"}, {"res", "48"}, {"spp", "256"}};
  std::unique_ptr<Scene> scene = Scene::load(bundled_scene("cornell-box.xml"), parameters);
  RenderResult result = render_scene(cpu(), *scene);
  EXPECT_EQ(result.nonfinite_samples, 0u);
  std::vector<float4> mean = result.rgb(), variance = result.rgb_variance();

  // The camera of the scene file, in double precision.
  d3 o{278.0, 273.0, -800.0}, f{0.0, 0.0, 1.0}, u{0.0, 1.0, 0.0}, r{-1.0, 0.0, 0.0};
  double tan_half = std::tan(0.5 * 39.3077 * std::numbers::pi / 180.0);
  MeshData light_mesh = load_obj(bundled_scene("cornell-box/light.obj"));
  std::vector<d3> light;
  for (float3 p : light_mesh.positions) {
    d3 q{p.x, p.y, p.z};
    if (std::find(light.begin(), light.end(), q) == light.end())
      light.push_back(q);
  }
  ASSERT_EQ(light.size(), 4u);
  d3 centre = (light[0] + light[1] + light[2] + light[3]) * 0.25;
  std::sort(light.begin(), light.end(), [&](d3 a, d3 b) {
    return std::atan2(a[2] - centre[2], a[0] - centre[0]) <
           std::atan2(b[2] - centre[2], b[0] - centre[0]);
  });
  const d3 wall_normal{0.0, 0.0, -1.0};
  const double wall_z = 559.2;
  const double albedo[3] = {0.725, 0.71, 0.68}, emission[3] = {17.0, 12.0, 4.0};

  int tested = 0, outliers = 0;
  double z_sum[3] = {0.0, 0.0, 0.0};
  int per_channel = 0;
  const int sub = 8; // quadrature over the pixel footprint
  for (uint32_t py = 0; py < 48; ++py) {
    for (uint32_t px = 0; px < 48; ++px) {
      double expected_f = 0.0;
      bool usable = true;
      for (int sy = 0; sy < sub && usable; ++sy) {
        for (int sx = 0; sx < sub && usable; ++sx) {
          double fx = (px + (sx + 0.5) / sub) / 48.0, fy = (py + (sy + 0.5) / sub) / 48.0;
          d3 d = normalize(f + r * ((2.0 * fx - 1.0) * tan_half) + u * ((1.0 - 2.0 * fy) * tan_half));
          d3 x = o + d * ((wall_z - o[2]) / d[2]);
          // Above both blocks and away from the side walls: the light is
          // unoccluded and the camera sees the wall.
          usable = x[1] > 380.0 && x[1] < 540.0 && x[0] > 20.0 && x[0] < 536.0;
          expected_f += form_factor(x, wall_normal, light);
        }
      }
      if (!usable)
        continue;
      expected_f /= sub * sub;
      size_t i = size_t(py) * 48 + px;
      ++per_channel;
      for (int c = 0; c < 3; ++c) {
        double expected = albedo[c] * emission[c] * expected_f;
        double standard_error = std::sqrt(variance[i][c] / result.spp);
        ASSERT_GT(standard_error, 0.0);
        double z = (mean[i][c] - expected) / standard_error;
        z_sum[c] += z;
        ++tested;
        if (std::abs(z) > 5.0) {
          ++outliers;
          ADD_FAILURE() << "pixel (" << px << ", " << py << ") channel " << c << ": " << mean[i][c]
                        << " vs " << expected << " (z = " << z << ")";
        }
      }
    }
  }
  // The channels of a pixel are correlated: each channel's aggregate z is
  // standard normal, their sum over channels is not.
  std::printf("[ measured ] %d pixel channels, aggregate z per channel %.2f %.2f %.2f\n", tested,
              z_sum[0] / std::sqrt(per_channel), z_sum[1] / std::sqrt(per_channel),
              z_sum[2] / std::sqrt(per_channel));
  EXPECT_GT(tested, 300);
  EXPECT_EQ(outliers, 0);
  for (double z : z_sum)
    EXPECT_LT(std::abs(z / std::sqrt(per_channel)), 4.5);
}

TEST(PathIntegrator, MatchesTheFirstLightRenderer) {
  // The first-light renderer's compiled-in box (commit 50066d8), rendered by
  // it at 48x48 with 4096 spp, eight bounces: mean and per-sample variance.
  ImageStats first_light =
      load_stats(std::string(LUISA_SOURCE_DIR) + "/test/render/data/first-light-cornell-box-48.exr",
                 "", 4096);
  SceneParameter parameters[] = {{"res", "48"}, {"spp", "1024"}};
  std::unique_ptr<Scene> scene = Scene::load(bundled_scene("cornell-box.xml"), parameters);
  ImageStats ours = stats_of(render_scene(cpu(), *scene));
  PixelTest pixels = two_sample_pixel_test(ours, first_light);
  MeanTest means = image_mean_test(ours, first_light);
  std::printf("[ measured ] scene file vs compiled-in box: %s; %s\n", pixels.summary().c_str(),
              means.summary().c_str());
  print_power("scene file vs compiled-in box", ours, first_light);
  EXPECT_TRUE(pixels.passed) << pixels.summary();
  EXPECT_TRUE(means.passed) << means.summary();
}

TEST(PathIntegrator, BackendsAgreeStatistically) {
  // Every other backend against the cpu, with different seeds.
  SceneParameter parameters[] = {{"res", "48"}, {"spp", "512"}};
  std::unique_ptr<Scene> scene = Scene::load(bundled_scene("cornell-box.xml"), parameters);
  ImageStats reference = stats_of(render_scene(cpu(), *scene));
  int compared = 0;
  for (Device *device : devices()) {
    if (device->backend_name() == "cpu")
      continue;
    std::unique_ptr<Scene> other = Scene::load(bundled_scene("cornell-box.xml"), parameters);
    RenderOptions options;
    options.seed = 7;
    RenderResult result = render_scene(*device, *other, options);
    EXPECT_EQ(result.nonfinite_samples, 0u);
    ImageStats stats = stats_of(result);
    PixelTest pixels = two_sample_pixel_test(stats, reference);
    MeanTest means = image_mean_test(stats, reference);
    std::string name{device->backend_name()};
    std::printf("[ measured ] %s vs cpu: %s; %s\n", name.c_str(), pixels.summary().c_str(),
                means.summary().c_str());
    print_power((name + " vs cpu").c_str(), stats, reference);
    EXPECT_TRUE(pixels.passed) << name;
    EXPECT_TRUE(means.passed) << name;
    ++compared;
  }
  if (compared == 0)
    GTEST_SKIP() << "SKIPPED: backend: no backend besides cpu to compare";
}

TEST(PathIntegrator, MatchesTheCyclesReference) {
  // Blender's Cycles renders the same scene file (renderer/reference/
  // cycles_reference.py reads the XML and the OBJ meshes) at 4x the samples.
  if (std::system("command -v blender > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "SKIPPED: blender is not installed (Debian package blender; "
                    "scripts/bootstrap.sh installs it)";
  auto dir = std::filesystem::temp_directory_path() / ("luisa-cycles-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  constexpr uint32_t reference_spp = 4096;
  std::string command = "blender -b --factory-startup -noaudio -P '" +
                        std::string(LUISA_SOURCE_DIR) + "/renderer/reference/cycles_reference.py' -- --scene '" +
                        bundled_scene("cornell-box.xml") + "' -D res=48 --output '" +
                        (dir / "cycles.exr").string() + "' --spp " + std::to_string(reference_spp) +
                        " > '" + (dir / "blender.log").string() + "' 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << "blender failed; see " << dir / "blender.log";
  ImageData cycles = load_image(dir / "cycles.exr");
  ASSERT_EQ(cycles.size.x, 48u);
  ASSERT_EQ(cycles.size.y, 48u);

  SceneParameter parameters[] = {{"res", "48"}, {"spp", "1024"}};
  std::unique_ptr<Scene> scene = Scene::load(bundled_scene("cornell-box.xml"), parameters);
  ImageStats ours = stats_of(render_scene(cpu(), *scene));
  // Cycles reports no variance: ours stands for both renders.
  ImageStats reference;
  reference.size = cycles.size;
  reference.spp = reference_spp;
  reference.variance = ours.variance;
  size_t c = cycles.channel_count();
  for (size_t i = 0; i < ours.mean.size(); ++i)
    reference.mean.push_back(float4{cycles.pixels[i * c + 0], cycles.pixels[i * c + 1],
                                    cycles.pixels[i * c + 2], 1.f});
  PixelTest pixels = two_sample_pixel_test(ours, reference);
  MeanTest means = image_mean_test(ours, reference);
  std::printf("[ measured ] luisa vs cycles: %s; %s\n", pixels.summary().c_str(),
              means.summary().c_str());
  print_power("luisa vs cycles", ours, reference);
  EXPECT_TRUE(pixels.passed) << pixels.summary();
  EXPECT_TRUE(means.passed) << means.summary();
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(means.ratio[k], 1.0, 0.01) << "channel " << k;
  std::filesystem::remove_all(dir);
}

TEST(PathIntegrator, NoNonFiniteSampleReachesTheFilm) {
  for (const char *tall : {"white", "mirror"})
    for (const char *depth : {"1", "2", "9", "-1"}) {
      SceneParameter parameters[] = {{"res", "24"}, {"spp", "8"}, {"tall_block", tall},
                                     {"max_depth", depth}};
      std::unique_ptr<Scene> scene = Scene::load(bundled_scene("cornell-box.xml"), parameters);
      RenderResult result = render_scene(cpu(), *scene);
      EXPECT_EQ(result.nonfinite_samples, 0u) << tall << " " << depth;
      double total = 0.0;
      for (float v : result.pixels) {
        ASSERT_TRUE(std::isfinite(v));
        ASSERT_GE(v, 0.f);
        total += v;
      }
      EXPECT_GT(total, 0.0);
    }
}

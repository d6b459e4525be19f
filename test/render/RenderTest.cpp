//===- RenderTest.cpp - the first-light path tracer against analytic values -===//
//
// Direct lighting of the Cornell box's back wall above the blocks has a
// closed form: the light is a polygon that nothing occludes there, so the
// wall's radiance is albedo * Le * F with F the point-to-polygon form
// factor (Lambert's formula). A depth-1 render (next-event estimation and
// BSDF sampling combined by MIS) must agree with it in a per-pixel Z-test.
// Full renders never let a NaN or Inf reach the film.
//
//===----------------------------------------------------------------------===//

#include <luisa/render/image_io.h>
#include <luisa/render/path_tracer.h>
#include <luisa/runtime.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <unistd.h>
#include <array>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;

namespace {

Device &cpu() {
  static Context context;
  static Device device = context.create_device("cpu");
  return device;
}

using d3 = std::array<double, 3>;
d3 to_d3(float3 v) { return {v.x, v.y, v.z}; }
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

} // namespace

TEST(Render, DirectLightingMatchesLambertsFormula) {
  Scene scene = cornell_box();
  RenderOptions options;
  options.resolution = {48u, 48u};
  options.spp = 256;
  options.max_depth = 1;
  PathTracer tracer{cpu(), scene, options};
  Stream stream = cpu().create_stream();
  RenderResult result = tracer.render(stream);
  EXPECT_EQ(result.nonfinite_samples, 0u);

  // The camera of the path tracer, in double precision.
  const Camera &camera = scene.camera;
  d3 o = to_d3(camera.position), f = normalize(to_d3(camera.forward));
  d3 r = normalize(cross(f, to_d3(camera.up))), u = cross(r, f);
  double tan_half = std::tan(0.5 * camera.fov * std::numbers::pi / 180.0);
  // The light polygon: the emitting triangles' outline.
  std::vector<d3> light;
  for (uint32_t i : scene.emitters())
    for (float3 p : {scene.triangles[i].p0, scene.triangles[i].p1, scene.triangles[i].p2})
      if (std::find(light.begin(), light.end(), to_d3(p)) == light.end())
        light.push_back(to_d3(p));
  ASSERT_EQ(light.size(), 4u);
  // Around the rectangle: by angle about its centre in its (xz) plane.
  d3 centre = (light[0] + light[1] + light[2] + light[3]) * 0.25;
  std::sort(light.begin(), light.end(), [&](d3 a, d3 b) {
    return std::atan2(a[2] - centre[2], a[0] - centre[0]) <
           std::atan2(b[2] - centre[2], b[0] - centre[0]);
  });
  const d3 wall_normal{0.0, 0.0, -1.0};
  const double wall_z = 559.2;
  const float3 albedo = scene.materials[0].albedo;
  const float3 emission = scene.triangles[scene.emitters()[0]].emission;

  int tested = 0, outliers = 0;
  double z_sum = 0.0;
  const int sub = 8; // quadrature over the pixel footprint
  for (uint32_t py = 0; py < options.resolution.y; ++py) {
    for (uint32_t px = 0; px < options.resolution.x; ++px) {
      double expected_f = 0.0;
      bool usable = true;
      for (int sy = 0; sy < sub && usable; ++sy) {
        for (int sx = 0; sx < sub && usable; ++sx) {
          double fx = (px + (sx + 0.5) / sub) / options.resolution.x;
          double fy = (py + (sy + 0.5) / sub) / options.resolution.y;
          d3 d = normalize(f + r * ((2.0 * fx - 1.0) * tan_half) +
                           u * ((1.0 - 2.0 * fy) * tan_half));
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
      size_t i = size_t(py) * options.resolution.x + px;
      for (int c = 0; c < 3; ++c) {
        double expected = double(albedo[c]) * emission[c] * expected_f;
        double standard_error = std::sqrt(result.variance[i][c] / options.spp);
        ASSERT_GT(standard_error, 0.0);
        double z = (result.mean[i][c] - expected) / standard_error;
        z_sum += z;
        ++tested;
        if (std::abs(z) > 5.0) {
          ++outliers;
          ADD_FAILURE() << "pixel (" << px << ", " << py << ") channel " << c
                        << ": " << result.mean[i][c] << " vs " << expected
                        << " (z = " << z << ")";
        }
      }
    }
  }
  std::printf("[ measured ] %d pixel channels, mean z %.3f, aggregate z %.2f\n",
              tested, z_sum / tested, z_sum / std::sqrt(double(tested)));
  EXPECT_GT(tested, 300);
  EXPECT_EQ(outliers, 0);
  // The sum of independent z-scores is itself standard normal.
  EXPECT_LT(std::abs(z_sum / std::sqrt(double(tested))), 4.5);
}

TEST(Render, NoNonFiniteSampleReachesTheFilm) {
  for (bool mirror : {false, true}) {
    for (PixelFilter filter : {PixelFilter::BOX, PixelFilter::GAUSSIAN}) {
      RenderOptions options;
      options.resolution = {32u, 24u};
      options.spp = 8;
      options.filter = filter;
      PathTracer tracer{cpu(), cornell_box(mirror), options};
      Stream stream = cpu().create_stream();
      RenderResult result = tracer.render(stream);
      EXPECT_EQ(result.nonfinite_samples, 0u);
      double total = 0.0;
      for (const float4 &p : result.mean)
        for (int c = 0; c < 3; ++c) {
          ASSERT_TRUE(std::isfinite(p[c]));
          ASSERT_GE(p[c], 0.f);
          total += p[c];
        }
      EXPECT_GT(total, 0.0);
      EXPECT_EQ(tracer.explanation().front().find("diffuse, mirror") != std::string::npos,
                mirror);
    }
  }
}

TEST(Render, BackendsAgreeStatistically) {
  // Every other backend against the cpu: independent renders (different
  // seeds) of the full path tracer, compared per pixel and channel by a
  // two-sample z-test on the means, and by the spread of the variances.
  RenderOptions options;
  options.resolution = {40u, 40u};
  options.spp = 64;
  Stream cpu_stream = cpu().create_stream();
  RenderResult reference = PathTracer{cpu(), cornell_box(), options}.render(cpu_stream);
  int compared = 0;
  for (const std::string &backend : Context::installed_backends()) {
    if (backend == "cpu")
      continue;
    static Context context;
    std::unique_ptr<Device> device;
    try {
      device = std::make_unique<Device>(context.create_device(backend));
    } catch (const RuntimeError &e) {
      std::printf("SKIPPED: backend %s: %s\n", backend.c_str(), e.what());
      continue;
    }
    RenderOptions other = options;
    other.seed = 7;
    Stream stream = device->create_stream();
    RenderResult result = PathTracer{*device, cornell_box(), other}.render(stream);
    EXPECT_EQ(result.nonfinite_samples, 0u) << backend;
    int outliers = 0, tested = 0;
    double z_sum = 0.0, log_variance_ratio = 0.0;
    int variance_pairs = 0;
    for (size_t i = 0; i < result.mean.size(); ++i)
      for (int c = 0; c < 3; ++c) {
        double v1 = reference.variance[i][c], v2 = result.variance[i][c];
        double se = std::sqrt((v1 + v2) / options.spp);
        if (se == 0.0) {
          EXPECT_EQ(reference.mean[i][c], result.mean[i][c]);
          continue;
        }
        double z = (result.mean[i][c] - reference.mean[i][c]) / se;
        z_sum += z;
        ++tested;
        if (std::abs(z) > 5.0)
          ++outliers;
        if (v1 > 0.0 && v2 > 0.0) {
          log_variance_ratio += std::log(v2 / v1);
          ++variance_pairs;
        }
      }
    double aggregate = z_sum / std::sqrt(double(tested));
    double mean_log_ratio = log_variance_ratio / variance_pairs;
    std::printf("[ measured ] %s vs cpu: %d pixel channels, %d with |z| > 5, aggregate z "
                "%.2f, mean log variance ratio %.3f\n",
                backend.c_str(), tested, outliers, aggregate, mean_log_ratio);
    EXPECT_LE(outliers, 1) << backend;
    EXPECT_LT(std::abs(aggregate), 4.5) << backend;
    EXPECT_LT(std::abs(mean_log_ratio), 0.1) << backend;
    ++compared;
  }
  if (compared == 0)
    GTEST_SKIP() << "SKIPPED: backend: no backend besides cpu to compare";
}

TEST(Render, BadOptionsAreErrors) {
  RenderOptions options;
  options.spp = 0;
  EXPECT_THROW(PathTracer(cpu(), cornell_box(), options), std::invalid_argument);
  options = {};
  options.resolution = {0u, 16u};
  EXPECT_THROW(PathTracer(cpu(), cornell_box(), options), std::invalid_argument);
  Scene dark = cornell_box();
  for (SceneTriangle &t : dark.triangles)
    t.emission = float3{0.f, 0.f, 0.f};
  EXPECT_THROW(PathTracer(cpu(), dark, RenderOptions{}), std::invalid_argument);
}

TEST(Render, ImagesRoundTripThroughExr) {
  auto dir = std::filesystem::temp_directory_path() / "luisa-render-test";
  std::filesystem::create_directories(dir);
  std::vector<float4> pixels;
  for (int i = 0; i < 12; ++i)
    pixels.push_back(float4{i * 0.5f, -1.f, 1e20f, 1.f});
  save_exr(dir / "a.exr", {4u, 3u}, pixels);
  uint2 resolution;
  std::vector<float4> back = load_exr(dir / "a.exr", resolution);
  EXPECT_EQ(resolution.x, 4u);
  EXPECT_EQ(resolution.y, 3u);
  for (size_t i = 0; i < pixels.size(); ++i)
    for (int c = 0; c < 3; ++c)
      EXPECT_EQ(back[i][c], pixels[i][c]);
  save_png(dir / "a.png", {4u, 3u}, pixels);
  EXPECT_GT(std::filesystem::file_size(dir / "a.png"), 0u);
  EXPECT_THROW(save_image(dir / "a.bmp", {4u, 3u}, pixels), std::runtime_error);
  EXPECT_THROW(save_png(dir / "missing" / "a.png", {4u, 3u}, pixels), std::runtime_error);
  EXPECT_THROW(save_exr(dir / "b.exr", {5u, 3u}, pixels), std::runtime_error);
  EXPECT_NEAR(srgb_encode(0.5f), 0.7354f, 1e-4f);
  std::filesystem::remove_all(dir);
}

TEST(Render, MatchesTheCyclesReference) {
  // The same Cornell box rendered by Blender's Cycles (renderer/reference/
  // cycles_cornell_box.py, CPU) at 4 times the samples is the independent
  // reference: per pixel and channel a z-test of our mean against Cycles',
  // with our per-sample variance for both renders (Cycles reports none).
  if (std::system("command -v blender > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "SKIPPED: blender is not installed (Debian package blender; "
                    "scripts/bootstrap.sh installs it)";
  auto dir = std::filesystem::temp_directory_path() /
             ("luisa-cycles-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  constexpr uint32_t size = 48, spp = 1024, reference_spp = 4096;
  std::string command = "blender -b --factory-startup -noaudio -P '" +
                        std::string(LUISA_CYCLES_SCRIPT) + "' -- --output '" +
                        (dir / "cycles.exr").string() + "' --resolution " +
                        std::to_string(size) + " --spp " + std::to_string(reference_spp) +
                        " --max-depth 8 > '" + (dir / "blender.log").string() + "' 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << "blender failed; see " << dir / "blender.log";
  uint2 reference_size;
  std::vector<float4> reference = load_exr(dir / "cycles.exr", reference_size);
  ASSERT_EQ(reference_size.x, size);
  ASSERT_EQ(reference_size.y, size);

  RenderOptions options;
  options.resolution = {size, size};
  options.spp = spp;
  options.max_depth = 8;
  Stream stream = cpu().create_stream();
  RenderResult ours = PathTracer{cpu(), cornell_box(), options}.render(stream);
  EXPECT_EQ(ours.nonfinite_samples, 0u);

  int outliers = 0, tested = 0;
  double z_sum = 0.0;
  std::array<double, 3> ours_total{}, reference_total{};
  for (size_t i = 0; i < ours.mean.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      ours_total[c] += ours.mean[i][c];
      reference_total[c] += reference[i][c];
      double variance = ours.variance[i][c] * (1.0 / spp + 1.0 / reference_spp);
      if (variance <= 0.0)
        continue;
      double z = (ours.mean[i][c] - reference[i][c]) / std::sqrt(variance);
      ++tested;
      z_sum += z;
      outliers += std::abs(z) > 5.0;
    }
  double aggregate = z_sum / std::sqrt(double(tested));
  std::printf("[ measured ] luisa vs cycles: %d pixel channels, %d with |z| > 5, aggregate z "
              "%.2f, mean ratio %.4f %.4f %.4f\n",
              tested, outliers, aggregate, ours_total[0] / reference_total[0],
              ours_total[1] / reference_total[1], ours_total[2] / reference_total[2]);
  EXPECT_GT(tested, int(size * size * 3 * 9 / 10));
  EXPECT_LE(outliers, 2);
  EXPECT_LT(std::abs(aggregate), 4.5);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(ours_total[c] / reference_total[c], 1.0, 0.01) << "channel " << c;
  std::filesystem::remove_all(dir);
}

//===- EnvironmentTest.cpp - the constant and envmap emitters ----------------===//
//
// On every backend:
// - the furnace: a diffuse sphere of albedo a under a constant environment
//   L renders a L wherever it covers a pixel (L around it), with `path`
//   at a large max_depth (a convex sphere sees no inter-reflection) and
//   with `direct`;
// - envmap sampling against its pdf: a chi-square test over directions of
//   what sample_emitter draws against environment_pdf integrated per cell,
//   for a noisy map, a dark map with a single bright texel (a sun), the
//   museum, with rotations; the pdf is checked to be what envmap.cpp says
//   (patch luminance times solid angle, computed here independently);
// - the envmap seen directly: environment() at every texel's direction is
//   that texel (orientation, to_world, the poles and the seam), and a
//   camera's render is the image looked up as Mitsuba's envmap does
//   (written out here in double precision) over each pixel;
// - next-event estimation and BSDF sampling of an envmap estimate the same
//   image (`direct` with emitter samples only, BSDF samples only, and
//   `path` at depth 2), which also checks the MIS weights;
// - no NaN or Inf from any of it, bad parameters as located errors, and the
//   power estimate.
//
//===----------------------------------------------------------------------===//

#include "support/render_support.h"

#include <luisa/core/math.h>
#include <luisa/render/base/device_scene.h>
#include <luisa/render/image_io.h>
#include <luisa/dsl/syntax.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/special_functions/erf.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <numeric>
#include <random>
#include <unistd.h>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
using namespace luisa::render::test;

namespace {

constexpr double pi = std::numbers::pi;

/// A directory of the images the tests write.
std::filesystem::path scratch() {
  static std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() /
             ("luisa-environment-test-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

struct Map {
  uint32_t width = 0, height = 0;
  std::vector<double3> texels; // row-major from the top
  [[nodiscard]] const double3 &at(uint32_t i, uint32_t j) const { return texels[size_t(j) * width + i]; }
};

std::string write_exr(const std::string &name, const Map &map) {
  ImageData image;
  image.size = uint2{map.width, map.height};
  image.channels = {"R", "G", "B"};
  for (const double3 &t : map.texels) {
    image.pixels.push_back(static_cast<float>(t.x));
    image.pixels.push_back(static_cast<float>(t.y));
    image.pixels.push_back(static_cast<float>(t.z));
  }
  std::filesystem::path path = scratch() / name;
  save_exr(path, image);
  return path.string();
}

Map noisy_map(uint32_t width, uint32_t height, uint64_t seed) {
  std::mt19937_64 rng{seed};
  std::exponential_distribution<double> e{1.0};
  Map m{width, height, {}};
  for (uint32_t k = 0; k < width * height; ++k)
    m.texels.push_back(double3{e(rng), e(rng), e(rng)});
  return m;
}

Map sun_map(uint32_t width, uint32_t height, uint32_t si, uint32_t sj) {
  Map m{width, height, std::vector<double3>(size_t(width) * height, double3{0.01, 0.012, 0.015})};
  m.texels[size_t(sj) * width + si] = double3{4000.0, 3500.0, 3000.0};
  return m;
}

Map load_map(const std::string &file) {
  ImageData image = load_image(file);
  Map m{image.size.x, image.size.y, {}};
  size_t c = image.channel_count();
  int r = image.channel("R"), g = image.channel("G"), b = image.channel("B");
  for (size_t k = 0; k < size_t(m.width) * m.height; ++k)
    m.texels.push_back(double3{image.pixels[k * c + r], image.pixels[k * c + g], image.pixels[k * c + b]});
  return m;
}

/// A rotation written as the scene file's <rotate> elements (composed in
/// double precision, as the scene loader composes them) and for the host.
struct Rotation {
  std::vector<std::pair<double3, double>> steps; // axis, degrees; applied in order
  [[nodiscard]] Transform transform() const {
    Transform t;
    for (const auto &[axis, degrees] : steps)
      t = Transform::rotate(axis, degrees) * t;
    return t;
  }
  [[nodiscard]] std::string xml() const {
    std::string s = R"(<transform name="to_world">)";
    for (const auto &[axis, degrees] : steps)
      s += "<rotate x=\"" + std::to_string(axis.x) + "\" y=\"" + std::to_string(axis.y) + "\" z=\"" +
           std::to_string(axis.z) + "\" angle=\"" + std::to_string(degrees) + "\"/>";
    return s + "</transform>";
  }
  [[nodiscard]] double3 to_world(double3 d) const { return _t.apply_vector(d); }
  [[nodiscard]] double3 to_local(double3 d) const {
    double3 r;
    for (int c = 0; c < 3; ++c)
      r[c] = _t(0, c) * d.x + _t(1, c) * d.y + _t(2, c) * d.z;
    return r;
  }
  Rotation(std::vector<std::pair<double3, double>> s) : steps{std::move(s)}, _t{transform()} {}

private:
  Transform _t;
};

Rotation identity() { return Rotation{{}}; }
Rotation tilted() { return Rotation{{{double3{0.0, 1.0, 0.0}, 75.0}, {double3{0.0, 0.0, 1.0}, 30.0}}}; }

std::string envmap_xml(const std::string &file, const Rotation &rotation, double scale = 1.0) {
  return R"(<emitter type="envmap"><string name="filename" value=")" + file +
         R"("/><float name="scale" value=")" + std::to_string(scale) + R"("/>)" + rotation.xml() +
         "</emitter>";
}

// --- Mitsuba's envmap written out on the host ---------------------------------

double2 direction_to_uv(double3 d) {
  return double2{std::atan2(d.x, -d.z) / (2.0 * pi), std::acos(std::clamp(d.y, -1.0, 1.0)) / pi};
}
double3 uv_to_direction(double u, double v) {
  double theta = v * pi, phi = u * 2.0 * pi;
  return double3{std::sin(phi) * std::sin(theta), std::cos(theta), -std::cos(phi) * std::sin(theta)};
}
/// eval_spectrum: phi texel-centred and periodic, theta corner-aligned and clamped.
double3 mitsuba_lookup(const Map &m, double2 uv) {
  double u = uv.x - std::floor(uv.x), v = std::clamp(uv.y, 0.0, 1.0);
  double x = u * m.width - 0.5, y = v * (m.height - 1.0);
  double x0 = std::floor(x), y0 = std::min(std::floor(y), m.height - 2.0);
  double fx = x - x0, fy = y - y0;
  uint32_t i0 = uint32_t((int64_t(x0) + m.width) % m.width), i1 = (i0 + 1) % m.width;
  uint32_t j0 = uint32_t(y0), j1 = j0 + 1;
  double3 top = m.at(i0, j0) * (1.0 - fx) + m.at(i1, j0) * fx;
  double3 bottom = m.at(i0, j1) * (1.0 - fx) + m.at(i1, j1) * fx;
  return top * (1.0 - fy) + bottom * fy;
}

// --- kernels against the device scene -------------------------------------------

/// A scene holding only the environment (and a speck of a shape, which
/// every scene needs), its device scene, and kernels probing it.
class EnvironmentProbe {
public:
  EnvironmentProbe(Device &device, const std::string &emitter) : _device{&device} {
    _scene = scene_from(R"(<scene version="3.0.0">
  <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="1"/>
    <integer name="height" value="1"/></film></sensor>
  <shape type="sphere"><point name="center" x="0" y="-1000" z="0"/><float name="radius" value="0.001"/></shape>
  )" + emitter + "</scene>");
    RenderOptions options;
    options.device_scene_only = true;
    _pipeline = std::make_unique<Pipeline>(device, *_scene, options);
    const device::DeviceScene &scene = _pipeline->device_scene();
    Kernel1D sample = [&](BufferVar<float2> u, BufferVar<float4> out0, BufferVar<float4> out1) {
      UInt i = dispatch_id().x;
      device::SurfaceInteraction it;
      it.p = make_float3(0.f);
      it.ng = make_float3(0.f, 0.f, 1.f);
      it.shading = device::Frame::from_normal(it.ng);
      it.uv = make_float2(0.f);
      it.wi = it.ng;
      it.t = 1.f;
      it.instance = 0u;
      it.primitive = 0u;
      it.material = ~0u;
      it.light = ~0u;
      device::SampledWavelengths swl;
      device::EmitterSample e = scene.sample_emitter(it, 0.f, u.read(i), swl);
      out0.write(i, make_float4(e.sample.wo, e.sample.pdf));
      out1.write(i, make_float4(e.sample.L, cast<float>(isinf(e.sample.distance))));
    };
    Kernel1D evaluate = [&](BufferVar<float4> d, BufferVar<float4> out) {
      UInt i = dispatch_id().x;
      device::SampledWavelengths swl;
      Float3 w = d.read(i).xyz();
      out.write(i, make_float4(scene.environment(w, swl), scene.environment_pdf(w)));
    };
    _sample = device.compile(sample);
    _evaluate = device.compile(evaluate);
  }

  struct Sample {
    double3 wo;
    double pdf;
    double3 L;
    bool at_infinity;
  };
  std::vector<Sample> sample(const std::vector<float2> &u) {
    size_t n = u.size();
    Buffer<float2> in = _device->create_buffer<float2>(n);
    Buffer<float4> out0 = _device->create_buffer<float4>(n), out1 = _device->create_buffer<float4>(n);
    std::vector<float4> a(n), b(n);
    Stream stream = _device->create_stream();
    stream << in.copy_from(u.data()) << _sample(in, out0, out1).dispatch(n) << out0.copy_to(a.data())
           << out1.copy_to(b.data()) << synchronize();
    std::vector<Sample> s(n);
    for (size_t i = 0; i < n; ++i)
      s[i] = Sample{double3{a[i].x, a[i].y, a[i].z}, a[i].w, double3{b[i].x, b[i].y, b[i].z},
                    b[i].w == 1.f};
    return s;
  }
  /// environment() and environment_pdf() along world directions.
  std::vector<std::pair<double3, double>> evaluate(const std::vector<double3> &directions) {
    size_t n = directions.size();
    std::vector<float4> in(n), out(n);
    for (size_t i = 0; i < n; ++i)
      in[i] = float4{float(directions[i].x), float(directions[i].y), float(directions[i].z), 0.f};
    Buffer<float4> a = _device->create_buffer<float4>(n), b = _device->create_buffer<float4>(n);
    Stream stream = _device->create_stream();
    stream << a.copy_from(in.data()) << _evaluate(a, b).dispatch(n) << b.copy_to(out.data())
           << synchronize();
    std::vector<std::pair<double3, double>> r(n);
    for (size_t i = 0; i < n; ++i)
      r[i] = {double3{out[i].x, out[i].y, out[i].z}, out[i].w};
    return r;
  }
  [[nodiscard]] Pipeline &pipeline() { return *_pipeline; }
  [[nodiscard]] Scene &scene() { return *_scene; }

private:
  Device *_device;
  std::unique_ptr<Scene> _scene;
  std::unique_ptr<Pipeline> _pipeline;
  Shader<1, Buffer<float2>, Buffer<float4>, Buffer<float4>> _sample;
  Shader<1, Buffer<float4>, Buffer<float4>> _evaluate;
};

std::string backend_name(Device &device) { return std::string(device.backend_name()); }

// --- the chi-square test -----------------------------------------------------------

/// The patches of envmap.cpp: between texel centres, patch (c, j) spans u in
/// [(c + 1/2) / W, (c + 3/2) / W) and theta in [j, j + 1] pi / (H - 1). Cells
/// are blocks of `block` x `block` patches, or (block 0) quarters of a patch
/// (halves in u and in cos theta).
struct Cells {
  uint32_t width, height, block;
  [[nodiscard]] uint32_t rows() const { return height - 1; }
  [[nodiscard]] uint32_t columns() const { return width; }
  [[nodiscard]] uint32_t cells_x() const {
    return block == 0 ? 2 * columns() : (columns() + block - 1) / block;
  }
  [[nodiscard]] uint32_t cells_y() const {
    return block == 0 ? 2 * rows() : (rows() + block - 1) / block;
  }
  /// The patch of a local direction and the position within it: (column,
  /// row, fraction of u, fraction of cos theta).
  void locate(double3 local, uint32_t &c, uint32_t &j, double &fu, double &fc) const {
    double2 uv = direction_to_uv(local);
    double u = uv.x - std::floor(uv.x);
    double x = u * width - 0.5 + width;
    double x0 = std::floor(x);
    c = uint32_t(int64_t(x0) % width);
    fu = x - x0;
    j = std::min(uint32_t(uv.y * rows()), rows() - 1);
    double c0 = std::cos(j * pi / rows()), c1 = std::cos((j + 1) * pi / rows());
    fc = std::clamp((c0 - local.y) / (c0 - c1), 0.0, 1.0);
  }
  [[nodiscard]] size_t cell_of(double3 local) const {
    uint32_t c, j;
    double fu, fc;
    locate(local, c, j, fu, fc);
    if (block == 0)
      return size_t(2 * j + (fc >= 0.5)) * cells_x() + 2 * c + (fu >= 0.5);
    return size_t(j / block) * cells_x() + c / block;
  }
  /// A local direction at fractions (fu, fc) of patch (c, j).
  [[nodiscard]] double3 at(uint32_t c, uint32_t j, double fu, double fc) const {
    double c0 = std::cos(j * pi / rows()), c1 = std::cos((j + 1) * pi / rows());
    double cos_theta = c0 + (c1 - c0) * fc, sin_theta = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
    double phi = 2.0 * pi * (c + 0.5 + fu) / width;
    return double3{std::sin(phi) * sin_theta, cos_theta, -std::cos(phi) * sin_theta};
  }
  [[nodiscard]] double solid_angle(uint32_t j) const {
    return 2.0 * pi / width * (std::cos(j * pi / rows()) - std::cos((j + 1) * pi / rows()));
  }
};

struct ChiSquare {
  double statistic = 0.0, p_value = 0.0;
  int dof = 0;
  bool impossible = false;
};

/// Mitsuba's pooled statistic (statistics.h) and its p-value.
ChiSquare chi_square(const std::vector<double> &observed, const std::vector<double> &expected) {
  PooledStatistic pooled = pooled_statistic(observed, expected);
  ChiSquare r;
  r.statistic = pooled.statistic;
  r.dof = pooled.dof;
  r.impossible = pooled.impossible;
  boost::math::chi_squared distribution(std::max(r.dof, 1));
  r.p_value = boost::math::cdf(boost::math::complement(distribution, r.statistic));
  return r;
}

struct MapCase {
  std::string name;
  Map map;
  Rotation rotation;
  uint32_t block; // 0: quarter patches
};

std::vector<MapCase> map_cases() {
  std::vector<MapCase> cases;
  cases.push_back({"noisy 24x12, identity", noisy_map(24, 12, 1), identity(), 0});
  cases.push_back({"noisy 16x9, tilted", noisy_map(16, 9, 2), tilted(), 0});
  cases.push_back({"sun 32x16, identity", sun_map(32, 16, 20, 5), identity(), 0});
  cases.push_back({"sun at the pole and the seam 32x16, tilted", sun_map(32, 16, 31, 0), tilted(), 0});
  cases.push_back({"one texel (padded to 2x3)", Map{1, 1, {double3{0.3, 0.5, 0.7}}}, tilted(), 0});
  if (!shared_data().empty())
    cases.push_back({"museum 512x256, tilted", load_map(shared_data() + "/common/textures/museum.exr"),
                     tilted(), 8});
  return cases;
}

double luminance_of(double3 c) { return 0.212671 * c.x + 0.715160 * c.y + 0.072169 * c.z; }

} // namespace

TEST(Environment, EnvmapSamplesFollowTheirPdfOnEveryBackend) {
  std::vector<MapCase> cases = map_cases();
  const size_t n = size_t(1) << 20;
  const int tests = int(cases.size() * devices().size());
  const double significance = 1.0 - std::pow(1.0 - 0.01, 1.0 / tests);
  std::mt19937_64 rng{0x5eed};
  UnitUniform<float> uniform;
  std::vector<float2> u(n);
  for (float2 &x : u)
    x = float2{std::min(uniform(rng), 0x1.fffffep-1f), std::min(uniform(rng), 0x1.fffffep-1f)};
  // The corners of the unit square too: no sample may fail there.
  u[0] = float2{0.f, 0.f};
  u[1] = float2{0x1.fffffep-1f, 0x1.fffffep-1f};
  u[2] = float2{0.f, 0x1.fffffep-1f};
  u[3] = float2{0x1.fffffep-1f, 0.f};
  for (const MapCase &mc : cases) {
    std::string file = write_exr("chi2-" + std::to_string(&mc - cases.data()) + ".exr", mc.map);
    // The padded image the emitter sees (Mitsuba's pad_to).
    Map padded{std::max(mc.map.width, 2u), std::max(mc.map.height, 3u), {}};
    for (uint32_t j = 0; j < padded.height; ++j)
      for (uint32_t i = 0; i < padded.width; ++i)
        padded.texels.push_back(mc.map.at(std::min(i, mc.map.width - 1), std::min(j, mc.map.height - 1)));
    Cells cells{padded.width, padded.height, mc.block};
    for (Device *device : devices()) {
      SCOPED_TRACE(mc.name + " on " + backend_name(*device));
      EnvironmentProbe probe{*device, envmap_xml(file, mc.rotation)};
      auto start = std::chrono::steady_clock::now();
      std::vector<EnvironmentProbe::Sample> samples = probe.sample(u);

      // The pdf per patch: constant over the patch (checked at its centre
      // and four inset corners), and what the header says.
      uint32_t rows = cells.rows(), columns = cells.columns();
      // (Inset from the edges: a patch next to a pole is narrow in direction.)
      const double inset[5][2] = {{0.5, 0.5}, {0.02, 0.05}, {0.98, 0.05}, {0.02, 0.95}, {0.98, 0.95}};
      std::vector<double3> probes;
      for (uint32_t j = 0; j < rows; ++j)
        for (uint32_t c = 0; c < columns; ++c)
          for (const auto &f : inset)
            probes.push_back(mc.rotation.to_world(cells.at(c, j, f[0], f[1])));
      std::vector<std::pair<double3, double>> values = probe.evaluate(probes);
      std::vector<double> patch_pdf(size_t(rows) * columns), independent(size_t(rows) * columns);
      double total = 0.0, worst_constancy = 0.0, worst_formula = 0.0, integral = 0.0;
      for (uint32_t j = 0; j < rows; ++j)
        for (uint32_t c = 0; c < columns; ++c) {
          uint32_t c1 = (c + 1) % padded.width;
          double mean = 0.25 * (std::max(0.0, luminance_of(padded.at(c, j))) +
                                std::max(0.0, luminance_of(padded.at(c1, j))) +
                                std::max(0.0, luminance_of(padded.at(c, j + 1))) +
                                std::max(0.0, luminance_of(padded.at(c1, j + 1))));
          independent[size_t(j) * columns + c] = mean;
          total += mean * cells.solid_angle(j);
        }
      for (size_t k = 0; k < patch_pdf.size(); ++k) {
        double centre = values[k * 5].second;
        for (int f = 1; f < 5; ++f)
          worst_constancy = std::max(worst_constancy, std::abs(values[k * 5 + f].second - centre) /
                                                          std::max(centre, 1e-30));
        patch_pdf[k] = centre;
        integral += centre * cells.solid_angle(uint32_t(k / columns));
        double expected = independent[k] / total;
        worst_formula = std::max(worst_formula, std::abs(centre - expected) / std::max(expected, 1e-12));
      }
      EXPECT_LT(worst_constancy, 1e-5) << "the pdf varies inside a patch";
      EXPECT_LT(worst_formula, 1e-4) << "pdf != luminance / its integral over the sphere";
      EXPECT_NEAR(integral, 1.0, 1e-4);

      // Every sample: a unit direction at infinity with pdf and radiance
      // as environment() and environment_pdf() give them.
      std::vector<double3> directions;
      for (const auto &s : samples)
        directions.push_back(s.wo);
      std::vector<std::pair<double3, double>> at_samples = probe.evaluate(directions);
      size_t bad = 0, pdf_mismatch = 0, radiance_mismatch = 0;
      double weight_sample = 0.0, weight_lookup = 0.0;
      std::vector<double> observed(size_t(cells.cells_x()) * cells.cells_y(), 0.0);
      for (size_t i = 0; i < n; ++i) {
        const auto &s = samples[i];
        bool finite = std::isfinite(s.pdf) && std::isfinite(s.L.x + s.L.y + s.L.z) &&
                      std::isfinite(s.wo.x + s.wo.y + s.wo.z);
        if (!finite || !(s.pdf > 0.0) || std::abs(length(s.wo) - 1.0) > 1e-5 || !s.at_infinity) {
          ++bad;
          continue;
        }
        pdf_mismatch += std::abs(at_samples[i].second - s.pdf) > 1e-4 * s.pdf;
        double3 d = at_samples[i].first - s.L;
        double scale = std::max({at_samples[i].first.x, at_samples[i].first.y, at_samples[i].first.z, 1e-3});
        radiance_mismatch += std::max({std::abs(d.x), std::abs(d.y), std::abs(d.z)}) > 1e-3 * scale;
        weight_sample += luminance_of(s.L) / s.pdf;
        weight_lookup += luminance_of(at_samples[i].first) / at_samples[i].second;
        observed[cells.cell_of(mc.rotation.to_local(s.wo))] += 1.0;
      }
      EXPECT_EQ(bad, 0u) << "samples not finite, of pdf 0, not unit or not at infinity";
      // Directions on a patch's edge may land in its neighbour when the
      // direction is looked up again.
      EXPECT_LT(double(pdf_mismatch), 1e-3 * n) << "sample pdf != environment_pdf";
      // The sample's radiance is looked up from its (u, v), environment()'s
      // from the direction: next to a very bright texel (and at a pole) an
      // ulp of the direction changes the radiance by more than 1e-3, so a
      // few such samples are allowed, but not in the mean of the weights.
      EXPECT_LT(double(radiance_mismatch), 1e-2 * n) << "sample radiance != environment";
      EXPECT_NEAR(weight_sample / weight_lookup, 1.0, 1e-4) << "mean weight L / pdf";

      std::vector<double> expected(observed.size(), 0.0);
      for (uint32_t j = 0; j < rows; ++j)
        for (uint32_t c = 0; c < columns; ++c) {
          double mass = patch_pdf[size_t(j) * columns + c] * cells.solid_angle(j) * double(n);
          if (cells.block == 0) {
            // The pdf is constant on the patch: each quarter has a quarter
            // of its solid angle.
            for (int q = 0; q < 4; ++q)
              expected[size_t(2 * j + q / 2) * cells.cells_x() + 2 * c + q % 2] += 0.25 * mass;
          } else {
            expected[size_t(j / cells.block) * cells.cells_x() + c / cells.block] += mass;
          }
        }
      ChiSquare chi2 = chi_square(observed, expected);
      double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::printf("[envmap chi2] %s on %s: chi2 %.1f, dof %d, p %.3g (significance %.3g), %zu "
                  "samples, %zu cells, pdf integral %.6f, worst pdf error %.1e, %.2f s\n",
                  mc.name.c_str(), backend_name(*device).c_str(), chi2.statistic, chi2.dof,
                  chi2.p_value, significance, n, observed.size(), integral, worst_formula, seconds);
      EXPECT_FALSE(chi2.impossible) << "samples where the pdf is 0";
      EXPECT_GE(chi2.p_value, significance);
      EXPECT_GT(chi2.dof, 10);
    }
  }
}

TEST(Environment, SunTexelReceivesItsShareOfSamples) {
  // The four patches around a bright texel hold nearly all the luminance:
  // the share of samples there is fixed by the texel values alone.
  Map map = sun_map(32, 16, 20, 5);
  std::string file = write_exr("sun-share.exr", map);
  Cells cells{32, 16, 1};
  double sun = 0.0, total = 0.0;
  for (uint32_t j = 0; j < cells.rows(); ++j)
    for (uint32_t c = 0; c < cells.columns(); ++c) {
      uint32_t c1 = (c + 1) % 32;
      double mean = 0.25 * (luminance_of(map.at(c, j)) + luminance_of(map.at(c1, j)) +
                            luminance_of(map.at(c, j + 1)) + luminance_of(map.at(c1, j + 1)));
      total += mean * cells.solid_angle(j);
      if ((c == 19 || c == 20) && (j == 4 || j == 5))
        sun += mean * cells.solid_angle(j);
    }
  double share = sun / total;
  ASSERT_GT(share, 0.9);
  const size_t n = 1 << 18;
  std::vector<float2> u(n);
  std::mt19937_64 rng{3};
  UnitUniform<float> uniform;
  for (float2 &x : u)
    x = float2{std::min(uniform(rng), 0x1.fffffep-1f), std::min(uniform(rng), 0x1.fffffep-1f)};
  for (Device *device : devices()) {
    EnvironmentProbe probe{*device, envmap_xml(file, identity())};
    size_t in = 0;
    for (const auto &s : probe.sample(u)) {
      uint32_t c, j;
      double fu, fc;
      cells.locate(s.wo, c, j, fu, fc);
      in += (c == 19 || c == 20) && (j == 4 || j == 5);
    }
    double sigma = std::sqrt(share * (1.0 - share) / n);
    EXPECT_NEAR(double(in) / n, share, 5.0 * sigma) << backend_name(*device);
  }
}

TEST(Environment, EnvmapTexelsAreSeenInTheirDirections) {
  // environment() at each texel's direction (texel-centred u, corner-aligned
  // v, then to_world) is that texel times scale: orientation and the seam
  // (the first and last rows lie on the poles, where u is undefined).
  Map map = noisy_map(12, 7, 5);
  std::string file = write_exr("texels.exr", map);
  for (const Rotation &rotation : {identity(), tilted()}) {
    std::vector<double3> directions;
    for (uint32_t j = 1; j + 1 < map.height; ++j)
      for (uint32_t i = 0; i < map.width; ++i)
        directions.push_back(rotation.to_world(uv_to_direction((i + 0.5) / map.width, double(j) / (map.height - 1))));
    // Known directions in the emitter's frame: +x is u = 1/4, +z the
    // centre column, -z the seam between the last column and the first.
    directions.push_back(rotation.to_world(double3{1.0, 0.0, 0.0}));
    directions.push_back(rotation.to_world(double3{0.0, 0.0, 1.0}));
    directions.push_back(rotation.to_world(double3{0.0, 0.0, -1.0}));
    for (Device *device : devices()) {
      EnvironmentProbe probe{*device, envmap_xml(file, rotation, 2.5)};
      std::vector<std::pair<double3, double>> values = probe.evaluate(directions);
      double worst = 0.0;
      size_t base = size_t(map.width) * (map.height - 2);
      for (size_t k = 0; k < base; ++k) {
        double3 expected = map.texels[k + map.width] * 2.5;
        for (int c = 0; c < 3; ++c)
          worst = std::max(worst, std::abs(values[k].first[c] - expected[c]) / 2.5);
      }
      EXPECT_LT(worst, 1e-4) << backend_name(*device);
      // u = 1/4 lies on the column whose centre is 1/4 (12 columns: 2.5,
      // i.e. halfway between columns 2 and 3), v = 1/2 between rows 3 and 3.
      double3 expected[3] = {mitsuba_lookup(map, double2{0.25, 0.5}) * 2.5,
                             mitsuba_lookup(map, double2{0.5, 0.5}) * 2.5,
                             (map.at(0, 3) + map.at(11, 3)) * 0.5 * 2.5};
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c)
          EXPECT_NEAR(values[base + k].first[c], expected[k][c], 1e-4 * 2.5 * 8.0)
              << backend_name(*device) << " axis direction " << k;
    }
  }
}

namespace {

/// Camera rays of `camera` for film positions (normalized), computed by
/// the camera's own kernel on the cpu.
std::vector<double3> camera_directions(const Camera &camera, const std::vector<float2> &films) {
  size_t n = films.size();
  Buffer<float2> in = cpu().create_buffer<float2>(n);
  Buffer<float4> out = cpu().create_buffer<float4>(n);
  Kernel1D k = [&] {
    UInt i = dispatch_id().x;
    device::CameraRay ray = camera.generate_ray(in->read(i), make_float2(0.5f));
    out->write(i, make_float4(normalize(ray.ray.direction), 0.f));
  };
  auto shader = cpu().compile(k);
  std::vector<float4> host(n);
  Stream stream = cpu().create_stream();
  stream << in.copy_from(films.data()) << shader().dispatch(n) << out.copy_to(host.data())
         << synchronize();
  std::vector<double3> d(n);
  for (size_t i = 0; i < n; ++i)
    d[i] = double3{host[i].x, host[i].y, host[i].z};
  return d;
}

std::string camera_scene(const std::string &integrator, const std::string &emitter, int width,
                         int height, int spp) {
  return R"(<scene version="3.0.0">
  )" + integrator + R"(
  <sensor type="perspective">
    <float name="fov" value="100"/>
    <transform name="to_world"><lookat origin="0, 0, 0" target="0.3, 0.8, 1" up="0, 1, 0"/></transform>
    <sampler type="independent"><integer name="sample_count" value=")" +
         std::to_string(spp) + R"("/></sampler>
    <film type="hdrfilm"><integer name="width" value=")" + std::to_string(width) +
         R"("/><integer name="height" value=")" + std::to_string(height) + R"("/>
      <rfilter type="box"/></film>
  </sensor>
  <shape type="sphere"><point name="center" x="0" y="0" z="-50"/><float name="radius" value="0.01"/></shape>
  )" + emitter + "</scene>";
}

} // namespace

TEST(Environment, CameraSeesTheEnvmapAsMitsubaLooksItUp) {
  // A camera looking up and away from the axes at a tilted envmap: each
  // pixel's mean is the image looked up as Mitsuba's eval_spectrum does
  // (written out above), averaged over the pixel (16 x 16 points). With
  // hide_emitters the camera sees nothing.
  Map map = noisy_map(20, 11, 9);
  std::string file = write_exr("camera.exr", map);
  Rotation rotation = tilted();
  const int width = 24, height = 16, spp = 64, sub = 16;
  std::unique_ptr<Scene> scene =
      scene_from(camera_scene(R"(<integrator type="path"/>)", envmap_xml(file, rotation), width, height, spp));
  std::vector<float2> films;
  for (int py = 0; py < height; ++py)
    for (int px = 0; px < width; ++px)
      for (int sy = 0; sy < sub; ++sy)
        for (int sx = 0; sx < sub; ++sx)
          films.push_back(float2{(px + (sx + 0.5f) / sub) / width, (py + (sy + 0.5f) / sub) / height});
  std::vector<double3> directions = camera_directions(*scene->camera(), films);
  std::vector<double3> expected(size_t(width) * height, double3{0.0, 0.0, 0.0});
  for (size_t k = 0; k < directions.size(); ++k)
    expected[k / (sub * sub)] =
        expected[k / (sub * sub)] + mitsuba_lookup(map, direction_to_uv(rotation.to_local(directions[k]))) *
                                        (1.0 / (sub * sub));
  const char *integrators[] = {R"(<integrator type="path"/>)",
                               R"(<integrator type="direct"/>)",
                               R"(<integrator type="path"><boolean name="hide_emitters" value="true"/></integrator>)",
                               R"(<integrator type="direct"><boolean name="hide_emitters" value="true"/></integrator>)"};
  for (Device *device : devices()) {
    for (const char *integrator : integrators) {
      bool hidden = std::string(integrator).find("hide_emitters") != std::string::npos;
      std::unique_ptr<Scene> s =
          scene_from(camera_scene(integrator, envmap_xml(file, rotation), width, height, spp));
      RenderResult r = render_scene(*device, *s);
      EXPECT_EQ(r.nonfinite_samples, 0u);
      size_t failed = 0;
      double worst = 0.0;
      // Šidák over the pixel channels at 0.01.
      double alpha = 1.0 - std::pow(0.99, 1.0 / (3.0 * width * height));
      double z_limit = std::sqrt(2.0) * boost::math::erfc_inv(alpha);
      for (size_t p = 0; p < expected.size(); ++p)
        for (int c = 0; c < 3; ++c) {
          double mean = r.pixels[p * 3 + c], variance = r.variance[p * 3 + c];
          double target = hidden ? 0.0 : expected[p][c];
          double z = std::abs(mean - target) / std::sqrt(variance / spp + 1e-10 + 1e-8 * target * target);
          worst = std::max(worst, z);
          failed += z > z_limit;
        }
      std::printf("[envmap camera] %s on %s: worst |z| %.2f (limit %.2f), %zu of %d pixel channels fail\n",
                  integrator, backend_name(*device).c_str(), worst, z_limit, failed, 3 * width * height);
      EXPECT_EQ(failed, 0u) << integrator << " on " << backend_name(*device);
    }
  }
}

namespace {

/// A diffuse sphere of albedo `albedo` seen by an orthographic camera (the
/// view [-1, 1]^2 along +z), under `emitter`.
std::string sphere_scene(const std::string &integrator, const std::string &emitter,
                         const std::string &albedo, int size, int spp,
                         const std::string &bsdf = "") {
  return R"(<scene version="3.0.0">
  )" + integrator + R"(
  <sensor type="orthographic">
    <sampler type="independent"><integer name="sample_count" value=")" +
         std::to_string(spp) + R"("/></sampler>
    <film type="hdrfilm"><integer name="width" value=")" + std::to_string(size) +
         R"("/><integer name="height" value=")" + std::to_string(size) + R"("/>
      <rfilter type="box"/></film>
  </sensor>
  <shape type="sphere"><point name="center" x="0" y="0" z="5"/><float name="radius" value="0.7"/>
    )" + (bsdf.empty() ? R"(<bsdf type="diffuse"><rgb name="reflectance" value=")" + albedo + R"("/></bsdf>)" : bsdf) +
         R"(
  </shape>
  )" + emitter + "</scene>";
}

/// Pixels of the sphere scene wholly inside (1), outside (0) or on the
/// silhouette (-1).
std::vector<int> coverage(int size) {
  std::vector<int> inside(size_t(size) * size);
  for (int py = 0; py < size; ++py)
    for (int px = 0; px < size; ++px) {
      double x0 = 1.0 - 2.0 * (px + 1) / size, x1 = 1.0 - 2.0 * px / size;
      double y0 = 1.0 - 2.0 * (py + 1) / size, y1 = 1.0 - 2.0 * py / size;
      double far = std::hypot(std::max(std::abs(x0), std::abs(x1)), std::max(std::abs(y0), std::abs(y1)));
      double nx = (x0 <= 0.0 && 0.0 <= x1) ? 0.0 : std::min(std::abs(x0), std::abs(x1));
      double ny = (y0 <= 0.0 && 0.0 <= y1) ? 0.0 : std::min(std::abs(y0), std::abs(y1));
      double near = std::hypot(nx, ny);
      inside[size_t(py) * size + px] = far < 0.7 ? 1 : near > 0.7 ? 0 : -1;
    }
  return inside;
}

} // namespace

TEST(Environment, ConstantFurnaceOnEveryBackend) {
  const double3 albedo{0.9, 0.8, 0.95}, L{0.5, 1.0, 1.5};
  const int size = 24, spp = 256;
  std::vector<int> inside = coverage(size);
  const std::string emitter = R"(<emitter type="constant"><rgb name="radiance" value="0.5, 1.0, 1.5"/></emitter>)";
  struct Case {
    const char *name;
    std::string integrator;
    bool hidden;
    std::string light_sampler;
  } cases[] = {
      {"path, max_depth 64", R"(<integrator type="path"><integer name="max_depth" value="64"/></integrator>)", false, "uniform"},
      {"path, unbounded, power light sampler", R"(<integrator type="path"/>)", false, "power"},
      {"path, hide_emitters", R"(<integrator type="path"><integer name="max_depth" value="64"/><boolean name="hide_emitters" value="true"/></integrator>)", true, "uniform"},
      {"direct", R"(<integrator type="direct"/>)", false, "uniform"},
  };
  for (Device *device : devices()) {
    for (const Case &c : cases) {
      std::unique_ptr<Scene> scene = scene_from(sphere_scene(c.integrator, emitter, "0.9, 0.8, 0.95", size, spp));
      RenderOptions options;
      options.light_sampler = c.light_sampler;
      auto start = std::chrono::steady_clock::now();
      RenderResult r = render_scene(*device, *scene, options);
      double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      EXPECT_EQ(r.nonfinite_samples, 0u);
      double alpha = 1.0 - std::pow(0.99, 1.0 / (3.0 * size * size));
      double z_limit = std::sqrt(2.0) * boost::math::erfc_inv(alpha);
      size_t failed = 0, inside_pixels = 0;
      double sums[3] = {}, variances[3] = {}, worst_outside = 0.0;
      for (size_t p = 0; p < inside.size(); ++p) {
        if (inside[p] < 0)
          continue;
        for (int k = 0; k < 3; ++k) {
          double mean = r.pixels[p * 3 + k], variance = r.variance[p * 3 + k];
          if (inside[p] == 1) {
            double z = std::abs(mean - albedo[k] * L[k]) / std::sqrt(variance / spp + 1e-12);
            failed += z > z_limit;
            sums[k] += mean;
            variances[k] += variance / spp;
          } else {
            worst_outside = std::max(worst_outside, std::abs(mean - (c.hidden ? 0.0 : L[k])));
          }
        }
        inside_pixels += inside[p] == 1;
      }
      ASSERT_GT(inside_pixels, 100u);
      EXPECT_EQ(failed, 0u) << c.name << " on " << backend_name(*device);
      // The background is exactly L (or 0): camera rays that miss.
      EXPECT_LT(worst_outside, 1e-6) << c.name << " on " << backend_name(*device);
      std::printf("[furnace] %s on %s (%.2f s):", c.name, backend_name(*device).c_str(), seconds);
      for (int k = 0; k < 3; ++k) {
        double mean = sums[k] / inside_pixels, se = std::sqrt(variances[k]) / inside_pixels;
        double z = (mean - albedo[k] * L[k]) / se;
        std::printf(" %.5f (a L = %.5f, z %.2f)", mean, albedo[k] * L[k], z);
        EXPECT_LT(std::abs(z), 4.0) << c.name << " channel " << k << " on " << backend_name(*device);
      }
      std::printf("\n");
    }
  }
}

TEST(Environment, EmitterAndBsdfSamplingAgreeUnderAnEnvmap) {
  // Direct lighting of a diffuse sphere under a tilted envmap with a sun:
  // light samples only, BSDF samples only, and the path tracer at depth 2
  // (MIS) estimate the same image.
  Map map = sun_map(16, 9, 5, 3);
  for (double3 &t : map.texels)
    t = t * 0.01 + double3{0.2, 0.3, 0.25};
  std::string file = write_exr("nee-vs-bsdf.exr", map);
  const int size = 16, spp = 1024;
  const std::string emitter = envmap_xml(file, tilted());
  const char *integrators[] = {
      R"(<integrator type="direct"><integer name="emitter_samples" value="1"/><integer name="bsdf_samples" value="0"/></integrator>)",
      R"(<integrator type="direct"><integer name="emitter_samples" value="0"/><integer name="bsdf_samples" value="1"/></integrator>)",
      R"(<integrator type="path"><integer name="max_depth" value="2"/></integrator>)"};
  for (Device *device : devices()) {
    std::vector<ImageStats> images;
    for (const char *integrator : integrators) {
      std::unique_ptr<Scene> scene = scene_from(sphere_scene(integrator, emitter, "0.7, 0.5, 0.3", size, spp));
      RenderResult r = render_scene(*device, *scene);
      EXPECT_EQ(r.nonfinite_samples, 0u);
      images.push_back(stats_of(r));
    }
    for (int k : {1, 2}) {
      PixelTest pixels = two_sample_pixel_test(images[0], images[k]);
      MeanTest means = image_mean_test(images[0], images[k]);
      std::printf("[envmap nee vs %s] %s: %s; %s\n", k == 1 ? "bsdf" : "path", backend_name(*device).c_str(),
                  pixels.summary().c_str(), means.summary().c_str());
      EXPECT_TRUE(pixels.passed) << pixels.summary();
      EXPECT_TRUE(means.passed) << means.summary();
    }
  }
}

TEST(Environment, DegenerateDirectionsStayFinite) {
  Map map = sun_map(16, 8, 0, 0);
  std::string file = write_exr("degenerate.exr", map);
  std::vector<double3> directions = {
      {0.0, 1.0, 0.0}, {0.0, -1.0, 0.0}, {0.0, 0.0, -1.0}, {-0.0, 0.0, -1.0}, {1e-30, 0.0, -1.0},
      {-1e-30, 0.0, -1.0}, {0.0, 0.0, 1.0}, {1e-7, 1.0, 0.0}, {0.0, 1.0, 1e-7}, {-1.0, 0.0, 0.0}};
  for (Device *device : devices()) {
    for (const Rotation &rotation : {identity(), tilted()}) {
      EnvironmentProbe probe{*device, envmap_xml(file, rotation)};
      for (const auto &[L, pdf] : probe.evaluate(directions)) {
        EXPECT_TRUE(std::isfinite(L.x + L.y + L.z) && L.x >= 0.0) << backend_name(*device);
        EXPECT_TRUE(std::isfinite(pdf) && pdf > 0.0) << backend_name(*device);
      }
    }
  }
}

TEST(Environment, PowerEstimates) {
  // The bounding sphere of a sphere of radius 0.7 at (0, 0, 5): its box's
  // half diagonal, 0.7 sqrt 3; power 4 pi * pi r^2 * luminance(L), for the
  // constant and for an envmap of the same constant radiance.
  Map flat{8, 5, std::vector<double3>(40, double3{0.5, 1.0, 1.5})};
  std::string file = write_exr("flat.exr", flat);
  double r = 0.7 * std::sqrt(3.0) * (1.0 + 0x1p-24 * 1500.0); // Mitsuba's (1 + RayEpsilon)
  double expected = 4.0 * pi * pi * r * r * luminance_of(double3{0.5, 1.0, 1.5});
  for (const std::string &emitter :
       {std::string(R"(<emitter type="constant"><rgb name="radiance" value="0.5, 1.0, 1.5"/></emitter>)"),
        envmap_xml(file, tilted())}) {
    std::unique_ptr<Scene> scene = scene_from(sphere_scene(R"(<integrator type="path"/>)", emitter, "0.5", 4, 1));
    RenderOptions options;
    options.device_scene_only = true;
    options.light_sampler = "power";
    Pipeline pipeline{cpu(), *scene, options};
    ASSERT_EQ(scene->lights().size(), 1u);
    EXPECT_NEAR(scene->lights()[0]->power(), expected, 1e-5 * expected) << emitter;
  }
}

TEST(Environment, ExplainSaysWhetherThereIsOne) {
  auto explanation = [](const std::string &emitter) {
    std::unique_ptr<Scene> scene = scene_from(sphere_scene(R"(<integrator type="path"/>)", emitter, "0.5", 4, 1));
    RenderOptions options;
    options.device_scene_only = true;
    Pipeline pipeline{cpu(), *scene, options};
    std::string all;
    for (const std::string &line : pipeline.explanation())
      all += line + "\n";
    return all;
  };
  EXPECT_NE(explanation(R"(<emitter type="point"><point name="position" x="0" y="3" z="5"/></emitter>)")
                .find("environment: none"),
            std::string::npos);
  EXPECT_NE(explanation(R"(<emitter type="constant"/>)").find("environment: constant"), std::string::npos);
}

TEST(Environment, BadParametersAreLocatedErrors) {
  Map flat{4, 3, std::vector<double3>(12, double3{1.0, 1.0, 1.0})};
  std::string exr = write_exr("bad.exr", flat);
  std::string png = (scratch() / "bad.png").string();
  save_png(png, uint2{4, 3}, std::vector<float4>(12, float4{0.5f, 0.5f, 0.5f, 1.f}));
  struct Case {
    const char *what;
    std::string emitters;
    const char *message;
  } cases[] = {
      {"missing file", R"(<emitter type="envmap"><string name="filename" value="/nonexistent/sky.exr"/></emitter>)", "sky.exr"},
      {"not EXR or HDR", R"(<emitter type="envmap"><string name="filename" value=")" + png + R"("/></emitter>)", "OpenEXR"},
      {"negative scale", R"(<emitter type="envmap"><string name="filename" value=")" + exr + R"("/><float name="scale" value="-1"/></emitter>)", "scale"},
      {"shear", R"(<emitter type="envmap"><string name="filename" value=")" + exr + R"("/><transform name="to_world"><scale x="1" y="2" z="1"/></transform></emitter>)", "rotation"},
      {"negative radiance", R"(<emitter type="constant"><rgb name="radiance" value="1, -1, 1"/></emitter>)", "negative"},
      {"textured radiance", R"(<emitter type="constant"><texture name="radiance" type="checkerboard"/></emitter>)", "vary"},
      {"two environments", R"(<emitter type="constant"/>
  <emitter type="envmap"><string name="filename" value=")" + exr + R"("/></emitter>)", "only one environment"},
  };
  for (const Case &c : cases) {
    try {
      std::unique_ptr<Scene> scene =
          scene_from(sphere_scene(R"(<integrator type="path"/>)", c.emitters, "0.5", 4, 1));
      RenderOptions options;
      options.device_scene_only = true;
      Pipeline pipeline{cpu(), *scene, options};
      ADD_FAILURE() << c.what << ": no error";
    } catch (const SceneError &e) {
      EXPECT_EQ(e.location().file, "test.xml") << c.what;
      EXPECT_GT(e.location().line, 0u) << c.what;
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << c.what << ": " << e.what();
    }
  }
}

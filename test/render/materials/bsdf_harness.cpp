//===- bsdf_harness.cpp - testing a BSDF on its own ------------------------===//

#include "bsdf_harness.h"

#include "support/render_support.h"

#include "../../../renderer/src/materials/microfacet.h"

#include <luisa/core/math.h>
#include <luisa/render/base/device_scene.h>
#include <luisa/dsl/syntax.h>

#include <boost/math/distributions/chi_squared.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <numeric>
#include <random>

namespace luisa::render::test {

using namespace luisa::compute;

namespace {

constexpr double pi = std::numbers::pi;

/// The most elements one probe dispatch handles (64 MiB of float4).
constexpr size_t dispatch_chunk = size_t(1) << 22;

/// The surface point every probe kernel shades: the world frame, normal +z.
device::SurfaceInteraction probe_interaction(Expr<float3> wi, uint32_t material) {
  device::SurfaceInteraction it;
  it.p = make_float3(0.f);
  it.ng = make_float3(0.f, 0.f, 1.f);
  it.shading.s = make_float3(1.f, 0.f, 0.f);
  it.shading.t = make_float3(0.f, 1.f, 0.f);
  it.shading.n = make_float3(0.f, 0.f, 1.f);
  it.uv = make_float2(0.5f);
  it.dp_du = make_float3(1.f, 0.f, 0.f);
  it.dp_dv = make_float3(0.f, 1.f, 0.f);
  it.wi = wi;
  it.t = 1.f;
  it.instance = 0u;
  it.primitive = 0u;
  it.material = material;
  it.light = ~0u;
  return it;
}

} // namespace

float3 direction_from_cos_theta(float cos_theta, float phi) {
  float sin_theta = std::sqrt(std::max(0.f, 1.f - cos_theta * cos_theta));
  return float3{sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
}

struct BsdfProbe::Impl {
  std::unique_ptr<Scene> scene;
  std::unique_ptr<Pipeline> pipeline;
  uint32_t material = ~0u;
  uint32_t flags = 0;
  std::map<TransportMode,
           Shader<1, Buffer<float4>, Buffer<float2>, Buffer<float4>, Buffer<float4>, Buffer<float>>>
      samplers;
  std::map<TransportMode, Shader<1, Buffer<float4>, Buffer<float4>, Buffer<float4>>> evaluators;
};

BsdfProbe::BsdfProbe(Device &device, BsdfUnderTest bsdf)
    : _impl{std::make_unique<Impl>()}, _device{&device}, _bsdf{std::move(bsdf)} {
  std::string xml = R"(<scene version="3.0.0">
  <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="1"/>
    <integer name="height" value="1"/></film></sensor>
  <shape type="rectangle">)" + _bsdf.xml +
                    R"(</shape>
</scene>)";
  _impl->scene = scene_from(xml);
  RenderOptions options;
  options.device_scene_only = true;
  _impl->pipeline = std::make_unique<Pipeline>(device, *_impl->scene, options);
  const Material *material = _impl->scene->instances().front().material;
  _impl->material = _impl->pipeline->material_index(material);
  _impl->flags = material->flags();
}

BsdfProbe::~BsdfProbe() = default;

uint32_t BsdfProbe::flags() const noexcept { return _impl->flags; }

BsdfProbe &probe(Device &device, const BsdfUnderTest &bsdf) {
  static std::map<std::pair<Device *, std::string>, std::unique_ptr<BsdfProbe>> probes;
  auto &slot = probes[{&device, bsdf.xml}];
  if (!slot)
    slot = std::make_unique<BsdfProbe>(device, bsdf);
  return *slot;
}

std::vector<BsdfProbe::Sample> BsdfProbe::sample(const std::vector<float3> &wi,
                                                 const std::vector<float> &u_lobe,
                                                 const std::vector<float2> &u, TransportMode mode) {
  Impl &p = *_impl;
  if (wi.empty())
    return {};
  if (!p.samplers.contains(mode)) {
    const device::DeviceScene &scene = p.pipeline->device_scene();
    uint32_t material = p.material;
    Kernel1D k = [&](BufferVar<float4> in, BufferVar<float2> in_u, BufferVar<float4> out0,
                     BufferVar<float4> out1, BufferVar<float> out2) {
      UInt i = dispatch_id().x;
      Float4 x = in.read(i);
      device::SurfaceInteraction it = probe_interaction(x.xyz(), material);
      device::SampledWavelengths swl;
      scene.with_bsdf(it, swl, [&](const device::BSDF &bsdf) {
        device::BSDFSample s = bsdf.sample(x.xyz(), x.w, in_u.read(i), mode);
        out0.write(i, make_float4(s.wo, s.pdf));
        out1.write(i, make_float4(s.weight, as<float>(s.lobe)));
        out2.write(i, s.eta);
      });
    };
    p.samplers.emplace(mode, _device->compile(k));
  }
  size_t n = wi.size();
  std::vector<float4> in(n), out0(n), out1(n);
  std::vector<float> out2(n);
  for (size_t i = 0; i < n; ++i)
    in[i] = float4{wi[i].x, wi[i].y, wi[i].z, u_lobe[i]};
  // In chunks: a storage buffer binding covers 128 MiB on llvmpipe.
  size_t chunk = std::min(n, dispatch_chunk);
  Buffer<float4> in_buffer = _device->create_buffer<float4>(chunk);
  Buffer<float2> u_buffer = _device->create_buffer<float2>(chunk);
  Buffer<float4> out0_buffer = _device->create_buffer<float4>(chunk);
  Buffer<float4> out1_buffer = _device->create_buffer<float4>(chunk);
  Buffer<float> out2_buffer = _device->create_buffer<float>(chunk);
  Stream stream = _device->create_stream();
  for (size_t offset = 0; offset < n; offset += chunk) {
    size_t m = std::min(chunk, n - offset);
    stream << in_buffer.view(0, m).copy_from(in.data() + offset)
           << u_buffer.view(0, m).copy_from(u.data() + offset)
           << p.samplers.at(mode)(in_buffer, u_buffer, out0_buffer, out1_buffer, out2_buffer).dispatch(m)
           << out0_buffer.view(0, m).copy_to(out0.data() + offset)
           << out1_buffer.view(0, m).copy_to(out1.data() + offset)
           << out2_buffer.view(0, m).copy_to(out2.data() + offset) << synchronize();
  }
  std::vector<Sample> samples(n);
  for (size_t i = 0; i < n; ++i) {
    samples[i] = Sample{float3{out0[i].x, out0[i].y, out0[i].z}, out0[i].w,
                        float3{out1[i].x, out1[i].y, out1[i].z},
                        std::bit_cast<uint32_t>(out1[i].w), out2[i]};
  }
  return samples;
}

std::vector<BsdfProbe::Eval> BsdfProbe::evaluate(const std::vector<float3> &wi,
                                                 const std::vector<float3> &wo, TransportMode mode) {
  Impl &p = *_impl;
  if (wi.empty())
    return {};
  if (!p.evaluators.contains(mode)) {
    const device::DeviceScene &scene = p.pipeline->device_scene();
    uint32_t material = p.material;
    Kernel1D k = [&](BufferVar<float4> in_wi, BufferVar<float4> in_wo, BufferVar<float4> out) {
      UInt i = dispatch_id().x;
      Float3 a = in_wi.read(i).xyz(), b = in_wo.read(i).xyz();
      device::SurfaceInteraction it = probe_interaction(a, material);
      device::SampledWavelengths swl;
      scene.with_bsdf(it, swl, [&](const device::BSDF &bsdf) {
        Float3 f = bsdf.evaluate(a, b, mode);
        Float pdf = bsdf.pdf(a, b, mode);
        out.write(i, make_float4(f, pdf));
      });
    };
    p.evaluators.emplace(mode, _device->compile(k));
  }
  size_t n = wi.size();
  std::vector<float4> a(n), b(n), out(n);
  for (size_t i = 0; i < n; ++i) {
    a[i] = float4{wi[i].x, wi[i].y, wi[i].z, 0.f};
    b[i] = float4{wo[i].x, wo[i].y, wo[i].z, 0.f};
  }
  size_t chunk = std::min(n, dispatch_chunk);
  Buffer<float4> a_buffer = _device->create_buffer<float4>(chunk);
  Buffer<float4> b_buffer = _device->create_buffer<float4>(chunk);
  Buffer<float4> out_buffer = _device->create_buffer<float4>(chunk);
  Stream stream = _device->create_stream();
  for (size_t offset = 0; offset < n; offset += chunk) {
    size_t m = std::min(chunk, n - offset);
    stream << a_buffer.view(0, m).copy_from(a.data() + offset)
           << b_buffer.view(0, m).copy_from(b.data() + offset)
           << p.evaluators.at(mode)(a_buffer, b_buffer, out_buffer).dispatch(m)
           << out_buffer.view(0, m).copy_to(out.data() + offset) << synchronize();
  }
  std::vector<Eval> evals(n);
  for (size_t i = 0; i < n; ++i)
    evals[i] = Eval{float3{out[i].x, out[i].y, out[i].z}, out[i].w};
  return evals;
}

// --- chi-square -------------------------------------------------------------

namespace {

constexpr int phi_bins = 128, cos_bins = 64;

float3 direction(double phi, double cos_theta) {
  double sin_theta = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
  return float3{static_cast<float>(std::cos(phi) * sin_theta),
                static_cast<float>(std::sin(phi) * sin_theta), static_cast<float>(cos_theta)};
}

/// The pdf integrated over each cell of the (phi, cos theta) grid, refined
/// per cell until the trapezoid estimates on k x k and (2k - 1) x (2k - 1)
/// nodes agree within `tolerance` (relative) or `floor` (absolute).
std::vector<double> integrate_pdf(BsdfProbe &probe, float3 wi, double floor) {
  const double dphi = 2.0 * pi / phi_bins, dcos = 2.0 / cos_bins;
  const size_t cells = size_t(phi_bins) * cos_bins;
  auto estimate = [&](const std::vector<size_t> &which, int k) {
    std::vector<float3> wis, wos;
    wis.reserve(which.size() * k * k);
    for (size_t cell : which) {
      int cx = int(cell % phi_bins), cy = int(cell / phi_bins);
      for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) {
          // Nodes inset a little from the edges (the poles), as Mitsuba's.
          double fx = (i + 1e-4) * (1.0 - 2e-4) / (k - 1), fy = (j + 1e-4) * (1.0 - 2e-4) / (k - 1);
          wis.push_back(wi);
          wos.push_back(direction(-pi + (cx + fx) * dphi, -1.0 + (cy + fy) * dcos));
        }
    }
    std::vector<BsdfProbe::Eval> evals = probe.evaluate(wis, wos, TransportMode::RADIANCE);
    std::vector<double> integrals(which.size());
    double cell_area = dphi * dcos;
    for (size_t c = 0; c < which.size(); ++c) {
      double sum = 0.0;
      for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) {
          double w = (i == 0 || i == k - 1 ? 0.5 : 1.0) * (j == 0 || j == k - 1 ? 0.5 : 1.0);
          sum += w * std::max(double(evals[c * k * k + j * k + i].pdf), 0.0);
        }
      integrals[c] = sum * cell_area / double((k - 1) * (k - 1));
    }
    return integrals;
  };
  std::vector<size_t> all(cells);
  std::iota(all.begin(), all.end(), size_t(0));
  std::vector<double> coarse = estimate(all, 5);
  std::vector<double> result = coarse;
  std::vector<size_t> open = all;
  for (int k = 9; k <= 257 && !open.empty(); k = 2 * k - 1) {
    std::vector<double> fine = estimate(open, k);
    std::vector<size_t> still;
    for (size_t c = 0; c < open.size(); ++c) {
      size_t cell = open[c];
      double previous = result[cell];
      result[cell] = fine[c];
      if (std::abs(fine[c] - previous) > std::max(1e-3 * fine[c], floor))
        still.push_back(cell);
    }
    open = std::move(still);
  }
  return result;
}

} // namespace

MitsubaComparison compare_with_mitsuba(BsdfProbe &probe, const std::vector<const MitsubaValue *> &values,
                                       TransportMode mode,
                                       const std::function<float(const MitsubaValue &, float)> &mitsuba_pdf) {
  bool radiance = mode == TransportMode::RADIANCE;
  std::vector<float3> wi, wo;
  for (const MitsubaValue *v : values) {
    wi.push_back(v->wi);
    wo.push_back(v->wo);
  }
  std::vector<BsdfProbe::Eval> ours = probe.evaluate(wi, wo, mode);
  auto expected_pdf = [&](const MitsubaValue &v) {
    float pdf = radiance ? v.pdf_radiance : v.pdf_importance;
    return mitsuba_pdf ? mitsuba_pdf(v, pdf) : pdf;
  };
  double scale_f = 1e-6, scale_pdf = 1e-6;
  for (const MitsubaValue *v : values) {
    float3 f = radiance ? v->f_radiance : v->f_importance;
    scale_f = std::max({scale_f, double(f.x), double(f.y), double(f.z)});
    scale_pdf = std::max(scale_pdf, double(expected_pdf(*v)));
  }
  MitsubaComparison r;
  for (size_t i = 0; i < values.size(); ++i) {
    float3 f = radiance ? values[i]->f_radiance : values[i]->f_importance;
    double pdf = expected_pdf(*values[i]);
    for (int c = 0; c < 3; ++c)
      r.worst_f = std::max(r.worst_f, std::abs(double(ours[i].f[c]) - f[c]) /
                                          std::max(std::abs(double(f[c])), 0.05 * scale_f));
    r.worst_pdf = std::max(r.worst_pdf, std::abs(double(ours[i].pdf) - pdf) / std::max(std::abs(pdf), 0.05 * scale_pdf));
  }
  return r;
}

SampleInputs uniform_sample_inputs(size_t n, uint64_t seed) {
  std::mt19937_64 rng{seed};
  UnitUniform<float> uniform;
  SampleInputs inputs{std::vector<float>(n), std::vector<float2>(n)};
  for (size_t i = 0; i < n; ++i) {
    inputs.u_lobe[i] = uniform(rng);
    float x = uniform(rng);
    inputs.u[i] = float2{x, uniform(rng)};
  }
  return inputs;
}

ChiSquareResult chi_square(BsdfProbe &probe, float3 wi, size_t sample_count, int test_count) {
  ChiSquareResult r;
  SampleInputs inputs = uniform_sample_inputs(sample_count, 0x5eed);
  std::vector<BsdfProbe::Sample> samples =
      probe.sample(std::vector<float3>(sample_count, wi), inputs.u_lobe, inputs.u);
  std::vector<double> observed(size_t(phi_bins) * cos_bins, 0.0);
  for (const BsdfProbe::Sample &s : samples) {
    bool zero = s.weight.x == 0.f && s.weight.y == 0.f && s.weight.z == 0.f;
    if (zero || !(s.pdf > 0.f) || (s.lobe & bsdf_flags::DELTA))
      continue;
    double phi = std::atan2(double(s.wo.y), double(s.wo.x));
    int cx = std::clamp(int((phi + pi) / (2.0 * pi) * phi_bins), 0, phi_bins - 1);
    int cy = std::clamp(int((double(s.wo.z) + 1.0) * 0.5 * cos_bins), 0, cos_bins - 1);
    observed[size_t(cy) * phi_bins + cx] += 1.0;
    ++r.histogram_samples;
  }
  // Expected counts: the pdf integrated per cell, to within a tenth of a
  // sample per cell.
  std::vector<double> integrals = integrate_pdf(probe, wi, 0.05 / double(sample_count));
  std::vector<double> expected(integrals.size());
  for (size_t i = 0; i < integrals.size(); ++i) {
    expected[i] = integrals[i] * double(sample_count);
    r.pdf_integral += integrals[i];
  }
  auto [statistic, dof, impossible] = pooled_statistic(observed, expected);
  r.statistic = statistic;
  r.degrees_of_freedom = dof;
  r.significance = 1.0 - std::pow(1.0 - 0.01, 1.0 / std::max(test_count, 1));
  char text[400];
  if (dof < 1) {
    // Everything in one cell (a near-delta lobe) or nothing sampled: the
    // test says nothing; compare what was sampled with what integrates.
    r.p_value = std::abs(double(r.histogram_samples) - r.pdf_integral * sample_count) <
                        5.0 * std::sqrt(std::max(1.0, r.pdf_integral * sample_count))
                    ? 1.0
                    : 0.0;
  } else {
    boost::math::chi_squared distribution(dof);
    r.p_value = boost::math::cdf(boost::math::complement(distribution, statistic));
  }
  r.passed = !impossible && r.p_value >= r.significance && r.pdf_integral < 1.0 + 1e-2;
  std::snprintf(text, sizeof text,
                "%s, cos(theta_i) = %.4g: chi2 %.1f, dof %d, p %.3g (significance %.3g), %zu "
                "samples binned, pdf integrates to %.5f%s: %s",
                probe.bsdf().name.c_str(), double(wi.z), statistic, dof, r.p_value, r.significance,
                r.histogram_samples, r.pdf_integral,
                impossible ? ", samples where the pdf is 0" : "", r.passed ? "passed" : "FAILED");
  r.summary = text;
  return r;
}

// --- consistency, reciprocity, albedo, robustness -----------------------------

namespace {

float3 random_direction(std::mt19937_64 &rng) {
  UnitUniform<double> u;
  double z = 1.0 - 2.0 * u(rng), phi = 2.0 * pi * u(rng);
  return direction(phi, z);
}

double max_component(float3 v) { return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}); }

} // namespace

ConsistencyResult consistency(BsdfProbe &probe, size_t n, double tolerance) {
  ConsistencyResult r;
  std::mt19937_64 rng{7};
  UnitUniform<float> uniform;
  std::vector<float3> wi(n);
  std::vector<float> u_lobe(n);
  std::vector<float2> u(n);
  for (size_t i = 0; i < n; ++i) {
    wi[i] = random_direction(rng);
    u_lobe[i] = std::min(uniform(rng), 0x1.fffffep-1f);
    u[i] = float2{std::min(uniform(rng), 0x1.fffffep-1f), std::min(uniform(rng), 0x1.fffffep-1f)};
  }
  std::vector<BsdfProbe::Sample> samples = probe.sample(wi, u_lobe, u);
  std::vector<float3> check_wi, check_wo;
  std::vector<size_t> which;
  for (size_t i = 0; i < n; ++i) {
    const BsdfProbe::Sample &s = samples[i];
    if (!(s.pdf > 0.f))
      continue;
    if (s.lobe & bsdf_flags::DELTA) {
      ++r.delta_samples;
      continue;
    }
    check_wi.push_back(wi[i]);
    check_wo.push_back(s.wo);
    which.push_back(i);
  }
  std::vector<BsdfProbe::Eval> evals = probe.evaluate(check_wi, check_wo);
  for (size_t k = 0; k < which.size(); ++k) {
    const BsdfProbe::Sample &s = samples[which[k]];
    const BsdfProbe::Eval &e = evals[k];
    ++r.samples;
    double pdf_error = std::abs(double(e.pdf) - s.pdf) / std::max(double(s.pdf), 1e-6);
    r.worst_pdf_error = std::max(r.worst_pdf_error, pdf_error);
    r.pdf_mismatches += pdf_error > tolerance;
    if (e.pdf > 0.f) {
      float3 expected{e.f.x / e.pdf, e.f.y / e.pdf, e.f.z / e.pdf};
      double scale = std::max(max_component(expected), 1e-6);
      double error = max_component(float3{s.weight.x - expected.x, s.weight.y - expected.y,
                                          s.weight.z - expected.z}) / scale;
      r.worst_weight_error = std::max(r.worst_weight_error, error);
      r.weight_mismatches += error > tolerance;
    } else {
      r.weight_mismatches += max_component(s.weight) > 0.0;
    }
  }
  r.passed = r.weight_mismatches == 0 && r.pdf_mismatches == 0;
  char text[300];
  std::snprintf(text, sizeof text,
                "%s: %zu non-delta samples (%zu delta), weight != eval / pdf in %zu (worst %.2e), "
                "sample pdf != pdf in %zu (worst %.2e): %s",
                probe.bsdf().name.c_str(), r.samples, r.delta_samples, r.weight_mismatches,
                r.worst_weight_error, r.pdf_mismatches, r.worst_pdf_error,
                r.passed ? "passed" : "FAILED");
  r.summary = text;
  return r;
}

double reciprocity_error(BsdfProbe &probe, size_t n) {
  std::mt19937_64 rng{11};
  std::vector<float3> a(n), b(n);
  for (size_t i = 0; i < n; ++i) {
    float3 x = random_direction(rng), y = random_direction(rng);
    a[i] = float3{x.x, x.y, std::abs(x.z)};
    b[i] = float3{y.x, y.y, std::abs(y.z)};
  }
  std::vector<BsdfProbe::Eval> ab = probe.evaluate(a, b), ba = probe.evaluate(b, a);
  double worst = 0.0;
  for (size_t i = 0; i < n; ++i) {
    // evaluate() includes |cos theta_o|: divide it out of both.
    for (int c = 0; c < 3; ++c) {
      double f1 = ab[i].f[c] / std::abs(b[i].z), f2 = ba[i].f[c] / std::abs(a[i].z);
      double scale = std::max(std::abs(f1), std::abs(f2));
      if (scale > 1e-4 && std::abs(a[i].z) > 1e-3 && std::abs(b[i].z) > 1e-3)
        worst = std::max(worst, std::abs(f1 - f2) / scale);
    }
  }
  return worst;
}

Albedo albedo(BsdfProbe &probe, float3 wi, size_t n, TransportMode mode) {
  std::mt19937_64 rng{13};
  UnitUniform<float> uniform;
  size_t side = std::max<size_t>(1, size_t(std::sqrt(double(n))));
  n = side * side;
  std::vector<float3> wis(n, wi);
  std::vector<float> u_lobe(n);
  std::vector<float2> u(n);
  for (size_t j = 0; j < side; ++j)
    for (size_t i = 0; i < side; ++i) {
      size_t k = j * side + i;
      u_lobe[k] = std::min(uniform(rng), 0x1.fffffep-1f);
      u[k] = float2{std::min((i + uniform(rng)) / side, 0x1.fffffep-1f),
                    std::min((j + uniform(rng)) / side, 0x1.fffffep-1f)};
    }
  std::vector<BsdfProbe::Sample> samples = probe.sample(wis, u_lobe, u, mode);
  Albedo a;
  for (int c = 0; c < 3; ++c) {
    double sum = 0.0, squares = 0.0;
    for (const BsdfProbe::Sample &s : samples) {
      double w = s.pdf > 0.f ? double(s.weight[c]) : 0.0;
      sum += w;
      squares += w * w;
    }
    double mean = sum / n;
    a.mean[c] = mean;
    a.standard_error[c] = std::sqrt(std::max(squares / n - mean * mean, 0.0) / n);
  }
  return a;
}

RobustnessResult robustness(BsdfProbe &probe, size_t n) {
  std::mt19937_64 rng{17};
  UnitUniform<float> uniform;
  auto degenerate = [&](size_t i) -> float3 {
    float3 d = random_direction(rng);
    switch (i % 10) {
    case 0: return float3{0.f, 0.f, 0.f};                   // zero length
    case 1: return float3{d.x, d.y, 0.f};                   // exactly grazing (not unit)
    case 2: return normalize(float3{d.x, d.y, 1e-4f * (uniform(rng) - 0.5f)}); // nearly grazing
    case 3: return float3{0.f, 0.f, 1.f};                   // the normal
    case 4: return float3{0.f, 0.f, -1.f};                  // below
    default: return d;
    }
  };
  std::vector<float3> wi(n), wo(n);
  std::vector<float> u_lobe(n);
  std::vector<float2> u(n);
  for (size_t i = 0; i < n; ++i) {
    wi[i] = degenerate(i);
    size_t mode = (i / 10) % 6;
    wo[i] = mode == 0 ? float3{-wi[i].x, -wi[i].y, -wi[i].z}
            : mode == 1 ? float3{-wi[i].x, -wi[i].y, wi[i].z}
            : mode == 2 ? wi[i]
                        : degenerate(i / 7);
    auto edge = [&](float v) { return (i / 60) % 5 == 0 ? 0.f : (i / 60) % 5 == 1 ? 0x1.fffffep-1f : v; };
    u_lobe[i] = edge(uniform(rng));
    u[i] = float2{edge(uniform(rng)), edge(uniform(rng))};
  }
  RobustnessResult r;
  auto check = [&](float v) {
    ++r.values;
    r.nonfinite += !std::isfinite(v);
    r.negative += v < 0.f;
  };
  for (TransportMode mode : {TransportMode::RADIANCE, TransportMode::IMPORTANCE}) {
    for (const BsdfProbe::Sample &s : probe.sample(wi, u_lobe, u, mode)) {
      check(s.pdf);
      for (int c = 0; c < 3; ++c)
        check(s.weight[c]);
      if (s.pdf > 0.f)
        for (int c = 0; c < 3; ++c) {
          ++r.values;
          r.nonfinite += !std::isfinite(s.wo[c]);
        }
    }
    for (const BsdfProbe::Eval &e : probe.evaluate(wi, wo, mode)) {
      check(e.pdf);
      for (int c = 0; c < 3; ++c)
        check(e.f[c]);
    }
  }
  char text[200];
  std::snprintf(text, sizeof text, "%s: %zu values from %zu inputs, %zu not finite, %zu negative",
                probe.bsdf().name.c_str(), r.values, n, r.nonfinite, r.negative);
  r.summary = text;
  return r;
}

ChiSquareResult local_chi_square(BsdfProbe &probe, float3 wi, double3 center, Window window,
                                 size_t sample_count, int test_count) {
  constexpr int B = 24;
  double3 c = center * (1.0 / std::sqrt(luisa::dot(center, center)));
  double3 helper = std::abs(c.z) < 0.9 ? double3{0.0, 0.0, 1.0} : double3{1.0, 0.0, 0.0};
  double3 e1 = luisa::cross(helper, c);
  e1 = e1 * (1.0 / std::sqrt(luisa::dot(e1, e1)));
  double3 e2 = luisa::cross(c, e1);
  auto direction = [&](double x, double y) {
    double3 d = c + e1 * x + e2 * y;
    d = d * (1.0 / std::sqrt(luisa::dot(d, d)));
    return float3{float(d.x), float(d.y), float(d.z)};
  };
  SampleInputs inputs = uniform_sample_inputs(sample_count, 0xc41);
  std::vector<double> observed(B * B + 1, 0.0);
  size_t binned = 0;
  for (const BsdfProbe::Sample &s : probe.sample(std::vector<float3>(sample_count, wi), inputs.u_lobe, inputs.u)) {
    bool zero = s.weight.x == 0.f && s.weight.y == 0.f && s.weight.z == 0.f;
    double3 wo{s.wo.x, s.wo.y, s.wo.z};
    double along = luisa::dot(wo, c);
    int cell = B * B;
    if (!zero && s.pdf > 0.f && along > 0.0) {
      double x = luisa::dot(wo, e1) / along, y = luisa::dot(wo, e2) / along;
      int ix = int(std::floor((x - window.x0) / (window.x1 - window.x0) * B));
      int iy = int(std::floor((y - window.y0) / (window.y1 - window.y0) * B));
      if (ix >= 0 && ix < B && iy >= 0 && iy < B)
        cell = iy * B + ix, ++binned;
    }
    observed[cell] += 1.0;
  }
  auto integrate = [&](int order) {
    std::vector<double> x, w;
    host::gauss_legendre(order, x, w);
    std::vector<float3> wi_list, wo_list;
    std::vector<double> weights;
    double hx = (window.x1 - window.x0) / B, hy = (window.y1 - window.y0) / B;
    for (int iy = 0; iy < B; ++iy)
      for (int ix = 0; ix < B; ++ix)
        for (int j = 0; j < order; ++j)
          for (int i = 0; i < order; ++i) {
            double px = window.x0 + (ix + x[i]) * hx, py = window.y0 + (iy + x[j]) * hy;
            wi_list.push_back(wi);
            wo_list.push_back(direction(px, py));
            weights.push_back(w[i] * w[j] * hx * hy * std::pow(1.0 + px * px + py * py, -1.5));
          }
    std::vector<BsdfProbe::Eval> evals = probe.evaluate(wi_list, wo_list);
    std::vector<double> integral(B * B, 0.0);
    for (size_t k = 0; k < evals.size(); ++k)
      integral[k / (order * order)] += weights[k] * std::max(double(evals[k].pdf), 0.0);
    return integral;
  };
  std::vector<double> coarse = integrate(10), fine = integrate(20);
  ChiSquareResult r;
  std::vector<double> expected(B * B + 1, 0.0);
  double inside = 0.0;
  int unresolved = 0;
  for (int k = 0; k < B * B; ++k) {
    expected[k] = fine[k] * double(sample_count);
    unresolved += std::abs(fine[k] - coarse[k]) * double(sample_count) > 0.1 + 1e-3 * expected[k];
    inside += fine[k];
  }
  expected[B * B] = std::max(0.0, 1.0 - inside) * double(sample_count);
  r.pdf_integral = inside;
  r.histogram_samples = binned;
  auto [statistic, dof, impossible] = pooled_statistic(observed, expected);
  r.statistic = statistic;
  r.degrees_of_freedom = dof;
  r.significance = 1.0 - std::pow(1.0 - 0.01, 1.0 / std::max(test_count, 1));
  if (dof >= 1) {
    boost::math::chi_squared chi2(dof);
    r.p_value = boost::math::cdf(boost::math::complement(chi2, statistic));
  } else {
    r.p_value = 0.0;
  }
  // A good part of the sampled directions must be in the window, or the
  // test says little.
  r.passed = !impossible && dof >= 20 && r.p_value >= r.significance && inside > 0.2;
  char text[400];
  std::snprintf(text, sizeof text,
                "%s, cos(theta_i) = %.4g, window %.2g x %.2g: chi2 %.1f, dof %d, p %.3g (significance "
                "%.3g), %zu of %zu samples in the window, pdf integrates to %.5f there%s%s: %s",
                probe.bsdf().name.c_str(), double(wi.z), window.x1 - window.x0, window.y1 - window.y0, statistic, dof, r.p_value,
                r.significance, binned, sample_count, inside,
                impossible ? ", samples where the pdf is 0" : "",
                unresolved ? ", some cells' integrals unresolved" : "", r.passed ? "passed" : "FAILED");
  r.summary = text;
  return r;
}

} // namespace luisa::render::test

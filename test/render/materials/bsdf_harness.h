//===- bsdf_harness.h - testing a BSDF on its own --------------*- C++ -*-===//
//
// A BSDF from a scene-file fragment, compiled into kernels that sample and
// evaluate it at one surface point whose shading frame is the world frame
// (normal +z), on any device; and the tests every BSDF must pass:
//
//   BsdfProbe probe{device, {"roughconductor ggx 0.1",
//                            R"(<bsdf type="roughconductor"><float name="alpha" value="0.1"/></bsdf>)"}};
//   ChiSquareResult chi2 = chi_square(probe, direction_from_cos_theta(0.3f));
//   EXPECT_TRUE(chi2.passed) << chi2.summary;
//
// - chi_square: Mitsuba's ChiSquareTest (src/python/python/chi2.py): samples
//   binned over (phi, cos theta) of the whole sphere against expected counts
//   from integrating the pdf over each cell, here adaptively (cells are
//   refined until two successive estimates agree, so that peaked lobes at
//   roughness 1e-3 integrate correctly), cells with expected counts below 5
//   pooled, p-value of the chi-square statistic against the Šidák-corrected
//   significance 0.01. Samples from delta lobes (and of weight zero) are left
//   out of the histogram: the pdf of the other lobes accounts for them.
// - consistency: for every sample of a non-delta lobe, the sample's weight
//   is evaluate / pdf and its pdf is pdf(wi, wo).
// - reciprocity_error: f(wi, wo) = f(wo, wi) for reflection.
// - albedo: the white furnace, E[weight] per channel with its standard error.
// - robustness: NaN, Inf and negative values over random and degenerate
//   inputs (zero-length, grazing and back-facing directions, u at 0 and 1).
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/render/pipeline.h>
#include <luisa/runtime.h>

#include "support/statistics.h"

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace luisa::render::test {

struct BsdfUnderTest {
  std::string name; // for messages
  std::string xml;  // <bsdf type="...">...</bsdf>
};

/// The unit direction with cos theta = `cos_theta` at azimuth `phi`.
[[nodiscard]] float3 direction_from_cos_theta(float cos_theta, float phi = 0.7f);

class BsdfProbe {
public:
  BsdfProbe(compute::Device &device, BsdfUnderTest bsdf);
  ~BsdfProbe();

  struct Sample {
    float3 wo;
    float pdf;
    float3 weight;
    uint32_t lobe;
    float eta;
  };
  struct Eval {
    float3 f;
    float pdf;
  };
  /// Samples for each (wi, u_lobe, u).
  [[nodiscard]] std::vector<Sample> sample(const std::vector<float3> &wi,
                                           const std::vector<float> &u_lobe,
                                           const std::vector<float2> &u,
                                           TransportMode mode = TransportMode::RADIANCE);
  /// evaluate and pdf for each (wi, wo).
  [[nodiscard]] std::vector<Eval> evaluate(const std::vector<float3> &wi,
                                           const std::vector<float3> &wo,
                                           TransportMode mode = TransportMode::RADIANCE);
  /// The material's lobe flags (host-known).
  [[nodiscard]] uint32_t flags() const noexcept;
  [[nodiscard]] const BsdfUnderTest &bsdf() const noexcept { return _bsdf; }
  [[nodiscard]] compute::Device &device() const noexcept { return *_device; }

private:
  struct Impl;
  std::unique_ptr<Impl> _impl;
  compute::Device *_device;
  BsdfUnderTest _bsdf;
};

/// One (wi, wo) pair of a configuration as Mitsuba 3 evaluates it, from the
/// tables the *MitsubaReference.py scripts generate (the .inc files).
struct MitsubaValue {
  int config;
  float3 wi, wo;
  float3 f_radiance;
  float pdf_radiance;
  float3 f_importance;
  float pdf_importance;
};

/// The probe's evaluate and pdf against Mitsuba's at the values of one
/// configuration, in `mode`: the worst error of each, relative to the value
/// and at least to 5 % of the largest (the far tails are tiny).
/// `mitsuba_pdf`, where given, replaces Mitsuba's pdf of a value (where the
/// models differ on purpose).
struct MitsubaComparison {
  double worst_f = 0.0, worst_pdf = 0.0;
};
[[nodiscard]] MitsubaComparison
compare_with_mitsuba(BsdfProbe &probe, const std::vector<const MitsubaValue *> &values, TransportMode mode,
                     const std::function<float(const MitsubaValue &, float)> &mitsuba_pdf = {});

/// `n` uniform sample inputs in [0, 1) drawn from `seed` (u_lobe, u.x, u.y
/// for each sample in turn).
struct SampleInputs {
  std::vector<float> u_lobe;
  std::vector<float2> u;
};
[[nodiscard]] SampleInputs uniform_sample_inputs(size_t n, uint64_t seed);

/// A probe made once per device and BSDF and kept for the process (its
/// kernels compile once).
[[nodiscard]] BsdfProbe &probe(compute::Device &device, const BsdfUnderTest &bsdf);

struct ChiSquareResult {
  double statistic = 0.0;
  int degrees_of_freedom = 0;
  double p_value = 1.0;
  double significance = 0.01; // after Šidák's correction
  size_t histogram_samples = 0; // samples of non-delta lobes binned
  double pdf_integral = 0.0;    // the pdf integrated over the sphere
  bool passed = false;
  std::string summary;
};

/// `test_count` is the number of chi-square tests the caller runs in all
/// (Šidák's correction of the significance 0.01).
[[nodiscard]] ChiSquareResult chi_square(BsdfProbe &probe, float3 wi,
                                         size_t sample_count = size_t(1) << 20,
                                         int test_count = 1);

/// A window of the gnomonic plane tangent at a direction `center`: x along
/// the horizontal e1 = (helper x center), y along e2 = center x e1, the
/// rectangle [x0, x1] x [y0, y1].
struct Window {
  double x0, x1, y0, y1;
};

/// chi_square for lobes narrower than its cells (128 x 64 over the
/// sphere; roughness 1e-3, index-matched transmission): samples binned in
/// 24 x 24 cells of `window` around `center`, plus one cell for every other
/// outcome (elsewhere, or no sample); expected counts from the pdf times the
/// projection's Jacobian (1 + x^2 + y^2)^(-3/2), integrated per cell by
/// Gauss-Legendre on 20 x 20 nodes (and reported where 10 x 10 differs by
/// more than a tenth of a sample). Pooling and significance as chi_square's;
/// it passes only where at least a fifth of the pdf lies in the window.
[[nodiscard]] ChiSquareResult local_chi_square(BsdfProbe &probe, float3 wi, double3 center,
                                               Window window, size_t sample_count,
                                               int test_count);

struct ConsistencyResult {
  size_t samples = 0;      // non-delta samples checked
  size_t delta_samples = 0;
  size_t weight_mismatches = 0;
  size_t pdf_mismatches = 0;
  double worst_weight_error = 0.0; // relative
  double worst_pdf_error = 0.0;
  bool passed = false;
  std::string summary;
};
[[nodiscard]] ConsistencyResult consistency(BsdfProbe &probe, size_t n = 1 << 16,
                                            double tolerance = 1e-3);

/// The largest relative difference of f(wi, wo) and f(wo, wi) over random
/// pairs in the upper hemisphere (0 if the BSDF has no reflection).
[[nodiscard]] double reciprocity_error(BsdfProbe &probe, size_t n = 1 << 14);

struct Albedo {
  std::array<double, 3> mean{};
  std::array<double, 3> standard_error{};
};
/// The directional albedo for `wi` (importance transport unless given).
[[nodiscard]] Albedo albedo(BsdfProbe &probe, float3 wi, size_t n = 1 << 20,
                            TransportMode mode = TransportMode::RADIANCE);

struct RobustnessResult {
  size_t values = 0;
  size_t nonfinite = 0;
  size_t negative = 0;
  [[nodiscard]] bool passed() const noexcept { return nonfinite == 0 && negative == 0; }
  std::string summary;
};
[[nodiscard]] RobustnessResult robustness(BsdfProbe &probe, size_t n = 1000000);

} // namespace luisa::render::test

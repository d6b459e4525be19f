//===- statistics.h - comparing renders with references --------*- C++ -*-===//
//
// The image tests of the renderer. Every test states its null hypothesis
// (the two images have the same expectation per pixel and channel) and its
// power: the smallest uniform bias (the image scaled by 1 + b) and the
// smallest structured bias (scaled by 1 + b and 1 - b in alternating 4x4
// pixel blocks, which cancels in image means) that it rejects.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/core/basic_types.h>

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <type_traits>
#include <vector>

namespace luisa::render::test {

/// Uniform variates in [0, 1) from the top bits of a 64-bit engine's output
/// (24 for float, 53 for double). Replaces std::uniform_real_distribution,
/// which in libstdc++ evaluates a long-double logarithm on every call (a
/// third of the host time of the BSDF tests) and can round up to 1.
template <typename T>
struct UnitUniform {
  static_assert(std::is_same_v<T, float> || std::is_same_v<T, double>);
  template <typename Engine>
  T operator()(Engine &engine) const {
    static_assert(Engine::max() == UINT64_MAX, "needs a 64-bit engine");
    if constexpr (std::is_same_v<T, float>)
      return float(engine() >> 40) * 0x1p-24f;
    else
      return double(engine() >> 11) * 0x1p-53;
  }
};

/// A render's per-pixel means and per-sample variances (rgb in xyz of the
/// float4s), row-major from the top.
struct ImageStats {
  uint2 size{0u, 0u};
  std::vector<float4> mean;
  std::vector<float4> variance;
  /// Samples per pixel behind `mean`; 0 for a reference treated as exact.
  uint32_t spp = 0;
};

struct PixelTest {
  size_t tested = 0;
  size_t failed = 0;
  double alpha = 0.0;       // the per-pixel significance after Šidák's correction
  double min_p = 1.0;
  double pass_fraction = 1.0;
  bool passed = true;
  /// The pixel and channel with the smallest p, and the two values there.
  size_t worst_pixel = 0;
  int worst_channel = 0;
  double worst_a = 0.0, worst_b = 0.0;
  [[nodiscard]] std::string summary() const;
};

/// Mitsuba's render test (src/render/tests/test_renders.py): in XYZ, per
/// pixel and channel z = |ours - reference| sqrt(spp / reference_variance)
/// (variance clamped to at least 1e-4), p = 2 (1 - Phi(z)); significance
/// 0.01 Šidák-corrected over the pixels; passes when at least 99.75 % of
/// the pixel channels pass.
[[nodiscard]] PixelTest mitsuba_pixel_test(const ImageStats &ours, const ImageStats &reference);

/// Both images noisy: z = (a - b) / sqrt(v / na + v / nb) per pixel and
/// channel (rgb) with v the larger per-sample variance of the two (a
/// conservative choice: one estimate may have seen none of a rare event);
/// same significance and pass rule as mitsuba_pixel_test. `pixels`, if
/// given, says which pixels to test.
[[nodiscard]] PixelTest two_sample_pixel_test(const ImageStats &a, const ImageStats &b,
                                              const std::vector<bool> *pixels = nullptr);

struct MeanTest {
  std::array<double, 3> ratio{1.0, 1.0, 1.0};
  std::array<double, 3> z{0.0, 0.0, 0.0};
  bool passed = true;
  [[nodiscard]] std::string summary() const;
};

/// The image mean per channel: z = (mean_a - mean_b) / its standard error
/// from the per-pixel variances (`b` exact where its spp is 0); passes when
/// |z| < 4 in every channel (the three channels are tested separately, as
/// they are correlated).
[[nodiscard]] MeanTest image_mean_test(const ImageStats &a, const ImageStats &b);

struct Power {
  double uniform = 0.0;    // smallest relative bias caught, 0 if none up to 1
  double structured = 0.0;
  [[nodiscard]] std::string summary() const;
};

/// The smallest biases of the noisy pixels (both images' variances above
/// 1e-4 in every channel; searched from 1e-4 to 1) for which `passes` becomes false.
[[nodiscard]] Power measure_power(const ImageStats &a, const ImageStats &b,
                                  const std::function<bool(const ImageStats &, const ImageStats &)> &passes);

/// Mitsuba's pooled chi-square statistic (ChiSquareTest): cells sorted by
/// expected count, those expecting fewer than 5 pooled until their sum
/// exceeds 5; `impossible` where a cell of expected count 0 has samples.
struct PooledStatistic {
  double statistic = 0.0;
  int dof = 0;
  bool impossible = false;
};
[[nodiscard]] PooledStatistic pooled_statistic(const std::vector<double> &observed,
                                               const std::vector<double> &expected);

/// RGB EXR files: the mean (channels R, G, B) and, where given, a variance
/// file or channels "variance.R/G/B" in the same file.
[[nodiscard]] ImageStats load_stats(const std::string &mean_file, const std::string &variance_file,
                                    uint32_t spp);

} // namespace luisa::render::test

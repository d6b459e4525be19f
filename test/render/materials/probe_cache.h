//===- probe_cache.h - one BSDF probe per device and BSDF -------*- C++ -*-===//
//
// The material tests use the same BSDFs in several tests; a probe's kernels
// compile once (per transport mode) however many tests use it, which is most
// of the tests' run time on a cold shader cache. And a check the tests add to
// the chi-square test: the smooth lobes' share of the samples.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "materials/bsdf_harness.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <utility>

namespace luisa::render::test {

/// The probe of `bsdf` (by its XML) on `device`, made on first use. Probes
/// live until the end of the test binary (destroyed before the devices,
/// which exist before the first probe is made).
inline BsdfProbe &cached_probe(compute::Device &device, const BsdfUnderTest &bsdf) {
  static std::map<std::pair<const compute::Device *, std::string>, std::unique_ptr<BsdfProbe>> probes;
  auto key = std::make_pair(static_cast<const compute::Device *>(&device), bsdf.xml);
  auto it = probes.find(key);
  if (it == probes.end())
    it = probes.emplace(key, std::make_unique<BsdfProbe>(device, bsdf)).first;
  return *it->second;
}

/// The full grid of parameters runs on the cpu backend; the others run one
/// configuration of each BSDF (the kernels are the same code, the backends
/// differ in how they compile it), which keeps the tests to minutes.
inline bool full_grid(const compute::Device &device) { return device.backend_name() == "cpu"; }

/// Whether the number of samples chi_square binned (those of the smooth
/// lobes) agrees with the pdf's integral (the smooth lobes' probability): a
/// binomial test at 5 sigma. It sees an error in the lobe probabilities
/// that a histogram with few samples per cell does not.
inline bool smooth_fraction_agrees(const ChiSquareResult &r, size_t sample_count) {
  double n = double(sample_count), p = std::clamp(r.pdf_integral, 0.0, 1.0);
  double sigma = std::sqrt(n * p * (1.0 - p));
  return std::abs(double(r.histogram_samples) - n * p) <= 5.0 * sigma + 2e-4 * n * p + 1.0;
}

} // namespace luisa::render::test

//===- sampler.h - sample generators ----------------------------*- C++ -*-===//
//
// A Sampler plugin holds the sample count and seed; in a kernel it starts a
// SamplerState per pixel sample, which hands out the sample's dimensions
// one or two at a time. Dimensions are counted at run time (a path's
// bounces are a loop), so stratified and low-discrepancy samplers can give
// every dimension its own decorrelated pattern.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/scene_node.h"

#include <luisa/dsl/syntax.h>

#include <memory>

namespace luisa::render {

class SceneLoader;

namespace device {

class SamplerState {
public:
  virtual ~SamplerState() = default;
  [[nodiscard]] virtual compute::Float next_1d() = 0;
  [[nodiscard]] virtual compute::Float2 next_2d() = 0;
};

/// PCG hashing of Jarzynski and Olano, "Hash functions for GPU rendering"
/// (JCGT 2020), shared by the samplers.
[[nodiscard]] compute::UInt pcg_hash(compute::Expr<uint> v);
/// A float in [0, 1) from the top 24 bits of `bits`.
[[nodiscard]] compute::Float uint_to_unit_float(compute::Expr<uint> bits);

} // namespace device

class Sampler : public SceneNode {
public:
  Sampler(SceneLoader &loader, const Properties &props);

  [[nodiscard]] uint32_t sample_count() const noexcept { return _sample_count; }
  [[nodiscard]] uint32_t seed() const noexcept { return _seed; }
  /// Sets the sample count, rounded as the sampler needs (a square for
  /// stratified, a power of two for ldsampler).
  void set_sample_count(uint32_t count) noexcept { _sample_count = round_sample_count(count); }
  void set_seed(uint32_t seed) noexcept { _seed = seed; }

  /// In a kernel: the state of sample `sample_index` of `pixel`.
  [[nodiscard]] virtual std::unique_ptr<device::SamplerState>
  start(compute::Expr<uint2> pixel, compute::Expr<uint> sample_index) const = 0;

protected:
  [[nodiscard]] virtual uint32_t round_sample_count(uint32_t count) const noexcept {
    return count;
  }

private:
  uint32_t _sample_count;
  uint32_t _seed;
};

} // namespace luisa::render

//===- pcg.h - hashing and permutations the samplers share -----*- C++ -*-===//
#pragma once

#include "luisa/render/base/sampler.h"

namespace luisa::render::device {

/// A hash of several words (PCG hashes chained).
[[nodiscard]] compute::UInt hash_combine(compute::Expr<uint> a, compute::Expr<uint> b);
/// Kensler's permutation of [0, n) ("Correlated Multi-Jittered Sampling",
/// Pixar 2013): element i of the permutation chosen by `seed`.
[[nodiscard]] compute::UInt permute(compute::Expr<uint> i, uint32_t n, compute::Expr<uint> seed);
/// Kensler's hash-based float in [0, 1) for `i` and `seed`.
[[nodiscard]] compute::Float randfloat(compute::Expr<uint> i, compute::Expr<uint> seed);
[[nodiscard]] compute::UInt reverse_bits(compute::Expr<uint> x);

/// The state of the independent sampler: a PCG (LCG step, RXS-M-XS
/// output) per pixel sample.
class PcgState final : public SamplerState {
public:
  explicit PcgState(compute::Expr<uint> seed) : _state{pcg_hash(seed)} {}
  compute::Float next_1d() override;
  compute::Float2 next_2d() override;

private:
  compute::UInt _state;
};

} // namespace luisa::render::device

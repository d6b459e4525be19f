//===- ldsampler.cpp - shuffled, Owen-scrambled Sobol points -------------------===//
//
// Mitsuba's `ldsampler` (a low-discrepancy sampler): `sample_count` (4,
// rounded up to a power of two), `seed`. Every 2-D dimension is the first two
// Sobol dimensions (a (0, 2)-sequence), every 1-D dimension the first,
// each Owen-scrambled with its own seed and its sample order shuffled per
// pixel, following Burley, "Practical Hash-based Owen Scrambling" (JCGT
// 2020); the scrambling is Laine and Karras's hash in reversed bit order.
// pbrt-v4 calls this the PaddedSobolSampler.
//
//===----------------------------------------------------------------------===//

#include "pcg.h"

#include "luisa/render/base/scene.h"

#include <bit>

namespace luisa::render {

using namespace luisa::compute;

namespace {

UInt laine_karras(Expr<uint> value, Expr<uint> seed) {
  UInt x = value + seed;
  x = x ^ (x * 0x6c50b47cu);
  x = x ^ (x * 0xb82f1e52u);
  x = x ^ (x * 0xc7afe638u);
  x = x ^ (x * 0x8d22f6e6u);
  return x;
}

UInt nested_uniform_scramble(Expr<uint> x, Expr<uint> seed) {
  return device::reverse_bits(laine_karras(device::reverse_bits(x), seed));
}

/// The second Sobol dimension: direction numbers v(k+1) = v(k) ^ v(k) >> 1.
UInt sobol_dimension_1(Expr<uint> index) {
  UInt result = 0u;
  UInt v = 1u << 31u;
  UInt i = index;
  $while (i != 0u) {
    $if ((i & 1u) != 0u) { result = result ^ v; };
    i = i >> 1u;
    v = v ^ (v >> 1u);
  };
  return result;
}

class SobolState final : public device::SamplerState {
public:
  SobolState(Expr<uint> seed, Expr<uint> index) : _seed{seed}, _index{index} {}

  Float next_1d() override {
    UInt seed = device::hash_combine(_seed, _dimension);
    _dimension = _dimension + 1u;
    UInt shuffled = nested_uniform_scramble(_index, seed);
    return device::uint_to_unit_float(
        nested_uniform_scramble(device::reverse_bits(shuffled), device::pcg_hash(seed ^ 0x9e3779b9u)));
  }
  Float2 next_2d() override {
    UInt seed = device::hash_combine(_seed, _dimension);
    _dimension = _dimension + 1u;
    UInt shuffled = nested_uniform_scramble(_index, seed);
    UInt x = nested_uniform_scramble(device::reverse_bits(shuffled), device::pcg_hash(seed ^ 0x9e3779b9u));
    UInt y = nested_uniform_scramble(sobol_dimension_1(shuffled), device::pcg_hash(seed ^ 0x7f4a7c15u));
    return make_float2(device::uint_to_unit_float(x), device::uint_to_unit_float(y));
  }

private:
  UInt _seed, _index, _dimension;
};

} // namespace

class LowDiscrepancySampler final : public Sampler {
public:
  LowDiscrepancySampler(SceneLoader &loader, const Properties &props) : Sampler{loader, props} {
    set_sample_count(sample_count());
  }

  std::unique_ptr<device::SamplerState> start(Expr<uint2> pixel, Expr<uint> index) const override {
    UInt seed = device::hash_combine(pixel.x, device::hash_combine(pixel.y, device::pcg_hash(this->seed())));
    return std::make_unique<SobolState>(seed, index);
  }

protected:
  [[nodiscard]] uint32_t round_sample_count(uint32_t count) const noexcept override {
    return std::bit_ceil(count);
  }
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SAMPLER, "ldsampler", luisa::render::LowDiscrepancySampler)

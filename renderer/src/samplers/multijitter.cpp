//===- multijitter.cpp - correlated multi-jittered sampling ---------------------===//
//
// Mitsuba's `multijitter`: `sample_count` (4, rounded up to m x n with
// m = floor(sqrt(count))), `seed`, `jitter` (true). 2-D dimensions are
// Kensler's correlated multi-jittered patterns ("Correlated Multi-Jittered
// Sampling", Pixar 2013): stratified in the m x n grid and in both 1-D
// projections; 1-D dimensions are permuted jittered strata. Each dimension
// has its own pattern, shuffled per pixel.
//
//===----------------------------------------------------------------------===//

#include "pcg.h"

#include "luisa/render/base/scene.h"

#include <cmath>

namespace luisa::render {

using namespace luisa::compute;

namespace {

class MultijitterState final : public device::SamplerState {
public:
  MultijitterState(Expr<uint> seed, Expr<uint> index, uint32_t m, uint32_t n, bool jitter)
      : _seed{seed}, _index{index}, _m{m}, _n{n}, _jitter{jitter} {}

  Float next_1d() override {
    UInt p = device::hash_combine(_seed, _dimension);
    _dimension = _dimension + 1u;
    uint32_t count = _m * _n;
    UInt stratum = device::permute(_index, count, p);
    Float j = _jitter ? device::randfloat(_index, p * 0x68bc21ebu) : Float{0.5f};
    return min((cast<float>(stratum) + j) * (1.f / float(count)), 0x1.fffffep-1f);
  }
  Float2 next_2d() override {
    UInt p = device::hash_combine(_seed, _dimension);
    _dimension = _dimension + 1u;
    uint32_t m = _m, n = _n;
    UInt s = device::permute(_index, m * n, p * 0x51633e2du);
    UInt sx = device::permute(s % m, m, p * 0xa511e9b3u);
    UInt sy = device::permute(s / m, n, p * 0x63d83595u);
    Float jx = _jitter ? device::randfloat(s, p * 0xa399d265u) : Float{0.5f};
    Float jy = _jitter ? device::randfloat(s, p * 0x711ad6a5u) : Float{0.5f};
    Float x = (cast<float>(s % m) + (cast<float>(sy) + jx) * (1.f / float(n))) * (1.f / float(m));
    Float y = (cast<float>(s / m) + (cast<float>(sx) + jy) * (1.f / float(m))) * (1.f / float(n));
    return min(make_float2(x, y), make_float2(0x1.fffffep-1f));
  }

private:
  UInt _seed, _index, _dimension;
  uint32_t _m, _n;
  bool _jitter;
};

} // namespace

class MultijitterSampler final : public Sampler {
public:
  MultijitterSampler(SceneLoader &loader, const Properties &props)
      : Sampler{loader, props}, _jitter{props.get_bool("jitter", true)} {
    set_sample_count(sample_count());
  }

  std::unique_ptr<device::SamplerState> start(Expr<uint2> pixel, Expr<uint> index) const override {
    auto [m, n] = grid(sample_count());
    UInt seed = device::hash_combine(pixel.x, device::hash_combine(pixel.y, device::pcg_hash(this->seed())));
    return std::make_unique<MultijitterState>(seed, index, m, n, _jitter);
  }

protected:
  [[nodiscard]] uint32_t round_sample_count(uint32_t count) const noexcept override {
    auto [m, n] = grid(count);
    return m * n;
  }

private:
  static std::pair<uint32_t, uint32_t> grid(uint32_t count) {
    uint32_t m = std::max(1u, static_cast<uint32_t>(std::floor(std::sqrt(double(count)))));
    uint32_t n = (count + m - 1) / m;
    return {m, n};
  }
  bool _jitter;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SAMPLER, "multijitter", luisa::render::MultijitterSampler)

//===- stratified.cpp - jittered strata per dimension ---------------------------===//
//
// Mitsuba's `stratified`: `sample_count` (4, rounded up to a square),
// `seed`, `jitter` (true). Each dimension (1-D or 2-D pair) gets its own
// permutation of the strata per pixel (Kensler's permute), so dimensions
// are decorrelated while each is stratified over the pixel's samples.
//
//===----------------------------------------------------------------------===//

#include "pcg.h"

#include "luisa/render/base/scene.h"

#include <cmath>

namespace luisa::render {

using namespace luisa::compute;

namespace {

class StratifiedState final : public device::SamplerState {
public:
  StratifiedState(Expr<uint> pixel_seed, Expr<uint> index, uint32_t count, bool jitter)
      : _seed{pixel_seed}, _index{index}, _count{count},
        _resolution{static_cast<uint32_t>(std::lround(std::sqrt(double(count))))}, _jitter{jitter} {}

  Float next_1d() override {
    UInt seed = device::hash_combine(_seed, _dimension);
    _dimension = _dimension + 1u;
    UInt stratum = device::permute(_index, _count, seed);
    Float j = _jitter ? device::randfloat(_index, seed * 0x68bc21ebu) : Float{0.5f};
    return min((cast<float>(stratum) + j) * (1.f / float(_count)), 0x1.fffffep-1f);
  }
  Float2 next_2d() override {
    UInt seed = device::hash_combine(_seed, _dimension);
    _dimension = _dimension + 1u;
    UInt stratum = device::permute(_index, _count, seed);
    UInt x = stratum % _resolution, y = stratum / _resolution;
    Float jx = _jitter ? device::randfloat(_index, seed * 0x68bc21ebu) : Float{0.5f};
    Float jy = _jitter ? device::randfloat(_index, seed * 0x02e5be93u) : Float{0.5f};
    float inv = 1.f / float(_resolution);
    return min(make_float2((cast<float>(x) + jx) * inv, (cast<float>(y) + jy) * inv),
               make_float2(0x1.fffffep-1f));
  }

private:
  UInt _seed;
  UInt _index;
  UInt _dimension;
  uint32_t _count, _resolution;
  bool _jitter;
};

} // namespace

class StratifiedSampler final : public Sampler {
public:
  StratifiedSampler(SceneLoader &loader, const Properties &props)
      : Sampler{loader, props}, _jitter{props.get_bool("jitter", true)} {
    set_sample_count(sample_count());
  }

  std::unique_ptr<device::SamplerState> start(Expr<uint2> pixel, Expr<uint> index) const override {
    UInt seed = device::hash_combine(pixel.x, device::hash_combine(pixel.y, device::pcg_hash(this->seed())));
    return std::make_unique<StratifiedState>(seed, index, sample_count(), _jitter);
  }

protected:
  [[nodiscard]] uint32_t round_sample_count(uint32_t count) const noexcept override {
    uint32_t resolution = static_cast<uint32_t>(std::ceil(std::sqrt(double(count))));
    return resolution * resolution;
  }

private:
  bool _jitter;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SAMPLER, "stratified", luisa::render::StratifiedSampler)

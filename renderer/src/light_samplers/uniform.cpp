//===- uniform.cpp - every light equally likely ---------------------------------===//
//
// Mitsuba's emitter sampling: a light index uniform over the scene's lights.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/light.h"
#include "luisa/render/base/light_sampler.h"

#include <bit>
#include <numeric>

namespace luisa::render {

using namespace luisa::compute;

namespace {

class UniformLightSampler final : public LightSampler {
public:
  explicit UniformLightSampler(size_t count) : _count{static_cast<uint32_t>(count)} {}
  [[nodiscard]] std::string name() const override { return "uniform"; }
  [[nodiscard]] std::vector<float> probabilities() const override {
    return std::vector<float>(_count, 1.f / float(_count));
  }
  [[nodiscard]] std::vector<uint32_t> encode() const override { return {}; }
  void select(BufferView<uint>, Expr<float> u, UInt &light, Float &pmf) const override {
    light = min(cast<uint>(u * float(_count)), _count - 1u);
    pmf = 1.f / float(_count);
  }
  [[nodiscard]] Float pmf(BufferView<uint>, Expr<uint>) const override {
    return Float{1.f / float(_count)};
  }

private:
  uint32_t _count;
};

} // namespace

std::unique_ptr<LightSampler> make_uniform_light_sampler(std::span<const Light *const> lights) {
  return std::make_unique<UniformLightSampler>(lights.size());
}

} // namespace luisa::render

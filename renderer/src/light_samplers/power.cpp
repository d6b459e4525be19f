//===- power.cpp - lights in proportion to their power --------------------------===//
//
// An alias table over the lights' estimated emitted power (Light::power):
// O(1) selection; a scene whose lights all estimate zero falls back to
// uniform weights.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/light.h"
#include "luisa/render/base/light_sampler.h"

#include <bit>
#include <numeric>

namespace luisa::render {

using namespace luisa::compute;

namespace {

/// Lights in proportion to their power: an alias table of (threshold,
/// alias, pmf) word triples.
class PowerLightSampler final : public LightSampler {
public:
  explicit PowerLightSampler(std::span<const Light *const> lights) {
    std::vector<double> power;
    for (const Light *light : lights)
      power.push_back(std::max(light->power(), 0.0));
    double total = std::accumulate(power.begin(), power.end(), 0.0);
    if (!(total > 0.0))
      power.assign(power.size(), 1.0);
    _table = AliasTable::build(power);
  }
  [[nodiscard]] std::string name() const override { return "power"; }
  [[nodiscard]] std::vector<float> probabilities() const override { return _table.pmf; }
  [[nodiscard]] std::vector<uint32_t> encode() const override {
    std::vector<uint32_t> words;
    for (size_t i = 0; i < _table.pmf.size(); ++i) {
      words.push_back(std::bit_cast<uint32_t>(_table.threshold[i]));
      words.push_back(_table.alias[i]);
      words.push_back(std::bit_cast<uint32_t>(_table.pmf[i]));
    }
    return words;
  }
  void select(BufferView<uint> words, Expr<float> u, UInt &light, Float &pmf) const override {
    uint32_t n = static_cast<uint32_t>(_table.pmf.size());
    Float scaled = u * float(n);
    UInt i = min(cast<uint>(scaled), n - 1u);
    Float remainder = scaled - cast<float>(i);
    Float threshold = as<float>(words->read(i * 3u));
    light = ite(remainder < threshold, i, words->read(i * 3u + 1u));
    pmf = as<float>(words->read(light * 3u + 2u));
  }
  [[nodiscard]] Float pmf(BufferView<uint> words, Expr<uint> light) const override {
    return as<float>(words->read(light * 3u + 2u));
  }

private:
  AliasTable _table;
};

} // namespace

std::unique_ptr<LightSampler> make_power_light_sampler(std::span<const Light *const> lights) {
  return std::make_unique<PowerLightSampler>(lights);
}

} // namespace luisa::render

//===- light_sampler.cpp - choosing a light for next-event estimation ----===//

#include "luisa/render/base/light_sampler.h"
#include "luisa/render/base/light.h"

#include <bit>
#include <numeric>
#include <stdexcept>

namespace luisa::render {

using namespace luisa::compute;

AliasTable AliasTable::build(std::span<const double> weights) {
  double total = std::accumulate(weights.begin(), weights.end(), 0.0);
  if (weights.empty() || !(total > 0.0))
    throw std::invalid_argument("an alias table needs a positive total weight");
  size_t n = weights.size();
  AliasTable table;
  table.threshold.assign(n, 1.f);
  table.alias.resize(n);
  table.pmf.resize(n);
  std::vector<double> scaled(n);
  std::vector<uint32_t> small, large;
  for (size_t i = 0; i < n; ++i) {
    table.pmf[i] = static_cast<float>(weights[i] / total);
    scaled[i] = weights[i] / total * double(n);
    table.alias[i] = static_cast<uint32_t>(i);
    (scaled[i] < 1.0 ? small : large).push_back(static_cast<uint32_t>(i));
  }
  // Vose's construction: pair each under-full entry with an over-full one.
  while (!small.empty() && !large.empty()) {
    uint32_t s = small.back(), l = large.back();
    small.pop_back();
    table.threshold[s] = static_cast<float>(scaled[s]);
    table.alias[s] = l;
    scaled[l] -= 1.0 - scaled[s];
    if (scaled[l] < 1.0) {
      large.pop_back();
      small.push_back(l);
    }
  }
  // Whatever is left is full up to rounding.
  for (uint32_t i : small)
    table.threshold[i] = 1.f;
  for (uint32_t i : large)
    table.threshold[i] = 1.f;
  return table;
}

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

std::vector<std::string> LightSampler::names() { return {"power", "uniform"}; }

std::unique_ptr<LightSampler> LightSampler::create(std::string_view name,
                                                   std::span<const Light *const> lights) {
  if (lights.empty())
    throw std::invalid_argument("a light sampler needs at least one light");
  if (name == "uniform")
    return std::make_unique<UniformLightSampler>(lights.size());
  if (name == "power")
    return std::make_unique<PowerLightSampler>(lights);
  throw std::invalid_argument("unknown light sampler '" + std::string(name) +
                              "' (valid: power, uniform)");
}

} // namespace luisa::render

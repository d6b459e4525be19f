//===- light_sampler.cpp - alias tables and the light samplers by name ---===//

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

std::unique_ptr<LightSampler> make_uniform_light_sampler(std::span<const Light *const> lights);
std::unique_ptr<LightSampler> make_power_light_sampler(std::span<const Light *const> lights);

std::vector<std::string> LightSampler::names() { return {"power", "uniform"}; }

std::unique_ptr<LightSampler> LightSampler::create(std::string_view name,
                                                   std::span<const Light *const> lights) {
  if (lights.empty())
    throw std::invalid_argument("a light sampler needs at least one light");
  if (name == "uniform")
    return make_uniform_light_sampler(lights);
  if (name == "power")
    return make_power_light_sampler(lights);
  throw std::invalid_argument("unknown light sampler '" + std::string(name) +
                              "' (valid: power, uniform)");
}

} // namespace luisa::render

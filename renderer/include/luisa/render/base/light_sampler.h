//===- light_sampler.h - choosing a light for next-event estimation -*- C++ -*-===//
//
// Mitsuba picks an emitter uniformly; `power` picks one in proportion to its
// estimated power (an alias table). Selected with luisa-render
// --light-sampler (scene files have no element for it).
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/dsl/syntax.h>

#include <memory>
#include <span>
#include <string>
#include <vector>

namespace luisa::render {

class Light;

/// An alias table (Walker; Vose's construction): O(1) sampling of a
/// discrete distribution, as two words per entry.
struct AliasTable {
  /// Per entry: the probability of keeping it, and the alias.
  std::vector<float> threshold;
  std::vector<uint32_t> alias;
  /// The normalized probabilities.
  std::vector<float> pmf;
  /// Builds the table of weights (non-negative, not all zero).
  [[nodiscard]] static AliasTable build(std::span<const double> weights);
};

class LightSampler {
public:
  virtual ~LightSampler() = default;
  [[nodiscard]] virtual std::string name() const = 0;
  /// The probability of each light, in light order, for the host.
  [[nodiscard]] virtual std::vector<float> probabilities() const = 0;
  /// The words the kernel reads (uploaded by the pipeline).
  [[nodiscard]] virtual std::vector<uint32_t> encode() const = 0;
  /// In a kernel: a light index from a uniform number, with its pmf.
  virtual void select(compute::BufferView<uint> words, compute::Expr<float> u,
                      compute::UInt &light, compute::Float &pmf) const = 0;
  [[nodiscard]] virtual compute::Float pmf(compute::BufferView<uint> words,
                                           compute::Expr<uint> light) const = 0;

  /// "uniform" or "power".
  [[nodiscard]] static std::unique_ptr<LightSampler> create(std::string_view name,
                                                            std::span<const Light *const> lights);
  [[nodiscard]] static std::vector<std::string> names();
};

} // namespace luisa::render

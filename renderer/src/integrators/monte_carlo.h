//===- monte_carlo.h - what the path-space integrators share ---*- C++ -*-===//
#pragma once

#include "luisa/render/base/integrator.h"
#include "luisa/render/base/scene.h"

namespace luisa::render {

/// Mitsuba's MonteCarloIntegrator parameters: `max_depth` (-1: unbounded;
/// 1: emitters seen directly; 2: direct lighting), `rr_depth` (5: Russian
/// roulette from that depth on), `hide_emitters` (false).
class MonteCarloIntegrator : public Integrator {
public:
  MonteCarloIntegrator(SceneLoader &loader, const Properties &props);
  bool set_max_depth(uint32_t depth) override {
    _max_depth = static_cast<int64_t>(depth);
    return true;
  }
  void explain(std::vector<std::string> &lines) const override;

protected:
  [[nodiscard]] int64_t max_depth() const noexcept { return _max_depth; }
  [[nodiscard]] uint32_t rr_depth() const noexcept { return _rr_depth; }
  [[nodiscard]] bool hide_emitters() const noexcept { return _hide_emitters; }

private:
  int64_t _max_depth;
  uint32_t _rr_depth;
  bool _hide_emitters;
};

namespace device {
/// The power heuristic (Veach), 0 where it is not finite, as Mitsuba's mis_weight.
[[nodiscard]] compute::Float mis_weight(compute::Expr<float> a, compute::Expr<float> b);
} // namespace device

} // namespace luisa::render

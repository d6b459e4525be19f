//===- monte_carlo.cpp - what the path-space integrators share --------------===//

#include "monte_carlo.h"

namespace luisa::render {

using namespace luisa::compute;

MonteCarloIntegrator::MonteCarloIntegrator(SceneLoader &, const Properties &props)
    : Integrator{props} {
  _max_depth = props.get_int("max_depth", -1);
  if (_max_depth < -1)
    props.error("max_depth", "max_depth must be -1 (unbounded) or at least 0");
  int64_t rr = props.get_int("rr_depth", 5);
  if (rr <= 0)
    props.error("rr_depth", "rr_depth must be at least 1");
  _rr_depth = static_cast<uint32_t>(std::min<int64_t>(rr, 1 << 30));
  _hide_emitters = props.get_bool("hide_emitters", false);
}

void MonteCarloIntegrator::explain(std::vector<std::string> &lines) const {
  lines.push_back("  max depth " + (_max_depth < 0 ? std::string("unbounded") : std::to_string(_max_depth)) +
                  ", Russian roulette from depth " + std::to_string(_rr_depth) +
                  (_hide_emitters ? ", emitters hidden from the camera" : ""));
}

namespace device {
Float mis_weight(Expr<float> a, Expr<float> b) {
  Float a2 = a * a, b2 = b * b;
  Float w = a2 / (a2 + b2);
  return ite(isnan(w) | isinf(w), 0.f, w);
}
} // namespace device

} // namespace luisa::render

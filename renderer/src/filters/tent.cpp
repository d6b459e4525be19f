//===- tent.cpp - the tent filter -----------------------------------------===//
//
// Mitsuba's `tent`: max(0, 1 - |x| / radius), `radius` (1).
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/filter.h"
#include "luisa/render/base/scene.h"

#include <cmath>
#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

class TentFilter final : public Filter {
public:
  TentFilter(SceneLoader &, const Properties &props)
      : Filter{props}, _radius{static_cast<float>(props.get_float("radius", 1.0))} {
    if (!(_radius > 0.f && _radius <= 16.f))
      props.error("radius", "the tent filter's radius must be in (0, 16]");
  }
  [[nodiscard]] float radius() const noexcept override { return _radius; }
  [[nodiscard]] double evaluate(double x) const noexcept override {
    return std::max(0.0, 1.0 - std::abs(x) / _radius);
  }
  [[nodiscard]] Float evaluate(Expr<float> x) const override {
    return max(0.f, 1.f - abs(x) * (1.f / _radius));
  }

private:
  float _radius;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(FILTER, "tent", luisa::render::TentFilter)

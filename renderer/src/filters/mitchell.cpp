//===- mitchell.cpp - the Mitchell-Netravali filter -----------------------===//
//
// Mitsuba's `mitchell`: Mitchell and Netravali's cubic, `B` and `C` (1/3),
// radius 2.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/filter.h"
#include "luisa/render/base/scene.h"

#include <cmath>
#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

class MitchellFilter final : public Filter {
public:
  MitchellFilter(SceneLoader &, const Properties &props)
      : Filter{props}, _b{static_cast<float>(props.get_float("B", 1.0 / 3.0))},
        _c{static_cast<float>(props.get_float("C", 1.0 / 3.0))} {}
  [[nodiscard]] float radius() const noexcept override { return 2.f; }
  [[nodiscard]] double evaluate(double x) const noexcept override {
    x = std::abs(x);
    double b = _b, c = _c, x2 = x * x, x3 = x2 * x;
    double r = x < 1.0 ? (12 - 9 * b - 6 * c) * x3 + (-18 + 12 * b + 6 * c) * x2 + (6 - 2 * b)
                       : (-b - 6 * c) * x3 + (6 * b + 30 * c) * x2 + (-12 * b - 48 * c) * x +
                             (8 * b + 24 * c);
    return x < 2.0 ? r / 6.0 : 0.0;
  }
  [[nodiscard]] Float evaluate(Expr<float> v) const override {
    Float x = abs(v);
    float b = _b, c = _c;
    Float x2 = x * x, x3 = x2 * x;
    Float near = (12.f - 9.f * b - 6.f * c) * x3 + (-18.f + 12.f * b + 6.f * c) * x2 + (6.f - 2.f * b);
    Float far = (-b - 6.f * c) * x3 + (6.f * b + 30.f * c) * x2 + (-12.f * b - 48.f * c) * x +
                (8.f * b + 24.f * c);
    return ite(x < 2.f, ite(x < 1.f, near, far) * (1.f / 6.f), 0.f);
  }

private:
  float _b, _c;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(FILTER, "mitchell", luisa::render::MitchellFilter)

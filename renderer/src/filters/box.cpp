//===- box.cpp - the box filter -------------------------------------------===//
//
// Mitsuba's `box`: 1 on [-0.5, 0.5), a pixel wide; no parameters. The
// film adds samples to their own pixel only (no splatting).
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/filter.h"
#include "luisa/render/base/scene.h"

#include <cmath>
#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

class BoxFilter final : public Filter {
public:
  BoxFilter(SceneLoader &, const Properties &props) : Filter{props} {}
  [[nodiscard]] float radius() const noexcept override { return 0.5f; }
  [[nodiscard]] double evaluate(double x) const noexcept override {
    return x >= -0.5 && x < 0.5 ? 1.0 : 0.0;
  }
  [[nodiscard]] Float evaluate(Expr<float> x) const override {
    return cast<float>(x >= -0.5f & x < 0.5f);
  }
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(FILTER, "box", luisa::render::BoxFilter)

//===- lanczos.cpp - the Lanczos sinc filter ------------------------------===//
//
// Mitsuba's `lanczos`: sinc(x) sinc(x / lobes), `lobes` (3), radius = lobes.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/filter.h"
#include "luisa/render/base/scene.h"

#include <cmath>
#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

class LanczosFilter final : public Filter {
public:
  LanczosFilter(SceneLoader &, const Properties &props) : Filter{props} {
    int64_t lobes = props.get_int("lobes", 3);
    if (lobes < 1 || lobes > 8)
      props.error("lobes", "the lanczos filter's lobes must be 1 to 8");
    _lobes = static_cast<float>(lobes);
  }
  [[nodiscard]] float radius() const noexcept override { return _lobes; }
  [[nodiscard]] double evaluate(double x) const noexcept override {
    x = std::abs(x);
    if (x < 1e-7)
      return 1.0;
    if (x > _lobes)
      return 0.0;
    double x1 = std::numbers::pi * x, x2 = x1 / _lobes;
    return std::sin(x1) * std::sin(x2) / (x1 * x2);
  }
  [[nodiscard]] Float evaluate(Expr<float> v) const override {
    Float x = abs(v);
    Float x1 = std::numbers::pi_v<float> * x, x2 = x1 / _lobes;
    Float r = sin(x1) * sin(x2) / (x1 * x2);
    return ite(x < 1e-7f, 1.f, ite(x > _lobes, 0.f, r));
  }

private:
  float _lobes;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(FILTER, "lanczos", luisa::render::LanczosFilter)

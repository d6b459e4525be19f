//===- gaussian.cpp - the truncated Gaussian filter -----------------------===//
//
// Mitsuba's `gaussian` (the default filter): `stddev` (0.5), radius 4
// stddev; exp(-x^2 / 2 s^2) - exp(-r^2 / 2 s^2), clamped at 0 so that it
// meets zero at the radius.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/filter.h"
#include "luisa/render/base/scene.h"

#include <cmath>
#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

class GaussianFilter final : public Filter {
public:
  GaussianFilter(SceneLoader &, const Properties &props)
      : Filter{props}, _stddev{static_cast<float>(props.get_float("stddev", 0.5))} {
    if (!(_stddev > 0.f && _stddev <= 4.f))
      props.error("stddev", "the gaussian filter's stddev must be in (0, 4]");
  }
  [[nodiscard]] float radius() const noexcept override { return 4.f * _stddev; }
  [[nodiscard]] double evaluate(double x) const noexcept override {
    double alpha = -1.0 / (2.0 * double(_stddev) * _stddev);
    double r = radius();
    return std::max(0.0, std::exp(alpha * x * x) - std::exp(alpha * r * r));
  }
  [[nodiscard]] Float evaluate(Expr<float> x) const override {
    float alpha = -1.f / (2.f * _stddev * _stddev);
    float bias = std::exp(alpha * radius() * radius());
    return max(0.f, exp(alpha * x * x) - bias);
  }

private:
  float _stddev;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(FILTER, "gaussian", luisa::render::GaussianFilter)

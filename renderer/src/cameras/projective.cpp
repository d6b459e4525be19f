//===- projective.cpp - what perspective and thin-lens sensors share -------===//

#include "projective.h"

#include <luisa/core/math.h>

#include <cmath>
#include <numbers>

namespace luisa::render {

double horizontal_fov(const Properties &props, double aspect) {
  constexpr double degrees = 180.0 / std::numbers::pi;
  if (props.has("fov") && props.has("focal_length"))
    props.error("fov", "give either 'fov' or 'focal_length', not both");
  double fov;
  std::string axis;
  if (props.has("fov")) {
    fov = props.get_float("fov");
    static constexpr std::string_view axes[] = {"x", "y", "diagonal", "smaller", "larger"};
    axis = props.get_choice("fov_axis", "x", axes);
    if (axis == "smaller")
      axis = aspect > 1.0 ? "y" : "x";
    else if (axis == "larger")
      axis = aspect > 1.0 ? "x" : "y";
  } else {
    std::string text = props.get_string("focal_length", "50mm");
    std::string number = text.ends_with("mm") ? text.substr(0, text.size() - 2) : text;
    char *end = nullptr;
    double f = std::strtod(number.c_str(), &end);
    if (number.empty() || end != number.c_str() + number.size() || !(f > 0.0))
      props.error("focal_length", "focal_length '" + text + "' is not of the form <x>mm");
    fov = 2.0 * degrees * std::atan(std::sqrt(36.0 * 36.0 + 24.0 * 24.0) / (2.0 * f));
    axis = "diagonal";
  }
  double result = fov;
  if (axis == "y") {
    result = 2.0 * degrees * std::atan(std::tan(0.5 * fov / degrees) * aspect);
  } else if (axis == "diagonal") {
    double diagonal = 2.0 * std::tan(0.5 * fov / degrees);
    double width = diagonal / std::sqrt(1.0 + 1.0 / (aspect * aspect));
    result = 2.0 * degrees * std::atan(width * 0.5);
  }
  if (!(result > 0.0 && result < 180.0))
    props.error(props.has("fov") ? "fov" : "focal_length",
                "the horizontal field of view must be between 0 and 180 degrees, not " +
                    std::to_string(result));
  return result;
}

void check_no_scale(const Properties &props, const Transform &m) {
  for (int c = 0; c < 3; ++c) {
    double3 axis = m.apply_vector(double3{c == 0 ? 1.0 : 0.0, c == 1 ? 1.0 : 0.0, c == 2 ? 1.0 : 0.0});
    if (std::abs(length(axis) - 1.0) > 1e-4)
      props.error("to_world", "scale factors in the to_world of a " + props.plugin() +
                                  " are not allowed (as in Mitsuba)");
  }
}

float pinhole_pixel_step(double fov_x, uint2 size) {
  return static_cast<float>(2.0 * std::tan(0.5 * fov_x * std::numbers::pi / 180.0) / size.x);
}

compute::Float3 pinhole_direction(compute::Expr<float2> f, double fov_x, uint2 size) {
  using namespace luisa::compute;
  float aspect = float(size.x) / float(size.y);
  float tan_half = static_cast<float>(std::tan(0.5 * fov_x * std::numbers::pi / 180.0));
  return normalize(make_float3((1.f - 2.f * f.x) * tan_half, (1.f - 2.f * f.y) * tan_half / aspect, 1.f));
}

} // namespace luisa::render

//===- cylinder.cpp - an analytic open cylinder -------------------------------===//
//
// Mitsuba's `cylinder`: `p0` (0, 0, 0), `p1` (0, 0, 1), `radius` (1),
// `to_world`, `flip_normals`. The side only (no caps), normals outward.
//
//===----------------------------------------------------------------------===//

#include "analytic_shape.h"

#include <luisa/core/math.h>

namespace luisa::render {

class CylinderShape final : public AnalyticShape {
public:
  CylinderShape(SceneLoader &loader, const Properties &props)
      : AnalyticShape{loader, props, GeometryKind::CYLINDER, unit_to_world(props)} {}

private:
  static Transform unit_to_world(const Properties &props) {
    double radius = props.get_float("radius", 1.0);
    double3 p0 = props.get_point("p0", double3{0.0, 0.0, 0.0});
    double3 p1 = props.get_point("p1", double3{0.0, 0.0, 1.0});
    double3 axis = p1 - p0;
    double height = length(axis);
    if (!(radius > 0.0) || !(height > 0.0))
      props.error("a cylinder needs a positive radius and p0 != p1");
    // A frame whose z is the axis (Duff et al.'s basis).
    double3 n = axis / double3{height};
    double sign = std::copysign(1.0, n.z);
    double a = -1.0 / (sign + n.z), b = n.x * n.y * a;
    double3 s{1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x};
    double3 t{b, sign + n.y * n.y * a, -n.y};
    Transform::Rows rows{};
    for (int i = 0; i < 3; ++i) {
      rows[i][0] = s[i] * radius;
      rows[i][1] = t[i] * radius;
      rows[i][2] = n[i] * height;
      rows[i][3] = p0[i];
    }
    rows[3][3] = 1.0;
    return props.get_transform("to_world", Transform{}) * Transform{rows};
  }
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SHAPE, "cylinder", luisa::render::CylinderShape)

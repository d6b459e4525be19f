//===- sphere.cpp - an analytic sphere ------------------------------------------===//
//
// Mitsuba's `sphere`: `center` (0, 0, 0), `radius` (1), `to_world`
// (uniform scale only), `flip_normals`. Intersected exactly by every
// backend; UV is (phi / 2 pi, theta / pi) in the sphere's own frame.
//
//===----------------------------------------------------------------------===//

#include "analytic_shape.h"

namespace luisa::render {

class SphereShape final : public AnalyticShape {
public:
  SphereShape(SceneLoader &loader, const Properties &props)
      : AnalyticShape{loader, props, GeometryKind::SPHERE, unit_to_world(props)} {}

private:
  static Transform unit_to_world(const Properties &props) {
    double radius = props.get_float("radius", 1.0);
    if (!(radius > 0.0))
      props.error("radius", "a sphere's radius must be positive");
    double3 center = props.get_point("center", double3{0.0, 0.0, 0.0});
    return props.get_transform("to_world", Transform{}) * Transform::translate(center) *
           Transform::scale(double3{radius, radius, radius});
  }
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SHAPE, "sphere", luisa::render::SphereShape)

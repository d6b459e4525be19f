//===- analytic_shape.cpp - what sphere, disk and cylinder share ----------===//

#include "analytic_shape.h"

#include <cmath>

namespace luisa::render {

AnalyticShape::AnalyticShape(SceneLoader &loader, const Properties &props, GeometryKind kind,
                             const Transform &unit_to_world)
    : Shape{loader, props}, _kind{kind}, _unit_to_world{unit_to_world} {
  if (!_unit_to_world.is_affine() || !(std::abs(_unit_to_world.determinant3x3()) > 0.0))
    props.error("the " + props.plugin() + "'s transform is singular or not affine");
}

} // namespace luisa::render

//===- disk.cpp - an analytic disk ------------------------------------------------===//
//
// Mitsuba's `disk`: the unit disk in z = 0 facing +z, placed by `to_world`;
// `flip_normals`. Intersected exactly by every backend.
//
//===----------------------------------------------------------------------===//

#include "analytic_shape.h"

namespace luisa::render {

class DiskShape final : public AnalyticShape {
public:
  DiskShape(SceneLoader &loader, const Properties &props)
      : AnalyticShape{loader, props, GeometryKind::DISK,
                      props.get_transform("to_world", Transform{})} {}
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SHAPE, "disk", luisa::render::DiskShape)

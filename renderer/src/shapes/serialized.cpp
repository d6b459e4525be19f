//===- serialized.cpp - Mitsuba's compressed mesh format ---------------------===//
//
// Mitsuba's `serialized`: `filename`, `shape_index` (0), `face_normals`
// (false), `flip_normals`, `to_world`.
//
//===----------------------------------------------------------------------===//

#include "mesh_shape.h"

namespace luisa::render {

class SerializedShape final : public MeshShape {
public:
  SerializedShape(SceneLoader &loader, const Properties &props) : MeshShape{loader, props} {
    int64_t index = props.get_int("shape_index", 0);
    if (index < 0)
      props.error("shape_index", "shape_index must not be negative");
    MeshData mesh = load_serialized(props.get_file("filename"), static_cast<uint32_t>(index));
    set_mesh(loader, props, std::move(mesh), true);
  }
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SHAPE, "serialized", luisa::render::SerializedShape)

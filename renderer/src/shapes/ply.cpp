//===- ply.cpp - Stanford PLY meshes --------------------------------------------===//
//
// Mitsuba's `ply`: `filename`, `face_normals` (false), `flip_tex_coords`
// (false), `flip_normals`, `to_world`; ASCII and binary files.
//
//===----------------------------------------------------------------------===//

#include "mesh_shape.h"

namespace luisa::render {

class PlyShape final : public MeshShape {
public:
  PlyShape(SceneLoader &loader, const Properties &props) : MeshShape{loader, props} {
    MeshData mesh = load_ply(props.get_file("filename"));
    if (props.get_bool("flip_tex_coords", false))
      for (float2 &uv : mesh.uvs)
        uv.y = 1.f - uv.y;
    set_mesh(loader, props, std::move(mesh), true);
  }
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SHAPE, "ply", luisa::render::PlyShape)

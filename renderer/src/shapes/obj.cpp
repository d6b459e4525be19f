//===- obj.cpp - Wavefront OBJ meshes -----------------------------------------===//
//
// Mitsuba's `obj`:
//
// | parameter | default | |
// |---|---|---|
// | filename | - | the .obj file |
// | face_normals | false | shade with face normals (else the file's, or smooth ones computed) |
// | flip_tex_coords | true | v -> 1 - v, the usual OBJ convention |
// | flip_normals | false | |
// | to_world | identity | |
//
//===----------------------------------------------------------------------===//

#include "mesh_shape.h"

namespace luisa::render {

class ObjShape final : public MeshShape {
public:
  ObjShape(SceneLoader &loader, const Properties &props) : MeshShape{loader, props} {
    MeshData mesh = load_obj(props.get_file("filename"));
    if (props.get_bool("flip_tex_coords", true))
      for (float2 &uv : mesh.uvs)
        uv.y = 1.f - uv.y;
    set_mesh(loader, props, std::move(mesh), true);
  }
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SHAPE, "obj", luisa::render::ObjShape)

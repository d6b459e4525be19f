//===- rectangle.cpp - the square [-1, 1]^2 in z = 0 ---------------------------===//
//
// Mitsuba's `rectangle`: `to_world`, `flip_normals`. Normal +z, UV (0, 0)
// at (-1, -1) and (1, 1) at (1, 1). Two triangles (exact: it is flat).
//
//===----------------------------------------------------------------------===//

#include "mesh_shape.h"

namespace luisa::render {

class RectangleShape final : public MeshShape {
public:
  RectangleShape(SceneLoader &loader, const Properties &props) : MeshShape{loader, props} {
    MeshData mesh;
    mesh.positions = {{-1.f, -1.f, 0.f}, {1.f, -1.f, 0.f}, {1.f, 1.f, 0.f}, {-1.f, 1.f, 0.f}};
    mesh.normals.assign(4, float3{0.f, 0.f, 1.f});
    mesh.uvs = {{0.f, 0.f}, {1.f, 0.f}, {1.f, 1.f}, {0.f, 1.f}};
    mesh.triangles = {{0, 1, 2}, {2, 3, 0}};
    set_mesh(loader, props, std::move(mesh), false);
  }
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SHAPE, "rectangle", luisa::render::RectangleShape)

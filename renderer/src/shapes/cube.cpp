//===- cube.cpp - the cube [-1, 1]^3 --------------------------------------------===//
//
// Mitsuba's `cube`: `to_world`, `flip_normals`. Six faces of two triangles
// with outward face normals and per-face UVs over [0, 1]^2.
//
//===----------------------------------------------------------------------===//

#include "mesh_shape.h"

namespace luisa::render {

class CubeShape final : public MeshShape {
public:
  CubeShape(SceneLoader &loader, const Properties &props) : MeshShape{loader, props} {
    MeshData mesh;
    // Each face: the axis it faces along, and two axes spanning it so that
    // (u, v, normal) is right-handed.
    for (int axis = 0; axis < 3; ++axis) {
      for (float sign : {-1.f, 1.f}) {
        int a = (axis + 1) % 3, b = (axis + 2) % 3;
        if (sign < 0.f)
          std::swap(a, b);
        uint32_t base = static_cast<uint32_t>(mesh.positions.size());
        const float2 corners[4] = {{-1.f, -1.f}, {1.f, -1.f}, {1.f, 1.f}, {-1.f, 1.f}};
        for (const float2 &c : corners) {
          float3 p{0.f, 0.f, 0.f}, n{0.f, 0.f, 0.f};
          p[axis] = sign;
          p[a] = c.x;
          p[b] = c.y;
          n[axis] = sign;
          mesh.positions.push_back(p);
          mesh.normals.push_back(n);
          mesh.uvs.push_back({0.5f * (c.x + 1.f), 0.5f * (c.y + 1.f)});
        }
        mesh.triangles.push_back({base, base + 1, base + 2});
        mesh.triangles.push_back({base + 2, base + 3, base});
      }
    }
    set_mesh(loader, props, std::move(mesh), false);
  }
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SHAPE, "cube", luisa::render::CubeShape)

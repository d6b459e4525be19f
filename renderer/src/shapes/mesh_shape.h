//===- mesh_shape.h - what the triangle-mesh shapes share --------*- C++ -*-===//
#pragma once

#include "luisa/render/base/scene.h"
#include "luisa/render/base/shape.h"

namespace luisa::render {

/// A shape that is one triangle mesh with a to_world transform. Subclasses
/// load or build the mesh; this class adds normals where Mitsuba would
/// (smooth vertex normals unless `face_normals`) and counts its memory.
class MeshShape : public Shape {
public:
  MeshShape(SceneLoader &loader, const Properties &props);

  void append_instances(std::vector<ShapeInstance> &out, const Transform &transform) const override;

protected:
  /// Takes the mesh (validated here: indices in range, finite positions).
  void set_mesh(SceneLoader &loader, const Properties &props, MeshData mesh, bool recompute_normals);
  [[nodiscard]] bool face_normals() const noexcept { return _face_normals; }

private:
  std::shared_ptr<const MeshData> _mesh;
  Transform _to_world;
  bool _face_normals;
};

} // namespace luisa::render

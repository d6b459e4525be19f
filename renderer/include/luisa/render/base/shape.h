//===- shape.h - geometry -------------------------------------*- C++ -*-===//
//
// Mitsuba's `shape` plugins. A shape contributes accel instances: a
// triangle mesh (obj, ply, serialized, rectangle, cube) or an analytic
// primitive (sphere, disk, cylinder: intersected exactly by every backend,
// so silhouettes match a reference), each with its object-to-world
// transform, material and area light. Shape groups contribute nothing
// themselves; `instance` shapes place their shapes again.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/scene_node.h"
#include "luisa/render/loaders/mesh_loaders.h"

#include <memory>
#include <vector>

namespace luisa::render {

class Material;
class Light;
class SceneLoader;

enum class GeometryKind : uint32_t {
  MESH,     // triangles in object space
  SPHERE,   // the unit sphere at the origin
  DISK,     // the unit disk in z = 0
  CYLINDER, // the side of the unit cylinder, 0 <= z <= 1
};
[[nodiscard]] std::string_view geometry_name(GeometryKind kind) noexcept;

struct ShapeInstance {
  GeometryKind kind = GeometryKind::MESH;
  /// Object-space triangles (MESH only); instances of a shape group share it.
  std::shared_ptr<const MeshData> mesh;
  Transform to_world;
  bool flip_normals = false;
  /// Shade with the geometric normal even where the mesh has normals.
  bool face_normals = false;
  const Material *material = nullptr;
  const Light *emitter = nullptr;
  /// The shape that made it (for messages and the shape_index AOV).
  const class Shape *shape = nullptr;
};

/// The world-space area of an instance, and (meshes) of each triangle.
[[nodiscard]] double instance_area(const struct ShapeInstance &instance,
                                   std::vector<double> *triangle_areas = nullptr);

class Shape : public SceneNode {
public:
  Shape(SceneLoader &loader, const Properties &props);

  [[nodiscard]] const Material *material() const noexcept { return _material; }
  [[nodiscard]] const Light *emitter() const noexcept { return _emitter; }
  [[nodiscard]] bool flip_normals() const noexcept { return _flip_normals; }
  /// Appends this shape's instances (placed by `transform` after its own).
  virtual void append_instances(std::vector<ShapeInstance> &out,
                                const Transform &transform) const = 0;
  /// Shape groups are placed only by `instance` shapes.
  [[nodiscard]] virtual bool is_group() const noexcept { return false; }

protected:
  /// A mesh instance of this shape (material, emitter and flags filled in).
  [[nodiscard]] ShapeInstance make_instance(GeometryKind kind, std::shared_ptr<const MeshData> mesh,
                                            const Transform &to_world) const;

private:
  const Material *_material = nullptr;
  const Light *_emitter = nullptr;
  bool _flip_normals = false;
};

} // namespace luisa::render

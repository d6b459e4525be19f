//===- scene.h - the first-light scene description --------------*- C++ -*-===//
//
// A scene is a set of triangles, each with a material and optionally an
// emission, and a pinhole camera. This is what the first-light path tracer
// renders; the scene graph of DESIGN.md §8 replaces it when the full
// renderer arrives.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/core/basic_types.h>

#include <string>
#include <vector>

namespace luisa::render {

/// The material models the path tracer compiles: only those a scene uses.
enum class MaterialKind : uint32_t {
  DIFFUSE, // Lambertian reflection of `albedo`
  MIRROR,  // perfect specular reflection scaled by `albedo`
};

struct Material {
  MaterialKind kind;
  float3 albedo;
};

/// A triangle of the scene; `emission` is the radiance it emits from its
/// front face (the side its counter-clockwise winding faces).
struct SceneTriangle {
  float3 p0, p1, p2;
  uint32_t material;
  float3 emission;
};

struct Camera {
  float3 position;
  float3 forward;
  float3 up;
  /// Vertical field of view, in degrees.
  float fov;
};

struct Scene {
  std::string name;
  std::vector<Material> materials;
  std::vector<SceneTriangle> triangles;
  Camera camera;

  /// Triangles with a non-zero emission.
  [[nodiscard]] std::vector<uint32_t> emitters() const;
  /// The material kinds that some triangle uses, each once, in order.
  [[nodiscard]] std::vector<MaterialKind> used_material_kinds() const;
};

/// The Cornell box as Cornell published it (geometry in millimetres, the
/// measured camera); see docs/renderer.md for the provenance of the
/// colours. `mirror_block` makes the tall block a mirror: a second material
/// model for the polymorphic dispatch to choose from.
[[nodiscard]] Scene cornell_box(bool mirror_block = false);

} // namespace luisa::render

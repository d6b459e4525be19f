//===- mesh_loaders.h - triangle meshes from OBJ, PLY and Mitsuba files -*- C++ -*-===//
//
// What the shape plugins `obj`, `ply` and `serialized` read: positions,
// optional per-vertex normals, UVs and colours, and triangles, in the file's
// own coordinates (the shape applies `to_world`). The conventions are Mitsuba
// 3's, so that its scenes render as Mitsuba renders them (docs/renderer.md,
// "Meshes"). Errors throw MeshLoadError naming the file and, where there is
// one, the line or element at fault.
//
// What a shape plugin still does itself, as Mitsuba's do: it applies
// `flip_tex_coords` (v -> 1 - v; Mitsuba's default is true for `obj`, false
// for `ply`; UVs here are the file's); when `normals` is empty and the shape
// is not flat-shaded (`face_normals`), it calls compute_vertex_normals();
// with `face_normals` it ignores `normals`.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/core/basic_types.h>
#include <luisa/runtime/accel.h>

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace luisa::render {

class MeshLoadError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// A per-vertex or per-face attribute of a mesh beyond positions, normals,
/// UVs and vertex colours (Mitsuba's mesh attributes, read by the
/// `mesh_attribute` texture): "vertex_<name>" or "face_<name>", of one or
/// three components. Face attributes have one value per triangle (a polygon
/// of the file gives its value to each triangle of its fan).
struct MeshAttribute {
  std::string name;
  uint32_t dimension = 1;
  /// `dimension` floats per vertex or triangle.
  std::vector<float> values;
  [[nodiscard]] bool per_face() const noexcept { return name.starts_with("face_"); }
};

struct MeshData {
  std::vector<float3> positions;
  /// Empty, or one per vertex; unit length, or zero where the file gave a
  /// zero normal.
  std::vector<float3> normals;
  /// Empty, or one per vertex.
  std::vector<float2> uvs;
  /// Empty, or one per vertex (linear RGB, in [0, 1] for integer sources).
  std::vector<float3> colors;
  std::vector<compute::Triangle> triangles;
  /// Further attributes (PLY files), in file order.
  std::vector<MeshAttribute> attributes;
  /// The shape's name where the file stores one (`.serialized` version 4),
  /// else empty.
  std::string name;
  /// The file asks for flat shading (`.serialized` flag 0x0010). Mitsuba 3
  /// ignores this flag in version 3 and 4 files, so a plugin matching it
  /// does too; it is reported for completeness.
  bool face_normals_hint = false;

  /// The attribute `name`, or nullptr (vertex colours are `colors`, which
  /// the mesh_attribute texture reads as "vertex_color").
  [[nodiscard]] const MeshAttribute *attribute(std::string_view name) const noexcept;
  /// Bytes the arrays hold.
  [[nodiscard]] size_t memory_bytes() const noexcept;
};

/// Wavefront OBJ (tinyobjloader): polygons are triangulated as fans; a
/// vertex is one distinct (position, normal, uv) index triple of the file.
[[nodiscard]] MeshData load_obj(const std::filesystem::path &path);
/// Stanford PLY, ASCII or binary (either byte order).
[[nodiscard]] MeshData load_ply(const std::filesystem::path &path);
/// Mitsuba's `.serialized` format: the shape `shape_index` of the file.
[[nodiscard]] MeshData load_serialized(const std::filesystem::path &path, uint32_t shape_index = 0);
/// How many shapes a `.serialized` file holds (its end-of-file dictionary).
[[nodiscard]] uint32_t serialized_shape_count(const std::filesystem::path &path);

/// Smooth vertex normals as Mitsuba computes them when a mesh has none
/// (each face's normal weighted by its angle at the vertex).
void compute_vertex_normals(MeshData &mesh);

} // namespace luisa::render

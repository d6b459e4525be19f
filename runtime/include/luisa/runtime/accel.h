//===- accel.h - meshes and acceleration structures -------------*- C++ -*-===//
//
// A Mesh is a triangle mesh over two device buffers (vertices and index
// triples); an Accel places instances of meshes in the world. Both are built
// by commands in a stream, after their buffers have been filled:
//
//   Mesh mesh = device.create_mesh(vertices, triangles);
//   Accel accel = device.create_accel();
//   accel.emplace_back(mesh, make_float4x4(...));
//   stream << mesh.build() << accel.build() << render(accel).dispatch(n);
//
// An instance may instead hold an analytic shape (AnalyticShape: a sphere,
// a disk or an open cylinder in object space), which needs no resource and
// no build of its own and is intersected exactly rather than tessellated:
//
//   accel.emplace_back(AnalyticShape::SPHERE, translation(c) * scaling(r));
//
// Kernels trace rays with `accel.intersect(ray)` and
// `accel.intersect_any(ray)` (luisa/dsl/rtx.h). The CPU backend builds with
// Embree (analytic shapes are user geometries); OpenCL and Vulkan build a
// two-level BVH on the host and traverse it in the kernel (docs/runtime.md).
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/core/basic_types.h"
#include "luisa/runtime/buffer.h"
#include "luisa/runtime/error.h"
#include "luisa/runtime/resource.h"

#include <string>
#include <vector>

namespace luisa::compute {

/// Three vertex indices (the layout a mesh's triangle buffer has).
struct Triangle {
  uint i0, i1, i2;
};

/// Analytic primitives an accel instance may hold instead of a mesh, in
/// object space; the instance's transform places (and may scale
/// non-uniformly) them. A hit reports primitive 0 and, as barycentrics, the
/// surface parameters (u, v) Mitsuba 3 gives the shape, computed from the
/// object-space hit point p (phi = atan2(p.y, p.x), plus 2 pi when negative):
///   SPHERE:   u = phi / (2 pi), v = theta / pi with theta = acos(p.z);
///   DISK:     u = sqrt(p.x^2 + p.y^2) (the radius), v = phi / (2 pi);
///   CYLINDER: u = phi / (2 pi), v = p.z.
/// Surfaces are two-sided (a ray from inside the sphere hits its far side).
enum class AnalyticShape : uint32_t {
  SPHERE,   ///< the unit sphere |p| = 1 centred at the origin
  DISK,     ///< the unit disk x^2 + y^2 <= 1 in the plane z = 0
  CYLINDER, ///< the side x^2 + y^2 = 1, 0 <= z <= 1 (open: no caps)
};
static_assert(uint32_t(AccelInstanceKind::SPHERE) == uint32_t(AnalyticShape::SPHERE) + 1 &&
              uint32_t(AccelInstanceKind::DISK) == uint32_t(AnalyticShape::DISK) + 1 &&
              uint32_t(AccelInstanceKind::CYLINDER) == uint32_t(AnalyticShape::CYLINDER) + 1);

class Mesh final : public Resource {
public:
  Mesh() noexcept = default;
  /// `vertex_stride` bytes per vertex, the position a float3 at its start.
  Mesh(std::shared_ptr<DeviceInterface> device, uint64_t handle,
       uint64_t vertex_buffer, size_t vertex_offset, size_t vertex_size,
       size_t vertex_stride, uint64_t triangle_buffer, size_t triangle_offset,
       size_t triangle_size) noexcept
      : Resource{std::move(device), Tag::MESH, handle},
        _vertex_buffer{vertex_buffer}, _vertex_offset{vertex_offset},
        _vertex_size{vertex_size}, _vertex_stride{vertex_stride},
        _triangle_buffer{triangle_buffer}, _triangle_offset{triangle_offset},
        _triangle_size{triangle_size} {}

  [[nodiscard]] size_t vertex_count() const noexcept {
    return _vertex_stride ? _vertex_size / _vertex_stride : 0;
  }
  [[nodiscard]] size_t triangle_count() const noexcept {
    return _triangle_size / sizeof(Triangle);
  }
  /// Builds (or refits) the mesh from the current content of its buffers.
  [[nodiscard]] std::unique_ptr<MeshBuildCommand>
  build(AccelBuildRequest request = AccelBuildRequest::PREFER_UPDATE) const {
    return std::make_unique<MeshBuildCommand>(
        handle(), request, _vertex_buffer, _vertex_offset, _vertex_size,
        _vertex_stride, _triangle_buffer, _triangle_offset, _triangle_size);
  }

private:
  uint64_t _vertex_buffer = invalid_resource_handle;
  size_t _vertex_offset = 0, _vertex_size = 0, _vertex_stride = 0;
  uint64_t _triangle_buffer = invalid_resource_handle;
  size_t _triangle_offset = 0, _triangle_size = 0;
};

class Accel final : public Resource {
public:
  Accel() noexcept = default;
  Accel(std::shared_ptr<DeviceInterface> device, uint64_t handle) noexcept
      : Resource{std::move(device), Tag::ACCEL, handle} {}

  /// Adds an instance of `mesh` with object-to-world `transform` (an affine
  /// matrix; its last row is ignored).
  void emplace_back(const Mesh &mesh, const float4x4 &transform = float4x4{1.f},
                    uint32_t mask = 0xffu, bool opaque = true) {
    if (!mesh.valid())
      throw RuntimeError("accel instance #" + std::to_string(_instances.size()) +
                         ": the mesh was moved from or never created");
    AccelInstance instance;
    instance.mesh = mesh.handle();
    instance.transform = to_rows(transform);
    instance.mask = mask;
    instance.opaque = opaque;
    _instances.push_back(instance);
  }
  /// Adds an instance of an analytic shape with object-to-world `transform`
  /// (affine, invertible; its last row is ignored). Masks and the opaque
  /// flag mean what they mean for meshes.
  void emplace_back(AnalyticShape shape, const float4x4 &transform = float4x4{1.f},
                    uint32_t mask = 0xffu, bool opaque = true) {
    if (uint32_t(shape) > uint32_t(AnalyticShape::CYLINDER))
      throw RuntimeError("accel instance #" + std::to_string(_instances.size()) +
                         ": unknown analytic shape " + std::to_string(uint32_t(shape)) +
                         " (SPHERE, DISK and CYLINDER are 0, 1 and 2)");
    AccelInstance instance;
    instance.kind = AccelInstanceKind(uint32_t(shape) + 1);
    instance.transform = to_rows(transform);
    instance.mask = mask;
    instance.opaque = opaque;
    _instances.push_back(instance);
  }
  void set_transform(size_t index, const float4x4 &transform) {
    at(index).transform = to_rows(transform);
  }
  void set_mask(size_t index, uint32_t mask) { at(index).mask = mask; }
  void set_opaque(size_t index, bool opaque) { at(index).opaque = opaque; }
  void pop_back() {
    if (!_instances.empty())
      _instances.pop_back();
  }
  [[nodiscard]] size_t size() const noexcept { return _instances.size(); }
  [[nodiscard]] const std::vector<AccelInstance> &instances() const noexcept {
    return _instances;
  }
  /// Builds (or refits) the top level over the instances as they are now.
  [[nodiscard]] std::unique_ptr<AccelBuildCommand>
  build(AccelBuildRequest request = AccelBuildRequest::PREFER_UPDATE) const {
    return std::make_unique<AccelBuildCommand>(handle(), request, _instances);
  }
  /// In a kernel or callable: `accel->intersect(ray)` captures the accel.
  /// (A template, as the proxy is defined by the DSL.)
  template <typename Self = Accel>
  [[nodiscard]] detail::CaptureProxy<Self> operator->() const {
    return detail::CaptureProxy<Self>{*this};
  }

private:
  AccelInstance &at(size_t index) {
    if (index >= _instances.size())
      throw RuntimeError("accel instance #" + std::to_string(index) +
                         " does not exist (the accel has " +
                         std::to_string(_instances.size()) + ")");
    return _instances[index];
  }
  static std::array<float, 12> to_rows(const float4x4 &m) {
    std::array<float, 12> rows{};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        rows[r * 4 + c] = m[c][r];
    return rows;
  }

  std::vector<AccelInstance> _instances;
};

} // namespace luisa::compute

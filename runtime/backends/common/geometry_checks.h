//===- geometry_checks.h - what a mesh or accel build rejects ---*- C++ -*-===//
//
// The checks every backend runs on mesh and accel builds, so that bad input
// gets the same message everywhere: layouts when the command is dispatched,
// buffer contents when the build runs (then the error surfaces at the
// stream's synchronize()).
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/error.h"
#include "luisa/runtime/rhi/command.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace luisa::compute::backend {

inline void check_mesh_layout(const MeshBuildCommand &command) {
  if (command.vertex_stride() < 3 * sizeof(float) || command.vertex_stride() % 4 != 0)
    throw RuntimeError("mesh build: a vertex stride of " +
                       std::to_string(command.vertex_stride()) +
                       " bytes cannot hold a float3 position (at least 12, a multiple of 4)");
  if (command.vertex_offset() % 4 != 0 || command.triangle_offset() % 4 != 0)
    throw RuntimeError("mesh build: the vertex and triangle views must start at a multiple of 4 bytes");
  if (command.triangle_size() % (3 * sizeof(uint32_t)) != 0)
    throw RuntimeError("mesh build: the triangle buffer has " +
                       std::to_string(command.triangle_size()) +
                       " bytes, not a whole number of triangles (12 bytes each)");
}

/// Every index names a vertex and every vertex a triangle uses is finite.
inline void check_mesh_content(const std::byte *vertices, size_t vertex_count,
                               size_t vertex_stride, const uint32_t *indices,
                               size_t triangle_count) {
  for (size_t t = 0; t < triangle_count; ++t)
    for (int k = 0; k < 3; ++k) {
      uint32_t index = indices[3 * t + k];
      if (index >= vertex_count)
        throw RuntimeError("mesh build: triangle #" + std::to_string(t) +
                           " refers to vertex #" + std::to_string(index) +
                           ", but the vertex buffer has " + std::to_string(vertex_count) +
                           " vertices");
      float p[3];
      std::memcpy(p, vertices + size_t(index) * vertex_stride, sizeof(p));
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
        throw RuntimeError("mesh build: vertex #" + std::to_string(index) + " (of triangle #" +
                           std::to_string(t) + ") has a non-finite coordinate");
    }
}

/// The instance's kind is a mesh or one of the analytic shapes.
inline void check_instance_kind(const AccelInstance &instance, size_t index) {
  if (uint32_t(instance.kind) > uint32_t(AccelInstanceKind::CYLINDER))
    throw RuntimeError("accel build: instance #" + std::to_string(index) + " has an unknown kind " +
                       std::to_string(uint32_t(instance.kind)) +
                       " (0 mesh, 1 sphere, 2 disk, 3 cylinder)");
}

/// The transform is finite and invertible (the traversal of OpenCL and
/// Vulkan maps rays into object space with its inverse).
inline void check_instance_transform(const AccelInstance &instance, size_t index) {
  const auto &m = instance.transform;
  for (float v : m)
    if (!std::isfinite(v))
      throw RuntimeError("accel build: instance #" + std::to_string(index) +
                         " has a non-finite transform");
  double det = double(m[0]) * (double(m[5]) * m[10] - double(m[6]) * m[9]) -
               double(m[1]) * (double(m[4]) * m[10] - double(m[6]) * m[8]) +
               double(m[2]) * (double(m[4]) * m[9] - double(m[5]) * m[8]);
  if (!(std::abs(det) > 1e-30))
    throw RuntimeError("accel build: instance #" + std::to_string(index) +
                       " has a singular transform (determinant " + std::to_string(det) + ")");
}

} // namespace luisa::compute::backend

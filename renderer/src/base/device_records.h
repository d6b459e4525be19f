//===- device_records.h - the device scene's per-instance data --*- C++ -*-===//
//
// What the kernel reads about an accel instance; private to the pipeline and
// the geometry code.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/core/basic_types.h>
#include <luisa/dsl/syntax.h>

namespace luisa::render {

namespace instance_flags {
inline constexpr uint32_t HAS_NORMALS = 1u << 0;
inline constexpr uint32_t HAS_UVS = 1u << 1;
inline constexpr uint32_t FLIP_NORMALS = 1u << 2;
inline constexpr uint32_t FACE_NORMALS = 1u << 3;
} // namespace instance_flags

/// Bindless slots of a mesh, from its first: positions (float3), triangles,
/// normals (float3), UVs (float2); the emitter alias table of an instance
/// (threshold and alias words) has a slot of its own.
namespace mesh_slots {
inline constexpr uint32_t POSITIONS = 0;
inline constexpr uint32_t TRIANGLES = 1;
inline constexpr uint32_t NORMALS = 2;
inline constexpr uint32_t UVS = 3;
inline constexpr uint32_t COUNT = 4;
} // namespace mesh_slots

struct InstanceRecord {
  uint geometry;       // tag of its geometry model among those the scene uses
  uint flags;          // instance_flags
  uint mesh_slot;      // first bindless slot of its mesh
  uint alias_slot;     // bindless slot of its triangle alias table (emitters)
  uint material;       // material instance, or ~0u
  uint light;          // light index of its area light, or ~0u
  uint triangle_count;
  float area;          // world-space surface area
  float4x4 to_world;
  float4x4 to_object;
  float3x3 normal_to_world; // inverse transpose of to_world's linear part
};

} // namespace luisa::render

LUISA_STRUCT(luisa::render::InstanceRecord, geometry, flags, mesh_slot, alias_slot, material, light,
             triangle_count, area, to_world, to_object, normal_to_world) {};

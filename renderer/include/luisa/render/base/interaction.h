//===- interaction.h - what kernels know about a surface point --*- C++ -*-===//
//
// Kernel-side values (DSL variables) shared by the plugins: a shading frame
// and a surface interaction. Directions follow Mitsuba's naming: `wi` points
// from the surface towards where the path came from (the camera side), `wo`
// towards where it goes next (a sampled or light direction).
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/dsl/syntax.h>

namespace luisa::render::device {

using namespace luisa::compute;

/// An orthonormal frame (s, t, n); local coordinates have n as +z.
class Frame {
public:
  Frame() = default;
  /// The frame of Duff et al., "Building an orthonormal basis, revisited"
  /// (JCGT 2017), around a unit normal.
  [[nodiscard]] static Frame from_normal(Expr<float3> n);
  /// A frame with normal n and first tangent as close to `s` as possible.
  [[nodiscard]] static Frame from_normal_and_tangent(Expr<float3> n, Expr<float3> s);

  [[nodiscard]] Float3 to_local(Expr<float3> v) const;
  [[nodiscard]] Float3 to_world(Expr<float3> v) const;

  Float3 s, t, n;
};

/// A point on a surface that a ray hit (or that a light sampled).
struct SurfaceInteraction {
  Float3 p;     // world position
  Float3 ng;    // geometric normal (the shape's orientation, not faced to the ray)
  Frame shading; // shading frame around the shading normal, s along dp_du
  Float2 uv;
  Float2 barycentrics; // (b1, b2) in a mesh's triangle `primitive` (mesh attributes)
  Float3 dp_du, dp_dv; // position derivatives in UV (world; a frame where there are no UVs)
  Float3 wi;    // world direction towards the previous vertex
  Float t;      // ray distance
  UInt instance;
  UInt primitive;
  UInt material; // material instance index, or ~0u
  UInt light;    // area light index, or ~0u

  [[nodiscard]] Float3 wi_local() const { return shading.to_local(wi); }
  [[nodiscard]] Bool has_material() const { return material != ~0u; }
  [[nodiscard]] Bool is_emitter() const { return light != ~0u; }
};

} // namespace luisa::render::device

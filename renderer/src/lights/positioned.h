//===- positioned.h - what lights at a point share ---------------*- C++ -*-===//
//
// Point, spot and projector lights sit at one point: the sample towards it
// from a receiver, and the world-to-light rotation of spot and projector.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/light.h"
#include "luisa/render/base/transform.h"

#include <array>

namespace luisa::render {

/// In a kernel: the direction and distance from `ref` to `position`, pdf 1
/// (0 at the light itself); L is left for the caller.
[[nodiscard]] inline device::LightSample sample_towards(compute::Expr<float3> position,
                                                        const device::SurfaceInteraction &ref) {
  using namespace luisa::compute;
  Float3 d = position - ref.p;
  Float distance_squared = dot(d, d);
  Float distance = sqrt(distance_squared);
  device::LightSample result;
  result.wo = d / distance;
  result.distance = distance;
  result.pdf = cast<float>(distance_squared > 0.f);
  result.L = make_float3(0.f);
  return result;
}

/// The columns of the linear part of to_world's inverse: a world vector v
/// is v.x c0 + v.y c1 + v.z c2 in the light's frame.
[[nodiscard]] inline std::array<float3, 3> to_local_columns(const Transform &to_world) {
  Transform to_local = to_world.inverse();
  std::array<float3, 3> columns;
  for (int c = 0; c < 3; ++c) {
    double3 v = to_local.apply_vector(double3{c == 0 ? 1.0 : 0.0, c == 1 ? 1.0 : 0.0, c == 2 ? 1.0 : 0.0});
    columns[c] = float3{float(v.x), float(v.y), float(v.z)};
  }
  return columns;
}

} // namespace luisa::render

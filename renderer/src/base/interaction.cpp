//===- interaction.cpp - frames and samplers' shared helpers -----------===//

#include "luisa/render/base/interaction.h"
#include "luisa/render/base/sampler.h"

namespace luisa::render::device {

Frame Frame::from_normal(Expr<float3> n) {
  // Duff et al., "Building an orthonormal basis, revisited" (JCGT 2017).
  Frame f;
  Float sign = copysign(1.f, n.z);
  Float a = -1.f / (sign + n.z);
  Float b = n.x * n.y * a;
  f.s = make_float3(1.f + sign * n.x * n.x * a, sign * b, -sign * n.x);
  f.t = make_float3(b, sign + n.y * n.y * a, -n.y);
  f.n = n;
  return f;
}

Frame Frame::from_normal_and_tangent(Expr<float3> n, Expr<float3> s) {
  Frame f;
  Float3 projected = s - n * dot(n, s);
  Float length_squared = dot(projected, projected);
  $if (length_squared > 1e-12f) {
    f.s = projected * rsqrt(length_squared);
    f.t = cross(n, f.s);
    f.n = n;
  } $else {
    Frame g = from_normal(n);
    f.s = g.s;
    f.t = g.t;
    f.n = n;
  };
  return f;
}

Float3 Frame::to_local(Expr<float3> v) const {
  return make_float3(dot(v, s), dot(v, t), dot(v, n));
}

Float3 Frame::to_world(Expr<float3> v) const { return s * v.x + t * v.y + n * v.z; }

UInt pcg_hash(Expr<uint> v) {
  UInt state = v * 747796405u + 2891336453u;
  UInt word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
  return (word >> 22u) ^ word;
}

Float uint_to_unit_float(Expr<uint> bits) { return cast<float>(bits >> 8u) * 0x1p-24f; }

} // namespace luisa::render::device

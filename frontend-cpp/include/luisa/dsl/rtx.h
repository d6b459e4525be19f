//===- rtx.h - ray queries in kernels ---------------------------*- C++ -*-===//
//
// Rays against an Accel (luisa/runtime/accel.h), taken as a parameter
// (AccelVar) or captured (`accel->intersect(ray)`):
//
//   Kernel2D primary = [&](AccelVar accel, ImageFloat out) {
//     Var<Ray> ray = make_ray(origin, direction);
//     Var<TriangleHit> hit = accel.intersect(ray);
//     $if(!hit->miss()) { out.write(dispatch_id().xy(), ...); };
//   };
//
// `intersect` finds the closest hit with t in [t_min, t_max] among the
// instances whose mask shares a bit with the ray's mask; `intersect_any`
// whether an opaque instance is hit at all (non-opaque ones do not occlude).
// Triangles are two-sided and the test is watertight: a ray through a
// shared edge or vertex of a closed mesh hits one of its triangles.
//
// Instances of analytic shapes (accel.emplace_back(AnalyticShape::SPHERE,
// transform), also DISK and CYLINDER; luisa/runtime/accel.h) are hit
// exactly, in the same float formulation on every backend, and report the
// same TriangleHit: `primitive` 0, `t` as for triangles, and as
// `barycentrics` the surface parameters (u, v) Mitsuba 3 gives the shape,
// from the object-space hit point p with phi = atan2(p.y, p.x) in
// [0, 2 pi) (0 where p.x = p.y = 0):
//   SPHERE   (|p| = 1):                      u = phi / 2pi, v = acos(p.z) / pi
//   DISK     (x^2 + y^2 <= 1, z = 0):        u = sqrt(p.x^2 + p.y^2), v = phi / 2pi
//   CYLINDER (x^2 + y^2 = 1, 0 <= z <= 1):   u = phi / 2pi, v = p.z
// The shapes are two-sided (a ray from inside a sphere or cylinder hits its
// far side; a cylinder has no caps). docs/runtime.md has the details.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/dsl/builtin.h"
#include "luisa/dsl/resource.h"
#include "luisa/dsl/struct.h"
#include "luisa/runtime/accel.h"

namespace luisa::compute {

struct Ray {
  float3 origin;
  float3 direction;
  float t_min;
  float t_max;
};

/// The closest hit: instance and triangle index, barycentric coordinates
/// (the weights of the triangle's vertices 1 and 2) and the distance along
/// the ray in units of its direction's length. For an analytic instance
/// `primitive` is 0 and `barycentrics` are the shape's (u, v) (above). A
/// miss has instance ~0u and the other members undefined.
struct TriangleHit {
  uint instance;
  uint primitive;
  float2 barycentrics;
  float t;
};

} // namespace luisa::compute

LUISA_STRUCT(luisa::compute::Ray, origin, direction, t_min, t_max) {};
LUISA_STRUCT(luisa::compute::TriangleHit, instance, primitive, barycentrics, t) {
  [[nodiscard]] auto miss() const { return this->instance == ~0u; }
};

namespace luisa::compute {

/// A ray from `origin` along `direction` (not normalized by the query: t
/// is measured in units of its length) for t in [t_min, t_max].
template <typename O, typename D, typename T0 = float, typename T1 = float>
  requires(std::convertible_to<O, Expr<float3>> && std::convertible_to<D, Expr<float3>> &&
           std::convertible_to<T0, Expr<float>> && std::convertible_to<T1, Expr<float>>)
[[nodiscard]] Expr<Ray> make_ray(const O &origin, const D &direction, const T0 &t_min = 0.f,
                                 const T1 &t_max = std::numeric_limits<float>::max(),
                                 SourceLocation location = SourceLocation::current()) {
  const detail::Expression *members[] = {
      Expr<float3>(origin).expression(), Expr<float3>(direction).expression(),
      Expr<float>(t_min).expression(), Expr<float>(t_max).expression()};
  const detail::Expression *ray = detail::builder()->make(Type::of<Ray>(), members);
  detail::builder()->mark(location);
  return Expr<Ray>{ray};
}

namespace detail {

inline const Expression *capture(const Accel &accel, SourceLocation location) {
  CapturedResource resource{CapturedResource::Tag::ACCEL, accel.handle()};
  return builder()->capture(Type::of<Accel>(), resource, location);
}

} // namespace detail

template <>
struct Expr<Accel> {
  using value_type = Accel;
  explicit Expr(const detail::Expression *e) noexcept : _expression{e} {}
  /// Captures a runtime accel.
  Expr(const Accel &accel, SourceLocation location = SourceLocation::current())
      : _expression{detail::capture(accel, location)} {}
  Expr(const Expr &) = default;
  Expr &operator=(const Expr &) = delete;
  [[nodiscard]] const detail::Expression *expression() const noexcept {
    return _expression;
  }

  /// The closest hit of instances whose mask shares a bit with `mask`.
  template <typename R, typename M = uint>
    requires(std::convertible_to<R, Expr<Ray>> && std::convertible_to<M, Expr<uint>>)
  [[nodiscard]] Expr<TriangleHit> intersect(const R &ray, const M &mask = 0xffu,
                                            SourceLocation location = SourceLocation::current()) const {
    Expr<Ray> r{ray};
    return detail::call<TriangleHit>(detail::CallOp::TRACE_CLOSEST, location, _expression,
                                     r.origin.expression(), r.direction.expression(),
                                     r.t_min.expression(), r.t_max.expression(),
                                     Expr<uint>(mask).expression());
  }
  /// Whether the ray hits an opaque instance whose mask shares a bit with
  /// `mask` (shadow rays).
  template <typename R, typename M = uint>
    requires(std::convertible_to<R, Expr<Ray>> && std::convertible_to<M, Expr<uint>>)
  [[nodiscard]] Expr<bool> intersect_any(const R &ray, const M &mask = 0xffu,
                                         SourceLocation location = SourceLocation::current()) const {
    Expr<Ray> r{ray};
    return detail::call<bool>(detail::CallOp::TRACE_ANY, location, _expression,
                              r.origin.expression(), r.direction.expression(),
                              r.t_min.expression(), r.t_max.expression(),
                              Expr<uint>(mask).expression());
  }
  /// The object-to-world transform of instance `index` (last row 0, 0, 0, 1).
  template <typename I>
    requires detail::index_like<I>
  [[nodiscard]] Expr<float4x4> instance_transform(const I &index,
                                                  SourceLocation location = SourceLocation::current()) const {
    return detail::call<float4x4>(detail::CallOp::INSTANCE_TRANSFORM, location, _expression,
                                  detail::convert<uint>(index));
  }

private:
  const detail::Expression *_expression;
};

namespace detail {

/// `accel->intersect(ray)` on a runtime accel captures it.
template <>
class CaptureProxy<Accel> {
public:
  explicit CaptureProxy(const Accel &accel) noexcept : _accel{&accel} {}
  [[nodiscard]] const CaptureProxy *operator->() const noexcept { return this; }
  template <typename R, typename M = uint>
  [[nodiscard]] Expr<TriangleHit> intersect(const R &ray, const M &mask = 0xffu,
                                            SourceLocation location = SourceLocation::current()) const {
    return Expr<Accel>{*_accel, location}.intersect(ray, mask, location);
  }
  template <typename R, typename M = uint>
  [[nodiscard]] Expr<bool> intersect_any(const R &ray, const M &mask = 0xffu,
                                         SourceLocation location = SourceLocation::current()) const {
    return Expr<Accel>{*_accel, location}.intersect_any(ray, mask, location);
  }
  template <typename I>
  [[nodiscard]] Expr<float4x4> instance_transform(const I &index,
                                                  SourceLocation location = SourceLocation::current()) const {
    return Expr<Accel>{*_accel, location}.instance_transform(index, location);
  }

private:
  const Accel *_accel;
};

} // namespace detail

using AccelVar = Var<Accel>;

} // namespace luisa::compute

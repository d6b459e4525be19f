//===- perturbed_frame.h - a nested BSDF in another shading frame -*- C++ -*-===//
//
// What normalmap and bumpmap share: the nested BSDF is evaluated and
// sampled in a perturbed shading frame, given by its axes in the
// coordinates of the original shading frame (the one the integrator
// passes directions in). As Mitsuba's, a direction must lie on the same
// side of both frames' surfaces, else the BSDF is black for it (a
// perturbed normal cannot move light through the surface).
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/material.h"

#include <memory>

namespace luisa::render {

class PerturbedFrameBSDF final : public device::BSDF {
public:
  /// `s`, `t`, `n`: the perturbed frame's axes in the original frame.
  PerturbedFrameBSDF(std::unique_ptr<device::BSDF> nested, compute::Expr<float3> s,
                     compute::Expr<float3> t, compute::Expr<float3> n)
      : _nested{std::move(nested)}, _s{s}, _t{t}, _n{n} {}

  [[nodiscard]] uint32_t flags() const noexcept override { return _nested->flags(); }
  compute::Float3 evaluate(compute::Expr<float3> wi, compute::Expr<float3> wo,
                           TransportMode mode) const override {
    compute::Float3 f = _nested->evaluate(to_perturbed(wi), to_perturbed(wo), mode);
    return compute::ite(same_sides(wi, wo), f, compute::make_float3(0.f));
  }
  compute::Float pdf(compute::Expr<float3> wi, compute::Expr<float3> wo,
                     TransportMode mode) const override {
    compute::Float p = _nested->pdf(to_perturbed(wi), to_perturbed(wo), mode);
    return compute::ite(same_sides(wi, wo), p, 0.f);
  }
  device::BSDFSample sample(compute::Expr<float3> wi, compute::Expr<float> u_lobe,
                            compute::Expr<float2> u, TransportMode mode) const override {
    device::BSDFSample s = _nested->sample(to_perturbed(wi), u_lobe, u, mode);
    compute::Float3 wo = _s * s.wo.x + _t * s.wo.y + _n * s.wo.z;
    compute::Bool valid = same_sides(wi, wo);
    s.wo = wo;
    s.pdf = compute::ite(valid, s.pdf, 0.f);
    s.weight = compute::ite(valid, s.weight, compute::make_float3(0.f));
    return s;
  }
  compute::Float3 albedo() const override { return _nested->albedo(); }

private:
  [[nodiscard]] compute::Float3 to_perturbed(compute::Expr<float3> v) const {
    return compute::make_float3(compute::dot(_s, v), compute::dot(_t, v), compute::dot(_n, v));
  }
  /// Each direction on the same side of the original and the perturbed
  /// surface.
  [[nodiscard]] compute::Bool same_sides(compute::Expr<float3> wi, compute::Expr<float3> wo) const {
    return (wi.z * compute::dot(_n, wi) > 0.f) & (wo.z * compute::dot(_n, wo) > 0.f);
  }

  std::unique_ptr<device::BSDF> _nested;
  compute::Float3 _s, _t, _n;
};

/// The frame with normal `n` (in the original frame) whose first axis is
/// `dp_du` (also in the original frame) made orthogonal to it, as
/// Mitsuba's normalmap and bumpmap build it; the original frame where n or
/// the tangent degenerates.
inline void perturbed_frame(compute::Expr<float3> n_in, compute::Expr<float3> dp_du,
                            compute::Float3 &s, compute::Float3 &t, compute::Float3 &n) {
  using namespace luisa::compute;
  Float length = compute::length(n_in);
  Bool ok = length > 1e-6f;
  n = ite(ok, n_in / max(length, 1e-20f), make_float3(0.f, 0.f, 1.f));
  Float3 tangent = dp_du - n * dot(n, dp_du);
  Float tangent_length = compute::length(tangent);
  // A tangent parallel to n: any axis orthogonal to n.
  Float3 fallback = ite(abs(n.x) < 0.9f, make_float3(1.f, 0.f, 0.f), make_float3(0.f, 1.f, 0.f));
  fallback = normalize(fallback - n * dot(n, fallback));
  s = ite(tangent_length > 1e-6f, tangent / max(tangent_length, 1e-20f), fallback);
  t = cross(n, s);
}

} // namespace luisa::render

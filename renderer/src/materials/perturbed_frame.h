//===- perturbed_frame.h - a nested BSDF in another shading frame -*- C++ -*-===//
//
// What normalmap and bumpmap share: the nested BSDF is evaluated and
// sampled in a perturbed shading frame, given by its axes in the
// coordinates of the original shading frame (the one the integrator
// passes directions in). As Mitsuba 3.9's (since 3.7.1, both on by
// default):
// - wo must lie on the same side of both frames' surfaces, else the BSDF
//   is black for it (a perturbed normal cannot move light through the
//   surface);
// - `flip_invalid_normals`: a perturbed normal that wi sees from behind is
//   mirrored about the original normal, (-x, -y, z), so that wi always
//   lies above it;
// - `use_shadowing_function`: the BSDF value (and the sampled weight, not
//   the pdf) is scaled by the shadowing of Estevez et al., "A
//   Microfacet-Based Shadowing Function to Solve the Bump Terminator
//   Problem" (Ray Tracing Gems, 2019): 2 / (1 + sqrt(1 + a tan^2 theta_o)),
//   a = min(tan^2 theta_n / 8, 1), of the perturbed normal's tilt theta_n
//   and wo in the original frame. (Not reciprocal: it depends on wo alone.)
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/material.h"
#include "luisa/render/base/scene_node.h"

#include <memory>
#include <string>

namespace luisa::render {

/// The two switches of normalmap and bumpmap (see above), part of the
/// material's model: they change its code.
struct PerturbationOptions {
  bool flip_invalid_normals = true;
  bool shadowing = true;

  [[nodiscard]] static PerturbationOptions from(const Properties &props) {
    return {props.get_bool("flip_invalid_normals", true), props.get_bool("use_shadowing_function", true)};
  }
  /// What the model name says of them ("" for the defaults).
  [[nodiscard]] std::string model_suffix() const {
    std::string s = std::string{flip_invalid_normals ? "" : ",noflip"} + (shadowing ? "" : ",noshadowing");
    return s.empty() ? s : "[" + s.substr(1) + "]";
  }
  /// In a kernel: `n` (in the original frame), mirrored where `wi` sees it
  /// from behind, if the option is on.
  [[nodiscard]] compute::Float3 facing(compute::Expr<float3> n, compute::Expr<float3> wi) const {
    if (!flip_invalid_normals)
      return n;
    return compute::ite(wi.z * compute::dot(wi, n) <= 0.f, n * compute::make_float3(-1.f, -1.f, 1.f), n);
  }
};

class PerturbedFrameBSDF final : public device::BSDF {
public:
  /// `s`, `t`, `n`: the perturbed frame's axes in the original frame.
  PerturbedFrameBSDF(std::unique_ptr<device::BSDF> nested, compute::Expr<float3> s,
                     compute::Expr<float3> t, compute::Expr<float3> n, bool shadowing)
      : _nested{std::move(nested)}, _s{s}, _t{t}, _n{n}, _shadowing{shadowing} {}

  [[nodiscard]] uint32_t flags() const noexcept override { return _nested->flags(); }
  compute::Float3 evaluate(compute::Expr<float3> wi, compute::Expr<float3> wo,
                           TransportMode mode) const override {
    compute::Float3 f = _nested->evaluate(to_perturbed(wi), to_perturbed(wo), mode) * shadowing(wo);
    return compute::ite(same_side(wo), f, compute::make_float3(0.f));
  }
  compute::Float pdf(compute::Expr<float3> wi, compute::Expr<float3> wo,
                     TransportMode mode) const override {
    compute::Float p = _nested->pdf(to_perturbed(wi), to_perturbed(wo), mode);
    return compute::ite(same_side(wo), p, 0.f);
  }
  device::BSDFSample sample(compute::Expr<float3> wi, compute::Expr<float> u_lobe,
                            compute::Expr<float2> u, TransportMode mode) const override {
    device::BSDFSample s = _nested->sample(to_perturbed(wi), u_lobe, u, mode);
    compute::Float3 wo = _s * s.wo.x + _t * s.wo.y + _n * s.wo.z;
    compute::Bool valid = same_side(wo);
    s.wo = wo;
    s.pdf = compute::ite(valid, s.pdf, 0.f);
    s.weight = compute::ite(valid, s.weight * shadowing(wo), compute::make_float3(0.f));
    return s;
  }
  compute::Float3 albedo() const override { return _nested->albedo(); }

private:
  [[nodiscard]] compute::Float3 to_perturbed(compute::Expr<float3> v) const {
    return compute::make_float3(compute::dot(_s, v), compute::dot(_t, v), compute::dot(_n, v));
  }
  /// wo on the same side of the original and the perturbed surface.
  [[nodiscard]] compute::Bool same_side(compute::Expr<float3> wo) const {
    return wo.z * compute::dot(_n, wo) > 0.f;
  }
  /// Estevez et al.'s shadowing of wo (original frame), or 1.
  [[nodiscard]] compute::Float shadowing(compute::Expr<float3> wo) const {
    using namespace luisa::compute;
    if (!_shadowing)
      return 1.f;
    auto tan2 = [](Expr<float> cos) { return max(1.f - cos * cos, 0.f) / max(cos * cos, 1e-20f); };
    Float a = min(0.125f * tan2(_n.z), 1.f);
    return 2.f / (1.f + sqrt(1.f + a * tan2(wo.z)));
  }

  std::unique_ptr<device::BSDF> _nested;
  compute::Float3 _s, _t, _n;
  bool _shadowing;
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

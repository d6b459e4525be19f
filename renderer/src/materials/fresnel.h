//===- fresnel.h - dielectric interfaces the materials share ---*- C++ -*-===//
//
// Mitsuba's fresnel(), reflect() and refract() (include/mitsuba/render/
// fresnel.h) in the DSL, for the smooth and rough dielectric-based
// materials, and their host counterparts (the plastic's internal-reflection
// integral is computed on the host when the scene loads).
//
// `eta` is the relative IOR of the interface, interior over exterior: the
// normal (+z) points to the exterior. cos_theta_i < 0 means the incident
// direction is inside.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/dsl/syntax.h>

namespace luisa::render {

namespace device {

/// The result of fresnel_dielectric, as Mitsuba's fresnel() tuple (so that
/// `auto [F, cos_theta_t, eta_it, eta_ti] = fresnel_dielectric(c, eta)`).
struct DielectricFresnel {
  /// The unpolarized reflectance, 1 under total internal reflection.
  compute::Float F;
  /// The signed cosine of the transmitted direction (opposite side of
  /// cos_theta_i; 0 under total internal reflection).
  compute::Float cos_theta_t;
  /// The relative IOR in the direction of travel (eta from outside, 1 / eta
  /// from inside), and its reciprocal: the scale of the refracted tangent.
  compute::Float eta_it;
  compute::Float eta_ti;
};

/// Mitsuba's fresnel(cos_theta_i, eta): both sides, total internal
/// reflection, eta = 1 (F = 0) and cos_theta_i = 0 (F = 1) handled exactly.
[[nodiscard]] DielectricFresnel fresnel_dielectric(compute::Expr<float> cos_theta_i,
                                                   compute::Expr<float> eta);

/// Specular reflection in the local frame: (-x, -y, z).
[[nodiscard]] compute::Float3 reflect_local(compute::Expr<float3> wi);

/// Refraction in the local frame with fresnel_dielectric's cos_theta_t and
/// eta_ti: (-eta_ti x, -eta_ti y, cos_theta_t).
[[nodiscard]] compute::Float3 refract_local(compute::Expr<float3> wi,
                                            compute::Expr<float> cos_theta_t,
                                            compute::Expr<float> eta_ti);

} // namespace device

/// fresnel_dielectric's reflectance on the host, in double precision.
[[nodiscard]] double fresnel_dielectric_reflectance(double cos_theta_i, double eta);

/// The diffuse Fresnel reflectance of an interface: the reflectance
/// averaged over cosine-weighted incident directions from the side eta
/// refers to, 2 * integral_0^1 F(mu, eta) mu dmu, integrated numerically
/// (Mitsuba's fresnel_diffuse_reflectance fits the same integral).
[[nodiscard]] double fresnel_diffuse_reflectance(double eta);

} // namespace luisa::render

//===- microfacet.h - GGX and Beckmann microfacet distributions --*- C++ -*-===//
//
// The normal distributions of Mitsuba's rough BSDFs (its MicrofacetDistri-
// bution): Beckmann and GGX (Trowbridge-Reitz), isotropic or anisotropic
// (alpha_u along the shading frame's first tangent s, alpha_v along t),
// Smith's separable shadowing-masking, and sampling of either the visible
// normals or D(m) cos theta_m:
//
//   device::MicrofacetDistribution d{MicrofacetType::GGX, alpha_u, alpha_v, true};
//   Float3 m = d.sample(wi, u);          // wi.z > 0
//   Float pdf_m = d.pdf(wi, m);          // per solid angle of m
//
// Visible normals (Heitz and d'Eon 2014) are drawn for GGX by Heitz's
// "Sampling the GGX Distribution of Visible Normals" (JCGT 2018): the
// stretched view direction's projected hemisphere; for Beckmann by Jakob's
// "An Improved Visible Normal Sampling Routine for the Beckmann
// Distribution" (2014): Newton's method on the visible slopes' CDF in the
// erf domain.
//
// Deliberate difference from Mitsuba: Beckmann's Smith G1 is the exact
// 2 / (1 + erf(a) + exp(-a^2) / (a sqrt(pi))), not Mitsuba's rational fit
// (0.35 % off), so that the pdf is the density the visible-normal sampler
// draws (which follows the exact G1).
//
// The host half (double precision) holds the same distribution, isotropic,
// for the integrals roughplastic precomputes and for the tests' references.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <vector>

#include "luisa/render/base/interaction.h"

#include <luisa/core/basic_types.h>

#include <cstdint>
#include <string>
#include <string_view>

namespace luisa::render {

class Properties;
class SceneLoader;
class Texture;

enum class MicrofacetType : uint32_t { BECKMANN, GGX };

[[nodiscard]] std::string_view microfacet_type_name(MicrofacetType type) noexcept;

/// Mitsuba's smallest roughness (smaller alphas are clamped to it).
inline constexpr float min_microfacet_alpha = 1e-4f;

/// The distribution parameters of a rough BSDF as Mitsuba reads them:
/// `distribution` (beckmann, ggx; default beckmann), `alpha` (default 0.1)
/// or both of `alpha_u` and `alpha_v` (textures: the luminance is the
/// roughness), `sample_visible` (default true).
struct MicrofacetParameters {
  MicrofacetType type = MicrofacetType::BECKMANN;
  bool sample_visible = true;
  const Texture *alpha_u = nullptr;
  const Texture *alpha_v = nullptr; // the same texture where isotropic
  [[nodiscard]] bool anisotropic() const noexcept { return alpha_u != alpha_v; }
  /// What distinguishes kernel code: "ggx", "beckmann, anisotropic,
  /// all normals".
  [[nodiscard]] std::string model() const;
};

/// `distribution`, as Mitsuba reads it (case-insensitive).
[[nodiscard]] MicrofacetType load_microfacet_type(const Properties &props);
[[nodiscard]] MicrofacetParameters load_microfacet(SceneLoader &loader, const Properties &props);

namespace device {

class DeviceScene;
class SampledWavelengths;

class MicrofacetDistribution {
public:
  /// Roughnesses below min_microfacet_alpha (and NaN) are clamped to it.
  MicrofacetDistribution(MicrofacetType type, Expr<float> alpha_u, Expr<float> alpha_v,
                         bool sample_visible);

  [[nodiscard]] MicrofacetType type() const noexcept { return _type; }
  [[nodiscard]] bool sample_visible() const noexcept { return _sample_visible; }
  [[nodiscard]] Float alpha_u() const { return _alpha_u; }
  [[nodiscard]] Float alpha_v() const { return _alpha_v; }
  /// Walter et al.'s widening of the lobe that D cos theta sampling draws.
  void scale_alpha(Expr<float> factor);

  /// D(m); zero below the horizon and where D cos theta_m < 1e-20.
  [[nodiscard]] Float D(Expr<float3> m) const;
  /// Smith's G1 of direction v for the facet m; zero where v sees the
  /// facet's back or the macro-surface's other side.
  [[nodiscard]] Float smith_g1(Expr<float3> v, Expr<float3> m) const;
  [[nodiscard]] Float G(Expr<float3> wi, Expr<float3> wo, Expr<float3> m) const;
  /// The density of sample()'s normals per solid angle of m: D_wi(m) =
  /// G1(wi, m) |wi.m| D(m) / wi.z with visible normals, D(m) m.z otherwise.
  [[nodiscard]] Float pdf(Expr<float3> wi, Expr<float3> m) const;
  /// A unit normal with m.z >= 0, for wi in the upper hemisphere (unit).
  [[nodiscard]] Float3 sample(Expr<float3> wi, Expr<float2> u) const;

private:
  [[nodiscard]] Float3 sample_visible_ggx(Expr<float3> wi, Expr<float2> u) const;
  [[nodiscard]] Float3 sample_visible_beckmann(Expr<float3> wi, Expr<float2> u) const;
  [[nodiscard]] Float3 sample_all(Expr<float2> u) const;

  MicrofacetType _type;
  bool _sample_visible;
  Float _alpha_u, _alpha_v;
};

/// The roughness a texture gives (its luminance).
[[nodiscard]] Float read_roughness(const DeviceScene &scene, Expr<uint> texture,
                                   const SurfaceInteraction &it, const SampledWavelengths &swl);

/// Erf and its inverse (float; absolute error below 2e-7 and relative
/// error below 1e-6 respectively), which the Beckmann distribution needs.
[[nodiscard]] Float erf(Expr<float> x);
[[nodiscard]] Float erfinv(Expr<float> x);

} // namespace device

namespace host {

/// An isotropic distribution in double precision: what the device code
/// computes, for precomputed integrals and test references.
class MicrofacetDistribution {
public:
  MicrofacetDistribution(MicrofacetType type, double alpha);
  [[nodiscard]] double D(double3 m) const;
  [[nodiscard]] double smith_g1(double3 v, double3 m) const;
  /// A visible normal for wi (wi.z > 0, unit) from u in [0, 1)^2.
  [[nodiscard]] double3 sample_visible(double3 wi, double2 u) const;
  [[nodiscard]] double pdf_visible(double3 wi, double3 m) const;
  [[nodiscard]] MicrofacetType type() const noexcept { return _type; }
  [[nodiscard]] double alpha() const noexcept { return _alpha; }
  /// Beckmann: the slope x~ (alpha = 1, wi in the xz-plane at cos_theta)
  /// whose visible-slope CDF is u; the y~ slope is erfinv(2 u - 1).
  [[nodiscard]] static double beckmann_visible_slope(double cos_theta, double u);

private:
  MicrofacetType _type;
  double _alpha;
};

/// Single-scattering directional albedos of a rough interface lit from
/// above at cos_theta_i, integrated over the visible normals by Gauss-
/// Legendre quadrature of `order` nodes per dimension (the Heitz 2018
/// mapping for GGX, Jakob's for Beckmann). `eta` is the relative IOR
/// below over above (fresnel.h's convention); eta = 0 stands for F = 1 (a
/// perfect mirror).
[[nodiscard]] double microfacet_reflectance(const MicrofacetDistribution &distribution,
                                            double cos_theta_i, double eta, int order);
[[nodiscard]] double microfacet_transmittance(const MicrofacetDistribution &distribution,
                                              double cos_theta_i, double eta, int order);

/// Gauss-Legendre nodes and weights on [0, 1] (the quadrature above and
/// the tests' references use it).
void gauss_legendre(int n, std::vector<double> &x, std::vector<double> &w);

} // namespace host
} // namespace luisa::render

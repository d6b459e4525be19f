//===- principled_lobes.h - what principled and principledthin share -*- C++ -*-===//
//
// Burley's "Physically Based Shading at Disney" (2012) and "Extending the
// Disney BRDF to a BSDF with Integrated Subsurface Scattering" (2015) as
// Mitsuba 3 parameterises them (src/bsdfs/principledhelpers.h there): the
// Schlick terms, the roughness-to-alpha map, the macro/micro-surface side
// test, the GTR1 clearcoat distribution, and the diffuse (with retro-
// reflection and the fake subsurface of `flatness`) and sheen terms both
// models add to their reflection.
//
// A lobe whose parameter the scene leaves out (or gives as the number 0)
// is not compiled at all, as Mitsuba's has_* flags skip it; the flags are
// part of the material's model, so instances with the same lobes share
// kernel code.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "scalar_parameter.h"

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace luisa::render {

class Properties;

/// Mitsuba's get_flag: whether the scene gives the lobe parameter `name`
/// (anything but the number 0).
[[nodiscard]] bool principled_lobe_given(const Properties &props, std::string_view name);

/// The optional scalar parameters of a principled model, in the order its
/// closure reads them: each is loaded (default 0) and compiled only where
/// the scene gives it (principled_lobe_given) or `compiled` says so.
class LobeParameters {
public:
  /// Loads `name`; returns whether it is compiled.
  bool add(SceneLoader &loader, const Properties &props, const char *name,
           std::optional<bool> compiled = std::nullopt);
  /// "a,b" of the compiled parameters that were given by the scene: the
  /// model's part of the material's model name.
  [[nodiscard]] std::string model() const;
  /// The compiled parameters, in order.
  void encode(ParameterEncoder &encoder) const;

private:
  struct Entry {
    const char *name;
    bool compiled, given;
    ScalarParameter parameter;
  };
  std::vector<Entry> _entries;
};

/// A sampling rate of a lobe: a number >= 0 (default 1).
[[nodiscard]] float load_sampling_rate(const Properties &props, std::string_view name);

namespace device {

using namespace luisa::compute;

/// (1 - cos)^5, clamped.
[[nodiscard]] Float schlick_weight(Expr<float> cos_theta);

/// Schlick's Fresnel, lerp(R0, 1, w) = R0 + (1 - R0) w, takes this w: the
/// weight of the incident cosine into the denser side, of the transmitted
/// cosine out of it (cos_theta_i < 0: from inside an interface of eta).
[[nodiscard]] Float schlick_fresnel_weight(Expr<float> cos_theta_i, Expr<float> eta);

/// ((eta - 1) / (eta + 1))^2.
[[nodiscard]] Float schlick_r0(Expr<float> eta);

/// The GGX alphas (alpha_u, alpha_v) of a roughness and an anisotropy:
/// roughness^2, stretched by sqrt(1 - 0.9 anisotropic), at least 1e-3.
[[nodiscard]] Float2 principled_alpha(Expr<float> anisotropic, Expr<float> roughness,
                                      bool has_anisotropic);

/// Mitsuba's mac_mic_compatibility: the facet m, oriented to wi's side of
/// the macro-surface, faces wi and faces wo (reflection) or faces away
/// from it (transmission).
[[nodiscard]] Bool facet_agrees(Expr<float3> m, Expr<float3> wi, Expr<float3> wo,
                                Expr<float> cos_theta_i, bool reflection);

/// Burley's GTR1 (gamma 1) distribution of the clearcoat, isotropic; sampled
/// by D(m) cos theta_m (not by visible normals: the lobe is weak).
class Gtr1Distribution {
public:
  explicit Gtr1Distribution(Expr<float> alpha) : _alpha{alpha} {}
  [[nodiscard]] Float D(Expr<float3> m) const;
  [[nodiscard]] Float pdf(Expr<float3> m) const;
  [[nodiscard]] Float3 sample(Expr<float2> u) const;

private:
  Float _alpha;
};

/// The separable Smith GGX shadowing-masking of the clearcoat at `alpha`.
[[nodiscard]] Float clearcoat_g(Expr<float3> wi, Expr<float3> wo, Expr<float3> m, float alpha);

/// What the diffuse terms of both models read.
struct DisneyDiffuseInputs {
  Float cos_i, cos_o; // |cos theta| of wi and wo
  Float cos_d;        // wh . wo
  Float roughness;
  Float flatness;     // unused without has_flatness
  bool has_flatness;
};
/// The diffuse factor Mitsuba multiplies base_color / pi |cos_o| by:
/// Burley's diffuse with retro-reflection, blended with Hanrahan-Krueger's
/// fake subsurface by flatness.
[[nodiscard]] Float disney_diffuse(const DisneyDiffuseInputs &in);

/// The sheen colour (before its weight and |cos_o|): Schlick's weight of
/// cos_d, tinted towards base_color / luminance by sheen_tint.
[[nodiscard]] Float3 disney_sheen(Expr<float> cos_d, Expr<float3> base_color, Expr<float> lum,
                                  Expr<float> sheen_tint, bool has_sheen_tint);

/// base_color over its luminance (white for black).
[[nodiscard]] Float3 tint_colour(Expr<float3> base_color, Expr<float> lum);

} // namespace device
} // namespace luisa::render

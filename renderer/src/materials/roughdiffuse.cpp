//===- roughdiffuse.cpp - Oren-Nayar rough diffuse reflection -----------------------===//
//
// Mitsuba 0.6's `roughdiffuse` (Mitsuba 3 has none; scenes written for 0.6
// name it, with `useFastApprox` upgraded to `use_fast_approx`):
//
// | parameter | default | |
// |---|---|---|
// | reflectance | 0.5 | the facets' albedo (colour or texture; also read as `diffuse_reflectance`) |
// | alpha | 0.2 | the RMS slope of the facets (number or texture; its channels' mean) |
// | use_fast_approx | false | the qualitative model of Oren and Nayar instead of the full one |
//
// Oren and Nayar, "Generalization of Lambert's reflectance model" (1994):
// V-groove facets of Lambertian reflectors with masking, shadowing and
// (in the full model) interreflection, with sigma = alpha / sqrt(2) (0.6's
// conversion from the Beckmann RMS slope). One-sided, sampled by the
// cosine. A glossy lobe, as Mitsuba 0.6 flags it.
//
// Numerically: cos(phi_o - phi_i) is 0 where either direction is within
// 1e-4 of the normal (0.6's rule); tan(alpha + beta) / 2 uses the cosines
// directly rather than sqrt(1 - sin^2); the full model's value is clamped at
// 0 (it goes negative beyond alpha ~ 2, outside any meaningful roughness).
// Neither model conserves energy exactly: the full model's albedo with
// reflectance 1 reaches 1.05 at grazing incidence for alpha = 0.5.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"
#include "luisa/render/base/warp.h"

#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

namespace {

constexpr float inv_pi = std::numbers::inv_pi_v<float>;

class RoughDiffuseBSDF final : public device::BSDF {
public:
  RoughDiffuseBSDF(Float3 reflectance, Float alpha, Bool fast)
      : _reflectance{std::move(reflectance)}, _alpha{std::move(alpha)}, _fast{std::move(fast)} {}
  [[nodiscard]] uint32_t flags() const noexcept override { return bsdf_flags::GLOSSY_REFLECTION; }

  Float3 evaluate(Expr<float3> wi, Expr<float3> wo, TransportMode) const override {
    Bool valid = wi.z > 0.f & wo.z > 0.f;
    return ite(valid, oren_nayar(wi, wo), make_float3(0.f));
  }
  Float pdf(Expr<float3> wi, Expr<float3> wo, TransportMode) const override {
    return ite(wi.z > 0.f & wo.z > 0.f, wo.z * inv_pi, 0.f);
  }
  device::BSDFSample sample(Expr<float3> wi, Expr<float>, Expr<float2> u,
                            TransportMode) const override {
    device::BSDFSample s;
    s.wo = device::square_to_cosine_hemisphere(u);
    s.pdf = ite(wi.z > 0.f & s.wo.z > 0.f, s.wo.z * inv_pi, 0.f);
    s.eta = 1.f;
    s.lobe = bsdf_flags::GLOSSY_REFLECTION;
    s.weight = ite(s.pdf > 0.f, oren_nayar(wi, s.wo) / s.pdf, make_float3(0.f));
    return s;
  }
  Float3 albedo() const override { return _reflectance; }

private:
  /// f(wi, wo) cos theta_o for directions above the surface.
  [[nodiscard]] Float3 oren_nayar(Expr<float3> wi, Expr<float3> wo) const {
    Float cos_i = clamp(wi.z, 1e-30f, 1.f), cos_o = clamp(wo.z, 1e-30f, 1.f);
    Float sigma = _alpha * (1.f / std::numbers::sqrt2_v<float>);
    Float sigma2 = sigma * sigma;
    Float sin_i = sqrt(max(1.f - cos_i * cos_i, 0.f));
    Float sin_o = sqrt(max(1.f - cos_o * cos_o, 0.f));
    // cos(phi_o - phi_i) from the azimuths' cosines and sines, as 0.6's Frame.
    Float rcp_sin_i = 1.f / max(sin_i, 1e-30f), rcp_sin_o = 1.f / max(sin_o, 1e-30f);
    Float cos_phi_i = clamp(wi.x * rcp_sin_i, -1.f, 1.f);
    Float sin_phi_i = clamp(wi.y * rcp_sin_i, -1.f, 1.f);
    Float cos_phi_o = clamp(wo.x * rcp_sin_o, -1.f, 1.f);
    Float sin_phi_o = clamp(wo.y * rcp_sin_o, -1.f, 1.f);
    Float cos_phi_diff = ite(sin_i > 1e-4f & sin_o > 1e-4f,
                             cos_phi_i * cos_phi_o + sin_phi_i * sin_phi_o, 0.f);
    // alpha = max(theta_i, theta_o), beta = min(...).
    Bool i_higher = cos_i > cos_o;
    Float sin_alpha = ite(i_higher, sin_o, sin_i);
    Float sin_beta = ite(i_higher, sin_i, sin_o);
    Float cos_alpha = ite(i_higher, cos_o, cos_i);
    Float cos_beta = ite(i_higher, cos_i, cos_o);
    Float tan_beta = sin_beta / cos_beta;

    // The qualitative model.
    Float a = 1.f - 0.5f * sigma2 / (sigma2 + 0.33f);
    Float b = 0.45f * sigma2 / (sigma2 + 0.09f);
    Float fast = a + b * max(cos_phi_diff, 0.f) * sin_alpha * tan_beta;

    // The full model, with interreflections.
    Float theta_alpha = acos(cos_alpha), theta_beta = acos(cos_beta);
    Float tmp = sigma2 / (sigma2 + 0.09f);
    Float tmp2 = (4.f * inv_pi * inv_pi) * theta_alpha * theta_beta;
    Float tmp3 = 2.f * theta_beta * inv_pi;
    Float c1 = 1.f - 0.5f * sigma2 / (sigma2 + 0.33f);
    Float c2 = 0.45f * tmp * ite(cos_phi_diff > 0.f, sin_alpha, sin_alpha - tmp3 * tmp3 * tmp3);
    Float c3 = 0.125f * tmp * tmp2 * tmp2;
    Float c4 = 0.17f * sigma2 / (sigma2 + 0.13f);
    Float tan_half = (sin_alpha + sin_beta) / (cos_alpha + cos_beta);
    Float3 single = _reflectance * (c1 + cos_phi_diff * c2 * tan_beta +
                                    (1.f - abs(cos_phi_diff)) * c3 * tan_half);
    Float3 twice = _reflectance * _reflectance * (c4 * (1.f - cos_phi_diff * tmp3 * tmp3));
    Float3 full = max(single + twice, 0.f);

    return ite(_fast, _reflectance * fast, full) * (inv_pi * cos_o);
  }

  Float3 _reflectance;
  Float _alpha;
  Bool _fast;
};

} // namespace

class RoughDiffuseMaterial final : public Material {
public:
  RoughDiffuseMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    if (props.has("reflectance") && props.has("diffuse_reflectance"))
      props.error("diffuse_reflectance", "give either 'reflectance' or 'diffuse_reflectance'");
    const char *name = props.has("diffuse_reflectance") ? "diffuse_reflectance" : "reflectance";
    _reflectance = loader.load_texture(props, name, float3{0.5f, 0.5f, 0.5f});
    _alpha = loader.load_texture(props, "alpha", float3{0.2f, 0.2f, 0.2f},
                                 SpectrumUsage::UNBOUNDED);
    _fast = props.get_bool("use_fast_approx", false);
  }

  [[nodiscard]] uint32_t flags() const noexcept override { return bsdf_flags::GLOSSY_REFLECTION; }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write_texture(_reflectance);
    encoder.write_texture(_alpha);
    encoder.write(_fast ? 1u : 0u);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    Float3 reflectance =
        clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    Float3 alpha = scene.evaluate_texture(parameters.read_texture(), it, swl).xyz();
    Float mean_alpha = max((alpha.x + alpha.y + alpha.z) * (1.f / 3.f), 0.f);
    Bool fast = parameters.read_uint() != 0u;
    return std::make_unique<RoughDiffuseBSDF>(reflectance, mean_alpha, fast);
  }

private:
  const Texture *_reflectance = nullptr, *_alpha = nullptr;
  bool _fast = false;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "roughdiffuse", luisa::render::RoughDiffuseMaterial)

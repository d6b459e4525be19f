//===- roughconductor.cpp - a rough metal ------------------------------------------===//
//
// Mitsuba's `roughconductor`:
//
// | parameter | default | |
// |---|---|---|
// | material | none | a named metal (ior.h) or "none": eta 0, k 1, a perfect reflector |
// | eta, k | by `material` | the complex IOR per channel (colours, spectra, textures), instead of `material` |
// | specular_reflectance | 1 | a factor on the reflection (colour or texture; clamped to [0, 1]) |
// | distribution | beckmann | beckmann or ggx (microfacet.h) |
// | alpha | 0.1 | the roughness (a number or texture), or both of: |
// | alpha_u, alpha_v | - | the roughness along the shading frame's tangents s and t |
// | sample_visible | true | sample the visible normals (Heitz and d'Eon 2014), else D(m) cos theta_m |
//
// Walter et al.'s microfacet BRDF, F(wi.h) D(h) G(wi, wo, h) / (4 cos_i
// cos_o), with the conductor's Fresnel reflectance: one glossy reflection
// lobe, one-sided (black from below, as in Mitsuba; wrap it in `twosided`).
// A sample's weight is evaluate / pdf at the sampled direction with the
// half vector recomputed from it, so that both agree to rounding however
// sharp the lobe (alpha down to Mitsuba's clamp, 1e-4). Single scattering:
// energy reflected between facets is lost (about 1 % at alpha 0.1 and 40 %
// at GGX alpha 1 near grazing with F = 1; MicrofacetTest measures it).
//
//===----------------------------------------------------------------------===//

#include "ior.h"
#include "microfacet.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"
#include "luisa/render/base/warp.h"

namespace luisa::render {

using namespace luisa::compute;

namespace {

class RoughConductorBSDF final : public device::BSDF {
public:
  RoughConductorBSDF(device::MicrofacetDistribution distribution, Float3 eta, Float3 k,
                     Float3 specular)
      : _distribution{std::move(distribution)}, _eta{std::move(eta)}, _k{std::move(k)},
        _specular{std::move(specular)} {}
  [[nodiscard]] uint32_t flags() const noexcept override { return bsdf_flags::GLOSSY_REFLECTION; }

  Float3 evaluate(Expr<float3> wi, Expr<float3> wo, TransportMode) const override {
    return evaluate_pdf(wi, wo).first;
  }
  Float pdf(Expr<float3> wi, Expr<float3> wo, TransportMode) const override {
    return evaluate_pdf(wi, wo).second;
  }
  device::BSDFSample sample(Expr<float3> wi, Expr<float>, Expr<float2> u,
                            TransportMode) const override {
    Float3 m = _distribution.sample(wi, u);
    Float3 wo = 2.f * dot(wi, m) * m - wi;
    auto [f, pdf] = evaluate_pdf(wi, wo);
    Bool valid = pdf > 0.f;
    device::BSDFSample s;
    s.wo = ite(valid, wo, make_float3(0.f, 0.f, 1.f));
    s.pdf = ite(valid, pdf, 0.f);
    s.eta = 1.f;
    s.lobe = bsdf_flags::GLOSSY_REFLECTION;
    s.weight = ite(valid, f / pdf, make_float3(0.f));
    return s;
  }
  Float3 albedo() const override { return make_float3(0.f); }

private:
  /// evaluate and pdf, sharing the half vector and D.
  [[nodiscard]] std::pair<Float3, Float> evaluate_pdf(Expr<float3> wi, Expr<float3> wo) const {
    Float3 h = normalize(wi + wo);
    Bool valid = wi.z > 0.f & wo.z > 0.f & dot(wi, h) > 0.f & dot(wo, h) > 0.f;
    Float D = _distribution.D(h);
    Float g1_wi = _distribution.smith_g1(wi, h);
    Float3 F = device::fresnel_conductor(dot(wi, h), _eta, _k);
    Float3 f = _specular * F * (D * g1_wi * _distribution.smith_g1(wo, h) / (4.f * wi.z));
    Float pdf;
    if (_distribution.sample_visible())
      pdf = D * g1_wi / (4.f * wi.z);
    else
      pdf = _distribution.pdf(wi, h) / (4.f * dot(wo, h));
    // Validity first: h is NaN where wi = -wo (zero-length inputs included).
    valid = valid & pdf > 0.f & pdf < INFINITY;
    return {ite(valid, max(f, 0.f), make_float3(0.f)), ite(valid, pdf, 0.f)};
  }

  device::MicrofacetDistribution _distribution;
  Float3 _eta, _k, _specular;
};

} // namespace

class RoughConductorMaterial final : public Material {
public:
  RoughConductorMaterial(SceneLoader &loader, const Properties &props)
      : Material{props}, _ior{load_conductor_ior(loader, props)},
        _specular{loader.load_texture(props, "specular_reflectance", float3{1.f, 1.f, 1.f})},
        _microfacet{load_microfacet(loader, props)} {}

  [[nodiscard]] uint32_t flags() const noexcept override { return bsdf_flags::GLOSSY_REFLECTION; }
  [[nodiscard]] std::string model() const override {
    return plugin() + "[" + _microfacet.model() + "]";
  }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write_texture(_ior.eta);
    encoder.write_texture(_ior.k);
    encoder.write_texture(_specular);
    encoder.write_texture(_microfacet.alpha_u);
    if (_microfacet.anisotropic())
      encoder.write_texture(_microfacet.alpha_v);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    Float3 eta = scene.evaluate_texture(parameters.read_texture(), it, swl).xyz();
    Float3 k = scene.evaluate_texture(parameters.read_texture(), it, swl).xyz();
    Float3 specular =
        clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    Float alpha_u = device::read_roughness(scene, parameters.read_texture(), it, swl);
    Float alpha_v = _microfacet.anisotropic()
                        ? device::read_roughness(scene, parameters.read_texture(), it, swl)
                        : alpha_u;
    device::MicrofacetDistribution distribution{_microfacet.type, alpha_u, alpha_v,
                                                _microfacet.sample_visible};
    return std::make_unique<RoughConductorBSDF>(std::move(distribution), eta, k, specular);
  }

private:
  ConductorIor _ior;
  const Texture *_specular;
  MicrofacetParameters _microfacet;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "roughconductor", luisa::render::RoughConductorMaterial)

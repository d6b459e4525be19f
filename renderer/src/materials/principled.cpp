//===- principled.cpp - the Disney principled BSDF -----------------------------===//
//
// Mitsuba's `principled` (Burley 2012 and 2015 as Mitsuba 3 parameterises
// them; every parameter but eta and the sampling rates is in [0, 1]):
//
// | parameter | default | |
// |---|---|---|
// | base_color | 0.5 | colour or texture |
// | roughness | 0.5 | scalar or texture: GGX alpha = roughness^2 (at least 1e-3) |
// | anisotropic | 0 | stretches alpha along s and t by sqrt(1 - 0.9 anisotropic) |
// | metallic | 0 | blends in a conductor-like lobe with Schlick's Fresnel of base_color |
// | spec_trans | 0 | blends in a rough glass (GGX transmission tinted by sqrt(base_color)) |
// | eta, specular | -, 0.5 | the IOR, or specular in [0, 1] for eta = 2 / (1 - sqrt(0.08 specular)) - 1; one or the other |
// | spec_tint | 0 | tints the dielectric reflection towards base_color |
// | sheen, sheen_tint | 0, 0 | a grazing retro-reflective sheen, white or tinted |
// | clearcoat, clearcoat_gloss | 0, 0 | a GTR1 coat of 1/4 energy, alpha from 0.1 (gloss 0) to 0.001 (gloss 1) |
// | flatness | 0 | blends the diffuse towards Hanrahan-Krueger's fake subsurface |
// | main_specular_sampling_rate, clearcoat_sampling_rate, diffuse_reflectance_sampling_rate | 1 | the lobes' relative sampling weights |
//
// Scalar parameters are Mitsuba's eval_1 of their texture (principled_lobes.h).
// Lobes: diffuse reflection (front side), glossy reflection (both sides:
// from inside only the dielectric's), glossy transmission (with
// spec_trans). Sampling picks a lobe with Mitsuba's probabilities (which
// use the Fresnel term of the sampled facet), the weight is evaluate / pdf
// of the mixture. Two departures from Mitsuba 3.9.1, neither changing a
// rendered value: pdf is 0 from the back side of a material without
// transmission (Mitsuba returns a pdf there for a BSDF that is 0, which no
// sample can produce), and sheen counts where the diffuse weight is 0
// (spec_trans = 1), as Mitsuba's vectorized variants have it (its scalar
// variant skips it there).
//
//===----------------------------------------------------------------------===//

#include "fresnel.h"
#include "microfacet.h"
#include "principled_lobes.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"
#include "luisa/render/base/warp.h"

#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

namespace {

constexpr float inv_pi = std::numbers::inv_pi_v<float>;

/// Which lobes and parameters a principled material compiles (host-known).
struct PrincipledLobes {
  bool anisotropic = false, metallic = false, spec_trans = false, spec_tint = false,
       sheen = false, sheen_tint = false, clearcoat = false, flatness = false;
};

struct PrincipledValues {
  Float3 base_color;
  Float roughness, anisotropic, metallic, spec_trans, spec_tint, sheen, sheen_tint, clearcoat,
      clearcoat_gloss, flatness;
  Float eta;
  Float specular_rate, clearcoat_rate, diffuse_rate;
};

class PrincipledBSDF final : public device::BSDF {
public:
  PrincipledBSDF(PrincipledLobes lobes, PrincipledValues v) : _lobes{lobes}, _v{std::move(v)} {}

  [[nodiscard]] uint32_t flags() const noexcept override { return flags_of(_lobes); }
  [[nodiscard]] static uint32_t flags_of(const PrincipledLobes &lobes) noexcept {
    return bsdf_flags::DIFFUSE_REFLECTION | bsdf_flags::GLOSSY_REFLECTION |
           (lobes.spec_trans ? bsdf_flags::GLOSSY_TRANSMISSION : 0u);
  }

  Float3 evaluate(Expr<float3> wi, Expr<float3> wo, TransportMode mode) const override {
    return evaluate_pdf(wi, wo, mode).first;
  }
  Float pdf(Expr<float3> wi, Expr<float3> wo, TransportMode mode) const override {
    return evaluate_pdf(wi, wo, mode).second;
  }

  device::BSDFSample sample(Expr<float3> wi, Expr<float> u_lobe, Expr<float2> u,
                            TransportMode mode) const override {
    Float cos_i = wi.z;
    Bool front = cos_i > 0.f;
    device::MicrofacetDistribution specular = specular_distribution();
    Float3 m = specular.sample(ite(front, wi, -wi), u);
    device::DielectricFresnel fresnel = device::fresnel_dielectric(dot(wi, m), _v.eta);
    Float cos_theta_t = fresnel.cos_theta_t, eta_ti = fresnel.eta_ti;
    LobeProbabilities p = probabilities(front, fresnel.F);
    // Mitsuba's order on [0, 1): diffuse, clearcoat, transmission, reflection.
    Bool pick_diffuse = u_lobe < p.diffuse;
    Bool pick_clearcoat = !pick_diffuse & u_lobe < p.diffuse + p.clearcoat;
    Bool pick_transmission =
        !pick_diffuse & !pick_clearcoat & u_lobe < p.diffuse + p.clearcoat + p.spec_trans;
    // The specular reflection, unless another lobe was picked.
    Float3 wo = 2.f * dot(wi, m) * m - wi;
    Bool agrees = device::facet_agrees(m, wi, wo, cos_i, true) & cos_i * wo.z > 0.f;
    UInt lobe = bsdf_flags::GLOSSY_REFLECTION;
    $if (pick_diffuse) {
      wo = device::square_to_cosine_hemisphere(u);
      agrees = cos_i * wo.z > 0.f;
      lobe = bsdf_flags::DIFFUSE_REFLECTION;
    };
    if (_lobes.clearcoat) {
      $if (pick_clearcoat) {
        Float3 m_coat = clearcoat_distribution().sample(u);
        wo = 2.f * dot(wi, m_coat) * m_coat - wi;
        agrees = device::facet_agrees(m_coat, wi, wo, cos_i, true) & cos_i * wo.z > 0.f;
      };
    }
    if (_lobes.spec_trans) {
      $if (pick_transmission) {
        wo = (dot(wi, m) * eta_ti + cos_theta_t) * m - eta_ti * wi;
        agrees = device::facet_agrees(m, wi, wo, cos_i, false) & cos_i * wo.z < 0.f;
        lobe = bsdf_flags::GLOSSY_TRANSMISSION;
      };
    }
    auto [f, pdf] = evaluate_pdf(wi, wo, mode);
    Bool valid = p.valid & agrees & pdf > 0.f;
    device::BSDFSample s;
    s.wo = ite(valid, wo, make_float3(0.f, 0.f, 1.f));
    s.pdf = ite(valid, pdf, 0.f);
    s.eta = ite(lobe == bsdf_flags::GLOSSY_TRANSMISSION, fresnel.eta_it, 1.f);
    s.lobe = lobe;
    s.weight = ite(valid, f / pdf, make_float3(0.f));
    return s;
  }
  Float3 albedo() const override { return _v.base_color; }

private:
  struct LobeProbabilities {
    Float diffuse, clearcoat, spec_trans, spec_reflect;
    Bool valid;
  };

  /// Mitsuba's lobe probabilities, normalized; F is the dielectric Fresnel
  /// term of the facet in question. From inside only the dielectric lobes.
  [[nodiscard]] LobeProbabilities probabilities(const Bool &front, Expr<float> F) const {
    Float bsdf = bsdf_weight(), brdf = brdf_weight();
    LobeProbabilities p;
    p.spec_reflect = ite(front, _v.specular_rate * (1.f - bsdf * (1.f - F)), F);
    p.spec_trans = 0.f;
    if (_lobes.spec_trans)
      p.spec_trans = ite(front, _v.specular_rate * bsdf * (1.f - F), 1.f - F);
    p.clearcoat = 0.f;
    if (_lobes.clearcoat)
      p.clearcoat = ite(front, 0.25f * _v.clearcoat * _v.clearcoat_rate, 0.f);
    p.diffuse = ite(front, brdf * _v.diffuse_rate, 0.f);
    Float total = p.spec_reflect + p.spec_trans + p.clearcoat + p.diffuse;
    // From inside without transmission the material is black (and so is a
    // configuration whose sampling rates are all 0).
    p.valid = (front | bsdf > 0.f) & total > 0.f;
    Float scale = ite(p.valid, 1.f / total, 0.f);
    p.spec_reflect = p.spec_reflect * scale;
    p.spec_trans = p.spec_trans * scale;
    p.clearcoat = p.clearcoat * scale;
    p.diffuse = p.diffuse * scale;
    return p;
  }

  [[nodiscard]] Float brdf_weight() const { return (1.f - _v.metallic) * (1.f - _v.spec_trans); }
  [[nodiscard]] Float bsdf_weight() const { return (1.f - _v.metallic) * _v.spec_trans; }

  [[nodiscard]] device::MicrofacetDistribution specular_distribution() const {
    Float2 alpha = device::principled_alpha(_v.anisotropic, _v.roughness, _lobes.anisotropic);
    return {MicrofacetType::GGX, alpha.x, alpha.y, true};
  }
  [[nodiscard]] device::Gtr1Distribution clearcoat_distribution() const {
    return device::Gtr1Distribution{0.1f + (0.001f - 0.1f) * _v.clearcoat_gloss};
  }

  /// Mitsuba's principled_fresnel: metallic and spec_tint blend Schlick
  /// terms into the dielectric's Fresnel on the front side; from inside
  /// only the dielectric's, weighted by the transmission lobe.
  [[nodiscard]] Float3 principled_fresnel(Expr<float> F_dielectric, Expr<float> cos_theta_i,
                                          const Bool &front, Expr<float> lum) const {
    Float w = device::schlick_fresnel_weight(cos_theta_i, _v.eta);
    Float3 F_schlick = make_float3(0.f);
    if (_lobes.metallic)
      F_schlick = F_schlick + _v.metallic * (_v.base_color + (1.f - _v.base_color) * w);
    if (_lobes.spec_tint) {
      Float eta_it = ite(cos_theta_i >= 0.f, _v.eta, 1.f / _v.eta);
      Float3 r0 = device::tint_colour(_v.base_color, lum) * device::schlick_r0(eta_it);
      F_schlick = F_schlick + (1.f - _v.metallic) * _v.spec_tint * (r0 + (1.f - r0) * w);
    }
    Float3 F_front = (1.f - _v.metallic) * (1.f - _v.spec_tint) * F_dielectric + F_schlick;
    return ite(front, F_front, make_float3(bsdf_weight() * F_dielectric));
  }

  [[nodiscard]] std::pair<Float3, Float> evaluate_pdf(Expr<float3> wi, Expr<float3> wo,
                                                      TransportMode mode) const {
    Float cos_i = wi.z, cos_o = wo.z;
    Bool front = cos_i > 0.f;
    Bool reflect = cos_i * cos_o > 0.f, refract = cos_i * cos_o < 0.f;
    Float eta_path = ite(front, _v.eta, 1.f / _v.eta);
    // The (generalized) half vector on the upper side; |v|^2 is the
    // transmission's (wi.h + eta wo.h)^2 without cancellation.
    Float3 v = wi + wo * ite(reflect, 1.f, eta_path);
    Float v2 = dot(v, v);
    Float3 wh = v * rsqrt(v2);
    wh = ite(wh.z < 0.f, -wh, wh);
    Float wi_h = dot(wi, wh), wo_h = dot(wo, wh);
    Float F = device::fresnel_dielectric(wi_h, _v.eta).F;
    LobeProbabilities p = probabilities(front, F);
    // From inside, a material without transmission is black.
    Bool active = cos_i != 0.f & v2 > 0.f & (front | bsdf_weight() > 0.f);
    Bool agrees_reflect = device::facet_agrees(wh, wi, wo, cos_i, true) & reflect;
    Bool agrees_refract = device::facet_agrees(wh, wi, wo, cos_i, false) & refract;
    device::MicrofacetDistribution specular = specular_distribution();
    Float D = specular.D(wh);
    Float G = specular.G(wi, wo, wh);
    Float brdf = brdf_weight(), bsdf = bsdf_weight();
    Float lum = 1.f;
    if (_lobes.spec_tint || _lobes.sheen_tint)
      lum = device::rgb_luminance(_v.base_color);

    // The value.
    Float3 value = make_float3(0.f);
    Float3 F_principled = principled_fresnel(F, wi_h, front, lum);
    value = value + ite(agrees_reflect & F > 0.f, F_principled * (D * G / (4.f * abs(cos_i))),
                        make_float3(0.f));
    if (_lobes.spec_trans) {
      // Radiance is compressed into the smaller solid angle of the denser side.
      Float scale = 1.f;
      if (mode == TransportMode::RADIANCE)
        scale = 1.f / (eta_path * eta_path);
      Float t = abs(scale * (1.f - F) * D * G * eta_path * eta_path * wi_h * wo_h / (cos_i * v2));
      value = value + ite(agrees_refract & bsdf > 0.f & F < 1.f,
                          sqrt(max(_v.base_color, 0.f)) * (bsdf * t), make_float3(0.f));
    }
    if (_lobes.clearcoat) {
      Float Fc = 0.04f + 0.96f * device::schlick_fresnel_weight(wi_h, _v.eta);
      Float Dc = clearcoat_distribution().D(wh);
      Float Gc = device::clearcoat_g(wi, wo, wh, 0.25f);
      value = value + ite(agrees_reflect & front & _v.clearcoat > 0.f,
                          make_float3(0.25f * _v.clearcoat * Fc * Dc * Gc * abs(cos_o)),
                          make_float3(0.f));
    }
    Bool front_reflect = front & reflect;
    device::DisneyDiffuseInputs diffuse{abs(cos_i), abs(cos_o), dot(wh, wo), _v.roughness,
                                        _v.flatness, _lobes.flatness};
    value = value + ite(front_reflect & brdf > 0.f,
                        _v.base_color * (brdf * abs(cos_o) * inv_pi * device::disney_diffuse(diffuse)),
                        make_float3(0.f));
    if (_lobes.sheen) {
      Float3 sheen = device::disney_sheen(dot(wh, wo), _v.base_color, lum, _v.sheen_tint,
                                          _lobes.sheen_tint);
      value = value + ite(front_reflect & _v.sheen > 0.f & 1.f - _v.metallic > 0.f,
                          sheen * (_v.sheen * (1.f - _v.metallic) * abs(cos_o)), make_float3(0.f));
    }

    // The pdf: d omega_h / d omega_o of reflection or transmission.
    Float jacobian = abs(ite(reflect, 1.f / (4.f * wo_h), eta_path * eta_path * wo_h / v2));
    Float visible = specular.pdf(ite(front, wi, -wi), wh);
    Float pdf = ite(agrees_reflect, p.spec_reflect * visible * jacobian, 0.f);
    pdf = pdf + ite(reflect, p.diffuse * abs(cos_o) * inv_pi, 0.f);
    if (_lobes.spec_trans)
      pdf = pdf + ite(agrees_refract, p.spec_trans * visible * jacobian, 0.f);
    if (_lobes.clearcoat)
      pdf = pdf + ite(agrees_reflect, p.clearcoat * clearcoat_distribution().pdf(wh) * jacobian, 0.f);

    Bool pdf_valid = active & p.valid & pdf > 0.f & !isinf(pdf);
    Bool value_valid = active & !any(isinf(value)) & !any(isnan(value));
    return {ite(value_valid, max(value, 0.f), make_float3(0.f)), ite(pdf_valid, pdf, 0.f)};
  }

  PrincipledLobes _lobes;
  PrincipledValues _v;
};

} // namespace

class PrincipledMaterial final : public Material {
public:
  PrincipledMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    _base_color = loader.load_texture(props, "base_color", float3{0.5f, 0.5f, 0.5f});
    _roughness = {loader, props, "roughness", 0.5f};
    // In the order closure() reads them.
    _lobes.anisotropic = _optional.add(loader, props, "anisotropic");
    _lobes.metallic = _optional.add(loader, props, "metallic");
    _lobes.spec_trans = _optional.add(loader, props, "spec_trans");
    _lobes.spec_tint = _optional.add(loader, props, "spec_tint");
    _lobes.sheen = _optional.add(loader, props, "sheen");
    _lobes.sheen_tint = _optional.add(loader, props, "sheen_tint");
    _lobes.clearcoat = _optional.add(loader, props, "clearcoat");
    _optional.add(loader, props, "clearcoat_gloss", _lobes.clearcoat);
    _lobes.flatness = _optional.add(loader, props, "flatness");
    if (props.has("eta") && props.has("specular"))
      props.error("specular", "give either eta or specular, not both");
    if (props.has("eta")) {
      double eta = props.get_float("eta");
      if (!(eta > 0.0) || !std::isfinite(eta))
        props.error("eta", "the index of refraction must be a finite number > 0");
      // eta = 1 is no interface for the transmission lobe.
      if (_lobes.spec_trans && eta == 1.0)
        eta = 1.001;
      _eta = static_cast<float>(eta);
    } else {
      double specular = props.get_float("specular", 0.5);
      if (!(specular >= 0.0 && specular < 12.5))
        props.error("specular", "specular must be in [0, 12.5) (eta = 2 / (1 - sqrt(0.08 specular)) - 1)");
      if (_lobes.spec_trans && specular == 0.0)
        specular = 1e-3;
      _eta = static_cast<float>(2.0 / (1.0 - std::sqrt(0.08 * specular)) - 1.0);
    }
    _specular_rate = load_sampling_rate(props, "main_specular_sampling_rate");
    _clearcoat_rate = load_sampling_rate(props, "clearcoat_sampling_rate");
    _diffuse_rate = load_sampling_rate(props, "diffuse_reflectance_sampling_rate");
  }

  [[nodiscard]] uint32_t flags() const noexcept override { return PrincipledBSDF::flags_of(_lobes); }
  [[nodiscard]] std::string model() const override { return plugin() + "[" + _optional.model() + "]"; }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write_texture(_base_color);
    _roughness.encode(encoder);
    _optional.encode(encoder);
    encoder.write(_eta);
    encoder.write(_specular_rate);
    encoder.write(_clearcoat_rate);
    encoder.write(_diffuse_rate);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    PrincipledValues v;
    v.base_color = clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    device::OptionalScalars scalars{parameters, scene, it, swl};
    v.roughness = scalars.next();
    v.anisotropic = scalars.next(_lobes.anisotropic);
    v.metallic = scalars.next(_lobes.metallic);
    v.spec_trans = scalars.next(_lobes.spec_trans);
    v.spec_tint = scalars.next(_lobes.spec_tint);
    v.sheen = scalars.next(_lobes.sheen);
    v.sheen_tint = scalars.next(_lobes.sheen_tint);
    v.clearcoat = scalars.next(_lobes.clearcoat);
    v.clearcoat_gloss = scalars.next(_lobes.clearcoat);
    v.flatness = scalars.next(_lobes.flatness);
    v.eta = parameters.read_float();
    v.specular_rate = parameters.read_float();
    v.clearcoat_rate = parameters.read_float();
    v.diffuse_rate = parameters.read_float();
    return std::make_unique<PrincipledBSDF>(_lobes, std::move(v));
  }

private:
  PrincipledLobes _lobes;
  const Texture *_base_color = nullptr;
  ScalarParameter _roughness;
  LobeParameters _optional;
  float _eta = 1.5f;
  float _specular_rate = 1.f, _clearcoat_rate = 1.f, _diffuse_rate = 1.f;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "principled", luisa::render::PrincipledMaterial)

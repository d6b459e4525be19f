//===- principledthin.cpp - the Disney principled BSDF of thin sheets ----------===//
//
// Mitsuba's `principledthin` (Burley 2015's thin-surface model as Mitsuba 3
// parameterises it): a sheet with no inside, the same seen from both sides.
//
// | parameter | default | |
// |---|---|---|
// | base_color | 0.5 | colour or texture |
// | roughness | 0.5 | scalar or texture: GGX alpha = roughness^2 (at least 1e-3) |
// | anisotropic | 0 | stretches alpha along s and t by sqrt(1 - 0.9 anisotropic) |
// | spec_trans | 0 | the share of the glossy sheet: reflection by the dielectric's Fresnel, transmission straight through with roughness scaled by 0.65 eta - 0.35 |
// | eta | 1.5 | the sheet's IOR (scalar or texture) |
// | diff_trans | 0 | in [0, 2]: the diffuse share that is transmitted (a Lambertian back lobe), over 2 |
// | spec_tint | 0 | tints the glossy reflection towards base_color |
// | sheen, sheen_tint | 0, 0 | as principled's |
// | flatness | 0 | as principled's |
// | specular_reflectance_sampling_rate, specular_transmittance_sampling_rate, diffuse_reflectance_sampling_rate, diffuse_transmittance_sampling_rate | 1 | the lobes' relative sampling weights |
//
// Lobes: diffuse reflection; with diff_trans diffuse transmission; with
// spec_trans glossy reflection and transmission, all from both sides
// (directions are mirrored to the front side and back). A transmitted ray
// keeps its direction but for the facet's reflection turned through the
// sheet (no bending: eta = 1 across it).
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

struct ThinLobes {
  bool anisotropic = false, spec_trans = false, spec_tint = false, sheen = false,
       sheen_tint = false, flatness = false, diff_trans = false;
};

struct ThinValues {
  Float3 base_color;
  Float roughness, anisotropic, spec_trans, spec_tint, sheen, sheen_tint, flatness, diff_trans;
  Float eta;
  Float specular_reflect_rate, specular_trans_rate, diffuse_reflect_rate, diffuse_trans_rate;
};

class PrincipledThinBSDF final : public device::BSDF {
public:
  PrincipledThinBSDF(ThinLobes lobes, ThinValues v) : _lobes{lobes}, _v{std::move(v)} {}

  [[nodiscard]] uint32_t flags() const noexcept override { return flags_of(_lobes); }
  [[nodiscard]] static uint32_t flags_of(const ThinLobes &lobes) noexcept {
    uint32_t f = bsdf_flags::DIFFUSE_REFLECTION;
    if (lobes.diff_trans)
      f |= bsdf_flags::DIFFUSE_TRANSMISSION;
    if (lobes.spec_trans)
      f |= bsdf_flags::GLOSSY_REFLECTION | bsdf_flags::GLOSSY_TRANSMISSION;
    return f;
  }

  Float3 evaluate(Expr<float3> wi, Expr<float3> wo, TransportMode) const override {
    return evaluate_pdf(wi, wo).first;
  }
  Float pdf(Expr<float3> wi, Expr<float3> wo, TransportMode) const override {
    return evaluate_pdf(wi, wo).second;
  }

  device::BSDFSample sample(Expr<float3> wi_in, Expr<float> u_lobe, Expr<float2> u,
                            TransportMode) const override {
    // On the front side: the sheet is the same from both.
    Float side = ite(wi_in.z < 0.f, Float{-1.f}, Float{1.f});
    Float3 wi = wi_in * side;
    LobeProbabilities p = probabilities();
    // Order on [0, 1): glossy reflection, glossy transmission, diffuse
    // reflection, diffuse transmission (Mitsuba's).
    Bool pick_reflect = u_lobe < p.spec_reflect;
    Bool pick_transmit = !pick_reflect & u_lobe < p.spec_reflect + p.spec_trans;
    Bool pick_diffuse = !pick_reflect & !pick_transmit &
                        u_lobe < p.spec_reflect + p.spec_trans + p.diffuse_reflect;
    Float3 wo = device::square_to_cosine_hemisphere(u);
    Bool agrees = true;
    UInt lobe = bsdf_flags::DIFFUSE_REFLECTION;
    if (_lobes.diff_trans) {
      $if (!pick_reflect & !pick_transmit & !pick_diffuse) {
        wo = -wo;
        lobe = bsdf_flags::DIFFUSE_TRANSMISSION;
      };
    }
    if (_lobes.spec_trans) {
      $if (pick_reflect) {
        Float3 m = reflection_distribution().sample(wi, u);
        wo = 2.f * dot(wi, m) * m - wi;
        agrees = device::facet_agrees(m, wi, wo, wi.z, true) & wo.z > 0.f;
        lobe = bsdf_flags::GLOSSY_REFLECTION;
      } $else {
        $if (pick_transmit) {
          Float3 m = transmission_distribution().sample(wi, u);
          Float3 r = 2.f * dot(wi, m) * m - wi;
          wo = make_float3(r.x, r.y, -r.z);
          agrees = device::facet_agrees(m, wi, wo, wi.z, false) & wo.z < 0.f;
          lobe = bsdf_flags::GLOSSY_TRANSMISSION;
        };
      };
    }
    wo = wo * side;
    auto [f, pdf] = evaluate_pdf(wi_in, wo);
    Bool valid = agrees & pdf > 0.f;
    device::BSDFSample s;
    s.wo = ite(valid, wo, make_float3(0.f, 0.f, 1.f));
    s.pdf = ite(valid, pdf, 0.f);
    s.eta = 1.f;
    s.lobe = lobe;
    s.weight = ite(valid, f / pdf, make_float3(0.f));
    return s;
  }
  Float3 albedo() const override { return _v.base_color; }

private:
  struct LobeProbabilities {
    Float spec_reflect, spec_trans, diffuse_reflect, diffuse_trans;
    Bool valid;
  };

  [[nodiscard]] LobeProbabilities probabilities() const {
    LobeProbabilities p;
    p.spec_reflect = 0.f;
    p.spec_trans = 0.f;
    if (_lobes.spec_trans) {
      p.spec_reflect = 0.5f * _v.spec_trans * _v.specular_reflect_rate;
      p.spec_trans = 0.5f * _v.spec_trans * _v.specular_trans_rate;
    }
    p.diffuse_reflect = _v.diffuse_reflect_rate * (1.f - _v.spec_trans) * (1.f - _v.diff_trans);
    p.diffuse_trans = 0.f;
    if (_lobes.diff_trans)
      p.diffuse_trans = _v.diffuse_trans_rate * (1.f - _v.spec_trans) * _v.diff_trans;
    Float total = p.spec_reflect + p.spec_trans + p.diffuse_reflect + p.diffuse_trans;
    p.valid = total > 0.f;
    Float scale = ite(p.valid, 1.f / total, 0.f);
    p.spec_reflect = p.spec_reflect * scale;
    p.spec_trans = p.spec_trans * scale;
    p.diffuse_reflect = p.diffuse_reflect * scale;
    p.diffuse_trans = p.diffuse_trans * scale;
    return p;
  }

  [[nodiscard]] device::MicrofacetDistribution distribution(Expr<float> roughness) const {
    Float2 alpha = device::principled_alpha(_v.anisotropic, roughness, _lobes.anisotropic);
    return {MicrofacetType::GGX, alpha.x, alpha.y, true};
  }
  [[nodiscard]] device::MicrofacetDistribution reflection_distribution() const {
    return distribution(_v.roughness);
  }
  /// Burley 2015, figure 15: transmission through a thin sheet looks
  /// rougher or smoother with the IOR.
  [[nodiscard]] device::MicrofacetDistribution transmission_distribution() const {
    return distribution((0.65f * _v.eta - 0.35f) * _v.roughness);
  }

  [[nodiscard]] std::pair<Float3, Float> evaluate_pdf(Expr<float3> wi_in, Expr<float3> wo_in) const {
    Float side = ite(wi_in.z < 0.f, Float{-1.f}, Float{1.f});
    Float3 wi = wi_in * side, wo = wo_in * side;
    Float cos_i = wi.z, cos_o = wo.z;
    Bool active = cos_i != 0.f;
    Bool reflect = cos_o > 0.f, refract = cos_o < 0.f;
    // The half vector of wi and wo mirrored to the front (a transmission
    // is a reflection turned through the sheet).
    Float3 wo_r = make_float3(wo.x, wo.y, abs(wo.z));
    Float3 v = wi + wo_r;
    Float v2 = dot(v, v);
    Float3 wh = v * rsqrt(v2);
    active = active & v2 > 0.f;
    LobeProbabilities p = probabilities();
    Float lum = 1.f;
    if (_lobes.spec_tint || _lobes.sheen_tint)
      lum = device::rgb_luminance(_v.base_color);

    Float3 value = make_float3(0.f);
    Float pdf = 0.f;
    if (_lobes.spec_trans) {
      Bool agrees_reflect = device::facet_agrees(wh, wi, wo, cos_i, true) & reflect;
      Bool agrees_refract = device::facet_agrees(wh, wi, wo, cos_i, false) & refract;
      Float F = device::fresnel_dielectric(dot(wi, wh), _v.eta).F;
      device::MicrofacetDistribution reflection = reflection_distribution();
      device::MicrofacetDistribution transmission = transmission_distribution();
      // Mitsuba's thin_fresnel: lerp(F, Schlick of the tinted R0, spec_tint).
      Float3 F_thin = make_float3(F);
      if (_lobes.spec_tint) {
        Float3 r0 = device::tint_colour(_v.base_color, lum) * device::schlick_r0(_v.eta);
        Float w = device::schlick_fresnel_weight(dot(wi, wh), _v.eta);
        F_thin = F_thin + ((r0 + (1.f - r0) * w) - F_thin) * _v.spec_tint;
      }
      Float Dr = reflection.D(wh), Gr = reflection.G(wi, wo, wh);
      Float Dt = transmission.D(wh), Gt = transmission.G(wi, wo, wh);
      value = value + ite(agrees_reflect & _v.spec_trans > 0.f,
                          F_thin * (_v.spec_trans * Dr * Gr / (4.f * cos_i)), make_float3(0.f));
      value = value + ite(agrees_refract & _v.spec_trans > 0.f,
                          _v.base_color * (_v.spec_trans * (1.f - F) * Dt * Gt / (4.f * cos_i)),
                          make_float3(0.f));
      Float jacobian = abs(1.f / (4.f * dot(wo_r, wh)));
      pdf = pdf + ite(agrees_reflect, p.spec_reflect * reflection.pdf(wi, wh) * jacobian, 0.f);
      pdf = pdf + ite(agrees_refract, p.spec_trans * transmission.pdf(wi, wh) * jacobian, 0.f);
    }
    Float diffuse_share = (1.f - _v.spec_trans) * (1.f - _v.diff_trans);
    Bool diffuse_reflect = reflect & _v.spec_trans < 1.f & _v.diff_trans < 1.f;
    Float cos_d = dot(wh, wo);
    device::DisneyDiffuseInputs diffuse{cos_i, abs(cos_o), cos_d, _v.roughness, _v.flatness,
                                        _lobes.flatness};
    value = value + ite(diffuse_reflect,
                        _v.base_color * (diffuse_share * cos_o * inv_pi * device::disney_diffuse(diffuse)),
                        make_float3(0.f));
    if (_lobes.sheen) {
      Float3 sheen =
          device::disney_sheen(cos_d, _v.base_color, lum, _v.sheen_tint, _lobes.sheen_tint);
      value = value + ite(diffuse_reflect & _v.sheen > 0.f,
                          sheen * (_v.sheen * diffuse_share * abs(cos_o)), make_float3(0.f));
    }
    pdf = pdf + ite(reflect, p.diffuse_reflect * cos_o * inv_pi, 0.f);
    if (_lobes.diff_trans) {
      Bool diffuse_transmit = refract & _v.spec_trans < 1.f & _v.diff_trans > 0.f;
      value = value + ite(diffuse_transmit,
                          _v.base_color * ((1.f - _v.spec_trans) * _v.diff_trans * inv_pi * abs(cos_o)),
                          make_float3(0.f));
      pdf = pdf + ite(refract, p.diffuse_trans * -cos_o * inv_pi, 0.f);
    }
    Bool pdf_valid = active & p.valid & pdf > 0.f & !isinf(pdf);
    Bool value_valid = active & !any(isinf(value)) & !any(isnan(value));
    return {ite(value_valid, max(value, 0.f), make_float3(0.f)), ite(pdf_valid, pdf, 0.f)};
  }

  ThinLobes _lobes;
  ThinValues _v;
};

} // namespace

class PrincipledThinMaterial final : public Material {
public:
  PrincipledThinMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    _base_color = loader.load_texture(props, "base_color", float3{0.5f, 0.5f, 0.5f});
    _roughness = {loader, props, "roughness", 0.5f};
    _eta = {loader, props, "eta", 1.5f, SpectrumUsage::UNBOUNDED};
    // In the order closure() reads them.
    _lobes.anisotropic = _optional.add(loader, props, "anisotropic");
    _lobes.spec_trans = _optional.add(loader, props, "spec_trans");
    _lobes.spec_tint = _optional.add(loader, props, "spec_tint");
    _lobes.sheen = _optional.add(loader, props, "sheen");
    _lobes.sheen_tint = _optional.add(loader, props, "sheen_tint");
    _lobes.flatness = _optional.add(loader, props, "flatness");
    _lobes.diff_trans = _optional.add(loader, props, "diff_trans");
    _rates[0] = load_sampling_rate(props, "specular_reflectance_sampling_rate");
    _rates[1] = load_sampling_rate(props, "specular_transmittance_sampling_rate");
    _rates[2] = load_sampling_rate(props, "diffuse_reflectance_sampling_rate");
    _rates[3] = load_sampling_rate(props, "diffuse_transmittance_sampling_rate");
  }

  [[nodiscard]] uint32_t flags() const noexcept override { return PrincipledThinBSDF::flags_of(_lobes); }
  [[nodiscard]] std::string model() const override { return plugin() + "[" + _optional.model() + "]"; }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write_texture(_base_color);
    _roughness.encode(encoder);
    _eta.encode(encoder);
    _optional.encode(encoder);
    for (float rate : _rates)
      encoder.write(rate);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    ThinValues v;
    v.base_color = clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    device::OptionalScalars scalars{parameters, scene, it, swl};
    v.roughness = scalars.next();
    v.eta = scalars.next();
    v.anisotropic = scalars.next(_lobes.anisotropic);
    v.spec_trans = scalars.next(_lobes.spec_trans);
    v.spec_tint = scalars.next(_lobes.spec_tint);
    v.sheen = scalars.next(_lobes.sheen);
    v.sheen_tint = scalars.next(_lobes.sheen_tint);
    v.flatness = scalars.next(_lobes.flatness);
    // Given in [0, 2], used in [0, 1].
    v.diff_trans = 0.5f * scalars.next(_lobes.diff_trans);
    v.specular_reflect_rate = parameters.read_float();
    v.specular_trans_rate = parameters.read_float();
    v.diffuse_reflect_rate = parameters.read_float();
    v.diffuse_trans_rate = parameters.read_float();
    return std::make_unique<PrincipledThinBSDF>(_lobes, std::move(v));
  }

private:
  ThinLobes _lobes;
  const Texture *_base_color = nullptr;
  ScalarParameter _roughness, _eta;
  LobeParameters _optional;
  float _rates[4] = {1.f, 1.f, 1.f, 1.f};
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "principledthin", luisa::render::PrincipledThinMaterial)

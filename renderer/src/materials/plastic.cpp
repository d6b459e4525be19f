//===- plastic.cpp - a diffuse base under a smooth dielectric coating ---------------===//
//
// Mitsuba's `plastic`:
//
// | parameter | default | |
// |---|---|---|
// | diffuse_reflectance | 0.5 | the base's albedo (colour or texture) |
// | specular_reflectance | 1 | a factor on the coating's reflection (colour or texture) |
// | int_ior | polypropylene (1.49) | the coating's IOR: a number or a name (ior.h) |
// | ext_ior | air (1.000277) | the exterior IOR: a number or a name |
// | nonlinear | false | account for the colour shift of internal scattering |
//
// One-sided (black from below). A delta reflection off the coating with the
// Fresnel reflectance F_i, and the diffuse base seen through it (Mitsuba's
// model, after Weidlich and Wilkie's layered model):
//
//   f_diffuse = d / (1 - Fdr_int) / eta^2 (1 - F_i)(1 - F_o) / pi,
//
// with d / (1 - d Fdr_int) instead under `nonlinear`. Fdr_int, the fraction
// of diffuse light the coating reflects back from inside, is the integral
// 2 * integral_0^1 F(mu, 1 / eta) mu dmu, computed here numerically when the
// scene loads (Mitsuba evaluates a fitted polynomial of it, within 0.1 % for
// common IORs). The lobes are chosen with Mitsuba's probabilities:
// specular F_i w / (F_i w + (1 - F_i)(1 - w)), w = s / (s + d) from the
// mean specular and diffuse reflectances. diffuse_reflectance is clamped to
// [0, 1], specular_reflectance to [0, 1].
//
//===----------------------------------------------------------------------===//

#include "fresnel.h"
#include "ior.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"
#include "luisa/render/base/warp.h"

#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

namespace {

constexpr uint32_t plastic_flags = bsdf_flags::DELTA_REFLECTION | bsdf_flags::DIFFUSE_REFLECTION;

struct PlasticParameters {
  Float eta;
  Float fdr_int;
  Float specular_sampling_weight;
  Bool nonlinear;
  Float3 diffuse;
  Float3 specular;
};

class PlasticBSDF final : public device::BSDF {
public:
  explicit PlasticBSDF(PlasticParameters p) : _p{std::move(p)} {}
  [[nodiscard]] uint32_t flags() const noexcept override { return plastic_flags; }

  Float3 evaluate(Expr<float3> wi, Expr<float3> wo, TransportMode) const override {
    Bool valid = wi.z > 0.f & wo.z > 0.f;
    Float f_i = device::fresnel_dielectric(wi.z, _p.eta).F;
    Float f_o = device::fresnel_dielectric(wo.z, _p.eta).F;
    Float3 f = diffuse_term() * ((1.f - f_i) * (1.f - f_o) / (_p.eta * _p.eta) *
                                 std::numbers::inv_pi_v<float> * wo.z);
    return ite(valid, f, make_float3(0.f));
  }
  Float pdf(Expr<float3> wi, Expr<float3> wo, TransportMode) const override {
    Bool valid = wi.z > 0.f & wo.z > 0.f;
    Float f_i = device::fresnel_dielectric(wi.z, _p.eta).F;
    Float p = (1.f - probability_specular(f_i)) * std::numbers::inv_pi_v<float> * wo.z;
    return ite(valid, p, 0.f);
  }
  device::BSDFSample sample(Expr<float3> wi, Expr<float> u_lobe, Expr<float2> u,
                            TransportMode) const override {
    Float f_i = device::fresnel_dielectric(wi.z, _p.eta).F;
    Float p_specular = probability_specular(f_i);
    Float p_diffuse = 1.f - p_specular;
    Bool specular = u_lobe < p_specular;
    Float3 wo_diffuse = device::square_to_cosine_hemisphere(u);
    Float f_o = device::fresnel_dielectric(wo_diffuse.z, _p.eta).F;
    Float pdf_diffuse = p_diffuse * std::numbers::inv_pi_v<float> * wo_diffuse.z;
    Float3 weight_specular = _p.specular * (f_i / p_specular);
    Float3 weight_diffuse =
        diffuse_term() * ((1.f - f_i) * (1.f - f_o) / (_p.eta * _p.eta) / p_diffuse);
    device::BSDFSample s;
    s.wo = ite(specular, device::reflect_local(wi), wo_diffuse);
    s.pdf = ite(wi.z > 0.f, ite(specular, p_specular, pdf_diffuse), 0.f);
    s.eta = 1.f;
    s.lobe = ite(specular, UInt{bsdf_flags::DELTA_REFLECTION}, UInt{bsdf_flags::DIFFUSE_REFLECTION});
    s.weight = ite(s.pdf > 0.f, ite(specular, weight_specular, weight_diffuse), make_float3(0.f));
    return s;
  }
  Float3 albedo() const override { return _p.diffuse; }

private:
  /// The diffuse base as seen below the coating, before the Fresnel terms.
  [[nodiscard]] Float3 diffuse_term() const {
    Float3 internal = ite(_p.nonlinear, _p.diffuse * _p.fdr_int, make_float3(_p.fdr_int));
    return _p.diffuse / (1.f - internal);
  }
  [[nodiscard]] Float probability_specular(Expr<float> f_i) const {
    Float w = _p.specular_sampling_weight;
    Float specular = f_i * w;
    Float diffuse = (1.f - f_i) * (1.f - w);
    return ite(specular + diffuse > 0.f, specular / (specular + diffuse), w);
  }

  PlasticParameters _p;
};

} // namespace

class PlasticMaterial final : public Material {
public:
  PlasticMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    double int_ior = load_ior(props, "int_ior", "polypropylene");
    double ext_ior = load_ior(props, "ext_ior", "air");
    _eta = static_cast<float>(int_ior) / static_cast<float>(ext_ior);
    _fdr_int = static_cast<float>(fresnel_diffuse_reflectance(1.0 / _eta));
    _diffuse = loader.load_texture(props, "diffuse_reflectance", float3{0.5f, 0.5f, 0.5f});
    _specular = loader.load_texture(props, "specular_reflectance", float3{1.f, 1.f, 1.f});
    _nonlinear = props.get_bool("nonlinear", false);
    // Mitsuba steers samples by the textures' means (Texture::mean(): the
    // channels' mean of a constant colour, the mean luminance of a bitmap).
    auto mean = [](const Texture *t) {
      float3 a = t->average();
      if (t->is_constant())
        return (a.x + a.y + a.z) / 3.f;
      return static_cast<float>(luminance(double3{a.x, a.y, a.z}));
    };
    float d = mean(_diffuse), s = mean(_specular);
    _specular_sampling_weight = d + s > 0.f ? s / (d + s) : 0.5f;
  }

  [[nodiscard]] uint32_t flags() const noexcept override { return plastic_flags; }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write(_eta);
    encoder.write(_fdr_int);
    encoder.write(_specular_sampling_weight);
    encoder.write(_nonlinear ? 1u : 0u);
    encoder.write_texture(_diffuse);
    encoder.write_texture(_specular);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    PlasticParameters p;
    p.eta = parameters.read_float();
    p.fdr_int = parameters.read_float();
    p.specular_sampling_weight = parameters.read_float();
    p.nonlinear = parameters.read_uint() != 0u;
    p.diffuse = clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    p.specular = clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    return std::make_unique<PlasticBSDF>(std::move(p));
  }

private:
  float _eta = 1.f, _fdr_int = 0.f, _specular_sampling_weight = 0.5f;
  bool _nonlinear = false;
  const Texture *_diffuse = nullptr, *_specular = nullptr;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "plastic", luisa::render::PlasticMaterial)

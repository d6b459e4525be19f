//===- roughplastic.cpp - a diffuse base under a rough dielectric coating ----------===//
//
// Mitsuba's `roughplastic`:
//
// | parameter | default | |
// |---|---|---|
// | diffuse_reflectance | 0.5 | the base's albedo (colour or texture; clamped to [0, 1]) |
// | specular_reflectance | 1 | a factor on the coating's reflection (colour or texture; clamped to [0, 1]) |
// | int_ior | polypropylene (1.49) | interior IOR: a number or a name (ior.h) |
// | ext_ior | air (1.000277) | exterior IOR: a number or a name; must differ from int_ior |
// | nonlinear | false | account for the colour shift of internal scattering: d / (1 - d R_int) instead of d / (1 - R_int) |
// | distribution | beckmann | beckmann or ggx (microfacet.h) |
// | alpha | 0.1 | the roughness: a number, as in Mitsuba (the integrals below depend on it); alpha_u and alpha_v are accepted where equal |
// | sample_visible | true | sample the visible normals, else D(m) cos theta_m |
//
// Mitsuba's model: the coating's microfacet reflection F D G / (4 cos_i
// cos_o) (glossy), plus the base seen through it (diffuse),
//
//   d / (1 - R_int) * t(cos_i) t(cos_o) / (pi eta^2),
//
// with t(mu) the coating's rough transmittance from outside and R_int the
// diffuse reflectance of its inside, both precomputed when the scene loads,
// as Mitsuba does: t at Mitsuba's 64 cosines max(1e-6, j / 63), linearly
// interpolated, and R_int = 2 mean_j(mu_j R(mu_j)) over the same cosines
// (Mitsuba's Riemann sum of 2 integral R(mu) mu dmu, kept so that renders
// match). Each t(mu) and R(mu) is a single-scattering integral over the
// visible normals (microfacet.h's host quadrature) at Gauss-Legendre order
// 64 for t and 128 for R (whose total internal reflection is a kink), both
// converged to 1e-5. The lobe is chosen as Mitsuba's: the glossy one with
// probability proportional to (1 - t(cos_i)) s / (s + d), s and d the mean
// specular and diffuse reflectances; sample weights are evaluate / pdf of
// the mixture. One-sided, as in Mitsuba.
//
//===----------------------------------------------------------------------===//

#include "fresnel.h"
#include "ior.h"
#include "microfacet.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"
#include "luisa/render/base/warp.h"
#include "luisa/render/image_io.h"

#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

namespace {

constexpr uint32_t rough_plastic_flags = bsdf_flags::GLOSSY_REFLECTION | bsdf_flags::DIFFUSE_REFLECTION;
/// Mitsuba's MI_ROUGH_TRANSMITTANCE_RES.
constexpr int transmittance_resolution = 64;
constexpr int transmittance_order = 64, reflectance_order = 128;

struct RoughPlasticParameters {
  Float eta;
  Float internal_reflectance;
  Float specular_sampling_weight;
  UInt transmittance; // the image slot of the table
  Float3 diffuse;
  Float3 specular;
};

class RoughPlasticBSDF final : public device::BSDF {
public:
  RoughPlasticBSDF(device::MicrofacetDistribution distribution, RoughPlasticParameters p,
                   bool nonlinear, const device::DeviceScene &scene)
      : _distribution{std::move(distribution)}, _p{std::move(p)}, _nonlinear{nonlinear},
        _scene{&scene} {}
  [[nodiscard]] uint32_t flags() const noexcept override { return rough_plastic_flags; }

  Float3 evaluate(Expr<float3> wi, Expr<float3> wo, TransportMode) const override {
    return evaluate_pdf(wi, wo).first;
  }
  Float pdf(Expr<float3> wi, Expr<float3> wo, TransportMode) const override {
    return evaluate_pdf(wi, wo).second;
  }
  device::BSDFSample sample(Expr<float3> wi, Expr<float> u_lobe, Expr<float2> u,
                            TransportMode) const override {
    Bool glossy = u_lobe < glossy_probability(transmittance(wi.z));
    Float3 wo;
    $if (glossy) {
      Float3 m = _distribution.sample(wi, u);
      wo = 2.f * dot(wi, m) * m - wi;
    } $else {
      wo = device::square_to_cosine_hemisphere(u);
    };
    auto [f, pdf] = evaluate_pdf(wi, wo);
    Bool valid = pdf > 0.f;
    device::BSDFSample s;
    s.wo = ite(valid, wo, make_float3(0.f, 0.f, 1.f));
    s.pdf = ite(valid, pdf, 0.f);
    s.eta = 1.f;
    s.lobe = ite(glossy, UInt{bsdf_flags::GLOSSY_REFLECTION}, bsdf_flags::DIFFUSE_REFLECTION);
    s.weight = ite(valid, f / pdf, make_float3(0.f));
    return s;
  }
  Float3 albedo() const override { return _p.diffuse; }

private:
  /// t(mu), Mitsuba's lerp_gather: texel i holds (t_i, t_{i+1}).
  [[nodiscard]] Float transmittance(Expr<float> cos_theta) const {
    Float x = clamp(cos_theta, 0.f, 1.f) * float(transmittance_resolution - 1);
    UInt i = min(cast<uint>(x), uint(transmittance_resolution - 2));
    Float fi = cast<float>(i);
    Float4 t = _scene->sample_image(
        _p.transmittance, make_float2((fi + 0.5f) / float(transmittance_resolution), 0.5f));
    return lerp(t.x, t.y, x - fi);
  }
  [[nodiscard]] Float glossy_probability(Expr<float> t_i) const {
    Float glossy = (1.f - t_i) * _p.specular_sampling_weight;
    Float diffuse = t_i * (1.f - _p.specular_sampling_weight);
    return ite(glossy + diffuse > 0.f, glossy / (glossy + diffuse), 1.f);
  }

  [[nodiscard]] std::pair<Float3, Float> evaluate_pdf(Expr<float3> wi, Expr<float3> wo) const {
    Float cos_i = wi.z, cos_o = wo.z;
    Bool valid = cos_i > 0.f & cos_o > 0.f;
    Float3 h = normalize(wi + wo);
    Float D = _distribution.D(h);
    Float g1_wi = _distribution.smith_g1(wi, h);
    Float F = device::fresnel_dielectric(dot(wi, h), _p.eta).F;
    Float3 glossy = _p.specular * (F * D * g1_wi * _distribution.smith_g1(wo, h) / (4.f * cos_i));
    Float t_i = transmittance(cos_i), t_o = transmittance(cos_o);
    Float3 denominator = make_float3(1.f - _p.internal_reflectance);
    if (_nonlinear)
      denominator = 1.f - _p.diffuse * _p.internal_reflectance;
    Float3 diffuse = _p.diffuse / denominator *
                     (std::numbers::inv_pi_v<float> / (_p.eta * _p.eta) * cos_o * t_i * t_o);
    Float glossy_pdf;
    if (_distribution.sample_visible())
      glossy_pdf = D * g1_wi / (4.f * cos_i);
    else
      glossy_pdf = _distribution.pdf(wi, h) / (4.f * dot(wo, h));
    Float p_glossy = glossy_probability(t_i);
    Float pdf = p_glossy * glossy_pdf + (1.f - p_glossy) * cos_o * std::numbers::inv_pi_v<float>;
    // Validity first: h is NaN where wi = -wo (zero-length inputs included).
    valid = valid & pdf > 0.f & !isinf(pdf);
    return {ite(valid, max(glossy + diffuse, 0.f), make_float3(0.f)), ite(valid, pdf, 0.f)};
  }

  device::MicrofacetDistribution _distribution;
  RoughPlasticParameters _p;
  bool _nonlinear;
  const device::DeviceScene *_scene;
};

double mean(float3 v) { return (double(v.x) + double(v.y) + double(v.z)) / 3.0; }

} // namespace

class RoughPlasticMaterial final : public Material {
public:
  RoughPlasticMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    double int_ior = load_ior(props, "int_ior", "polypropylene");
    double ext_ior = load_ior(props, "ext_ior", "air");
    if (int_ior == ext_ior)
      props.error("int_ior", "the interior and exterior indices of refraction of " +
                                 props.desc().describe() + " must differ");
    double eta = int_ior / ext_ior;
    _eta = static_cast<float>(eta);
    _diffuse = loader.load_texture(props, "diffuse_reflectance", float3{0.5f, 0.5f, 0.5f});
    _specular = loader.load_texture(props, "specular_reflectance", float3{1.f, 1.f, 1.f});
    _nonlinear = props.get_bool("nonlinear", false);
    _type = load_microfacet_type(props);
    _sample_visible = props.get_bool("sample_visible", true);
    double alpha = 0.1;
    if (props.has("alpha_u") || props.has("alpha_v")) {
      if (props.has("alpha"))
        props.error("alpha", "give either 'alpha' or 'alpha_u' and 'alpha_v', not both");
      double u = props.get_float("alpha_u"), v = props.get_float("alpha_v");
      if (u != v)
        props.error("alpha_u", "roughplastic does not support anisotropic roughness (as in "
                               "Mitsuba): alpha_u and alpha_v must be equal");
      alpha = u;
    } else {
      alpha = props.get_float("alpha", 0.1);
    }
    _alpha = std::max(static_cast<float>(alpha), min_microfacet_alpha);

    // Mitsuba's specular_sampling_weight from the textures' means.
    double s = mean(_specular->average()), d = mean(_diffuse->average());
    _specular_sampling_weight = s + d > 0.0 ? static_cast<float>(s / (s + d)) : 0.5f;

    // The coating's integrals (see the file comment).
    host::MicrofacetDistribution distribution{_type, _alpha};
    std::vector<float> t(transmittance_resolution);
    double r_sum = 0.0;
    for (int j = 0; j < transmittance_resolution; ++j) {
      double mu = std::max(1e-6, double(j) / (transmittance_resolution - 1));
      t[j] = static_cast<float>(
          host::microfacet_transmittance(distribution, mu, eta, transmittance_order));
      r_sum += mu * host::microfacet_reflectance(distribution, mu, 1.0 / eta, reflectance_order);
    }
    _internal_reflectance = static_cast<float>(2.0 * r_sum / transmittance_resolution);
    _table.size = uint2{uint32_t(transmittance_resolution), 1u};
    _table.channels = {"R", "G", "B", "A"};
    _table.pixels.resize(size_t(transmittance_resolution) * 4);
    for (int j = 0; j < transmittance_resolution; ++j) {
      _table.pixels[j * 4 + 0] = t[j];
      _table.pixels[j * 4 + 1] = t[std::min(j + 1, transmittance_resolution - 1)];
      _table.pixels[j * 4 + 2] = 0.f;
      _table.pixels[j * 4 + 3] = 1.f;
    }
  }

  [[nodiscard]] uint32_t flags() const noexcept override { return rough_plastic_flags; }
  [[nodiscard]] std::string model() const override {
    std::string s = plugin() + "[" + std::string{microfacet_type_name(_type)};
    if (!_sample_visible)
      s += ", all normals";
    if (_nonlinear)
      s += ", nonlinear";
    return s + "]";
  }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write(_eta);
    encoder.write(_alpha);
    encoder.write(_internal_reflectance);
    encoder.write(_specular_sampling_weight);
    encoder.write(encoder.context().image_slot(_table, false, 1u, false));
    encoder.write_texture(_diffuse);
    encoder.write_texture(_specular);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    RoughPlasticParameters p;
    p.eta = parameters.read_float();
    Float alpha = parameters.read_float();
    p.internal_reflectance = parameters.read_float();
    p.specular_sampling_weight = parameters.read_float();
    p.transmittance = parameters.read_uint();
    p.diffuse = clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    p.specular = clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    device::MicrofacetDistribution distribution{_type, alpha, alpha, _sample_visible};
    return std::make_unique<RoughPlasticBSDF>(std::move(distribution), std::move(p), _nonlinear,
                                              scene);
  }

private:
  float _eta = 1.5f, _alpha = 0.1f;
  const Texture *_diffuse = nullptr, *_specular = nullptr;
  bool _nonlinear = false, _sample_visible = true;
  MicrofacetType _type = MicrofacetType::BECKMANN;
  float _specular_sampling_weight = 0.5f, _internal_reflectance = 0.f;
  ImageData _table;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "roughplastic", luisa::render::RoughPlasticMaterial)

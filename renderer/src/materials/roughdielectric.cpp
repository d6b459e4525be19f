//===- roughdielectric.cpp - a rough glass interface -------------------------------===//
//
// Mitsuba's `roughdielectric`:
//
// | parameter | default | |
// |---|---|---|
// | int_ior | bk7 (1.5046) | interior IOR: a number or a name (ior.h) |
// | ext_ior | air (1.000277) | exterior IOR: a number or a name; must differ from int_ior |
// | specular_reflectance | 1 | a factor on the reflection (colour or texture; clamped to [0, 1]) |
// | specular_transmittance | 1 | a factor on the transmission (colour or texture; clamped to [0, 1]) |
// | distribution | beckmann | beckmann or ggx (microfacet.h) |
// | alpha | 0.1 | the roughness (a number or texture), or both of: |
// | alpha_u, alpha_v | - | the roughness along the shading frame's tangents s and t |
// | sample_visible | true | sample the visible normals, else D(m) cos theta_m with Walter et al.'s widened lobe |
//
// Walter et al. 2007: a glossy reflection and a glossy transmission lobe,
// seen from both sides (the normal points to the exterior; eta = int_ior /
// ext_ior from outside, its inverse from inside). A facet normal is sampled
// among those visible from wi (from -wi above when wi is below), then reflection with probability
// F(wi.m) and refraction otherwise; total internal reflection always
// reflects. In radiance transport a transmission's value carries
// (eta_i / eta_t)^2, the compression of solid angle across the interface,
// as Mitsuba (importance transport does not), which makes the radiance BTDF
// the adjoint of the importance one: f_rad(wi, wo) / |cos_o| = f_imp(wo, wi)
// / |cos_i|. BSDFSample.eta is eta_t / eta_i for a transmission. A sample's
// weight and pdf are evaluate / pdf at the sampled direction (half vector
// recomputed), and a sample whose direction leaves on the wrong side for its
// lobe (a refraction back up at grazing angles), or whose facet faces away
// from wi, is dropped, as the pdf, which counts each direction under the
// lobe its side says and through its own half vector, requires.
//
//===----------------------------------------------------------------------===//

#include "fresnel.h"
#include "ior.h"
#include "microfacet.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"

namespace luisa::render {

using namespace luisa::compute;

namespace {

constexpr uint32_t rough_dielectric_flags =
    bsdf_flags::GLOSSY_REFLECTION | bsdf_flags::GLOSSY_TRANSMISSION;

class RoughDielectricBSDF final : public device::BSDF {
public:
  RoughDielectricBSDF(device::MicrofacetDistribution distribution, Float eta, Float3 reflectance,
                      Float3 transmittance)
      : _distribution{std::move(distribution)}, _eta{std::move(eta)},
        _reflectance{std::move(reflectance)}, _transmittance{std::move(transmittance)} {}
  [[nodiscard]] uint32_t flags() const noexcept override { return rough_dielectric_flags; }

  Float3 evaluate(Expr<float3> wi, Expr<float3> wo, TransportMode mode) const override {
    return evaluate_pdf(wi, wo, mode).first;
  }
  Float pdf(Expr<float3> wi, Expr<float3> wo, TransportMode mode) const override {
    return evaluate_pdf(wi, wo, mode).second;
  }
  device::BSDFSample sample(Expr<float3> wi, Expr<float> u_lobe, Expr<float2> u,
                            TransportMode mode) const override {
    device::MicrofacetDistribution sampling = sampling_distribution(wi);
    Float3 m = sampling.sample(upper(wi), u);
    auto [F, cos_theta_t, eta_it, eta_ti] = device::fresnel_dielectric(dot(wi, m), _eta);
    Bool reflect = u_lobe <= F;
    Float3 wo = ite(reflect, 2.f * dot(wi, m) * m - wi,
                    (dot(wi, m) * eta_ti + cos_theta_t) * m - eta_ti * wi);
    auto [f, pdf] = evaluate_pdf(wi, wo, mode);
    // A facet facing away from wi (D cos theta sampling draws them) would
    // refract as if wi came from the other side: a direction whose half
    // vector is not m, which the pdf does not count.
    Bool valid = pdf > 0.f & (wi.z * wo.z > 0.f) == reflect & dot(wi, m) * wi.z > 0.f;
    device::BSDFSample s;
    s.wo = ite(valid, wo, make_float3(0.f, 0.f, 1.f));
    s.pdf = ite(valid, pdf, 0.f);
    s.eta = ite(reflect, 1.f, eta_it);
    s.lobe = ite(reflect, UInt{bsdf_flags::GLOSSY_REFLECTION}, bsdf_flags::GLOSSY_TRANSMISSION);
    s.weight = ite(valid, f / pdf, make_float3(0.f));
    return s;
  }
  Float3 albedo() const override { return make_float3(0.f); }

private:
  /// wi seen from the upper side: the facets visible from below are those
  /// visible from -wi above.
  [[nodiscard]] static Float3 upper(Expr<float3> wi) { return ite(wi.z < 0.f, -wi, wi); }

  /// The distribution facet normals are drawn from: Walter et al. widen the
  /// lobe of D cos theta sampling to lower the weights' variance.
  [[nodiscard]] device::MicrofacetDistribution sampling_distribution(Expr<float3> wi) const {
    device::MicrofacetDistribution d = _distribution;
    if (!d.sample_visible())
      d.scale_alpha(1.2f - 0.2f * sqrt(abs(wi.z)));
    return d;
  }

  [[nodiscard]] std::pair<Float3, Float> evaluate_pdf(Expr<float3> wi, Expr<float3> wo,
                                                      TransportMode mode) const {
    Float cos_i = wi.z, cos_o = wo.z;
    Bool reflect = cos_i * cos_o > 0.f;
    // The relative IOR across the interface as seen from wi's side.
    Float eta = ite(cos_i > 0.f, _eta, 1.f / _eta);
    // The (generalized) half vector, on the upper side. |v|^2 is the
    // transmission's (wi.m + eta wo.m)^2 without the cancellation of the
    // two dot products (eta near 1 sends wo nearly opposite wi).
    Float3 v = wi + wo * ite(reflect, 1.f, eta);
    Float v2 = dot(v, v);
    Float3 m = v * rsqrt(v2);
    m = ite(m.z < 0.f, -m, m);
    Float wi_m = dot(wi, m), wo_m = dot(wo, m);
    // Facet and macro-surface must agree on each direction's side.
    Bool valid = cos_i != 0.f & cos_o != 0.f & wi_m * cos_i > 0.f & wo_m * cos_o > 0.f;
    Float D = _distribution.D(m);
    Float G = _distribution.G(wi, wo, m);
    Float F = device::fresnel_dielectric(wi_m, _eta).F;
    Float3 f;
    Float jacobian; // d omega_m / d omega_o
    $if (reflect) {
      f = _reflectance * (F * D * G / (4.f * abs(cos_i)));
      jacobian = 1.f / (4.f * wo_m);
    } $else {
      Float scale = 1.f;
      if (mode == TransportMode::RADIANCE)
        scale = 1.f / (eta * eta);
      f = _transmittance * abs(scale * (1.f - F) * D * G * eta * eta * wi_m * wo_m / (cos_i * v2));
      jacobian = eta * eta * wo_m / v2;
    };
    device::MicrofacetDistribution sampling = sampling_distribution(wi);
    Float pdf = sampling.pdf(upper(wi), m) * ite(reflect, F, 1.f - F) *
                abs(jacobian);
    valid = valid & pdf > 0.f & !isinf(pdf);
    return {ite(valid, max(f, 0.f), make_float3(0.f)), ite(valid, pdf, 0.f)};
  }

  device::MicrofacetDistribution _distribution;
  Float _eta;
  Float3 _reflectance, _transmittance;
};

} // namespace

class RoughDielectricMaterial final : public Material {
public:
  RoughDielectricMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    double int_ior = load_ior(props, "int_ior", "bk7");
    double ext_ior = load_ior(props, "ext_ior", "air");
    if (int_ior == ext_ior)
      props.error("int_ior", "the interior and exterior indices of refraction of " +
                                 props.desc().describe() + " must differ");
    _eta = static_cast<float>(int_ior / ext_ior);
    _reflectance = loader.load_texture(props, "specular_reflectance", float3{1.f, 1.f, 1.f});
    _transmittance = loader.load_texture(props, "specular_transmittance", float3{1.f, 1.f, 1.f});
    _microfacet = load_microfacet(loader, props);
  }

  [[nodiscard]] uint32_t flags() const noexcept override { return rough_dielectric_flags; }
  [[nodiscard]] std::string model() const override {
    return plugin() + "[" + _microfacet.model() + "]";
  }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write(_eta);
    encoder.write_texture(_reflectance);
    encoder.write_texture(_transmittance);
    encoder.write_texture(_microfacet.alpha_u);
    if (_microfacet.anisotropic())
      encoder.write_texture(_microfacet.alpha_v);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    Float eta = parameters.read_float();
    Float3 reflectance =
        clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    Float3 transmittance =
        clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    Float alpha_u = device::read_roughness(scene, parameters.read_texture(), it, swl);
    Float alpha_v = _microfacet.anisotropic()
                        ? device::read_roughness(scene, parameters.read_texture(), it, swl)
                        : alpha_u;
    device::MicrofacetDistribution distribution{_microfacet.type, alpha_u, alpha_v,
                                                _microfacet.sample_visible};
    return std::make_unique<RoughDielectricBSDF>(std::move(distribution), eta, reflectance,
                                                 transmittance);
  }

private:
  float _eta = 1.f;
  const Texture *_reflectance = nullptr, *_transmittance = nullptr;
  MicrofacetParameters _microfacet;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "roughdielectric", luisa::render::RoughDielectricMaterial)

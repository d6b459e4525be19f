//===- thindielectric.cpp - a thin pane of glass ------------------------------------===//
//
// Mitsuba's `thindielectric`:
//
// | parameter | default | |
// |---|---|---|
// | int_ior | bk7 (1.5046) | the pane's IOR: a number or a name (ior.h) |
// | ext_ior | air (1.000277) | the surrounding IOR: a number or a name |
// | specular_reflectance | 1 | a factor on the reflection (colour or texture) |
// | specular_transmittance | 1 | a factor on the transmission (colour or texture) |
//
// A pane with two parallel interfaces and no absorption, seen from both
// sides: light reflects with R = F + T F T + T F^3 T + ... = 2F / (1 + F)
// (F the Fresnel reflectance at |cos theta_i|) and otherwise passes through
// undeflected, which is a null lobe (wo = -wi). Both are sampled in
// proportion, so weights are the factors alone; eta is 1 for both.
// Factors outside [0, 1] are clamped.
//
//===----------------------------------------------------------------------===//

#include "fresnel.h"
#include "ior.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"

namespace luisa::render {

using namespace luisa::compute;

namespace {

constexpr uint32_t thin_dielectric_flags =
    bsdf_flags::DELTA_REFLECTION | bsdf_flags::NULL_TRANSMISSION;

class ThinDielectricBSDF final : public device::BSDF {
public:
  ThinDielectricBSDF(Float eta, Float3 reflectance, Float3 transmittance)
      : _eta{std::move(eta)}, _reflectance{std::move(reflectance)},
        _transmittance{std::move(transmittance)} {}
  [[nodiscard]] uint32_t flags() const noexcept override { return thin_dielectric_flags; }
  Float3 evaluate(Expr<float3>, Expr<float3>, TransportMode) const override {
    return make_float3(0.f);
  }
  Float pdf(Expr<float3>, Expr<float3>, TransportMode) const override { return Float{0.f}; }
  device::BSDFSample sample(Expr<float3> wi, Expr<float> u_lobe, Expr<float2>,
                            TransportMode) const override {
    Float F = device::fresnel_dielectric(abs(wi.z), _eta).F;
    // The internal reflections of the pane: r' = r + t r t + t r^3 t + ...
    Float R = F * 2.f / (1.f + F);
    Bool reflect = u_lobe < R;
    device::BSDFSample s;
    s.wo = ite(reflect, device::reflect_local(wi), -wi);
    s.pdf = ite(reflect, R, 1.f - R);
    s.eta = 1.f;
    s.lobe = ite(reflect, UInt{bsdf_flags::DELTA_REFLECTION}, UInt{bsdf_flags::NULL_TRANSMISSION});
    s.weight = ite(s.pdf > 0.f, ite(reflect, _reflectance, _transmittance), make_float3(0.f));
    return s;
  }
  Float3 albedo() const override { return make_float3(0.f); }

private:
  Float _eta;
  Float3 _reflectance, _transmittance;
};

} // namespace

class ThinDielectricMaterial final : public Material {
public:
  ThinDielectricMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    double int_ior = load_ior(props, "int_ior", "bk7");
    double ext_ior = load_ior(props, "ext_ior", "air");
    _eta = static_cast<float>(int_ior) / static_cast<float>(ext_ior);
    _reflectance = loader.load_texture(props, "specular_reflectance", float3{1.f, 1.f, 1.f});
    _transmittance = loader.load_texture(props, "specular_transmittance", float3{1.f, 1.f, 1.f});
  }

  [[nodiscard]] uint32_t flags() const noexcept override { return thin_dielectric_flags; }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write(_eta);
    encoder.write_texture(_reflectance);
    encoder.write_texture(_transmittance);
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
    return std::make_unique<ThinDielectricBSDF>(eta, reflectance, transmittance);
  }

private:
  float _eta = 1.f;
  const Texture *_reflectance = nullptr, *_transmittance = nullptr;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "thindielectric", luisa::render::ThinDielectricMaterial)

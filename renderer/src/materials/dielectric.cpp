//===- dielectric.cpp - a smooth glass interface -----------------------------------===//
//
// Mitsuba's `dielectric`:
//
// | parameter | default | |
// |---|---|---|
// | int_ior | bk7 (1.5046) | interior IOR: a number or a name (ior.h) |
// | ext_ior | air (1.000277) | exterior IOR: a number or a name |
// | specular_reflectance | 1 | a factor on the reflection (colour or texture) |
// | specular_transmittance | 1 | a factor on the transmission (colour or texture) |
//
// Two delta lobes, reflection and transmission, seen from both sides (the
// shading normal points to the exterior), chosen in proportion to the
// Fresnel reflectance F, so that a sample's weight is the factor alone:
// reflection weighs specular_reflectance with pdf F, transmission
// specular_transmittance with pdf 1 - F, and in radiance transport also
// (eta_t / eta_i)^-2 = eta_ti^2, the compression of solid angle across the
// interface, as Mitsuba applies it (importance transport has no such factor,
// so there reflection plus transmission sum to exactly 1). BSDFSample.eta is
// eta_it for transmission (Mitsuba's), which path tracers need for Russian
// roulette. Factors outside [0, 1] are clamped.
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

constexpr uint32_t dielectric_flags = bsdf_flags::DELTA_REFLECTION | bsdf_flags::DELTA_TRANSMISSION;

class DielectricBSDF final : public device::BSDF {
public:
  DielectricBSDF(Float eta, Float3 reflectance, Float3 transmittance)
      : _eta{std::move(eta)}, _reflectance{std::move(reflectance)},
        _transmittance{std::move(transmittance)} {}
  [[nodiscard]] uint32_t flags() const noexcept override { return dielectric_flags; }
  Float3 evaluate(Expr<float3>, Expr<float3>, TransportMode) const override {
    return make_float3(0.f);
  }
  Float pdf(Expr<float3>, Expr<float3>, TransportMode) const override { return Float{0.f}; }
  device::BSDFSample sample(Expr<float3> wi, Expr<float> u_lobe, Expr<float2>,
                            TransportMode mode) const override {
    auto [F, cos_theta_t, eta_it, eta_ti] = device::fresnel_dielectric(wi.z, _eta);
    Bool reflect = u_lobe < F;
    device::BSDFSample s;
    s.wo = ite(reflect, device::reflect_local(wi), device::refract_local(wi, cos_theta_t, eta_ti));
    s.pdf = ite(reflect, F, 1.f - F);
    s.eta = ite(reflect, 1.f, eta_it);
    s.lobe = ite(reflect, UInt{bsdf_flags::DELTA_REFLECTION}, UInt{bsdf_flags::DELTA_TRANSMISSION});
    Float3 transmitted = _transmittance;
    if (mode == TransportMode::RADIANCE)
      transmitted = transmitted * (eta_ti * eta_ti);
    s.weight = ite(s.pdf > 0.f, ite(reflect, _reflectance, transmitted), make_float3(0.f));
    return s;
  }
  Float3 albedo() const override { return make_float3(0.f); }

private:
  Float _eta;
  Float3 _reflectance, _transmittance;
};

} // namespace

class DielectricMaterial final : public Material {
public:
  DielectricMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    double int_ior = load_ior(props, "int_ior", "bk7");
    double ext_ior = load_ior(props, "ext_ior", "air");
    _eta = static_cast<float>(int_ior) / static_cast<float>(ext_ior);
    _reflectance = loader.load_texture(props, "specular_reflectance", float3{1.f, 1.f, 1.f});
    _transmittance = loader.load_texture(props, "specular_transmittance", float3{1.f, 1.f, 1.f});
  }

  [[nodiscard]] uint32_t flags() const noexcept override { return dielectric_flags; }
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
    return std::make_unique<DielectricBSDF>(eta, reflectance, transmittance);
  }

private:
  float _eta = 1.f;
  const Texture *_reflectance = nullptr, *_transmittance = nullptr;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "dielectric", luisa::render::DielectricMaterial)

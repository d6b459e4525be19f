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
#include "smooth_dielectric.h"

#include "luisa/render/base/material.h"

namespace luisa::render {

using namespace luisa::compute;

namespace {

constexpr uint32_t dielectric_flags = bsdf_flags::DELTA_REFLECTION | bsdf_flags::DELTA_TRANSMISSION;

class DielectricBSDF final : public device::BSDF {
public:
  DielectricBSDF(Float eta, Float3 reflectance, Float3 transmittance)
      : _eta{std::move(eta)}, _reflectance{std::move(reflectance)},
        _transmittance{std::move(transmittance)} {}
  static constexpr uint32_t lobes = dielectric_flags;
  [[nodiscard]] uint32_t flags() const noexcept override { return lobes; }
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

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "dielectric", luisa::render::SmoothDielectricMaterial<luisa::render::DielectricBSDF>)

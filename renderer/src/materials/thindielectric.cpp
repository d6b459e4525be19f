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
#include "smooth_dielectric.h"

#include "luisa/render/base/material.h"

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
  static constexpr uint32_t lobes = thin_dielectric_flags;
  [[nodiscard]] uint32_t flags() const noexcept override { return lobes; }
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

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "thindielectric", luisa::render::SmoothDielectricMaterial<luisa::render::ThinDielectricBSDF>)

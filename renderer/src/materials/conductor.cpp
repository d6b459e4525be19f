//===- conductor.cpp - a smooth metal ----------------------------------------------===//
//
// Mitsuba's `conductor`:
//
// | parameter | default | |
// |---|---|---|
// | material | none | "none" (eta 0, k 1: a perfect mirror) or a named metal ("Au", "Cu", "Al", "Ag", ..., "_palik" variants; ior.h), its measured spectra converted to RGB |
// | eta, k | 0, 1 | the complex IOR per channel (colours, spectra or textures), instead of `material` |
// | specular_reflectance | 1 | a factor on the reflection (colour or texture; clamped to [0, 1]) |
//
// A delta reflection lobe with the conductor's Fresnel reflectance; one-sided
// (black from below), as in Mitsuba.
//
//===----------------------------------------------------------------------===//

#include "ior.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"
#include "luisa/render/base/warp.h"

namespace luisa::render {

using namespace luisa::compute;

namespace {

class ConductorBSDF final : public device::BSDF {
public:
  ConductorBSDF(Float3 eta, Float3 k, Float3 specular)
      : _eta{std::move(eta)}, _k{std::move(k)}, _specular{std::move(specular)} {}
  [[nodiscard]] uint32_t flags() const noexcept override { return bsdf_flags::DELTA_REFLECTION; }
  Float3 evaluate(Expr<float3>, Expr<float3>, TransportMode) const override {
    return make_float3(0.f);
  }
  Float pdf(Expr<float3>, Expr<float3>, TransportMode) const override { return Float{0.f}; }
  device::BSDFSample sample(Expr<float3> wi, Expr<float>, Expr<float2>, TransportMode) const override {
    device::BSDFSample s;
    s.wo = make_float3(-wi.x, -wi.y, wi.z);
    Bool valid = wi.z > 0.f;
    s.pdf = cast<float>(valid);
    s.eta = 1.f;
    s.lobe = bsdf_flags::DELTA_REFLECTION;
    Float3 F = clamp(device::fresnel_conductor(min(wi.z, 1.f), _eta, _k), 0.f, 1.f);
    s.weight = ite(valid, _specular * F, make_float3(0.f));
    return s;
  }
  Float3 albedo() const override { return make_float3(0.f); }

private:
  Float3 _eta, _k, _specular;
};

} // namespace

class ConductorMaterial final : public Material {
public:
  ConductorMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    ConductorIor ior = load_conductor_ior(loader, props);
    _eta = ior.eta;
    _k = ior.k;
    _specular = loader.load_texture(props, "specular_reflectance", float3{1.f, 1.f, 1.f});
  }

  [[nodiscard]] uint32_t flags() const noexcept override { return bsdf_flags::DELTA_REFLECTION; }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write_texture(_eta);
    encoder.write_texture(_k);
    encoder.write_texture(_specular);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    Float3 eta = scene.evaluate_texture(parameters.read_texture(), it, swl).xyz();
    Float3 k = scene.evaluate_texture(parameters.read_texture(), it, swl).xyz();
    Float3 specular =
        clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    return std::make_unique<ConductorBSDF>(eta, k, specular);
  }

private:
  const Texture *_eta = nullptr, *_k = nullptr, *_specular = nullptr;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "conductor", luisa::render::ConductorMaterial)

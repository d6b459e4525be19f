//===- diffuse.cpp - the Lambertian BSDF ------------------------------------------===//
//
// Mitsuba's `diffuse`: `reflectance` (0.5; a colour, spectrum or texture).
// One-sided, as in Mitsuba: black from below the shading normal (wrap it in
// `twosided` for thin sheets). Sampled by the cosine.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"
#include "luisa/render/base/warp.h"

#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

namespace {

class DiffuseBSDF final : public device::BSDF {
public:
  explicit DiffuseBSDF(Float3 reflectance) : _reflectance{std::move(reflectance)} {}
  [[nodiscard]] uint32_t flags() const noexcept override { return bsdf_flags::DIFFUSE_REFLECTION; }
  Float3 evaluate(Expr<float3> wi, Expr<float3> wo, TransportMode) const override {
    Bool valid = wi.z > 0.f & wo.z > 0.f;
    return ite(valid, _reflectance * (wo.z * std::numbers::inv_pi_v<float>), make_float3(0.f));
  }
  Float pdf(Expr<float3> wi, Expr<float3> wo, TransportMode) const override {
    return ite(wi.z > 0.f & wo.z > 0.f, wo.z * std::numbers::inv_pi_v<float>, 0.f);
  }
  device::BSDFSample sample(Expr<float3> wi, Expr<float>, Expr<float2> u,
                            TransportMode) const override {
    device::BSDFSample s;
    s.wo = device::square_to_cosine_hemisphere(u);
    s.pdf = ite(wi.z > 0.f & s.wo.z > 0.f, s.wo.z * std::numbers::inv_pi_v<float>, 0.f);
    s.eta = 1.f;
    s.lobe = bsdf_flags::DIFFUSE_REFLECTION;
    s.weight = ite(s.pdf > 0.f, _reflectance, make_float3(0.f));
    return s;
  }
  Float3 albedo() const override { return _reflectance; }

private:
  Float3 _reflectance;
};

} // namespace

class DiffuseMaterial final : public Material {
public:
  DiffuseMaterial(SceneLoader &loader, const Properties &props)
      : Material{props},
        _reflectance{loader.load_texture(props, "reflectance", float3{0.5f, 0.5f, 0.5f})} {}

  [[nodiscard]] uint32_t flags() const noexcept override { return bsdf_flags::DIFFUSE_REFLECTION; }
  void encode(ParameterEncoder &encoder) const override { encoder.write_texture(_reflectance); }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    Float3 reflectance = clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    return std::make_unique<DiffuseBSDF>(reflectance);
  }

private:
  const Texture *_reflectance;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "diffuse", luisa::render::DiffuseMaterial)

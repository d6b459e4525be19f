//===- conductor.cpp - a smooth metal ----------------------------------------------===//
//
// Mitsuba's `conductor`:
//
// | parameter | default | |
// |---|---|---|
// | material | none | "none": a perfect mirror; named metals arrive with the materials issue |
// | eta, k | - | the complex IOR per channel, instead of `material` |
// | specular_reflectance | 1 | a factor on the reflection (colour or texture) |
//
// A delta reflection lobe with the conductor's Fresnel reflectance.
//
//===----------------------------------------------------------------------===//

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
    s.weight = ite(valid, _specular * device::fresnel_conductor(wi.z, _eta, _k), make_float3(0.f));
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
    bool has_eta = props.has("eta") || props.has("k");
    std::string material = props.get_string("material", has_eta ? "" : "none");
    if (has_eta && !material.empty())
      props.error("material", "give either 'material' or 'eta' and 'k', not both");
    if (!has_eta && material != "none")
      props.error("material", "named conductor materials ('" + material +
                                  "') are not implemented yet; give 'eta' and 'k', or 'none'");
    if (has_eta) {
      _eta = loader.load_texture(props, "eta", std::nullopt, SpectrumUsage::UNBOUNDED);
      _k = loader.load_texture(props, "k", std::nullopt, SpectrumUsage::UNBOUNDED);
    } else {
      // Mitsuba's "none": eta 0, k 1, which reflects everything.
      _eta = loader.load_texture(props, "eta", float3{0.f, 0.f, 0.f}, SpectrumUsage::UNBOUNDED);
      _k = loader.load_texture(props, "k", float3{1.f, 1.f, 1.f}, SpectrumUsage::UNBOUNDED);
    }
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
    Float3 specular = scene.evaluate_texture(parameters.read_texture(), it, swl).xyz();
    return std::make_unique<ConductorBSDF>(eta, k, specular);
  }

private:
  const Texture *_eta = nullptr, *_k = nullptr, *_specular = nullptr;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "conductor", luisa::render::ConductorMaterial)

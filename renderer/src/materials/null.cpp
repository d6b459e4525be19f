//===- null.cpp - an invisible surface ---------------------------------------------===//
//
// Mitsuba's `null`, with no parameters: light passes through undeflected (a
// null lobe: wo = -wi, weight 1, pdf 1; evaluate and pdf are 0). For shapes
// that only carry an emitter or bound a medium. The path integrator counts
// the crossing as a bounce, as Mitsuba 3's does.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"

namespace luisa::render {

using namespace luisa::compute;

namespace {

class NullBSDF final : public device::BSDF {
public:
  [[nodiscard]] uint32_t flags() const noexcept override { return bsdf_flags::NULL_TRANSMISSION; }
  Float3 evaluate(Expr<float3>, Expr<float3>, TransportMode) const override {
    return make_float3(0.f);
  }
  Float pdf(Expr<float3>, Expr<float3>, TransportMode) const override { return Float{0.f}; }
  device::BSDFSample sample(Expr<float3> wi, Expr<float>, Expr<float2>,
                            TransportMode) const override {
    device::BSDFSample s;
    s.wo = -wi;
    s.pdf = 1.f;
    s.eta = 1.f;
    s.lobe = bsdf_flags::NULL_TRANSMISSION;
    s.weight = make_float3(1.f);
    return s;
  }
  Float3 albedo() const override { return make_float3(0.f); }
};

} // namespace

class NullMaterial final : public Material {
public:
  NullMaterial(SceneLoader &, const Properties &props) : Material{props} {}
  [[nodiscard]] uint32_t flags() const noexcept override { return bsdf_flags::NULL_TRANSMISSION; }
  void encode(ParameterEncoder &) const override {}
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &,
                                        const device::SurfaceInteraction &,
                                        const device::SampledWavelengths &,
                                        const device::DeviceScene &) const override {
    return std::make_unique<NullBSDF>();
  }
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "null", luisa::render::NullMaterial)

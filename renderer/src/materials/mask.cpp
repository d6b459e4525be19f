//===- mask.cpp - a partly transparent surface ------------------------------------===//
//
// Mitsuba's `mask`:
//
// | parameter | default | |
// |---|---|---|
// | opacity | 0.5 | the fraction of light that meets the nested BSDF (number or texture) |
// | (nested bsdf) | - | exactly one: what the opaque part is |
//
// With probability 1 - opacity light passes through, undeflected (a null
// lobe: wo = -wi, weight 1, pdf 1 - opacity); otherwise the nested BSDF
// scatters it (its pdf times opacity, its weight unchanged). evaluate and
// pdf are the nested BSDF's times the opacity. The flags are the nested
// BSDF's and NULL_TRANSMISSION. A texture's scalar is Mitsuba's eval_1: a
// bitmap's luminance, a constant colour's mean; clamped to [0, 1].
//
// Shadow rays of the path integrator treat masked surfaces as opaque, as
// Mitsuba 3's do: light through the transparent part arrives by BSDF
// sampling (the null lobe) only.
//
//===----------------------------------------------------------------------===//

#include "scalar_parameter.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"

namespace luisa::render {

using namespace luisa::compute;

namespace {

/// The largest float below 1: a rescaled random number stays in [0, 1).
constexpr float one_minus_epsilon = 0x1.fffffep-1f;

class MaskBSDF final : public device::BSDF {
public:
  MaskBSDF(Float opacity, std::unique_ptr<device::BSDF> nested)
      : _opacity{std::move(opacity)}, _nested{std::move(nested)} {}
  [[nodiscard]] uint32_t flags() const noexcept override {
    return _nested->flags() | bsdf_flags::NULL_TRANSMISSION;
  }
  Float3 evaluate(Expr<float3> wi, Expr<float3> wo, TransportMode mode) const override {
    return _nested->evaluate(wi, wo, mode) * _opacity;
  }
  Float pdf(Expr<float3> wi, Expr<float3> wo, TransportMode mode) const override {
    return _nested->pdf(wi, wo, mode) * _opacity;
  }
  device::BSDFSample sample(Expr<float3> wi, Expr<float> u_lobe, Expr<float2> u,
                            TransportMode mode) const override {
    device::BSDFSample s;
    s.wo = -wi;
    s.pdf = 1.f - _opacity;
    s.eta = 1.f;
    s.lobe = bsdf_flags::NULL_TRANSMISSION;
    s.weight = ite(s.pdf > 0.f, make_float3(1.f), make_float3(0.f));
    $if (u_lobe < _opacity) {
      device::BSDFSample n =
          _nested->sample(wi, min(u_lobe / _opacity, one_minus_epsilon), u, mode);
      s.wo = n.wo;
      s.pdf = n.pdf * _opacity;
      s.eta = n.eta;
      s.lobe = n.lobe;
      s.weight = n.weight;
    };
    return s;
  }
  Float3 albedo() const override { return _nested->albedo(); }

private:
  Float _opacity;
  std::unique_ptr<device::BSDF> _nested;
};

} // namespace

class MaskMaterial final : public Material {
public:
  MaskMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    _opacity = {loader, props, "opacity", 0.5f};
    std::vector<const NodeDesc *> nested = props.nodes(NodeKind::BSDF);
    if (nested.size() != 1)
      props.error("mask takes exactly one nested BSDF, not " + std::to_string(nested.size()));
    _nested = loader.load<Material>(*nested[0]);
  }

  [[nodiscard]] uint32_t flags() const noexcept override {
    return _nested->flags() | bsdf_flags::NULL_TRANSMISSION;
  }
  [[nodiscard]] std::string model() const override { return "mask(" + _nested->model() + ")"; }
  void encode(ParameterEncoder &encoder) const override {
    _opacity.encode(encoder);
    _nested->encode(encoder);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    Float opacity = clamp(device::read_scalar_parameter(parameters, scene, it, swl), 0.f, 1.f);
    auto nested = _nested->closure(parameters, it, swl, scene);
    return std::make_unique<MaskBSDF>(opacity, std::move(nested));
  }

private:
  ScalarParameter _opacity;
  const Material *_nested = nullptr;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "mask", luisa::render::MaskMaterial)

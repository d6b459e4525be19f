//===- blendbsdf.cpp - a linear blend of two BSDFs --------------------------------===//
//
// Mitsuba's `blendbsdf`:
//
// | parameter | default | |
// |---|---|---|
// | weight | (required) | the blend: 0 is the first BSDF, 1 the second (number or texture) |
// | (two nested bsdfs) | - | the BSDFs blended, in file order |
//
// f = (1 - weight) f_0 + weight f_1, and pdf likewise. Sampling picks the
// second BSDF with probability weight and samples it; as in Mitsuba 3.9, a
// sample from a smooth lobe is then weighed against the whole mixture
// (pdf = (1 - w) pdf_0 + w pdf_1, weight = f / pdf), so that its pdf is
// pdf(wi, wo). A sample from a delta or null lobe keeps its weight and has
// pdf (probability of the BSDF) x (its pdf). (Mitsuba 3.9 also mixes the
// other BSDF's smooth density into a delta sample's pdf and weight, which
// counts a smooth lobe on a direction of measure zero; we do not.) The
// weight's scalar is Mitsuba's eval_1 (a bitmap's luminance, a constant
// colour's mean), clamped to [0, 1]. The flags are the union of both.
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

class BlendBSDF final : public device::BSDF {
public:
  BlendBSDF(Float weight, std::unique_ptr<device::BSDF> first,
            std::unique_ptr<device::BSDF> second)
      : _weight{std::move(weight)}, _bsdf{std::move(first), std::move(second)} {}
  [[nodiscard]] uint32_t flags() const noexcept override {
    return _bsdf[0]->flags() | _bsdf[1]->flags();
  }
  Float3 evaluate(Expr<float3> wi, Expr<float3> wo, TransportMode mode) const override {
    return _bsdf[0]->evaluate(wi, wo, mode) * (1.f - _weight) +
           _bsdf[1]->evaluate(wi, wo, mode) * _weight;
  }
  Float pdf(Expr<float3> wi, Expr<float3> wo, TransportMode mode) const override {
    return _bsdf[0]->pdf(wi, wo, mode) * (1.f - _weight) + _bsdf[1]->pdf(wi, wo, mode) * _weight;
  }
  device::BSDFSample sample(Expr<float3> wi, Expr<float> u_lobe, Expr<float2> u,
                            TransportMode mode) const override {
    device::BSDFSample s;
    Float chosen;       // the probability of the BSDF sampled
    Float3 other_f;     // the other BSDF's evaluate and pdf at the sample
    Float other_pdf;
    auto sample_one = [&](int i, Expr<float> u_rescaled, Expr<float> probability) {
      device::BSDFSample n = _bsdf[i]->sample(wi, u_rescaled, u, mode);
      s.wo = n.wo;
      s.pdf = n.pdf;
      s.eta = n.eta;
      s.lobe = n.lobe;
      s.weight = n.weight;
      chosen = probability;
      other_f = _bsdf[1 - i]->evaluate(wi, n.wo, mode);
      other_pdf = _bsdf[1 - i]->pdf(wi, n.wo, mode);
    };
    $if (u_lobe < _weight) {
      sample_one(1, min(u_lobe / _weight, one_minus_epsilon), _weight);
    } $else {
      Float rescaled = ite(_weight < 1.f, (u_lobe - _weight) / (1.f - _weight), 0.f);
      sample_one(0, min(rescaled, one_minus_epsilon), 1.f - _weight);
    };
    Bool delta = (s.lobe & bsdf_flags::DELTA) != 0u;
    Float mixture_pdf = chosen * s.pdf + (1.f - chosen) * other_pdf;
    Float3 mixture_f = s.weight * (chosen * s.pdf) + other_f * (1.f - chosen);
    Float3 smooth_weight = ite(mixture_pdf > 0.f, mixture_f / mixture_pdf, make_float3(0.f));
    s.weight = ite(delta, s.weight, smooth_weight);
    s.pdf = ite(delta, chosen * s.pdf, mixture_pdf);
    return s;
  }
  Float3 albedo() const override {
    return _bsdf[0]->albedo() * (1.f - _weight) + _bsdf[1]->albedo() * _weight;
  }

private:
  Float _weight;
  std::unique_ptr<device::BSDF> _bsdf[2];
};

} // namespace

class BlendMaterial final : public Material {
public:
  BlendMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    _weight = {loader, props, "weight", std::nullopt};
    std::vector<const NodeDesc *> nested = props.nodes(NodeKind::BSDF);
    if (nested.size() != 2)
      props.error("blendbsdf takes two nested BSDFs, not " + std::to_string(nested.size()));
    _bsdf[0] = loader.load<Material>(*nested[0]);
    _bsdf[1] = loader.load<Material>(*nested[1]);
  }

  [[nodiscard]] uint32_t flags() const noexcept override {
    return _bsdf[0]->flags() | _bsdf[1]->flags();
  }
  [[nodiscard]] std::string model() const override {
    return "blendbsdf(" + _bsdf[0]->model() + "," + _bsdf[1]->model() + ")";
  }
  void encode(ParameterEncoder &encoder) const override {
    _weight.encode(encoder);
    _bsdf[0]->encode(encoder);
    _bsdf[1]->encode(encoder);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    Float weight = clamp(device::read_scalar_parameter(parameters, scene, it, swl), 0.f, 1.f);
    auto first = _bsdf[0]->closure(parameters, it, swl, scene);
    auto second = _bsdf[1]->closure(parameters, it, swl, scene);
    return std::make_unique<BlendBSDF>(weight, std::move(first), std::move(second));
  }

private:
  ScalarParameter _weight;
  const Material *_bsdf[2] = {nullptr, nullptr};
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "blendbsdf", luisa::render::BlendMaterial)

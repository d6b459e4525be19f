//===- twosided.cpp - the same (or another) BSDF on the back ---------------------===//
//
// Mitsuba's `twosided`: one nested BSDF for both sides, or two (front,
// back). Directions arriving from below the shading normal are mirrored to
// the front of the back BSDF. Nested BSDFs must not transmit.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"

namespace luisa::render {

using namespace luisa::compute;

namespace {

Float3 flip_z(Expr<float3> v) { return make_float3(v.x, v.y, -v.z); }

class TwoSidedBSDF final : public device::BSDF {
public:
  TwoSidedBSDF(std::unique_ptr<device::BSDF> front, std::unique_ptr<device::BSDF> back)
      : _front{std::move(front)}, _back{std::move(back)} {}
  [[nodiscard]] uint32_t flags() const noexcept override {
    return _front->flags() | (_back ? _back->flags() : 0u);
  }
  Float3 evaluate(Expr<float3> wi, Expr<float3> wo, TransportMode mode) const override {
    Float3 f;
    $if (wi.z >= 0.f) {
      f = _front->evaluate(wi, wo, mode);
    } $else {
      f = back().evaluate(flip_z(wi), flip_z(wo), mode);
    };
    return f;
  }
  Float pdf(Expr<float3> wi, Expr<float3> wo, TransportMode mode) const override {
    Float p;
    $if (wi.z >= 0.f) {
      p = _front->pdf(wi, wo, mode);
    } $else {
      p = back().pdf(flip_z(wi), flip_z(wo), mode);
    };
    return p;
  }
  device::BSDFSample sample(Expr<float3> wi, Expr<float> u_lobe, Expr<float2> u,
                            TransportMode mode) const override {
    device::BSDFSample result;
    auto copy = [&](const device::BSDFSample &s, bool flipped) {
      result.wo = flipped ? flip_z(s.wo) : Float3{s.wo};
      result.pdf = s.pdf;
      result.eta = s.eta;
      result.lobe = s.lobe;
      result.weight = s.weight;
    };
    $if (wi.z >= 0.f) {
      copy(_front->sample(wi, u_lobe, u, mode), false);
    } $else {
      copy(back().sample(flip_z(wi), u_lobe, u, mode), true);
    };
    return result;
  }
  Float3 albedo() const override { return _front->albedo(); }

private:
  [[nodiscard]] const device::BSDF &back() const { return _back ? *_back : *_front; }
  std::unique_ptr<device::BSDF> _front, _back;
};

} // namespace

class TwoSidedMaterial final : public Material {
public:
  TwoSidedMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    std::vector<const NodeDesc *> nested = props.nodes(NodeKind::BSDF);
    if (nested.empty() || nested.size() > 2)
      props.error("twosided takes one or two nested BSDFs, not " + std::to_string(nested.size()));
    _front = loader.load<Material>(*nested[0]);
    _back = nested.size() == 2 ? loader.load<Material>(*nested[1]) : nullptr;
    for (const Material *m : {_front, _back})
      if (m && (m->flags() & bsdf_flags::TRANSMISSION))
        throw SceneError{m->location(), "twosided: the nested " + m->plugin() +
                                            " BSDF transmits light, which twosided cannot mirror"};
  }

  [[nodiscard]] uint32_t flags() const noexcept override {
    return _front->flags() | (_back ? _back->flags() : 0u);
  }
  [[nodiscard]] std::string model() const override {
    return "twosided(" + _front->model() + (_back ? "," + _back->model() : std::string{}) + ")";
  }
  void encode(ParameterEncoder &encoder) const override {
    _front->encode(encoder);
    if (_back)
      _back->encode(encoder);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    auto front = _front->closure(parameters, it, swl, scene);
    auto back = _back ? _back->closure(parameters, it, swl, scene) : nullptr;
    return std::make_unique<TwoSidedBSDF>(std::move(front), std::move(back));
  }

private:
  const Material *_front = nullptr, *_back = nullptr;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "twosided", luisa::render::TwoSidedMaterial)

//===- bumpmap.cpp - shading normals from a height texture -----------------------===//
//
// Mitsuba's `bumpmap`:
//
// | parameter | default | |
// |---|---|---|
// | (nested texture) | - | the height field (its luminance), in scene units per unit of uv times `scale` |
// | scale | 1 | a factor on the height |
// | (nested bsdf) | - | the BSDF shaded in the perturbed frame |
// | flip_invalid_normals | true | mirror a normal wi sees from behind (perturbed_frame.h) |
// | use_shadowing_function | true | Estevez et al.'s shadowing of the bump terminator (perturbed_frame.h) |
//
// As Mitsuba's BumpMap::frame: with h the scaled height and n the shading
// normal, dp_du' = dp_du + n (dh/du - n . dp_du), likewise for v, the
// perturbed normal is dp_du' x dp_dv' turned to the side of the geometric
// normal, and s is dp_du' made orthogonal to it. The height's gradient is
// a central difference over 2^-12 of uv (Mitsuba's eval_1_grad is the
// bilinear's exact slope: the same wherever the step stays in one texel
// cell, i.e. for images up to 2048 texels wide).
//
//===----------------------------------------------------------------------===//

#include "perturbed_frame.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/scene.h"

namespace luisa::render {

using namespace luisa::compute;

class BumpMapMaterial final : public Material {
public:
  BumpMapMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    std::vector<const NodeDesc *> nested = props.nodes(NodeKind::BSDF);
    if (nested.size() != 1)
      props.error("bumpmap takes one nested BSDF, not " + std::to_string(nested.size()));
    std::vector<const NodeDesc *> textures = props.nodes(NodeKind::TEXTURE);
    if (textures.size() != 1)
      props.error("bumpmap takes one nested texture (the height), not " + std::to_string(textures.size()));
    _nested = loader.load<Material>(*nested[0]);
    _height = loader.load<Texture>(*textures[0]);
    _scale = static_cast<float>(props.get_float("scale", 1.0));
    _options = PerturbationOptions::from(props);
  }
  [[nodiscard]] uint32_t flags() const noexcept override { return _nested->flags(); }
  [[nodiscard]] std::string model() const override { return "bumpmap" + _options.model_suffix() + "(" + _nested->model() + ")"; }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write_texture(_height);
    encoder.write(_scale);
    _nested->encode(encoder);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    UInt height = parameters.read_texture();
    Float scale = parameters.read_float();
    constexpr float step = 0x1p-12f;
    auto height_at = [&](Expr<float2> offset) {
      device::SurfaceInteraction at = it;
      at.uv = it.uv + offset;
      Float3 rgb = scene.evaluate_texture(height, at, swl).xyz();
      return dot(rgb, make_float3(0.2126f, 0.7152f, 0.0722f));
    };
    Float dh_du = (height_at(make_float2(step, 0.f)) - height_at(make_float2(-step, 0.f))) * (scale / (2.f * step));
    Float dh_dv = (height_at(make_float2(0.f, step)) - height_at(make_float2(0.f, -step))) * (scale / (2.f * step));
    // In the shading frame, where the shading normal is +z.
    Float3 dp_du = it.shading.to_local(it.dp_du), dp_dv = it.shading.to_local(it.dp_dv);
    Float3 normal = make_float3(0.f, 0.f, 1.f);
    Float3 du = dp_du + normal * (dh_du - dp_du.z), dv = dp_dv + normal * (dh_dv - dp_dv.z);
    Float3 n = cross(du, dv);
    n = ite(dot(it.shading.to_local(it.ng), n) < 0.f, -n, n);
    Float3 s, t, perturbed_n;
    perturbed_frame(_options.facing(n, it.wi_local()), du, s, t, perturbed_n);
    device::SurfaceInteraction perturbed = it;
    perturbed.shading.s = it.shading.to_world(s);
    perturbed.shading.t = it.shading.to_world(t);
    perturbed.shading.n = it.shading.to_world(perturbed_n);
    return std::make_unique<PerturbedFrameBSDF>(_nested->closure(parameters, perturbed, swl, scene), s, t,
                                                perturbed_n, _options.shadowing);
  }

private:
  const Material *_nested = nullptr;
  const Texture *_height = nullptr;
  float _scale = 1.f;
  PerturbationOptions _options;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "bumpmap", luisa::render::BumpMapMaterial)

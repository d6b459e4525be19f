//===- normalmap.cpp - shading normals from a texture ----------------------------===//
//
// Mitsuba's `normalmap`:
//
// | parameter | default | |
// |---|---|---|
// | normalmap | - | a texture whose RGB holds the shading normal in the shading frame as 0.5 (n + 1) (a bitmap with `raw` true, as Mitsuba requires) |
// | (nested bsdf) | - | the BSDF shaded in the perturbed frame |
// | flip_invalid_normals | true | mirror a normal wi sees from behind (perturbed_frame.h) |
// | use_shadowing_function | true | Estevez et al.'s shadowing of the bump terminator (perturbed_frame.h) |
//
// The perturbed frame: n = 2 rgb - 1 (normalised), s = dp_du made
// orthogonal to n, t = n x s, as in Mitsuba's NormalMap::frame; wo on
// opposite sides of the original and the perturbed surface sees no light
// (perturbed_frame.h).
//
//===----------------------------------------------------------------------===//

#include "perturbed_frame.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/scene.h"

namespace luisa::render {

using namespace luisa::compute;

class NormalMapMaterial final : public Material {
public:
  NormalMapMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    std::vector<const NodeDesc *> nested = props.nodes(NodeKind::BSDF);
    if (nested.size() != 1)
      props.error("normalmap takes one nested BSDF, not " + std::to_string(nested.size()));
    _nested = loader.load<Material>(*nested[0]);
    _normals = loader.load_texture(props, "normalmap", std::nullopt, SpectrumUsage::UNBOUNDED);
    _options = PerturbationOptions::from(props);
  }
  [[nodiscard]] uint32_t flags() const noexcept override { return _nested->flags(); }
  [[nodiscard]] std::string model() const override { return "normalmap" + _options.model_suffix() + "(" + _nested->model() + ")"; }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write_texture(_normals);
    _nested->encode(encoder);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    Float3 encoded = scene.evaluate_texture(parameters.read_texture(), it, swl).xyz();
    Float3 s, t, n;
    perturbed_frame(_options.facing(2.f * encoded - 1.f, it.wi_local()), it.shading.to_local(it.dp_du), s, t, n);
    device::SurfaceInteraction perturbed = it;
    perturbed.shading.s = it.shading.to_world(s);
    perturbed.shading.t = it.shading.to_world(t);
    perturbed.shading.n = it.shading.to_world(n);
    return std::make_unique<PerturbedFrameBSDF>(_nested->closure(parameters, perturbed, swl, scene), s, t, n,
                                                _options.shadowing);
  }

private:
  const Material *_nested = nullptr;
  const Texture *_normals = nullptr;
  PerturbationOptions _options;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(BSDF, "normalmap", luisa::render::NormalMapMaterial)

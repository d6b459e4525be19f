//===- scalar_parameter.cpp - scalar material parameters ------------------===//

#include "scalar_parameter.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/scene.h"
#include "luisa/render/base/texture.h"

namespace luisa::render {

ScalarParameter::ScalarParameter(SceneLoader &loader, const Properties &props,
                                 std::string_view name, std::optional<float> fallback,
                                 SpectrumUsage usage) {
  std::optional<float3> colour;
  if (fallback)
    colour = float3{*fallback, *fallback, *fallback};
  _texture = loader.load_texture(props, name, colour, usage);
}

void ScalarParameter::encode(ParameterEncoder &encoder) const {
  encoder.write_texture(_texture);
  encoder.write(_texture->is_constant() ? 0u : 1u);
}

namespace device {

Float read_scalar_parameter(ParameterReader &parameters, const DeviceScene &scene,
                            const SurfaceInteraction &it, const SampledWavelengths &swl) {
  Float3 v = scene.evaluate_texture(parameters.read_texture(), it, swl).xyz();
  Bool textured = parameters.read_uint() != 0u;
  return ite(textured, rgb_luminance(v), (v.x + v.y + v.z) * (1.f / 3.f));
}

Float rgb_luminance(Expr<float3> rgb) {
  return dot(rgb, make_float3(0.212671f, 0.715160f, 0.072169f));
}

} // namespace device
} // namespace luisa::render

//===- checkerboard.cpp - a procedural checkerboard ------------------------------===//
//
// Mitsuba's `checkerboard`: `color0` (0.4), `color1` (0.2), `to_uv`. A unit
// square of UV space holds 2 x 2 squares, color0 where both coordinates'
// fractions are on the same side of 1/2. The colours are constants here.
//
//===----------------------------------------------------------------------===//

#include "uv_transform.h"

#include "luisa/render/base/scene.h"
#include "luisa/render/base/texture.h"

namespace luisa::render {

using namespace luisa::compute;

class CheckerboardTexture final : public Texture {
public:
  CheckerboardTexture(SceneLoader &loader, const Properties &props)
      : Texture{props}, _color0{loader.load_color(props, "color0", float3{0.4f, 0.4f, 0.4f})},
        _color1{loader.load_color(props, "color1", float3{0.2f, 0.2f, 0.2f})},
        _uv{UvTransform::from(props)} {}

  [[nodiscard]] float3 average() const override {
    return float3{0.5f * (_color0.x + _color1.x), 0.5f * (_color0.y + _color1.y),
                  0.5f * (_color0.z + _color1.z)};
  }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write(_color0);
    encoder.write(_color1);
    _uv.encode(encoder);
  }
  Float4 evaluate(device::ParameterReader &parameters, const device::SurfaceInteraction &it,
                  const device::SampledWavelengths &, const device::DeviceScene &) const override {
    Float3 color0 = parameters.read_float3();
    Float3 color1 = parameters.read_float3();
    Float2 uv = UvTransform::apply(parameters, it.uv);
    Bool x = uv.x - floor(uv.x) > 0.5f, y = uv.y - floor(uv.y) > 0.5f;
    return make_float4(ite(x == y, color0, color1), 1.f);
  }

private:
  float3 _color0, _color1;
  UvTransform _uv;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(TEXTURE, "checkerboard", luisa::render::CheckerboardTexture)

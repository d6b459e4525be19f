//===- directionalarea.cpp - a shape emitting only along its normal ------------===//
//
// Mitsuba's `directionalarea`:
//
// | parameter | default | |
// |---|---|---|
// | radiance | 1 | emitted along the shape's normal only (a colour, spectrum or texture; not negative) |
//
// Nested in or referenced by a shape, which gives it its place (a
// `to_world` of its own is an error, as in Mitsuba). Its emission is a delta
// in direction: no ray from a camera or a BSDF sample meets it and no point
// can sample a direction towards it, so in Mitsuba's unidirectional
// integrators, and in ours (path, direct), it contributes nothing; only
// light tracing sees it (Mitsuba's sample_ray), which Luisa does not have.
// Its power for light selection is therefore 0, so that `power` never
// spends next-event samples on it.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/light.h"
#include "luisa/render/base/scene.h"

#include <cmath>

namespace luisa::render {

using namespace luisa::compute;

class DirectionalAreaLight final : public Light {
public:
  DirectionalAreaLight(SceneLoader &loader, const Properties &props)
      : Light{props}, _shape{loader.area_light_shape()} {
    if (!_shape)
      props.error("a 'directionalarea' emitter must be nested in or referenced by a <shape>");
    if (props.has("to_world"))
      props.error("to_world", "a 'directionalarea' emitter takes its place from its shape: "
                              "give the shape the to_world");
    _radiance = loader.load_texture(props, "radiance", float3{1.f, 1.f, 1.f}, SpectrumUsage::EMISSION);
    float3 average = _radiance->average();
    if (!(average.x >= 0.f && average.y >= 0.f && average.z >= 0.f) ||
        !std::isfinite(average.x + average.y + average.z))
      props.error("radiance", "a 'directionalarea' emitter's radiance must be finite and not negative");
  }

  /// Delta in direction: never hit, never sampled from a point.
  [[nodiscard]] bool is_delta() const noexcept override { return true; }
  [[nodiscard]] const Shape *shape() const noexcept override { return _shape; }
  [[nodiscard]] double power() const override { return 0.0; }
  void encode(ParameterEncoder &) const override {}
  device::LightSample sample(device::ParameterReader &, const device::SurfaceInteraction &ref,
                             Expr<float2>, const device::SampledWavelengths &,
                             const device::DeviceScene &) const override {
    device::LightSample result;
    result.wo = ref.shading.n;
    result.distance = Float{0.f};
    result.pdf = Float{0.f};
    result.L = make_float3(0.f);
    return result;
  }

private:
  const Shape *_shape;
  const Texture *_radiance = nullptr;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(EMITTER, "directionalarea", luisa::render::DirectionalAreaLight)

//===- point.cpp - an isotropic point light --------------------------------------===//
//
// Mitsuba's `point`: `intensity` (1; W/sr, a colour or spectrum), at
// `position` or at the origin of `to_world` (not both). A delta light:
// sampled by next-event estimation only.
//
//===----------------------------------------------------------------------===//

#include "positioned.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/light.h"
#include "luisa/render/base/scene.h"

#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

class PointLight final : public Light {
public:
  PointLight(SceneLoader &loader, const Properties &props) : Light{props} {
    if (props.has("position") && props.has("to_world"))
      props.error("position", "give either 'position' or 'to_world', not both");
    double3 p = props.get_point("position", double3{0.0, 0.0, 0.0});
    if (props.has("to_world"))
      p = props.get_transform("to_world").apply_point(double3{0.0, 0.0, 0.0});
    _position = float3{static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
    _intensity = loader.load_color(props, "intensity", float3{1.f, 1.f, 1.f}, SpectrumUsage::EMISSION);
    if (_intensity.x < 0.f || _intensity.y < 0.f || _intensity.z < 0.f)
      props.error("intensity", "a point light's intensity must not be negative");
  }

  [[nodiscard]] bool is_delta() const noexcept override { return true; }
  [[nodiscard]] double power() const override {
    return 4.0 * std::numbers::pi * luminance(double3{_intensity.x, _intensity.y, _intensity.z});
  }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write(_position);
    encoder.write(_intensity);
  }
  device::LightSample sample(device::ParameterReader &parameters,
                             const device::SurfaceInteraction &ref, Expr<float2>,
                             const device::SampledWavelengths &,
                             const device::DeviceScene &) const override {
    Float3 position = parameters.read_float3();
    Float3 intensity = parameters.read_float3();
    device::LightSample result = sample_towards(position, ref);
    result.L = intensity / (result.distance * result.distance);
    return result;
  }

private:
  float3 _position;
  float3 _intensity;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(EMITTER, "point", luisa::render::PointLight)

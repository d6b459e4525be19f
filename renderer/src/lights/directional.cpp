//===- directional.cpp - light from one direction at infinity ------------------===//
//
// Mitsuba's `directional`:
//
// | parameter | default | |
// |---|---|---|
// | irradiance | 1 | W/m^2 on a plane facing the light (a colour or spectrum; not negative) |
// | direction | - | the direction the light travels in (not zero); or |
// | to_world | identity | its +z is that direction (not both) |
//
// A delta light at infinity: sampled by next-event estimation only, shadow
// rays unbounded. Its power is the irradiance through the scene's bounding
// disk, pi r^2 E (Mitsuba's and pbrt's estimate).
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/light.h"
#include "luisa/render/base/scene.h"

#include <cmath>
#include <limits>
#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

class DirectionalLight final : public Light {
public:
  DirectionalLight(SceneLoader &loader, const Properties &props) : Light{props} {
    if (props.has("direction") && props.has("to_world"))
      props.error("direction", "give either 'direction' or 'to_world', not both");
    double3 d = props.has("direction")
                    ? props.get_vector("direction")
                    : props.get_transform("to_world", Transform{}).apply_vector(double3{0.0, 0.0, 1.0});
    double length = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    if (!(length > 0.0) || !std::isfinite(length))
      props.error(props.has("direction") ? "direction" : "to_world",
                  "a directional light's direction must not be zero");
    _direction = float3{float(d.x / length), float(d.y / length), float(d.z / length)};
    _irradiance = loader.load_color(props, "irradiance", float3{1.f, 1.f, 1.f}, SpectrumUsage::EMISSION);
    if (!(_irradiance.x >= 0.f && _irradiance.y >= 0.f && _irradiance.z >= 0.f) ||
        !std::isfinite(_irradiance.x + _irradiance.y + _irradiance.z))
      props.error("irradiance", "a directional light's irradiance must be finite and not negative");
  }

  [[nodiscard]] bool is_delta() const noexcept override { return true; }
  [[nodiscard]] double power() const override {
    double r = _bounds.radius;
    return std::numbers::pi * r * r * luminance(double3{_irradiance.x, _irradiance.y, _irradiance.z});
  }
  void encode(ParameterEncoder &encoder) const override {
    _bounds = encoder.context().scene_bounds();
    encoder.write(_direction);
    encoder.write(_irradiance);
  }
  device::LightSample sample(device::ParameterReader &parameters, const device::SurfaceInteraction &,
                             Expr<float2>, const device::SampledWavelengths &,
                             const device::DeviceScene &) const override {
    Float3 direction = parameters.read_float3();
    Float3 irradiance = parameters.read_float3();
    device::LightSample result;
    result.wo = -direction;
    result.distance = Float{std::numeric_limits<float>::infinity()};
    result.pdf = Float{1.f};
    result.L = irradiance;
    return result;
  }

private:
  float3 _direction;
  float3 _irradiance;
  /// Learnt when encoded (Mitsuba's set_scene), for power().
  mutable BoundingSphere _bounds;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(EMITTER, "directional", luisa::render::DirectionalLight)

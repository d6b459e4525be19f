//===- spot.cpp - a spot light ---------------------------------------------------===//
//
// Mitsuba's `spot`:
//
// | parameter | default | |
// |---|---|---|
// | intensity | 1 | W/sr at the centre of the beam (a colour or spectrum; not negative) |
// | cutoff_angle | 20 | degrees from the axis where the light ends (0 < cutoff <= 90) |
// | beam_width | 3/4 cutoff_angle | degrees from the axis where the fall-off begins (0 <= beam_width <= cutoff) |
// | texture | none | a texture projected over the cone: uv = 0.5 + 0.5 (x, y) / (z tan cutoff) in the light's frame |
// | to_world | identity | the light sits at its origin and shines along its +z |
//
// Inside beam_width the intensity is full; from there it falls linearly in
// the angle to zero at cutoff_angle, as Mitsuba's falloff_curve. A delta
// light: sampled by next-event estimation only.
//
//===----------------------------------------------------------------------===//

#include "positioned.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/light.h"
#include "luisa/render/base/scene.h"

#include <cmath>
#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

class SpotLight final : public Light {
public:
  SpotLight(SceneLoader &loader, const Properties &props) : Light{props} {
    _intensity = loader.load_color(props, "intensity", float3{1.f, 1.f, 1.f}, SpectrumUsage::EMISSION);
    if (!(_intensity.x >= 0.f && _intensity.y >= 0.f && _intensity.z >= 0.f) ||
        !std::isfinite(_intensity.x + _intensity.y + _intensity.z))
      props.error("intensity", "a spot light's intensity must be finite and not negative");
    double cutoff = props.get_float("cutoff_angle", 20.0);
    if (!(cutoff > 0.0 && cutoff <= 90.0))
      props.error("cutoff_angle", "a spot light's cutoff_angle must lie in (0, 90] degrees");
    double beam = props.get_float("beam_width", 0.75 * cutoff);
    if (!(beam >= 0.0 && beam <= cutoff))
      props.error("beam_width", "a spot light's beam_width must lie in [0, cutoff_angle]");
    _cutoff = static_cast<float>(cutoff * std::numbers::pi / 180.0);
    _beam = static_cast<float>(beam * std::numbers::pi / 180.0);
    if (props.has("texture"))
      _texture = loader.load_texture(props, "texture", std::nullopt);
    Transform to_world = props.get_transform("to_world", Transform{});
    double3 p = to_world.apply_point(double3{0.0, 0.0, 0.0});
    _position = float3{float(p.x), float(p.y), float(p.z)};
    // World to the light's frame (normalised per lookup, so that a scale in
    // to_world does not matter).
    _to_local = to_local_columns(to_world);
  }

  [[nodiscard]] bool is_delta() const noexcept override { return true; }
  [[nodiscard]] std::string model() const override { return _texture ? "spot(textured)" : "spot"; }
  [[nodiscard]] double power() const override {
    // The integral of the fall-off over the sphere: the full cone to
    // beam_width and the linear ramp beyond, integrated numerically.
    double solid_angle = 2.0 * std::numbers::pi * (1.0 - std::cos(double(_beam)));
    constexpr int steps = 64;
    double width = double(_cutoff) - double(_beam);
    for (int i = 0; i < steps && width > 0.0; ++i) {
      double theta = double(_beam) + (i + 0.5) * width / steps;
      solid_angle += 2.0 * std::numbers::pi * std::sin(theta) * (double(_cutoff) - theta) / width * width / steps;
    }
    return solid_angle * luminance(double3{_intensity.x, _intensity.y, _intensity.z});
  }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write(_position);
    encoder.write(_intensity);
    for (const float3 &column : _to_local)
      encoder.write(column);
    encoder.write(std::cos(_cutoff));
    encoder.write(std::cos(_beam));
    encoder.write(_cutoff);
    encoder.write(_cutoff > _beam ? 1.f / (_cutoff - _beam) : 0.f);
    encoder.write(std::tan(_cutoff));
    if (_texture)
      encoder.write_texture(_texture);
  }
  device::LightSample sample(device::ParameterReader &parameters,
                             const device::SurfaceInteraction &ref, Expr<float2>,
                             const device::SampledWavelengths &swl,
                             const device::DeviceScene &scene) const override {
    Float3 position = parameters.read_float3();
    Float3 intensity = parameters.read_float3();
    Float3 column0 = parameters.read_float3();
    Float3 column1 = parameters.read_float3();
    Float3 column2 = parameters.read_float3();
    Float cos_cutoff = parameters.read_float();
    Float cos_beam = parameters.read_float();
    Float cutoff = parameters.read_float();
    Float inv_transition = parameters.read_float();
    Float uv_factor = parameters.read_float();
    device::LightSample result = sample_towards(position, ref);
    Float distance_squared = result.distance * result.distance;
    // The direction leaving the light towards the receiver, in its frame.
    Float3 leaving = -result.wo;
    Float3 local = normalize(leaving.x * column0 + leaving.y * column1 + leaving.z * column2);
    Float cos_theta = local.z;
    Float3 value = intensity;
    if (_texture) {
      device::SurfaceInteraction at = ref;
      Float z = max(local.z, 1e-6f);
      at.uv = make_float2(0.5f + 0.5f * local.x / (z * uv_factor), 0.5f + 0.5f * local.y / (z * uv_factor));
      value *= scene.evaluate_texture(parameters.read_texture(), at, swl).xyz();
    }
    Float ramp = clamp((cutoff - acos(clamp(cos_theta, -1.f, 1.f))) * inv_transition, 0.f, 1.f);
    Float falloff = ite(cos_theta >= cos_beam, 1.f, ramp);
    falloff = ite(cos_theta > cos_cutoff, falloff, 0.f);
    result.L = value * falloff / max(distance_squared, 1e-20f);
    return result;
  }

private:
  float3 _position;
  float3 _intensity;
  std::array<float3, 3> _to_local;
  float _cutoff = 0.f, _beam = 0.f;
  const Texture *_texture = nullptr;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(EMITTER, "spot", luisa::render::SpotLight)

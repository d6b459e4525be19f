//===- projector.cpp - a textured light projected through a pinhole ---------===//
//
// Mitsuba's `projector`:
//
// | parameter | default | |
// |---|---|---|
// | irradiance | 1 | the projected image (a texture; its resolution sets the aspect ratio) |
// | scale | 1 | a factor on it |
// | fov, fov_axis, focal_length | - | the field of view, as the perspective sensor's (x by default) |
// | to_world | identity | the projector sits at its origin and looks along +z (no scale) |
//
// The reciprocal of the perspective camera: a receiver at p (the light's
// frame) sees the texel at uv = (0.5 - 0.5 x / (z tan(fov_x / 2)),
// 0.5 - 0.5 aspect y / (z tan(fov_x / 2))) with radiance
// pi scale irradiance(uv) / (z^2 cos theta), cos theta = z / |p|, zero
// outside [0, 1]^2 or behind (Mitsuba's sample_direction). A delta light:
// sampled by next-event estimation only.
//
//===----------------------------------------------------------------------===//

#include "positioned.h"
#include "../cameras/projective.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/light.h"
#include "luisa/render/base/scene.h"

#include <cmath>
#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

class ProjectorLight final : public Light {
public:
  ProjectorLight(SceneLoader &loader, const Properties &props) : Light{props} {
    _irradiance = loader.load_texture(props, "irradiance", float3{1.f, 1.f, 1.f}, SpectrumUsage::EMISSION);
    float3 average = _irradiance->average();
    if (_irradiance->is_constant() && !(average.x >= 0.f && average.y >= 0.f && average.z >= 0.f))
      props.error("irradiance", "a projector's irradiance must not be negative");
    _scale = static_cast<float>(props.get_float("scale", 1.0));
    if (!(_scale >= 0.f) || !std::isfinite(_scale))
      props.error("scale", "a projector's scale must be finite and not negative");
    uint2 size = _irradiance->resolution();
    _aspect = static_cast<float>(double(size.x) / double(size.y));
    double fov_x = horizontal_fov(props, _aspect);
    _tan_half_fov = static_cast<float>(std::tan(0.5 * fov_x * std::numbers::pi / 180.0));
    Transform to_world = props.get_transform("to_world", Transform{});
    check_no_scale(props, to_world);
    double3 p = to_world.apply_point(double3{0.0, 0.0, 0.0});
    _position = float3{float(p.x), float(p.y), float(p.z)};
    _to_local = to_local_columns(to_world);
  }

  [[nodiscard]] bool is_delta() const noexcept override { return true; }
  [[nodiscard]] double power() const override {
    // pi scale irradiance over the image rectangle at z = 1, whose area is
    // 4 tan^2(fov_x / 2) / aspect (Mitsuba's m_sensor_area).
    float3 a = _irradiance->average();
    double area = 4.0 * double(_tan_half_fov) * double(_tan_half_fov) / double(_aspect);
    return std::numbers::pi * double(_scale) * area * luminance(double3{a.x, a.y, a.z});
  }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write(_position);
    for (const float3 &column : _to_local)
      encoder.write(column);
    encoder.write(_scale * std::numbers::pi_v<float>);
    encoder.write(0.5f / _tan_half_fov);
    encoder.write(0.5f * _aspect / _tan_half_fov);
    encoder.write_texture(_irradiance);
  }
  device::LightSample sample(device::ParameterReader &parameters,
                             const device::SurfaceInteraction &ref, Expr<float2>,
                             const device::SampledWavelengths &swl,
                             const device::DeviceScene &scene) const override {
    Float3 position = parameters.read_float3();
    Float3 column0 = parameters.read_float3();
    Float3 column1 = parameters.read_float3();
    Float3 column2 = parameters.read_float3();
    Float scale = parameters.read_float();
    Float u_factor = parameters.read_float();
    Float v_factor = parameters.read_float();
    UInt texture = parameters.read_texture();
    device::LightSample result = sample_towards(position, ref);
    Float distance = result.distance;
    Float3 leaving = -result.wo * distance;
    Float3 local = leaving.x * column0 + leaving.y * column1 + leaving.z * column2;
    Float z = max(local.z, 1e-20f);
    Float2 uv = make_float2(0.5f - u_factor * local.x / z, 0.5f - v_factor * local.y / z);
    Bool inside = (local.z > 0.f) & all(uv >= 0.f) & all(uv <= 1.f);
    device::SurfaceInteraction at = ref;
    at.uv = uv;
    Float3 value = make_float3(0.f);
    $if (inside) {
      Float cos_theta = z / max(distance, 1e-20f);
      value = scene.evaluate_texture(texture, at, swl).xyz() * scale / (z * z * cos_theta);
    };
    result.L = value;
    return result;
  }

private:
  const Texture *_irradiance = nullptr;
  float _scale = 1.f, _aspect = 1.f, _tan_half_fov = 1.f;
  float3 _position;
  std::array<float3, 3> _to_local;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(EMITTER, "projector", luisa::render::ProjectorLight)

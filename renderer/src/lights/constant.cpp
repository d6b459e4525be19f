//===- constant.cpp - a uniform environment ----------------------------------===//
//
// Mitsuba's `constant`:
//
// | parameter | default | |
// |---|---|---|
// | radiance | 1 | the radiance arriving from every direction: an <rgb>, a <spectrum> (emission: a constant spectrum becomes XYZ (1, 1, 1)) or a constant texture; not spatially varying, not negative |
//
// An environment emitter: every ray that leaves the scene sees `radiance`.
// Next-event estimation samples the sphere of directions uniformly (pdf
// 1 / 4 pi), as Mitsuba's sample_direction does. Its power is that of
// radiance L arriving at the scene's bounding sphere of radius r from every
// direction: 4 pi * pi r^2 * L (pbrt's UniformInfiniteLight::Phi, and the
// mean weight of Mitsuba's sample_ray).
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

class ConstantEnvironment final : public Light {
public:
  ConstantEnvironment(SceneLoader &loader, const Properties &props) : Light{props} {
    const Texture *radiance =
        loader.load_texture(props, "radiance", float3{1.f, 1.f, 1.f}, SpectrumUsage::EMISSION);
    // Mitsuba: "Expected a non-spatially varying radiance spectra!"
    const auto *constant = dynamic_cast<const ConstantTexture *>(radiance);
    if (!constant)
      props.error("radiance", "a 'constant' emitter's radiance must not vary spatially (a " +
                                  radiance->plugin() + " texture was given)");
    _radiance = constant->value();
    if (!(_radiance.x >= 0.f && _radiance.y >= 0.f && _radiance.z >= 0.f) ||
        !std::isfinite(_radiance.x + _radiance.y + _radiance.z))
      props.error("radiance", "a 'constant' emitter's radiance must be finite and not negative");
  }

  [[nodiscard]] bool is_delta() const noexcept override { return false; }
  [[nodiscard]] bool is_environment() const noexcept override { return true; }
  [[nodiscard]] double power() const override {
    double r = _bounds.radius;
    return 4.0 * std::numbers::pi * (std::numbers::pi * r * r) *
           luminance(double3{_radiance.x, _radiance.y, _radiance.z});
  }
  void encode(ParameterEncoder &encoder) const override {
    _bounds = encoder.context().scene_bounds();
    encoder.write(_radiance);
  }

  device::LightSample sample(device::ParameterReader &parameters, const device::SurfaceInteraction &,
                             Expr<float2> u, const device::SampledWavelengths &,
                             const device::DeviceScene &) const override {
    Float3 radiance = parameters.read_float3();
    // Uniform on the sphere (Mitsuba's square_to_uniform_sphere).
    Float z = 1.f - 2.f * u.y;
    Float r = sqrt(max(1.f - z * z, 0.f));
    Float phi = 2.f * std::numbers::pi_v<float> * u.x;
    device::LightSample s;
    s.wo = make_float3(r * cos(phi), r * sin(phi), z);
    s.pdf = Float{inv_four_pi};
    s.distance = Float{std::numeric_limits<float>::infinity()};
    s.L = radiance;
    return s;
  }

  Float3 evaluate_direction(device::ParameterReader &parameters, Expr<float3>,
                            const device::SampledWavelengths &,
                            const device::DeviceScene &) const override {
    return parameters.read_float3();
  }
  Float pdf_direction(device::ParameterReader &, Expr<float3>,
                      const device::DeviceScene &) const override {
    return Float{inv_four_pi};
  }

private:
  static constexpr float inv_four_pi = 0.25f * std::numbers::inv_pi_v<float>;
  float3 _radiance;
  /// Learnt when encoded (Mitsuba's set_scene), for power().
  mutable BoundingSphere _bounds;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(EMITTER, "constant", luisa::render::ConstantEnvironment)

//===- scalar_parameter.h - scalar material parameters ---------*- C++ -*-===//
//
// A scalar parameter of a material (a roughness, a weight, an opacity) may
// be a number, a colour or a texture; kernels read it as Mitsuba's
// Texture::eval_1 does: a constant colour's mean, a texture's luminance.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/interaction.h"
#include "luisa/render/base/parameters.h"
#include "luisa/render/base/spectrum.h"

#include <optional>
#include <string_view>

namespace luisa::render {

class Properties;
class SceneLoader;
class Texture;

/// A scalar parameter, loaded with `fallback` where absent (an error where
/// there is none).
class ScalarParameter {
public:
  ScalarParameter() = default;
  ScalarParameter(SceneLoader &loader, const Properties &props, std::string_view name,
                  std::optional<float> fallback, SpectrumUsage usage = SpectrumUsage::ALBEDO);
  [[nodiscard]] const Texture *texture() const noexcept { return _texture; }
  void encode(ParameterEncoder &encoder) const;

private:
  const Texture *_texture = nullptr;
};

namespace device {

using namespace luisa::compute;

class DeviceScene;
class SampledWavelengths;

/// Reads what ScalarParameter::encode wrote.
[[nodiscard]] Float read_scalar_parameter(ParameterReader &parameters, const DeviceScene &scene,
                                          const SurfaceInteraction &it,
                                          const SampledWavelengths &swl);

/// The scalar parameters of a closure whose model leaves some out, in the
/// order they were encoded: `next(present)` reads the next one where the
/// model has it and is 0 where it does not (nothing was encoded for it).
class OptionalScalars {
public:
  OptionalScalars(ParameterReader &parameters, const DeviceScene &scene, const SurfaceInteraction &it,
                  const SampledWavelengths &swl) noexcept
      : _parameters{&parameters}, _scene{&scene}, _it{&it}, _swl{&swl} {}
  [[nodiscard]] Float next(bool present = true) const {
    if (!present)
      return 0.f;
    return read_scalar_parameter(*_parameters, *_scene, *_it, *_swl);
  }

private:
  ParameterReader *_parameters;
  const DeviceScene *_scene;
  const SurfaceInteraction *_it;
  const SampledWavelengths *_swl;
};

/// Mitsuba's luminance of a linear sRGB colour.
[[nodiscard]] Float rgb_luminance(Expr<float3> rgb);

} // namespace device
} // namespace luisa::render

//===- texture.h - spatially varying parameters -----------------*- C++ -*-===//
//
// Any colour or scalar parameter of a plugin is a Texture: a constant (what
// <rgb>, <spectrum> and <float> properties become) or a texture plugin
// (<texture type="bitmap">, "checkerboard"). Textures are evaluated in
// kernels by their index in the scene's texture table (DeviceScene::
// evaluate_texture), dispatched over the texture models the scene uses.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/interaction.h"
#include "luisa/render/base/parameters.h"
#include "luisa/render/base/spectrum.h"

#include <string>

namespace luisa::render {

namespace device {
class DeviceScene;
}

class Texture : public SceneNode {
public:
  using SceneNode::SceneNode;

  /// Textures of one model share kernel code.
  [[nodiscard]] virtual std::string model() const { return plugin(); }
  [[nodiscard]] virtual bool is_constant() const noexcept { return false; }
  /// The mean over the texture's domain (light power estimates, AOVs).
  [[nodiscard]] virtual float3 average() const = 0;
  /// Texels across and down (1 x 1 for what is not an image): a
  /// projector's aspect ratio, as Mitsuba's Texture::resolution.
  [[nodiscard]] virtual uint2 resolution() const { return uint2{1u, 1u}; }
  virtual void encode(ParameterEncoder &encoder) const = 0;
  /// In a kernel: the value at `it` (rgb; w is alpha or 1).
  [[nodiscard]] virtual compute::Float4 evaluate(device::ParameterReader &parameters,
                                                 const device::SurfaceInteraction &it,
                                                 const device::SampledWavelengths &swl,
                                                 const device::DeviceScene &scene) const = 0;
};

/// A constant colour or value: what scene-file colours become.
class ConstantTexture final : public Texture {
public:
  ConstantTexture(const Properties &props, float3 value)
      : Texture{props}, _value{value} {}
  [[nodiscard]] std::string model() const override { return "constant"; }
  [[nodiscard]] bool is_constant() const noexcept override { return true; }
  [[nodiscard]] float3 average() const override { return _value; }
  [[nodiscard]] float3 value() const noexcept { return _value; }
  void encode(ParameterEncoder &encoder) const override { encoder.write(_value); }
  [[nodiscard]] compute::Float4 evaluate(device::ParameterReader &parameters,
                                         const device::SurfaceInteraction &,
                                         const device::SampledWavelengths &,
                                         const device::DeviceScene &) const override {
    compute::Float3 v = parameters.read_float3();
    return compute::make_float4(v, 1.f);
  }

private:
  float3 _value;
};

} // namespace luisa::render

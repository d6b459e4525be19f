//===- light.h - emitters ---------------------------------------*- C++ -*-===//
//
// Mitsuba's `emitter` plugins. A light samples a direction from a receiving
// point (next-event estimation); lights that rays can hit (area lights)
// also evaluate their emission at a hit and the pdf with which sampling
// would have chosen that point, for multiple importance sampling.
// Environment emitters (constant, envmap) are at infinity: rays that leave
// the scene see them, by direction; a scene has at most one, as in Mitsuba.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/interaction.h"
#include "luisa/render/base/parameters.h"
#include "luisa/render/base/spectrum.h"

#include <string>

namespace luisa::render {

class Shape;

namespace device {

class DeviceScene;

struct LightSample {
  /// Radiance arriving from the light (before visibility and the pdf).
  Float3 L;
  /// World direction from the receiving point to the light.
  Float3 wo;
  /// Solid-angle pdf of the direction (1 for delta lights).
  Float pdf;
  /// Distance to the sampled point (infinity for directions at infinity).
  Float distance;
  /// Whether the light is a delta light (no MIS with BSDF sampling); set
  /// by the device scene.
  Bool delta;
};

} // namespace device

class Light : public SceneNode {
public:
  using SceneNode::SceneNode;

  [[nodiscard]] virtual std::string model() const { return plugin(); }
  /// Point, spot and directional lights: sampled only, never hit.
  [[nodiscard]] virtual bool is_delta() const noexcept = 0;
  /// The shape an area light sits on (null for other lights).
  [[nodiscard]] virtual const Shape *shape() const noexcept { return nullptr; }
  /// Constant and envmap: at infinity, seen by escaped rays (never hit).
  [[nodiscard]] virtual bool is_environment() const noexcept { return false; }
  /// An estimate of the emitted power (light selection by power). An
  /// environment's depends on the scene's bounding sphere, which it learns
  /// when it is encoded (Mitsuba's set_scene): valid after encode().
  [[nodiscard]] virtual double power() const = 0;
  virtual void encode(ParameterEncoder &encoder) const = 0;

  /// In a kernel: a direction from `ref` towards the light.
  [[nodiscard]] virtual device::LightSample sample(device::ParameterReader &parameters,
                                                   const device::SurfaceInteraction &ref,
                                                   compute::Expr<float2> u,
                                                   const device::SampledWavelengths &swl,
                                                   const device::DeviceScene &scene) const = 0;
  /// In a kernel, for lights rays can hit: the radiance leaving
  /// `on_light` towards its `wi`.
  [[nodiscard]] virtual compute::Float3 evaluate(device::ParameterReader &parameters,
                                                 const device::SurfaceInteraction &on_light,
                                                 const device::SampledWavelengths &swl,
                                                 const device::DeviceScene &scene) const;
  /// The solid-angle pdf with which `sample` from `ref_p` picks `on_light`.
  [[nodiscard]] virtual compute::Float pdf(device::ParameterReader &parameters,
                                           const device::SurfaceInteraction &on_light,
                                           compute::Expr<float3> ref_p,
                                           const device::DeviceScene &scene) const;
  /// In a kernel, for environment emitters: the radiance arriving from the
  /// world direction `direction` (unit, pointing away from the scene).
  [[nodiscard]] virtual compute::Float3 evaluate_direction(device::ParameterReader &parameters,
                                                           compute::Expr<float3> direction,
                                                           const device::SampledWavelengths &swl,
                                                           const device::DeviceScene &scene) const {
    return compute::make_float3(0.f);
  }
  /// The solid-angle pdf with which `sample` picks `direction` (from any
  /// point: an environment's samples do not depend on it).
  [[nodiscard]] virtual compute::Float pdf_direction(device::ParameterReader &parameters,
                                                     compute::Expr<float3> direction,
                                                     const device::DeviceScene &scene) const {
    return compute::Float{0.f};
  }
};

} // namespace luisa::render

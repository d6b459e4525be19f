//===- device_scene.h - what kernels see of the scene ------------*- C++ -*-===//
//
// The scene as plugins and integrators use it while a kernel is recorded:
// ray queries returning surface interactions, the materials' BSDFs, light
// selection and sampling, textures and shape sampling. The pipeline
// implements it over the device scene (accel, instance records, parameter
// words, bindless arrays); which models exist is fixed when the kernel is
// recorded, so every dispatch below is over the models the scene uses.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/interaction.h"
#include "luisa/render/base/light.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/spectrum.h"

#include <luisa/dsl/rtx.h>

#include <functional>

namespace luisa::render::device {

/// A point sampled on a shape, uniformly by area.
struct ShapeSample {
  Float3 p;
  Float3 n; // the shading normal (flipped with the shape)
  Float2 uv;
  Float pdf; // per unit area
  UInt primitive;      // a mesh's triangle (0 on analytic shapes)
  Float2 barycentrics; // (b1, b2) in it
};

/// How a surface point moves from one pixel to the next (DeviceScene::
/// position_differentials): towards the points seen one pixel across and
/// one pixel down.
struct PositionDifferentials {
  Float3 dp_dx, dp_dy;
};

struct EmitterSample {
  LightSample sample;
  /// Whether the shadow ray reached the light.
  Bool visible;
};

class DeviceScene {
public:
  virtual ~DeviceScene() = default;

  /// The closest hit along `ray`; `it` is filled where the result is true.
  [[nodiscard]] virtual Bool intersect(Expr<Ray> ray, SurfaceInteraction &it) const = 0;
  /// A ray leaving `it` in direction `wo`, offset so it does not hit it again.
  [[nodiscard]] virtual Var<Ray> spawn_ray(const SurfaceInteraction &it,
                                           Expr<float3> wo) const = 0;
  /// Whether anything blocks the segment from `it` along `wo` for `distance`.
  [[nodiscard]] virtual Bool occluded(const SurfaceInteraction &it, Expr<float3> wo,
                                      Expr<float> distance) const = 0;

  /// Runs `f` with the BSDF of `it`'s material (dispatched over the models
  /// the scene uses); never called where `it` has no material.
  virtual void with_bsdf(const SurfaceInteraction &it, const SampledWavelengths &swl,
                         const std::function<void(const BSDF &)> &f) const = 0;

  [[nodiscard]] virtual uint32_t light_count() const noexcept = 0;
  /// Whether some light is not delta (then BSDF-sampled rays can find
  /// light, and MIS is needed), and whether rays can hit lights.
  [[nodiscard]] virtual bool has_non_delta_lights() const noexcept = 0;
  /// Chooses a light by `u_select`, samples it from `it`, and traces the
  /// shadow ray; `sample.pdf` includes the selection probability.
  [[nodiscard]] virtual EmitterSample sample_emitter(const SurfaceInteraction &it,
                                                     Expr<float> u_select, Expr<float2> u,
                                                     const SampledWavelengths &swl) const = 0;
  /// The radiance a hit emitter `it` sends towards `it.wi`.
  [[nodiscard]] virtual Float3 emission(const SurfaceInteraction &it,
                                        const SampledWavelengths &swl) const = 0;
  /// The pdf (solid angle, with selection) that sample_emitter from `ref_p`
  /// had of choosing the point `it` on a light.
  [[nodiscard]] virtual Float emitter_pdf(const SurfaceInteraction &it,
                                          Expr<float3> ref_p) const = 0;

  /// Whether the scene has an environment emitter (constant, envmap; at
  /// most one). Without one, integrators record no environment code.
  [[nodiscard]] virtual bool has_environment() const noexcept = 0;
  /// The radiance the environment sends along -`direction` (what a ray
  /// leaving the scene in `direction` sees); only where has_environment().
  [[nodiscard]] virtual Float3 environment(Expr<float3> direction,
                                           const SampledWavelengths &swl) const = 0;
  /// The pdf (solid angle, with selection) that sample_emitter had of
  /// choosing `direction` on the environment; only where has_environment().
  [[nodiscard]] virtual Float environment_pdf(Expr<float3> direction) const = 0;

  [[nodiscard]] virtual Float4 evaluate_texture(Expr<uint> texture, const SurfaceInteraction &it,
                                                const SampledWavelengths &swl) const = 0;
  /// Samples the image in bindless slot `slot` (with the sampler it was
  /// given) at `uv`, (0, 0) being the top left of the image.
  [[nodiscard]] virtual Float4 sample_image(Expr<uint> slot, Expr<float2> uv) const = 0;
  /// Samples mip level `level` (fractional: a blend of the two levels around
  /// it where the slot's filter is linear) of an image made with mip levels.
  [[nodiscard]] virtual Float4 sample_image(Expr<uint> slot, Expr<float2> uv,
                                            Expr<float> level) const = 0;
  /// pbrt-v4's approximation of a pixel's footprint at the point `p` of a
  /// surface with normal `n` (Camera::Approximate_dp_dxy), used at every
  /// path vertex: the rays one pixel across and one down from the camera's
  /// ray through `p` (Camera::pixel_step), met with the tangent plane, scaled
  /// by max(1/8, 1/sqrt(spp)) as the pixel filter averages the rest.
  [[nodiscard]] virtual PositionDifferentials position_differentials(Expr<float3> p,
                                                                     Expr<float3> n) const = 0;
  /// The texel `texel` (column, row from the top) of the image in `slot`.
  [[nodiscard]] virtual Float4 read_image(Expr<uint> slot, Expr<uint2> texel) const = 0;
  /// Word `index` of the buffer in bindless slot `slot` (EncoderContext::buffer_slot).
  [[nodiscard]] virtual UInt read_word(Expr<uint> slot, Expr<uint> index) const = 0;
  /// A point on accel instance `instance`, uniform by area.
  [[nodiscard]] virtual ShapeSample sample_shape(Expr<uint> instance, Expr<float2> u) const = 0;
  /// The surface area of accel instance `instance` (world space).
  [[nodiscard]] virtual Float shape_area(Expr<uint> instance) const = 0;
};

} // namespace luisa::render::device

//===- camera.h - sensors ----------------------------------------*- C++ -*-===//
//
// Mitsuba's sensors: a to_world transform (camera space looks along +z with
// +y up and +x to the left of the image), the film and sampler they hold, and
// ray generation from a film position. Film positions are in [0, 1]^2 over
// the whole film, x to the right and y down.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/film.h"
#include "luisa/render/base/sampler.h"

#include <luisa/dsl/rtx.h>

namespace luisa::render {

namespace device {
struct CameraRay {
  compute::Var<compute::Ray> ray;
  compute::Float weight;
};
} // namespace device

class Camera : public SceneNode {
public:
  Camera(SceneLoader &loader, const Properties &props);

  [[nodiscard]] Film *film() const noexcept { return _film; }
  [[nodiscard]] Sampler *sampler() const noexcept { return _sampler; }
  [[nodiscard]] const Transform &to_world() const noexcept { return _to_world; }
  [[nodiscard]] float near_clip() const noexcept { return _near_clip; }
  [[nodiscard]] float far_clip() const noexcept { return _far_clip; }
  /// How the ray through one pixel differs from the ray through the next, at
  /// the image centre (pbrt-v4's camera ray differentials): its origin moves
  /// by `origin` world units and its direction by `direction` (the tangent
  /// of the angle). Texture filtering sizes its footprints by it.
  struct PixelStep {
    float origin = 0.f;
    float direction = 0.f;
  };
  [[nodiscard]] virtual PixelStep pixel_step() const noexcept = 0;
  /// Whether ray generation takes the second 2-D sample (a lens).
  [[nodiscard]] virtual bool needs_aperture_sample() const noexcept { return false; }
  /// One line for --explain.
  [[nodiscard]] virtual std::string describe() const = 0;

  /// In a kernel: the ray through `film_position` (and `aperture` on the
  /// lens), in world space, with its importance weight.
  [[nodiscard]] virtual device::CameraRay generate_ray(compute::Expr<float2> film_position,
                                                       compute::Expr<float2> aperture) const = 0;

private:
  Film *_film = nullptr;
  Sampler *_sampler = nullptr;
  Transform _to_world;
  float _near_clip, _far_clip;
};

} // namespace luisa::render

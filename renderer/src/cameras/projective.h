//===- projective.h - what perspective and thin-lens sensors share -*- C++ -*-===//
#pragma once

#include "luisa/render/base/camera.h"
#include "luisa/render/base/scene.h"

namespace luisa::render {

/// Mitsuba's parse_fov: the horizontal field of view in degrees from `fov`
/// and `fov_axis` (x, y, diagonal, smaller, larger) or `focal_length`
/// ("50mm", 35 mm film equivalent, measured on the diagonal).
[[nodiscard]] double horizontal_fov(const Properties &props, double aspect);
/// Mitsuba forbids scale in the to_world of a perspective sensor or a projector.
void check_no_scale(const Properties &props, const Transform &to_world);

/// The change per pixel of the direction tan(angle) of a pinhole with
/// horizontal field of view `fov_x` degrees.
[[nodiscard]] float pinhole_pixel_step(double fov_x, uint2 film_size);
/// In a kernel: the unit camera-space direction through film position `f`
/// ([0, 1]^2, x right, y down) of a pinhole with horizontal field of view
/// `fov_x` degrees (camera +x is the image's left, +y up, +z forward).
[[nodiscard]] compute::Float3 pinhole_direction(compute::Expr<float2> f, double fov_x, uint2 film_size);

} // namespace luisa::render

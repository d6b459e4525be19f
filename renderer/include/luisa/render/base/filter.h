//===- filter.h - pixel reconstruction filters ------------------*- C++ -*-===//
//
// Mitsuba's `rfilter` plugins: separable filters of a radius in pixels. The
// film splats every sample to the pixels within the radius with weight
// f(dx) f(dy) and divides each pixel by its sum of weights, as Mitsuba's
// ImageBlock does (so an image filtered here compares with Mitsuba's).
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/scene_node.h"

#include <luisa/dsl/syntax.h>

namespace luisa::render {

class SceneLoader;

class Filter : public SceneNode {
public:
  using SceneNode::SceneNode;
  /// Half the support, in pixels.
  [[nodiscard]] virtual float radius() const noexcept = 0;
  /// The 1-D filter at offset `x` (pixels), on the host.
  [[nodiscard]] virtual double evaluate(double x) const noexcept = 0;
  /// The same in a kernel.
  [[nodiscard]] virtual compute::Float evaluate(compute::Expr<float> x) const = 0;
  /// Whether a sample only reaches its own pixel (the box of radius 0.5):
  /// the film then adds without atomics.
  [[nodiscard]] bool is_pixel_box() const noexcept;
};

} // namespace luisa::render

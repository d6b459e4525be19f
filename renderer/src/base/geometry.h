//===- geometry.h - surface interactions and area sampling per geometry -*- C++ -*-===//
//
// Kernel code of the four geometry kinds an accel instance can be: what a
// hit means (position, normals, UV) and how to pick a point uniformly by
// area. Private to the pipeline; the instance's record says which kind.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "device_records.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/shape.h"

#include <luisa/dsl/bindless.h>
#include <luisa/runtime/bindless.h>

#include <memory>

namespace luisa::render::device {

class GeometryModel {
public:
  virtual ~GeometryModel() = default;
  [[nodiscard]] virtual GeometryKind kind() const noexcept = 0;
  /// Fills `it` (all but wi, material and light) from a hit of `ray`.
  virtual void interaction(const compute::BindlessArray &heap, const Var<InstanceRecord> &record,
                           const Var<TriangleHit> &hit, const Var<Ray> &ray,
                           SurfaceInteraction &it) const = 0;
  [[nodiscard]] virtual ShapeSample sample(const compute::BindlessArray &heap,
                                           const Var<InstanceRecord> &record,
                                           Expr<float2> u) const = 0;
  [[nodiscard]] static std::unique_ptr<GeometryModel> create(GeometryKind kind);
};

} // namespace luisa::render::device

namespace luisa::render {

/// Why an analytic shape's transform cannot be sampled uniformly by area
/// (empty when it can).
[[nodiscard]] std::string analytic_transform_problem(GeometryKind kind, const Transform &t);

} // namespace luisa::render

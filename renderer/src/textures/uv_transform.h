//===- uv_transform.h - the to_uv transform of textures ---------*- C++ -*-===//
#pragma once

#include "luisa/render/base/parameters.h"
#include "luisa/render/base/scene_node.h"

namespace luisa::render {

/// Mitsuba's `to_uv`: an affine map of the plane, given as a <transform>
/// whose x and y rows and columns are used (translate, scale, rotate about z).
struct UvTransform {
  float2 row0{1.f, 0.f}, row1{0.f, 1.f}, offset{0.f, 0.f};

  [[nodiscard]] static UvTransform from(const Properties &props) {
    UvTransform t;
    if (!props.has("to_uv"))
      return t;
    Transform m = props.get_transform("to_uv");
    t.row0 = float2{static_cast<float>(m(0, 0)), static_cast<float>(m(0, 1))};
    t.row1 = float2{static_cast<float>(m(1, 0)), static_cast<float>(m(1, 1))};
    t.offset = float2{static_cast<float>(m(0, 3)), static_cast<float>(m(1, 3))};
    return t;
  }
  void encode(ParameterEncoder &encoder) const {
    for (float v : {row0.x, row0.y, row1.x, row1.y, offset.x, offset.y})
      encoder.write(v);
  }
  /// In a kernel: reads the transform and applies it to `uv`.
  [[nodiscard]] static compute::Float2 apply(device::ParameterReader &parameters,
                                             compute::Expr<float2> uv) {
    compute::Float a = parameters.read_float(), b = parameters.read_float();
    compute::Float c = parameters.read_float(), d = parameters.read_float();
    compute::Float e = parameters.read_float(), f = parameters.read_float();
    return compute::make_float2(a * uv.x + b * uv.y + e, c * uv.x + d * uv.y + f);
  }
};

} // namespace luisa::render

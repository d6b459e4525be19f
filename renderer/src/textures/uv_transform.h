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
  /// In a kernel: the transform as encoded.
  struct Reader {
    compute::Float a, b, c, d, e, f;
    [[nodiscard]] compute::Float2 point(compute::Expr<float2> uv) const {
      return compute::make_float2(a * uv.x + b * uv.y + e, c * uv.x + d * uv.y + f);
    }
    /// A change of uv (a derivative) through the linear part.
    [[nodiscard]] compute::Float2 vector(compute::Expr<float2> duv) const {
      return compute::make_float2(a * duv.x + b * duv.y, c * duv.x + d * duv.y);
    }
  };
  [[nodiscard]] static Reader read(device::ParameterReader &parameters) {
    Reader r;
    r.a = parameters.read_float(), r.b = parameters.read_float();
    r.c = parameters.read_float(), r.d = parameters.read_float();
    r.e = parameters.read_float(), r.f = parameters.read_float();
    return r;
  }
  /// In a kernel: reads the transform and applies it to `uv`.
  [[nodiscard]] static compute::Float2 apply(device::ParameterReader &parameters,
                                             compute::Expr<float2> uv) {
    return read(parameters).point(uv);
  }
};

} // namespace luisa::render

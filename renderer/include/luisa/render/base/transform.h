//===- transform.h - affine transforms of scene files -----------*- C++ -*-===//
//
// Scene files compose transforms (translate, rotate, scale, matrix, lookat
// in any order); they are composed in double precision, as Mitsuba's parser
// does, and converted to float once for the device.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/core/basic_types.h>

#include <array>

namespace luisa::render {

/// A 4x4 matrix in double precision, row-major: `m[row][column]`.
class Transform {
public:
  using Rows = std::array<std::array<double, 4>, 4>;

  Transform() noexcept;
  explicit Transform(const Rows &rows) noexcept : _m{rows} {}

  [[nodiscard]] static Transform translate(double3 t) noexcept;
  [[nodiscard]] static Transform scale(double3 s) noexcept;
  /// A rotation by `degrees` about `axis` (right-handed).
  [[nodiscard]] static Transform rotate(double3 axis, double degrees) noexcept;
  /// Mitsuba's look-at: columns (left, up, direction, origin), where
  /// left = normalize(cross(up, direction)). Degenerate input gives the
  /// identity; the caller checks it first (`lookat_is_degenerate`).
  [[nodiscard]] static Transform look_at(double3 origin, double3 target, double3 up) noexcept;
  [[nodiscard]] static bool look_at_is_degenerate(double3 origin, double3 target,
                                                  double3 up) noexcept;

  /// `*this` applied after `other`.
  [[nodiscard]] Transform operator*(const Transform &other) const noexcept;
  [[nodiscard]] Transform inverse() const noexcept;
  [[nodiscard]] double determinant3x3() const noexcept;
  [[nodiscard]] bool is_identity() const noexcept;
  [[nodiscard]] bool is_affine() const noexcept;

  [[nodiscard]] double3 apply_point(double3 p) const noexcept;
  [[nodiscard]] double3 apply_vector(double3 v) const noexcept;
  /// Normals transform by the inverse transpose (not normalized).
  [[nodiscard]] double3 apply_normal(double3 n) const noexcept;
  [[nodiscard]] float3 apply_point(float3 p) const noexcept;
  [[nodiscard]] float3 apply_vector(float3 v) const noexcept;
  [[nodiscard]] float3 apply_normal(float3 n) const noexcept;

  [[nodiscard]] const Rows &rows() const noexcept { return _m; }
  [[nodiscard]] double operator()(int row, int column) const noexcept { return _m[row][column]; }
  /// The matrix in the kernels' column-major float layout.
  [[nodiscard]] float4x4 to_float4x4() const noexcept;

private:
  Rows _m;
};

} // namespace luisa::render

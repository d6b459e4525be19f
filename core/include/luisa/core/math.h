//===- math.h - host vector and matrix functions ----------------*- C++ -*-===//
//
// The geometric functions host code needs beside the kernel types of
// basic_types.h (dot, cross, normalize, matrix products, inverse), so that
// the runtime, the renderer and the tests share one copy. They compute in the
// vectors' own precision; the renderer composes scene transforms in double
// (render/base/transform.h) and converts once.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/core/basic_types.h"

#include <algorithm>
#include <cmath>

namespace luisa {

template <typename T, size_t N>
[[nodiscard]] constexpr T dot(const Vector<T, N> &a, const Vector<T, N> &b) noexcept {
  T sum{};
  for (size_t i = 0; i < N; ++i)
    sum += a[i] * b[i];
  return sum;
}

template <typename T>
[[nodiscard]] constexpr Vector<T, 3> cross(const Vector<T, 3> &a,
                                           const Vector<T, 3> &b) noexcept {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

template <typename T, size_t N>
[[nodiscard]] T length(const Vector<T, N> &a) noexcept {
  return std::sqrt(dot(a, a));
}

/// A zero vector stays zero (host code tests for degenerate input itself).
template <typename T, size_t N>
[[nodiscard]] Vector<T, N> normalize(const Vector<T, N> &a) noexcept {
  T l = length(a);
  return l > T(0) ? a / Vector<T, N>{l} : a;
}

template <typename T, size_t N>
[[nodiscard]] constexpr Vector<T, N> min(const Vector<T, N> &a, const Vector<T, N> &b) noexcept {
  Vector<T, N> r;
  for (size_t i = 0; i < N; ++i)
    r[i] = std::min(a[i], b[i]);
  return r;
}

template <typename T, size_t N>
[[nodiscard]] constexpr Vector<T, N> max(const Vector<T, N> &a, const Vector<T, N> &b) noexcept {
  Vector<T, N> r;
  for (size_t i = 0; i < N; ++i)
    r[i] = std::max(a[i], b[i]);
  return r;
}

template <typename T, size_t N>
[[nodiscard]] constexpr T reduce_max(const Vector<T, N> &a) noexcept {
  T m = a[0];
  for (size_t i = 1; i < N; ++i)
    m = std::max(m, a[i]);
  return m;
}

template <size_t N>
[[nodiscard]] constexpr Vector<float, N> operator*(const Matrix<N> &m,
                                                   const Vector<float, N> &v) noexcept {
  Vector<float, N> r;
  for (size_t c = 0; c < N; ++c)
    for (size_t i = 0; i < N; ++i)
      r[i] += m[c][i] * v[c];
  return r;
}

template <size_t N>
[[nodiscard]] constexpr Matrix<N> operator*(const Matrix<N> &a, const Matrix<N> &b) noexcept {
  Matrix<N> r;
  for (size_t c = 0; c < N; ++c)
    r[c] = a * b[c];
  return r;
}

template <size_t N>
[[nodiscard]] constexpr Matrix<N> transpose(const Matrix<N> &m) noexcept {
  Matrix<N> r;
  for (size_t c = 0; c < N; ++c)
    for (size_t i = 0; i < N; ++i)
      r[i][c] = m[c][i];
  return r;
}

} // namespace luisa

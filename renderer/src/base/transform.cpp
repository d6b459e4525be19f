//===- transform.cpp - affine transforms of scene files ------------------===//

#include "luisa/render/base/transform.h"

#include <luisa/core/math.h>

#include <cmath>
#include <numbers>

namespace luisa::render {

Transform::Transform() noexcept : _m{} {
  for (int i = 0; i < 4; ++i)
    _m[i][i] = 1.0;
}

Transform Transform::translate(double3 t) noexcept {
  Transform r;
  r._m[0][3] = t.x;
  r._m[1][3] = t.y;
  r._m[2][3] = t.z;
  return r;
}

Transform Transform::scale(double3 s) noexcept {
  Transform r;
  r._m[0][0] = s.x;
  r._m[1][1] = s.y;
  r._m[2][2] = s.z;
  return r;
}

Transform Transform::rotate(double3 axis, double degrees) noexcept {
  double3 a = normalize(axis);
  double theta = degrees * std::numbers::pi / 180.0;
  double s = std::sin(theta), c = std::cos(theta), t = 1.0 - c;
  Transform r;
  r._m[0] = {a.x * a.x * t + c, a.x * a.y * t - a.z * s, a.x * a.z * t + a.y * s, 0.0};
  r._m[1] = {a.y * a.x * t + a.z * s, a.y * a.y * t + c, a.y * a.z * t - a.x * s, 0.0};
  r._m[2] = {a.z * a.x * t - a.y * s, a.z * a.y * t + a.x * s, a.z * a.z * t + c, 0.0};
  return r;
}

bool Transform::look_at_is_degenerate(double3 origin, double3 target, double3 up) noexcept {
  double3 dir = target - origin;
  if (!(length(dir) > 0.0))
    return true;
  double3 left = cross(up, normalize(dir));
  return !(length(left) > 1e-12 * length(up));
}

Transform Transform::look_at(double3 origin, double3 target, double3 up) noexcept {
  if (look_at_is_degenerate(origin, target, up))
    return {};
  double3 dir = normalize(target - origin);
  double3 left = normalize(cross(normalize(up), dir));
  double3 new_up = cross(dir, left);
  Transform r;
  for (int i = 0; i < 3; ++i) {
    r._m[i][0] = left[i];
    r._m[i][1] = new_up[i];
    r._m[i][2] = dir[i];
    r._m[i][3] = origin[i];
  }
  return r;
}

Transform Transform::operator*(const Transform &o) const noexcept {
  Rows r{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k)
        r[i][j] += _m[i][k] * o._m[k][j];
  return Transform{r};
}

Transform Transform::inverse() const noexcept {
  // Gauss-Jordan elimination with partial pivoting; a singular matrix gives
  // non-finite entries, which callers reject (they check the determinant).
  Rows a = _m;
  Rows inv{};
  for (int i = 0; i < 4; ++i)
    inv[i][i] = 1.0;
  for (int c = 0; c < 4; ++c) {
    int pivot = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::abs(a[r][c]) > std::abs(a[pivot][c]))
        pivot = r;
    std::swap(a[c], a[pivot]);
    std::swap(inv[c], inv[pivot]);
    double d = a[c][c];
    for (int j = 0; j < 4; ++j) {
      a[c][j] /= d;
      inv[c][j] /= d;
    }
    for (int r = 0; r < 4; ++r) {
      if (r == c)
        continue;
      double f = a[r][c];
      for (int j = 0; j < 4; ++j) {
        a[r][j] -= f * a[c][j];
        inv[r][j] -= f * inv[c][j];
      }
    }
  }
  return Transform{inv};
}

double Transform::determinant3x3() const noexcept {
  const Rows &m = _m;
  return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
         m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
         m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

bool Transform::is_identity() const noexcept {
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      if (_m[i][j] != (i == j ? 1.0 : 0.0))
        return false;
  return true;
}

bool Transform::is_affine() const noexcept {
  return _m[3][0] == 0.0 && _m[3][1] == 0.0 && _m[3][2] == 0.0 && _m[3][3] == 1.0;
}

double3 Transform::apply_point(double3 p) const noexcept {
  double3 r;
  for (int i = 0; i < 3; ++i)
    r[i] = _m[i][0] * p.x + _m[i][1] * p.y + _m[i][2] * p.z + _m[i][3];
  double w = _m[3][0] * p.x + _m[3][1] * p.y + _m[3][2] * p.z + _m[3][3];
  return w == 1.0 ? r : r / double3{w};
}

double3 Transform::apply_vector(double3 v) const noexcept {
  double3 r;
  for (int i = 0; i < 3; ++i)
    r[i] = _m[i][0] * v.x + _m[i][1] * v.y + _m[i][2] * v.z;
  return r;
}

double3 Transform::apply_normal(double3 n) const noexcept {
  Transform inv = inverse();
  double3 r;
  for (int i = 0; i < 3; ++i)
    r[i] = inv._m[0][i] * n.x + inv._m[1][i] * n.y + inv._m[2][i] * n.z;
  return r;
}

namespace {
double3 to_double(float3 v) { return {v.x, v.y, v.z}; }
float3 to_float(double3 v) {
  return {static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)};
}
} // namespace

float3 Transform::apply_point(float3 p) const noexcept { return to_float(apply_point(to_double(p))); }
float3 Transform::apply_vector(float3 v) const noexcept {
  return to_float(apply_vector(to_double(v)));
}
float3 Transform::apply_normal(float3 n) const noexcept {
  return to_float(apply_normal(to_double(n)));
}

float4x4 Transform::to_float4x4() const noexcept {
  float4x4 r;
  for (int c = 0; c < 4; ++c)
    for (int i = 0; i < 4; ++i)
      r[c][i] = static_cast<float>(_m[i][c]);
  return r;
}

} // namespace luisa::render

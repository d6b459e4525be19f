//===- geometry.cpp - surface interactions and area sampling per geometry ---===//
//
// Meshes interpolate their vertices at the hit's barycentrics (more precise
// than o + t d); analytic shapes reproject the object-space hit onto the
// surface, as pbrt-v4 does for spheres. UVs: mesh UVs if the mesh has them,
// else the barycentrics (Mitsuba's rule); analytic shapes get the (u, v) the
// accel reports, which are Mitsuba's parameterizations.
//
//===----------------------------------------------------------------------===//

#include "geometry.h"

#include "luisa/render/base/warp.h"

#include <luisa/core/math.h>

#include <cmath>
#include <numbers>

namespace luisa::render::device {

namespace {

constexpr float pi = std::numbers::pi_v<float>;

Float3 transform_point(Expr<float4x4> m, Expr<float3> p) {
  return (m * make_float4(p, 1.f)).xyz();
}

Float3 transform_normal(Expr<float3x3> m, Expr<float3> n) { return normalize(m * n); }

Float3 transform_vector(Expr<float4x4> m, Expr<float3> v) { return (m * make_float4(v, 0.f)).xyz(); }

/// Orients the interaction's normals as its flags say; the shading frame's
/// s is dp_du made orthogonal to the shading normal, as Mitsuba's.
void finish_normals(const Var<InstanceRecord> &record, SurfaceInteraction &it, Float3 ng,
                    Float3 ns, Float3 dp_du, Float3 dp_dv) {
  $if ((record.flags & instance_flags::FLIP_NORMALS) != 0u) {
    ng = -ng;
    ns = -ns;
  };
  it.ng = ng;
  it.dp_du = dp_du;
  it.dp_dv = dp_dv;
  it.shading = Frame::from_normal_and_tangent(ns, dp_du);
}

/// A point of a mesh instance at barycentrics (b1, b2) of a triangle: world
/// position, geometric normal, shading normal (interpolated vertex normals,
/// falling back to the geometric one) and UV (the mesh's, or (b1, b2) as in
/// Mitsuba), before the instance's flip_normals.
struct MeshPoint {
  Float3 p, ng, ns;
  Float2 uv;
  Float3 dp_du, dp_dv;
};

class MeshGeometry final : public GeometryModel {
public:
  [[nodiscard]] GeometryKind kind() const noexcept override { return GeometryKind::MESH; }

  void interaction(const compute::BindlessArray &heap, const Var<InstanceRecord> &record,
                   const Var<TriangleHit> &hit, const Var<Ray> &, SurfaceInteraction &it) const override {
    MeshPoint m = evaluate(heap, record, hit.primitive, hit.barycentrics.x, hit.barycentrics.y);
    it.p = m.p;
    it.uv = m.uv;
    it.barycentrics = hit.barycentrics;
    finish_normals(record, it, m.ng, m.ns, m.dp_du, m.dp_dv);
  }

  [[nodiscard]] ShapeSample sample(const compute::BindlessArray &heap,
                                   const Var<InstanceRecord> &record, Expr<float2> u) const override {
    // A triangle by area from the instance's alias table, then a uniform
    // point in it (the square-root parameterization).
    UInt count = record.triangle_count;
    Float scaled = u.x * cast<float>(count);
    UInt i = min(cast<uint>(scaled), count - 1u);
    Float remainder = scaled - cast<float>(i);
    auto alias = heap->buffer<uint>(record.alias_slot);
    Float threshold = as<float>(alias.read(i * 2u));
    UInt triangle = ite(remainder < threshold, i, alias.read(i * 2u + 1u));
    // The remainder, rescaled, is a fresh uniform number.
    Float v = ite(remainder < threshold, remainder / threshold,
                  (remainder - threshold) / (1.f - threshold));
    v = clamp(v, 0.f, 0x1.fffffep-1f);
    Float su = sqrt(v);
    Float b1 = su * (1.f - u.y), b2 = su * u.y;
    MeshPoint m = evaluate(heap, record, triangle, b1, b2);
    ShapeSample s;
    s.primitive = triangle;
    s.barycentrics = make_float2(b1, b2);
    s.p = m.p;
    s.n = m.ns;
    $if ((record.flags & instance_flags::FLIP_NORMALS) != 0u) { s.n = -s.n; };
    s.uv = m.uv;
    s.pdf = 1.f / record.area;
    return s;
  }

private:
  static MeshPoint evaluate(const compute::BindlessArray &heap, const Var<InstanceRecord> &record,
                            Expr<uint> triangle, Expr<float> b1, Expr<float> b2) {
    UInt slot = record.mesh_slot;
    // A triangle's vertex indices: three words in the triangle buffer.
    auto words = heap->buffer<uint>(slot + mesh_slots::TRIANGLES);
    UInt base = triangle * 3u;
    UInt i0 = words.read(base), i1 = words.read(base + 1u), i2 = words.read(base + 2u);
    auto positions = heap->buffer<float3>(slot + mesh_slots::POSITIONS);
    Float3 p0 = positions.read(i0), p1 = positions.read(i1), p2 = positions.read(i2);
    Float b0 = 1.f - b1 - b2;
    MeshPoint m;
    m.p = transform_point(record.to_world, p0 * b0 + p1 * b1 + p2 * b2);
    m.ng = transform_normal(record.normal_to_world, cross(p1 - p0, p2 - p0));
    m.ns = m.ng;
    $if ((record.flags & (instance_flags::HAS_NORMALS | instance_flags::FACE_NORMALS)) ==
         instance_flags::HAS_NORMALS) {
      auto normals = heap->buffer<float3>(slot + mesh_slots::NORMALS);
      Float3 n = normals.read(i0) * b0 + normals.read(i1) * b1 + normals.read(i2) * b2;
      Float3 world = record.normal_to_world * n;
      // A degenerate interpolated normal falls back to the geometric one.
      $if (dot(world, world) > 1e-20f) { m.ns = normalize(world); };
    };
    m.uv = make_float2(b1, b2);
    // Without UVs, a frame around the geometric normal (Mitsuba's
    // coordinate_system); with them, the derivatives of the UV mapping.
    Frame frame = Frame::from_normal(m.ng);
    m.dp_du = frame.s;
    m.dp_dv = frame.t;
    $if ((record.flags & instance_flags::HAS_UVS) != 0u) {
      auto uvs = heap->buffer<float2>(slot + mesh_slots::UVS);
      Float2 uv0 = uvs.read(i0), uv1 = uvs.read(i1), uv2 = uvs.read(i2);
      m.uv = uv0 * b0 + uv1 * b1 + uv2 * b2;
      Float2 duv10 = uv1 - uv0, duv20 = uv2 - uv0;
      Float det = duv10.x * duv20.y - duv10.y * duv20.x;
      $if (abs(det) > 1e-12f) {
        Float3 dp10 = transform_vector(record.to_world, p1 - p0);
        Float3 dp20 = transform_vector(record.to_world, p2 - p0);
        Float inv = 1.f / det;
        m.dp_du = (dp10 * duv20.y - dp20 * duv10.y) * inv;
        m.dp_dv = (dp20 * duv10.x - dp10 * duv20.x) * inv;
      };
    };
    return m;
  }
};

/// Sphere, disk and cylinder: the object-space point from the ray,
/// reprojected onto the unit surface.
class AnalyticGeometry final : public GeometryModel {
public:
  explicit AnalyticGeometry(GeometryKind kind) : _kind{kind} {}
  [[nodiscard]] GeometryKind kind() const noexcept override { return _kind; }

  void interaction(const compute::BindlessArray &, const Var<InstanceRecord> &record,
                   const Var<TriangleHit> &hit, const Var<Ray> &ray,
                   SurfaceInteraction &it) const override {
    Float3 p_world = ray.origin + ray.direction * hit.t;
    Float3 p = transform_point(record.to_object, p_world);
    Float3 n, dp_du, dp_dv;
    if (_kind == GeometryKind::SPHERE) {
      p = p / length(p);
      n = p;
      // u = phi / 2 pi, v = theta / pi (Mitsuba's sphere).
      Float r = length(p.xy());
      dp_du = make_float3(-p.y, p.x, 0.f) * (2.f * pi);
      Float3 radial = ite(r > 1e-7f, make_float3(p.x, p.y, 0.f) / r, make_float3(1.f, 0.f, 0.f));
      dp_dv = (radial * p.z - make_float3(0.f, 0.f, r)) * pi;
    } else if (_kind == GeometryKind::DISK) {
      p = make_float3(p.x, p.y, 0.f);
      n = make_float3(0.f, 0.f, 1.f);
      // u = r, v = phi / 2 pi (Mitsuba's disk).
      Float r = length(p.xy());
      Float3 radial = ite(r > 1e-7f, p / r, make_float3(1.f, 0.f, 0.f));
      dp_du = radial;
      dp_dv = make_float3(-radial.y, radial.x, 0.f) * (2.f * pi * r);
    } else {
      Float r = length(p.xy());
      p = make_float3(p.x / r, p.y / r, p.z);
      n = make_float3(p.x, p.y, 0.f);
      // u = phi / 2 pi, v = z (Mitsuba's cylinder).
      dp_du = make_float3(-p.y, p.x, 0.f) * (2.f * pi);
      dp_dv = make_float3(0.f, 0.f, 1.f);
    }
    it.p = transform_point(record.to_world, p);
    it.uv = hit.barycentrics;
    it.barycentrics = hit.barycentrics;
    Float3 ng = transform_normal(record.normal_to_world, n);
    finish_normals(record, it, ng, ng, transform_vector(record.to_world, dp_du),
                   transform_vector(record.to_world, dp_dv));
  }

  [[nodiscard]] ShapeSample sample(const compute::BindlessArray &, const Var<InstanceRecord> &record,
                                   Expr<float2> u) const override {
    Float3 p, n;
    Float2 uv;
    if (_kind == GeometryKind::SPHERE) {
      Float z = 1.f - 2.f * u.x;
      Float r = sqrt(max(0.f, 1.f - z * z));
      Float phi = 2.f * pi * u.y;
      p = make_float3(r * cos(phi), r * sin(phi), z);
      n = p;
      uv = make_float2(u.y, acos(clamp(z, -1.f, 1.f)) * (1.f / pi));
    } else if (_kind == GeometryKind::DISK) {
      p = make_float3(square_to_uniform_disk_concentric(u), 0.f);
      n = make_float3(0.f, 0.f, 1.f);
      Float phi = atan2(p.y, p.x);
      phi = ite(phi < 0.f, phi + 2.f * pi, phi);
      uv = make_float2(length(p.xy()), phi * (0.5f / pi));
    } else {
      Float phi = 2.f * pi * u.y;
      p = make_float3(cos(phi), sin(phi), u.x);
      n = make_float3(p.x, p.y, 0.f);
      uv = make_float2(u.y, u.x);
    }
    ShapeSample s;
    s.primitive = 0u;
    s.barycentrics = uv;
    s.p = transform_point(record.to_world, p);
    s.n = transform_normal(record.normal_to_world, n);
    $if ((record.flags & instance_flags::FLIP_NORMALS) != 0u) { s.n = -s.n; };
    s.uv = uv;
    s.pdf = 1.f / record.area;
    return s;
  }

private:
  GeometryKind _kind;
};

} // namespace

std::unique_ptr<GeometryModel> GeometryModel::create(GeometryKind kind) {
  if (kind == GeometryKind::MESH)
    return std::make_unique<MeshGeometry>();
  return std::make_unique<AnalyticGeometry>(kind);
}

} // namespace luisa::render::device

namespace luisa::render {

namespace {
constexpr double pi = std::numbers::pi;
}

double instance_area(const ShapeInstance &instance, std::vector<double> *triangle_areas) {
  const Transform &m = instance.to_world;
  double3 ex = m.apply_vector(double3{1.0, 0.0, 0.0});
  double3 ey = m.apply_vector(double3{0.0, 1.0, 0.0});
  double3 ez = m.apply_vector(double3{0.0, 0.0, 1.0});
  switch (instance.kind) {
  case GeometryKind::SPHERE: return 4.0 * pi * dot(ex, ex);
  case GeometryKind::DISK: return pi * length(cross(ex, ey));
  case GeometryKind::CYLINDER: return 2.0 * pi * length(ex) * length(ez);
  case GeometryKind::MESH: break;
  }
  double total = 0.0;
  const MeshData &mesh = *instance.mesh;
  if (triangle_areas)
    triangle_areas->reserve(mesh.triangles.size());
  auto world = [&](uint32_t i) {
    float3 p = mesh.positions[i];
    return m.apply_point(double3{p.x, p.y, p.z});
  };
  for (const compute::Triangle &t : mesh.triangles) {
    double3 p0 = world(t.i0), p1 = world(t.i1), p2 = world(t.i2);
    double a = 0.5 * length(cross(p1 - p0, p2 - p0));
    total += a;
    if (triangle_areas)
      triangle_areas->push_back(a);
  }
  return total;
}

std::string analytic_transform_problem(GeometryKind kind, const Transform &m) {
  if (kind == GeometryKind::MESH)
    return {};
  if (!m.is_affine() || !(std::abs(m.determinant3x3()) > 0.0))
    return "its to_world is singular or not affine";
  double3 ex = m.apply_vector(double3{1.0, 0.0, 0.0});
  double3 ey = m.apply_vector(double3{0.0, 1.0, 0.0});
  double3 ez = m.apply_vector(double3{0.0, 0.0, 1.0});
  auto close = [](double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(a, b); };
  auto orthogonal = [](double3 a, double3 b) {
    return std::abs(dot(a, b)) <= 1e-6 * length(a) * length(b);
  };
  bool round = close(length(ex), length(ey)) && orthogonal(ex, ey);
  if (kind == GeometryKind::SPHERE &&
      !(round && close(length(ex), length(ez)) && orthogonal(ex, ez) && orthogonal(ey, ez)))
    return "a sphere's to_world must scale uniformly (no shear, equal scales)";
  if (kind == GeometryKind::CYLINDER && !(round && orthogonal(ex, ez) && orthogonal(ey, ez)))
    return "a cylinder's to_world must keep its cross-section circular";
  return {};
}

} // namespace luisa::render

//===- raytracing.cpp - meshes, accels and ray queries --------------------===//
//
// Rays traced in kernels against a brute-force intersector on the host (in
// double precision): the same hits, t within a relative 1e-4, on random
// triangle soups, on instances with transforms and masks, and through the
// shared edges and vertices of closed meshes, where a watertight test never
// misses. Bad build input must give clear errors.
//
//===----------------------------------------------------------------------===//

#include "conformance.h"

#include <gmock/gmock.h>

#include <array>
#include <functional>
#include <map>
#include <random>

using namespace conformance;
using ::testing::HasSubstr;

namespace {

struct HostMesh {
  std::vector<float3> vertices;
  std::vector<Triangle> triangles;
};

struct HostHit {
  bool hit = false;
  uint32_t instance = ~0u, primitive = ~0u;
  double t = 0, u = 0, v = 0;
  /// The smallest barycentric coordinate: how close the ray passes to an
  /// edge (where float and double tests may disagree).
  double edge = 0;
};

using double3 = std::array<double, 3>;

double3 sub(double3 a, double3 b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double3 cross(double3 a, double3 b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(double3 a, double3 b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double3 to_double(float3 p) { return {p.x, p.y, p.z}; }

/// Möller–Trumbore in double, two-sided.
bool intersect_triangle(double3 o, double3 d, double3 p0, double3 p1, double3 p2, double t_min,
                        double t_max, double &t, double &u, double &v) {
  double3 e1 = sub(p1, p0), e2 = sub(p2, p0);
  double3 p = cross(d, e2);
  double det = dot(e1, p);
  if (det == 0)
    return false;
  double inv = 1 / det;
  double3 s = sub(o, p0);
  u = dot(s, p) * inv;
  double3 q = cross(s, e1);
  v = dot(d, q) * inv;
  t = dot(e2, q) * inv;
  return u >= 0 && v >= 0 && u + v <= 1 && t >= t_min && t <= t_max;
}

/// An instance on the host: its mesh with vertices moved to world space.
struct HostInstance {
  const HostMesh *mesh;
  float4x4 transform{1.f};
  uint32_t mask = 0xff;
  bool opaque = true;
};

double3 transform_point(const float4x4 &m, float3 p) {
  double3 r{};
  for (int i = 0; i < 3; ++i)
    r[i] = double(m[0][i]) * p.x + double(m[1][i]) * p.y + double(m[2][i]) * p.z + m[3][i];
  return r;
}

HostHit brute_force(const std::vector<HostInstance> &instances, float3 origin, float3 direction,
                    float t_min, float t_max, uint32_t mask, bool opaque_only = false) {
  HostHit best;
  double3 o = to_double(origin), d = to_double(direction);
  double closest = t_max;
  for (uint32_t i = 0; i < instances.size(); ++i) {
    const HostInstance &instance = instances[i];
    if ((instance.mask & mask) == 0 || (opaque_only && !instance.opaque))
      continue;
    for (uint32_t p = 0; p < instance.mesh->triangles.size(); ++p) {
      Triangle tri = instance.mesh->triangles[p];
      double t, u, v;
      if (intersect_triangle(o, d, transform_point(instance.transform, instance.mesh->vertices[tri.i0]),
                             transform_point(instance.transform, instance.mesh->vertices[tri.i1]),
                             transform_point(instance.transform, instance.mesh->vertices[tri.i2]),
                             t_min, closest, t, u, v)) {
        closest = t;
        best = {true, i, p, t, u, v, std::min({u, v, 1 - u - v})};
      }
    }
  }
  return best;
}

HostMesh random_soup(std::mt19937 &rng, size_t count) {
  std::uniform_real_distribution<float> position{-1.f, 1.f}, offset{-0.2f, 0.2f};
  HostMesh mesh;
  for (size_t t = 0; t < count; ++t) {
    float3 center{position(rng), position(rng), position(rng)};
    for (int k = 0; k < 3; ++k)
      mesh.vertices.push_back(center + float3{offset(rng), offset(rng), offset(rng)});
    uint32_t base = uint32_t(3 * t);
    mesh.triangles.push_back({base, base + 1, base + 2});
  }
  return mesh;
}

/// A closed sphere: an icosahedron subdivided `levels` times, vertices on
/// the unit sphere, shared between triangles.
HostMesh icosphere(int levels) {
  const float g = (1.f + std::sqrt(5.f)) / 2.f;
  HostMesh mesh;
  mesh.vertices = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                   {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  mesh.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11},
                    {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                    {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8}, {3, 8, 9},
                    {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  auto normalize_vertex = [](float3 p) {
    float l = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
    return float3{p.x / l, p.y / l, p.z / l};
  };
  for (float3 &p : mesh.vertices)
    p = normalize_vertex(p);
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> midpoints;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      auto key = std::minmax(a, b);
      auto [it, inserted] = midpoints.try_emplace(key, uint32_t(mesh.vertices.size()));
      if (inserted)
        mesh.vertices.push_back(normalize_vertex((mesh.vertices[a] + mesh.vertices[b]) * 0.5f));
      return it->second;
    };
    std::vector<Triangle> finer;
    for (Triangle t : mesh.triangles) {
      uint32_t a = midpoint(t.i0, t.i1), b = midpoint(t.i1, t.i2), c = midpoint(t.i2, t.i0);
      finer.insert(finer.end(), {{t.i0, a, c}, {t.i1, b, a}, {t.i2, c, b}, {a, b, c}});
    }
    mesh.triangles = std::move(finer);
  }
  return mesh;
}

/// The device side of a HostMesh.
struct DeviceMesh {
  Buffer<float3> vertices;
  Buffer<Triangle> triangles;
  Mesh mesh;
  explicit DeviceMesh(const HostMesh &host)
      : vertices{upload(host.vertices)}, triangles{upload(host.triangles)},
        mesh{device().create_mesh(vertices, triangles)} {
    stream() << mesh.build() << synchronize();
  }
};

struct RayQuery {
  float3 origin;
  float3 direction;
  float t_min;
  float t_max;
};

struct TraceResult {
  uint instance;
  uint primitive;
  float2 barycentrics;
  float t;
  uint any;
};

} // namespace

LUISA_STRUCT(RayQuery, origin, direction, t_min, t_max) {};
LUISA_STRUCT(TraceResult, instance, primitive, barycentrics, t, any) {};

namespace {

/// Traces every ray with intersect and intersect_any.
std::vector<TraceResult> trace(const Accel &accel, const std::vector<RayQuery> &rays,
                               uint32_t mask = 0xff) {
  Kernel1D kernel = [](AccelVar accel, BufferVar<RayQuery> rays, BufferVar<TraceResult> results,
                       UInt mask) {
    UInt i = dispatch_id().x;
    Var<RayQuery> q = rays.read(i);
    Var<Ray> ray = make_ray(q.origin, q.direction, q.t_min, q.t_max);
    Var<TriangleHit> hit = accel.intersect(ray, mask);
    Var<TraceResult> r;
    r.instance = hit.instance;
    r.primitive = hit.primitive;
    r.barycentrics = hit.barycentrics;
    r.t = hit.t;
    r.any = ite(accel.intersect_any(ray, mask), Expr<uint>(1u), 0u);
    results.write(i, r);
  };
  static auto shader = device().compile(kernel);
  Buffer<RayQuery> ray_buffer = upload(rays);
  Buffer<TraceResult> results = device().create_buffer<TraceResult>(rays.size());
  stream() << shader(accel, ray_buffer, results, mask).dispatch(uint32_t(rays.size()));
  return download(results);
}

std::vector<RayQuery> random_rays(std::mt19937 &rng, size_t count, float extent) {
  std::uniform_real_distribution<float> position{-extent, extent}, unit{-1.f, 1.f};
  std::vector<RayQuery> rays;
  for (size_t i = 0; i < count; ++i) {
    float3 origin{position(rng), position(rng), position(rng)};
    float3 target{unit(rng), unit(rng), unit(rng)};
    rays.push_back({origin, target - origin, 0.f, i % 4 == 0 ? 0.7f : 1e30f});
  }
  return rays;
}

/// Checks device results against the brute force; rays passing within
/// `edge_tolerance` (barycentric) of an edge may hit either neighbour.
void expect_agreement(const std::vector<HostInstance> &instances, const std::vector<RayQuery> &rays,
                      const std::vector<TraceResult> &results, uint32_t mask = 0xff) {
  size_t hits = 0, mismatches = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const RayQuery &q = rays[i];
    HostHit want = brute_force(instances, q.origin, q.direction, q.t_min, q.t_max, mask);
    HostHit want_any = brute_force(instances, q.origin, q.direction, q.t_min, q.t_max, mask, true);
    const TraceResult &got = results[i];
    bool got_hit = got.instance != ~0u;
    bool ambiguous = want.hit && want.edge < 1e-5;
    if (!ambiguous && got_hit != want.hit) {
      ADD_FAILURE() << "ray " << i << ": device " << (got_hit ? "hits" : "misses")
                    << ", brute force " << (want.hit ? "hits" : "misses") << " (t " << want.t << ")";
      if (++mismatches > 10)
        return;
      continue;
    }
    if (!ambiguous && bool(got.any) != want_any.hit)
      ADD_FAILURE() << "ray " << i << ": intersect_any says " << got.any;
    if (!want.hit || !got_hit)
      continue;
    ++hits;
    EXPECT_NEAR(got.t, want.t, 1e-4 * std::max(1.0, want.t)) << "ray " << i;
    if (got.instance == want.instance && got.primitive == want.primitive) {
      EXPECT_NEAR(got.barycentrics.x, want.u, 1e-3) << "ray " << i;
      EXPECT_NEAR(got.barycentrics.y, want.v, 1e-3) << "ray " << i;
    } else if (!ambiguous) {
      // Two triangles at the same distance (coplanar overlaps) may tie.
      EXPECT_NEAR(got.t, want.t, 1e-5 * std::max(1.0, want.t))
          << "ray " << i << ": instance/primitive " << got.instance << "/" << got.primitive
          << ", brute force " << want.instance << "/" << want.primitive;
    }
  }
  EXPECT_GT(hits, rays.size() / 10) << "too few rays hit for the test to mean much";
}

} // namespace

TEST_F(Conformance, RandomRaysAgreeWithBruteForce) {
  std::mt19937 rng{7};
  for (size_t count : {1u, 17u, 600u}) {
    HostMesh soup = random_soup(rng, count);
    DeviceMesh mesh{soup};
    Accel accel = device().create_accel();
    accel.emplace_back(mesh.mesh);
    stream() << accel.build() << synchronize();
    std::vector<RayQuery> rays = random_rays(rng, count == 1 ? 256 : 2048, 3.f);
    // Half the rays aim at and around a triangle, near its edges too.
    std::uniform_real_distribution<float> weight{-0.2f, 1.2f};
    std::uniform_int_distribution<size_t> pick{0, count - 1};
    for (size_t r = 0; r < rays.size(); r += 2) {
      size_t t = pick(rng);
      float u = weight(rng), v = weight(rng) * (1.f - u);
      float3 target = soup.vertices[3 * t] * (1.f - u - v) + soup.vertices[3 * t + 1] * u +
                      soup.vertices[3 * t + 2] * v;
      rays[r].direction = target - rays[r].origin;
    }
    expect_agreement({{&soup}}, rays, trace(accel, rays));
  }
}

TEST_F(Conformance, RaysThroughSharedEdgesAndVerticesNeverMiss) {
  HostMesh sphere = icosphere(3);  // 1280 triangles
  DeviceMesh mesh{sphere};
  Accel accel = device().create_accel();
  accel.emplace_back(mesh.mesh);
  stream() << accel.build() << synchronize();
  std::mt19937 rng{11};
  std::uniform_real_distribution<float> unit{-1.f, 1.f}, fraction{0.f, 1.f};
  std::vector<RayQuery> rays;
  std::vector<float3> targets;
  auto aim = [&](float3 target) {
    // From outside, towards the target, off the normal by a random angle.
    float3 origin = target * 2.5f + float3{unit(rng), unit(rng), unit(rng)} * 0.6f;
    rays.push_back({origin, target - origin, 0.f, 1e30f});
    targets.push_back(target);
  };
  for (float3 v : sphere.vertices)
    aim(v);
  for (Triangle t : sphere.triangles) {
    uint32_t corners[3] = {t.i0, t.i1, t.i2};
    for (int e = 0; e < 3; ++e) {
      float3 a = sphere.vertices[corners[e]], b = sphere.vertices[corners[(e + 1) % 3]];
      aim((a + b) * 0.5f);
      float s = fraction(rng);
      aim(a * (1.f - s) + b * s);
    }
  }
  std::vector<TraceResult> results = trace(accel, rays);
  size_t misses = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    if (results[i].instance == ~0u || !results[i].any) {
      if (++misses <= 10)
        ADD_FAILURE() << "ray " << i << " aimed at (" << targets[i].x << ", " << targets[i].y
                      << ", " << targets[i].z << ") misses";
      continue;
    }
    // The target lies on the surface: the hit is at t = 1 or before it.
    EXPECT_LE(results[i].t, 1.f + 1e-4f) << "ray " << i;
  }
  EXPECT_EQ(misses, 0u) << "of " << rays.size() << " rays through edges and vertices";
}

TEST_F(Conformance, InstancesWithTransformsAndMasks) {
  std::mt19937 rng{5};
  HostMesh soup = random_soup(rng, 200);
  HostMesh sphere = icosphere(2);
  DeviceMesh soup_mesh{soup}, sphere_mesh{sphere};
  auto rotation_z = [](float angle, float3 scale, float3 translation) {
    float c = std::cos(angle), s = std::sin(angle);
    float4x4 m{1.f};
    m[0] = float4{c * scale.x, s * scale.x, 0.f, 0.f};
    m[1] = float4{-s * scale.y, c * scale.y, 0.f, 0.f};
    m[2] = float4{0.f, 0.f, scale.z, 0.f};
    m[3] = float4{translation.x, translation.y, translation.z, 1.f};
    return m;
  };
  std::vector<HostInstance> instances{
      {&soup, rotation_z(0.3f, {1.f, 1.f, 1.f}, {-1.5f, 0.f, 0.f}), 0x1},
      {&sphere, rotation_z(1.1f, {0.5f, 0.8f, 0.6f}, {1.2f, 0.3f, -0.4f}), 0x2},
      {&soup, rotation_z(-2.f, {0.7f, 0.7f, 1.5f}, {0.f, 1.6f, 0.5f}), 0x3, false}};
  Accel accel = device().create_accel();
  for (const HostInstance &instance : instances)
    accel.emplace_back(instance.mesh == &soup ? soup_mesh.mesh : sphere_mesh.mesh, instance.transform,
                       instance.mask, instance.opaque);
  stream() << accel.build() << synchronize();
  std::vector<RayQuery> rays = random_rays(rng, 3000, 4.f);
  for (uint32_t mask : {0xffu, 0x1u, 0x2u})
    expect_agreement(instances, rays, trace(accel, rays, mask), mask);

  // instance_transform gives back each instance's matrix.
  Kernel1D read_transforms = [](AccelVar accel, BufferVar<float4x4> out) {
    UInt i = dispatch_id().x;
    out.write(i, accel.instance_transform(i));
  };
  auto shader = device().compile(read_transforms);
  // One index past the end: the identity.
  Buffer<float4x4> matrices = device().create_buffer<float4x4>(instances.size() + 1);
  stream() << shader(accel, matrices).dispatch(uint32_t(instances.size() + 1));
  std::vector<float4x4> got = download(matrices);
  for (size_t i = 0; i <= instances.size(); ++i)
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r)
        EXPECT_EQ(got[i][c][r], i < instances.size() ? instances[i].transform[c][r]
                                                      : (c == r ? 1.f : 0.f))
            << "instance " << i;

  // Moving an instance and refitting moves its hits.
  instances[1].transform = rotation_z(0.2f, {0.9f, 0.9f, 0.9f}, {0.f, -1.5f, 0.f});
  accel.set_transform(1, instances[1].transform);
  stream() << accel.build() << synchronize();
  expect_agreement(instances, rays, trace(accel, rays));
}

TEST_F(Conformance, RebuiltMeshesAndEmptyGeometry) {
  std::mt19937 rng{3};
  HostMesh soup = random_soup(rng, 300);
  DeviceMesh mesh{soup};
  HostMesh empty;
  Buffer<float3> no_vertices = device().create_buffer<float3>(1);
  Buffer<Triangle> no_triangles = device().create_buffer<Triangle>(1);
  Mesh empty_mesh = device().create_mesh(no_vertices.view(0, 0), no_triangles.view(0, 0));
  Accel accel = device().create_accel();
  accel.emplace_back(empty_mesh);
  accel.emplace_back(mesh.mesh);
  accel.emplace_back(mesh.mesh, float4x4{1.f}, 0u);  // invisible: mask 0
  stream() << empty_mesh.build() << accel.build() << synchronize();
  std::vector<RayQuery> rays = random_rays(rng, 1000, 3.f);
  std::vector<HostInstance> instances{{&empty}, {&soup}, {&soup, float4x4{1.f}, 0u}};
  expect_agreement(instances, rays, trace(accel, rays));

  // The vertices move; a refit (PREFER_UPDATE) and a forced rebuild follow.
  for (float3 &p : soup.vertices)
    p = float3{p.y, p.z * 0.5f, p.x + 0.25f};
  for (AccelBuildRequest request : {AccelBuildRequest::PREFER_UPDATE, AccelBuildRequest::FORCE_BUILD}) {
    stream() << mesh.vertices.copy_from(soup.vertices.data()) << mesh.mesh.build(request)
             << accel.build(request) << synchronize();
    expect_agreement(instances, rays, trace(accel, rays));
  }

  // An accel with nothing in it misses everything.
  Accel nothing = device().create_accel();
  stream() << nothing.build() << synchronize();
  for (const TraceResult &r : trace(nothing, rays)) {
    EXPECT_EQ(r.instance, ~0u);
    EXPECT_EQ(r.any, 0u);
  }
}

TEST_F(Conformance, BadGeometryGivesClearErrors) {
  // Runs `commands` on the stream; it must fail with `message`.
  auto expect_error = [](const std::function<void()> &commands, const std::string &message) {
    try {
      commands();
      ADD_FAILURE() << "accepted; expected an error with \"" << message << "\"";
    } catch (const RuntimeError &e) {
      EXPECT_THAT(e.what(), HasSubstr(message));
    }
  };
  std::vector<float3> vertices{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  Buffer<float3> vertex_buffer = upload(vertices);
  Buffer<Triangle> bad_index = upload(std::vector<Triangle>{{0, 1, 2}, {0, 2, 3}});
  Mesh mesh = device().create_mesh(vertex_buffer, bad_index);
  expect_error([&] { stream() << mesh.build() << synchronize(); },
               "triangle #1 refers to vertex #3, but the vertex buffer has 3 vertices");

  vertices[1].x = std::numeric_limits<float>::quiet_NaN();
  Buffer<float3> nan_vertices = upload(vertices);
  Buffer<Triangle> triangle = upload(std::vector<Triangle>{{0, 1, 2}});
  Mesh nan_mesh = device().create_mesh(nan_vertices, triangle);
  expect_error([&] { stream() << nan_mesh.build() << synchronize(); },
               "vertex #1 (of triangle #0) has a non-finite coordinate");

  Buffer<uint> four_indices = upload(std::vector<uint>{0, 1, 2, 0});
  expect_error([&] { (void)device().create_mesh(vertex_buffer, four_indices); },
               "the triangle buffer has 4 indices, not a multiple of 3");

  Buffer<float3> good_vertices = upload(std::vector<float3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  Mesh good = device().create_mesh(good_vertices, triangle);
  Accel accel = device().create_accel();
  accel.emplace_back(good);
  expect_error([&] { stream() << accel.build() << synchronize(); },
               "the mesh of instance #0 was never built");
  expect_error([&] { (void)trace(accel, {{{0, 0, -1}, {0, 0, 1}, 0.f, 1e30f}}); },
               "never built");
  stream() << good.build() << synchronize();
  accel.emplace_back(good, float4x4{0.f});
  expect_error([&] { stream() << accel.build() << synchronize(); },
               "instance #1 has a singular transform");
  expect_error([&] { accel.set_transform(5, float4x4{1.f}); }, "accel instance #5 does not exist");

  // The stream goes on after the errors.
  accel.pop_back();
  stream() << accel.build() << synchronize();
  std::vector<TraceResult> hits = trace(accel, {{{0.2f, 0.2f, -1.f}, {0.f, 0.f, 1.f}, 0.f, 1e30f}});
  EXPECT_EQ(hits[0].instance, 0u);
  EXPECT_EQ(hits[0].primitive, 0u);
  EXPECT_FLOAT_EQ(hits[0].t, 1.f);
}

//===- raytracing.cpp - meshes, accels and ray queries --------------------===//
//
// Rays traced in kernels against a brute-force intersector on the host (in
// double precision): the same hits, t within a relative 1e-4, on random
// triangle soups, on instances with transforms and masks, and through the
// shared edges and vertices of closed meshes, where a watertight test never
// misses; analytic spheres, disks and cylinders under random transforms
// (their (u, v) within 1e-3), alone and among meshes. Bad build input must
// give clear errors.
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
  double edge = 1;
  /// The hit's analytic shape (-1: a triangle), and whether a float test
  /// may decide otherwise for some analytic instance (a ray within 1e-3
  /// radii of a silhouette or rim, a root within 1e-4 of t_min or t_max).
  int shape = -1;
  bool ambiguous = false;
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

/// An instance on the host: its mesh with vertices moved to world space,
/// or (shape >= 0) the AnalyticShape it holds.
struct HostInstance {
  const HostMesh *mesh;
  float4x4 transform{1.f};
  uint32_t mask = 0xff;
  bool opaque = true;
  int shape = -1;
};

constexpr double kTwoPi = 6.283185307179586476925286766559;

/// The azimuth of (x, y) in turns, [0, 1).
double turns(double x, double y) {
  double a = std::atan2(y, x) / kTwoPi;
  return a < 0 ? a + 1 : a;
}

/// |a - b| in turns: across the seam 0.999 and 0.001 are 0.002 apart.
double turn_distance(double a, double b) {
  double difference = std::abs(a - b);
  return std::min(difference, 1 - difference);
}

/// The world ray in an instance's object space, in double (the transform's
/// inverse in double: the float ray is exact there).
void to_object(const float4x4 &m, double3 o, double3 d, double3 &local_o, double3 &local_d) {
  double a[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      a[r][c] = m[c][r];
  double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
               a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
               a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  double inv[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      // The cofactor of a[c][r] over det.
      int r0 = (c + 1) % 3, r1 = (c + 2) % 3, c0 = (r + 1) % 3, c1 = (r + 2) % 3;
      inv[r][c] = (a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]) / det;
    }
  double3 p = sub(o, double3{m[3][0], m[3][1], m[3][2]});
  for (int r = 0; r < 3; ++r) {
    local_o[r] = inv[r][0] * p[0] + inv[r][1] * p[1] + inv[r][2] * p[2];
    local_d[r] = inv[r][0] * d[0] + inv[r][1] * d[1] + inv[r][2] * d[2];
  }
}

/// An analytic shape's nearest hit in [t_min, t_max] in double, with the
/// (u, v) of docs/runtime.md; `ambiguous` as HostHit documents.
bool intersect_shape(int shape, double3 o, double3 d, double t_min, double t_max, double &t,
                     double &u, double &v, bool &ambiguous, double silhouette_margin) {
  auto near_bound = [&](double root) {
    double scale = std::max(1.0, std::abs(root));
    return std::abs(root - t_min) < 1e-4 * scale || std::abs(root - t_max) < 1e-4 * scale;
  };
  double length = std::sqrt(dot(d, d));
  std::vector<double> roots;
  if (shape == int(AnalyticShape::DISK)) {
    // Nearly in the plane, t = -o.z / d.z inherits the rounding of the
    // object-space d.z magnified by |d| / |d.z|.
    if (std::abs(d[2]) < 2e-3 * length)
      ambiguous = true;
    if (d[2] == 0)
      return false;
    roots.push_back(-o[2] / d[2]);
  } else {
    int n = shape == int(AnalyticShape::SPHERE) ? 3 : 2;
    double a = 0, b = 0, c = -1;
    for (int k = 0; k < n; ++k) {
      a += d[k] * d[k];
      b += o[k] * d[k];
      c += o[k] * o[k];
    }
    if (a < 1e-10 * length * length)
      ambiguous = true;
    if (a == 0)
      return false;
    double l2 = 0;
    for (int k = 0; k < n; ++k) {
      double l = o[k] - b / a * d[k];
      l2 += l * l;
    }
    // Grazing where the window reaches: the float test may see a hit or not.
    double tangent = -b / a, scale = std::max(1.0, std::abs(tangent));
    if (std::abs(std::sqrt(l2) - 1) < silhouette_margin && tangent >= t_min - 1e-3 * scale &&
        tangent <= t_max + 1e-3 * scale)
      ambiguous = true;
    if (l2 > 1)
      return false;
    double root = std::sqrt(a * (1 - l2));
    double q = b < 0 ? root - b : -(root + b);
    double t0 = q / a, t1 = q != 0 ? c / q : t0;
    roots = {std::min(t0, t1), std::max(t0, t1)};
  }
  bool found = false;
  for (double root : roots) {
    double3 p{o[0] + root * d[0], o[1] + root * d[1], o[2] + root * d[2]};
    bool in_window = t_min <= root && root <= t_max;
    bool on_shape = true;
    if (shape == int(AnalyticShape::DISK)) {
      double r = std::sqrt(p[0] * p[0] + p[1] * p[1]);
      on_shape = r <= 1;
      ambiguous |= in_window && std::abs(r - 1) < 1e-4;
    } else if (shape == int(AnalyticShape::CYLINDER)) {
      on_shape = 0 <= p[2] && p[2] <= 1;
      ambiguous |= in_window && (std::abs(p[2]) < 1e-4 || std::abs(p[2] - 1) < 1e-4);
    }
    ambiguous |= on_shape && near_bound(root);
    if (found || !in_window || !on_shape)
      continue;
    found = true;
    t = root;
    if (shape == int(AnalyticShape::SPHERE)) {
      u = turns(p[0], p[1]);
      v = std::acos(std::clamp(p[2] / std::sqrt(dot(p, p)), -1.0, 1.0)) / (kTwoPi / 2);
    } else if (shape == int(AnalyticShape::DISK)) {
      u = std::sqrt(p[0] * p[0] + p[1] * p[1]);
      v = turns(p[0], p[1]);
    } else {
      u = turns(p[0], p[1]);
      v = p[2];
    }
  }
  return found;
}

double3 transform_point(const float4x4 &m, float3 p) {
  double3 r{};
  for (int i = 0; i < 3; ++i)
    r[i] = double(m[0][i]) * p.x + double(m[1][i]) * p.y + double(m[2][i]) * p.z + m[3][i];
  return r;
}

/// `silhouette_margin`: rays whose line passes within this many radii of an
/// analytic shape's silhouette are ambiguous.
HostHit brute_force(const std::vector<HostInstance> &instances, float3 origin, float3 direction,
                    float t_min, float t_max, uint32_t mask, bool opaque_only = false,
                    double silhouette_margin = 1e-3) {
  HostHit best;
  double3 o = to_double(origin), d = to_double(direction);
  double closest = t_max;
  for (uint32_t i = 0; i < instances.size(); ++i) {
    const HostInstance &instance = instances[i];
    if ((instance.mask & mask) == 0 || (opaque_only && !instance.opaque))
      continue;
    if (instance.shape >= 0) {
      double3 local_o, local_d;
      to_object(instance.transform, o, d, local_o, local_d);
      double t, u, v;
      bool ambiguous = false;
      bool hit = intersect_shape(instance.shape, local_o, local_d, t_min, closest, t, u, v, ambiguous,
                                 silhouette_margin);
      best.ambiguous |= ambiguous;
      if (hit) {
        closest = t;
        bool ambiguous_before = best.ambiguous;
        best = {true, i, 0, t, u, v, 1, instance.shape, ambiguous_before};
      }
      continue;
    }
    for (uint32_t p = 0; p < instance.mesh->triangles.size(); ++p) {
      Triangle tri = instance.mesh->triangles[p];
      double t, u, v;
      if (intersect_triangle(o, d, transform_point(instance.transform, instance.mesh->vertices[tri.i0]),
                             transform_point(instance.transform, instance.mesh->vertices[tri.i1]),
                             transform_point(instance.transform, instance.mesh->vertices[tri.i2]),
                             t_min, closest, t, u, v)) {
        closest = t;
        best = {true, i, p, t, u, v, std::min({u, v, 1 - u - v}), -1, best.ambiguous};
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

/// How closely analytic shapes must agree: rays within `silhouette` radii
/// of a silhouette are ambiguous, (u, v) within `uv`, at most a fraction
/// `skipped` of the rays ambiguous.
struct Tolerances {
  double silhouette = 1e-3, uv = 1e-3, skipped = 0.02;
};

/// Compares the (u, v) of an analytic hit: azimuths in turns (across the
/// seam), none at the sphere's poles or the disk's centre.
void expect_surface_parameters(int shape, float2 got, const HostHit &want, size_t ray, double tolerance) {
  bool sphere = shape == int(AnalyticShape::SPHERE), disk = shape == int(AnalyticShape::DISK);
  EXPECT_TRUE(got.x >= 0.f && got.x <= 1.f && got.y >= 0.f && got.y <= 1.f)
      << "ray " << ray << ": (u, v) = (" << got.x << ", " << got.y << ")";
  if (disk) {
    EXPECT_NEAR(got.x, want.u, tolerance) << "ray " << ray << " (disk radius)";
    if (want.u > 1e-2) {
      EXPECT_LT(turn_distance(got.y, want.v), tolerance) << "ray " << ray << ": disk v " << got.y << ", want " << want.v;
    }
    return;
  }
  if (!sphere || std::sin(want.v * kTwoPi / 2) > 1e-2) {
    EXPECT_LT(turn_distance(got.x, want.u), tolerance) << "ray " << ray << ": u " << got.x << ", want " << want.u;
  }
  EXPECT_NEAR(got.y, want.v, tolerance) << "ray " << ray << " (v)";
}

/// Checks device results against the brute force; rays passing within
/// `edge_tolerance` (barycentric) of an edge may hit either neighbour, and
/// rays the brute force calls ambiguous for an analytic shape may differ.
/// Returns the number of rays compared that hit.
size_t expect_agreement(const std::vector<HostInstance> &instances, const std::vector<RayQuery> &rays,
                        const std::vector<TraceResult> &results, uint32_t mask = 0xff,
                        Tolerances tolerances = {}) {
  size_t hits = 0, mismatches = 0, skipped = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const RayQuery &q = rays[i];
    HostHit want = brute_force(instances, q.origin, q.direction, q.t_min, q.t_max, mask, false,
                               tolerances.silhouette);
    HostHit want_any = brute_force(instances, q.origin, q.direction, q.t_min, q.t_max, mask, true,
                                   tolerances.silhouette);
    const TraceResult &got = results[i];
    bool got_hit = got.instance != ~0u;
    if (want.ambiguous || want_any.ambiguous) {
      ++skipped;
      continue;
    }
    bool ambiguous = want.hit && want.edge < 1e-5;
    if (!ambiguous && got_hit != want.hit) {
      ADD_FAILURE() << "ray " << i << ": device " << (got_hit ? "hits" : "misses")
                    << ", brute force " << (want.hit ? "hits" : "misses") << " (t " << want.t << ")";
      if (++mismatches > 10)
        return hits;
      continue;
    }
    if (!ambiguous && bool(got.any) != want_any.hit)
      ADD_FAILURE() << "ray " << i << ": intersect_any says " << got.any;
    if (!want.hit || !got_hit)
      continue;
    ++hits;
    EXPECT_NEAR(got.t, want.t, 1e-4 * std::max(1.0, want.t)) << "ray " << i;
    if (got.instance == want.instance && got.primitive == want.primitive && want.shape >= 0) {
      expect_surface_parameters(want.shape, got.barycentrics, want, i, tolerances.uv);
    } else if (got.instance == want.instance && got.primitive == want.primitive) {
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
  EXPECT_LT(skipped, tolerances.skipped * double(rays.size()) + 2)
      << "too many rays are ambiguous for the test to mean much";
  if (skipped > 0)
    std::printf("[ measured ] %zu rays: %zu hits compared, %zu ambiguous (near a silhouette, rim or window bound)\n",
                rays.size(), hits, skipped);
  return hits;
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

//===----------------------------------------------------------------------===//
// Analytic shapes
//===----------------------------------------------------------------------===//

namespace {

const char *shape_name(AnalyticShape shape) {
  return shape == AnalyticShape::SPHERE ? "sphere" : shape == AnalyticShape::DISK ? "disk" : "cylinder";
}

/// translate * rotate(random axis, random angle) * scale, as float columns:
/// scales in [0.3, 1.2], the same on every axis when `uniform_scale`.
float4x4 random_transform(std::mt19937 &rng, bool uniform_scale, float extent = 1.5f) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> angle{-3.14159, 3.14159}, scale{0.3, 1.2}, offset{-extent, extent};
  double3 axis{normal(rng), normal(rng), normal(rng)};
  double length = std::sqrt(dot(axis, axis));
  double x = axis[0] / length, y = axis[1] / length, z = axis[2] / length;
  double a = angle(rng), c = std::cos(a), s = std::sin(a), t = 1 - c;
  double r[3][3] = {{t * x * x + c, t * x * y - s * z, t * x * z + s * y},
                    {t * x * y + s * z, t * y * y + c, t * y * z - s * x},
                    {t * x * z - s * y, t * y * z + s * x, t * z * z + c}};
  double k[3] = {scale(rng), scale(rng), scale(rng)};
  if (uniform_scale)
    k[1] = k[2] = k[0];
  float4x4 m{1.f};
  for (int column = 0; column < 3; ++column)
    for (int row = 0; row < 3; ++row)
      m[column][row] = float(r[row][column] * k[column]);
  m[3] = float4{float(offset(rng)), float(offset(rng)), float(offset(rng)), 1.f};
  return m;
}

float3 to_float(double3 p) { return {float(p[0]), float(p[1]), float(p[2])}; }

/// A point on or near the shape in object space, and one inside it (the
/// sphere's and cylinder's interior; beside the disk).
float3 near_shape(std::mt19937 &rng, AnalyticShape shape, bool interior) {
  std::uniform_real_distribution<float> unit{-1.f, 1.f}, radial{0.9f, 1.1f}, height{-0.1f, 1.1f};
  std::uniform_real_distribution<float> turn{0.f, float(kTwoPi)};
  float phi = turn(rng), r = interior ? 0.8f * (unit(rng) * 0.5f + 0.5f) : radial(rng);
  switch (shape) {
  case AnalyticShape::SPHERE: {
    float z = unit(rng), ring = std::sqrt(std::max(0.f, 1.f - z * z));
    return float3{ring * std::cos(phi), ring * std::sin(phi), z} * r;
  }
  case AnalyticShape::DISK:
    return float3{r * std::cos(phi), r * std::sin(phi), interior ? 0.3f * unit(rng) : 0.f};
  default:
    return float3{r * std::cos(phi), r * std::sin(phi), interior ? 0.5f + 0.4f * unit(rng) : height(rng)};
  }
}

/// Rays at and around the instances: from outside towards points near a
/// random instance's surface, every fifth from inside it, and some with a
/// window (t_min or t_max) that cuts the near or the far root.
std::vector<RayQuery> rays_at_shapes(std::mt19937 &rng, const std::vector<HostInstance> &instances,
                                     size_t count, std::vector<size_t> *from_inside = nullptr) {
  std::uniform_real_distribution<float> position{-4.f, 4.f}, window{0.2f, 1.f};
  std::vector<RayQuery> rays;
  for (size_t r = 0; r < count; ++r) {
    const HostInstance &aim = instances[rng() % instances.size()];
    AnalyticShape shape = aim.shape >= 0 ? AnalyticShape(aim.shape) : AnalyticShape::SPHERE;
    float3 target = to_float(transform_point(aim.transform, near_shape(rng, shape, false)));
    float3 origin{position(rng), position(rng), position(rng)};
    bool inside = r % 5 == 0 && aim.shape >= 0;
    if (inside)
      origin = to_float(transform_point(aim.transform, near_shape(rng, shape, true)));
    RayQuery q{origin, target - origin, 0.f, 1e30f};
    if (r % 6 == 1)
      q.t_max = window(rng);
    if (r % 6 == 2)
      q.t_min = window(rng);
    if (inside && from_inside && q.t_min == 0.f && q.t_max == 1e30f &&
        aim.shape == int(AnalyticShape::SPHERE))
      from_inside->push_back(rays.size());
    rays.push_back(q);
  }
  return rays;
}

} // namespace

TEST_F(Conformance, AnalyticShapesAgreeWithDoublePrecision) {
  std::mt19937 rng{21};
  for (AnalyticShape shape : {AnalyticShape::SPHERE, AnalyticShape::DISK, AnalyticShape::CYLINDER}) {
    SCOPED_TRACE(shape_name(shape));
    // Six instances, alternately uniformly and non-uniformly scaled.
    std::vector<HostInstance> instances;
    Accel accel = device().create_accel();
    for (int i = 0; i < 6; ++i) {
      instances.push_back({nullptr, random_transform(rng, i % 2 == 0), 0xff, true, int(shape)});
      accel.emplace_back(shape, instances.back().transform);
    }
    stream() << accel.build() << synchronize();
    std::vector<size_t> from_inside;
    std::vector<RayQuery> rays = rays_at_shapes(rng, instances, 1500, &from_inside);
    std::vector<TraceResult> results = trace(accel, rays);
    EXPECT_GT(expect_agreement(instances, rays, results), 500u);
    for (const TraceResult &r : results)
      if (r.instance != ~0u) {
        EXPECT_EQ(r.primitive, 0u);
      }
    // A ray from inside a sphere hits it (its far side, or another first).
    if (shape == AnalyticShape::SPHERE) {
      EXPECT_GT(from_inside.size(), 20u);
      for (size_t i : from_inside)
        EXPECT_NE(results[i].instance, ~0u) << "ray " << i << " from inside a sphere misses";
    }
  }
}

TEST_F(Conformance, SmallDistantShapesKeepTheirSilhouettes) {
  // Spheres and cylinders of radius 0.01 to 0.02 at 30 to 60 from the rays'
  // origins: 3000 to 6000 radii, in object space. The textbook
  // discriminant B^2 - AC would cancel to noise in float; the formulation
  // every backend shares keeps the silhouette within a few ulps of |o|
  // (here 1e-2 radii) and t within 1e-4. (u, v) come from the object-space
  // hit point o + t d, whose cancellation costs a few ulps of |o| too.
  std::mt19937 rng{27};
  std::uniform_real_distribution<float> unit{-1.f, 1.f}, radius{0.01f, 0.02f}, distance{30.f, 60.f};
  std::vector<HostInstance> instances;
  Accel accel = device().create_accel();
  for (int i = 0; i < 8; ++i) {
    float3 direction{unit(rng), unit(rng), unit(rng)};
    float3 centre = direction * float(distance(rng) / std::sqrt(dot(to_double(direction), to_double(direction))));
    float4x4 m = random_transform(rng, i % 2 == 0);
    float r = radius(rng);
    for (int c = 0; c < 3; ++c)
      m[c] = m[c] * r;
    m[3] = float4{centre.x, centre.y, centre.z, 1.f};
    AnalyticShape shape = i % 4 == 3 ? AnalyticShape::CYLINDER : AnalyticShape::SPHERE;
    instances.push_back({nullptr, m, 0xff, true, int(shape)});
    accel.emplace_back(shape, m);
  }
  stream() << accel.build() << synchronize();
  std::vector<RayQuery> rays;
  for (int r = 0; r < 1000; ++r) {
    const HostInstance &aim = instances[rng() % instances.size()];
    AnalyticShape shape = AnalyticShape(aim.shape);
    float3 target = to_float(transform_point(aim.transform, near_shape(rng, shape, false)));
    float3 origin{unit(rng), unit(rng), unit(rng)};
    rays.push_back({origin, target - origin, 0.f, 1e30f});
  }
  // Half the targets lie within 10% of a radius of the silhouette, so many
  // more rays than elsewhere are within its 1e-2 radii.
  EXPECT_GT(expect_agreement(instances, rays, trace(accel, rays), 0xff, {1e-2, 5e-3, 0.1}), 300u);
}

TEST_F(Conformance, AnalyticShapesAtKnownPoints) {
  // A sphere of radius 0.5 at (2, 0, 0); a disk of radius 2 at z = 1 turned
  // by 90 degrees about z; a cylinder of radius 0.5 and height 4 along z.
  float4x4 sphere{1.f}, disk{1.f}, cylinder{1.f};
  sphere[0] = {0.5f, 0, 0, 0};
  sphere[1] = {0, 0.5f, 0, 0};
  sphere[2] = {0, 0, 0.5f, 0};
  sphere[3] = {2, 0, 0, 1};
  disk[0] = {0, 2, 0, 0};
  disk[1] = {-2, 0, 0, 0};
  disk[2] = {0, 0, 2, 0};
  disk[3] = {0, 0, 1, 1};
  cylinder[0] = {0.5f, 0, 0, 0};
  cylinder[1] = {0, 0.5f, 0, 0};
  cylinder[2] = {0, 0, 4, 0};
  cylinder[3] = {-3, 0, -2, 1};
  Accel accel = device().create_accel();
  accel.emplace_back(AnalyticShape::SPHERE, sphere);
  accel.emplace_back(AnalyticShape::DISK, disk);
  accel.emplace_back(AnalyticShape::CYLINDER, cylinder);
  stream() << accel.build() << synchronize();
  struct Case {
    RayQuery ray;
    uint instance;
    float t, u, v;
  };
  std::vector<Case> cases{
      // The sphere from the origin: object point (-1, 0, 0), phi = pi, theta = pi / 2.
      {{{0, 0, 0}, {1, 0, 0}, 0.f, 1e30f}, 0, 1.5f, 0.5f, 0.5f},
      // From its centre upwards, the direction 4 long: t = 0.125, the pole v = 0.
      {{{2, 0, 0}, {0, 0, 4}, 0.f, 1e30f}, 0, 0.125f, 0.f, 0.f},
      // A window past the near root: the far side, (1, 0, 0), u = 0.
      {{{0, 0, 0}, {1, 0, 0}, 1.6f, 1e30f}, 0, 2.5f, 0.f, 0.5f},
      // Along +y: object (0, -1, 0), phi = 3 pi / 2.
      {{{2, -3, 0}, {0, 1, 0}, 0.f, 1e30f}, 0, 2.5f, 0.75f, 0.5f},
      // Grazing: tangent at (2, 0.5, 0), object (0, 1, 0) (H = 0 exactly).
      {{{0, 0.5f, 0}, {1, 0, 0}, 0.f, 1e30f}, 0, 2.f, 0.25f, 0.5f},
      // The disk from above at world (0, 1, 1): object (0.5, 0, 0): radius 0.5, phi 0.
      {{{0, 1, 3}, {0, 0, -1}, 0.f, 1e30f}, 1, 2.f, 0.5f, 0.f},
      // From below (two-sided) at world (-1, 0, 1): object (0, 0.5, 0): phi = pi / 2.
      {{{-1, 0, -1}, {0, 0, 1}, 0.f, 1e30f}, 1, 2.f, 0.5f, 0.25f},
      // The cylinder from +x at world (-2.5, 0, 0): object (1, 0, 0.5).
      {{{0, 0, 0}, {-1, 0, 0}, 0.f, 1e30f}, 2, 2.5f, 0.f, 0.5f},
      // From inside it, towards -x: object (-1, 0, 0.75).
      {{{-3, 0, 1}, {-2, 0, 0}, 0.f, 1e30f}, 2, 0.25f, 0.5f, 0.75f},
  };
  std::vector<RayQuery> rays;
  for (const Case &c : cases)
    rays.push_back(c.ray);
  // Misses: the near root cut by t_max; past the cylinder's top; t_min >
  // t_max; passing the sphere 2e-5 radii outside its silhouette.
  rays.push_back({{0, 0, 0}, {1, 0, 0}, 0.f, 1.4f});
  rays.push_back({{0, 0.50001f, 0}, {1, 0, 0}, 0.f, 1e30f});
  rays.push_back({{0, 0, 3}, {-1, 0, 0}, 0.f, 1e30f});
  rays.push_back({{0, 0, 0}, {1, 0, 0}, 2.f, 1.f});
  std::vector<TraceResult> results = trace(accel, rays);
  for (size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE("case " + std::to_string(i));
    EXPECT_EQ(results[i].instance, cases[i].instance);
    EXPECT_EQ(results[i].primitive, 0u);
    EXPECT_NEAR(results[i].t, cases[i].t, 1e-5f);
    EXPECT_LT(turn_distance(results[i].barycentrics.x, cases[i].u), 1e-5);
    EXPECT_LT(turn_distance(results[i].barycentrics.y, cases[i].v), 1e-5);
    EXPECT_EQ(results[i].any, 1u);
  }
  for (size_t i = cases.size(); i < rays.size(); ++i) {
    EXPECT_EQ(results[i].instance, ~0u) << "ray " << i;
    EXPECT_EQ(results[i].any, 0u) << "ray " << i;
  }
}

TEST_F(Conformance, AnalyticShapesAmongMeshes) {
  std::mt19937 rng{23};
  HostMesh soup = random_soup(rng, 150);
  HostMesh ball = icosphere(2);
  DeviceMesh soup_mesh{soup}, ball_mesh{ball};
  // Meshes and shapes overlap; masks 1, 2 and 4; every third shape and the
  // soup's second instance do not occlude.
  std::vector<HostInstance> instances{{&soup, random_transform(rng, true), 0x1},
                                      {&ball, random_transform(rng, false), 0x2}};
  for (int i = 0; i < 9; ++i)
    instances.push_back({nullptr, random_transform(rng, i % 2 == 0), i % 4 == 3 ? 0x4u : 0x1u << (i % 2),
                         i % 3 != 2, i % 3});
  instances.push_back({&soup, random_transform(rng, false), 0x4, false});
  Accel accel = device().create_accel();
  auto add = [&](const HostInstance &instance) {
    if (instance.shape >= 0)
      accel.emplace_back(AnalyticShape(instance.shape), instance.transform, instance.mask, instance.opaque);
    else
      accel.emplace_back(instance.mesh == &soup ? soup_mesh.mesh : ball_mesh.mesh, instance.transform,
                         instance.mask, instance.opaque);
  };
  for (const HostInstance &instance : instances)
    add(instance);
  stream() << accel.build() << synchronize();
  std::vector<RayQuery> rays = rays_at_shapes(rng, instances, 3000);
  std::map<int, size_t> kinds;
  for (uint32_t mask : {0xffu, 0x1u, 0x2u, 0x4u}) {
    SCOPED_TRACE("mask " + std::to_string(mask));
    std::vector<TraceResult> results = trace(accel, rays, mask);
    expect_agreement(instances, rays, results, mask);
    for (const TraceResult &r : results)
      if (r.instance < instances.size())
        ++kinds[instances[r.instance].shape];
  }
  // Closest hits land on meshes and on every kind of shape.
  for (int kind : {-1, 0, 1, 2})
    EXPECT_GT(kinds[kind], 50u) << "kind " << kind;

  // instance_transform gives back every instance's matrix, shapes included.
  Kernel1D read_transforms = [](AccelVar accel, BufferVar<float4x4> out) {
    UInt i = dispatch_id().x;
    out.write(i, accel.instance_transform(i));
  };
  auto shader = device().compile(read_transforms);
  Buffer<float4x4> matrices = device().create_buffer<float4x4>(instances.size() + 1);
  stream() << shader(accel, matrices).dispatch(uint32_t(instances.size() + 1));
  std::vector<float4x4> got = download(matrices);
  for (size_t i = 0; i <= instances.size(); ++i)
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r)
        EXPECT_EQ(got[i][c][r], i < instances.size() ? instances[i].transform[c][r] : (c == r ? 1.f : 0.f))
            << "instance " << i;

  // Moving a sphere, a cylinder and a mesh, then refitting (PREFER_UPDATE)
  // and rebuilding, moves their hits; so do new masks and opaque flags.
  for (size_t i : {size_t{2}, size_t{4}, size_t{1}}) {
    instances[i].transform = random_transform(rng, i != 4);
    accel.set_transform(i, instances[i].transform);
  }
  instances[3].mask = 0x2;
  accel.set_mask(3, 0x2);
  instances[5].opaque = !instances[5].opaque;
  accel.set_opaque(5, instances[5].opaque);
  for (AccelBuildRequest request : {AccelBuildRequest::PREFER_UPDATE, AccelBuildRequest::FORCE_BUILD}) {
    stream() << accel.build(request) << synchronize();
    std::vector<RayQuery> moved = rays_at_shapes(rng, instances, 1500);
    for (uint32_t mask : {0xffu, 0x2u})
      expect_agreement(instances, moved, trace(accel, moved, mask), mask);
  }

  // An accel of shapes only, one hidden by mask 0, one shape of each kind.
  Accel shapes = device().create_accel();
  std::vector<HostInstance> alone;
  for (int i = 0; i < 4; ++i) {
    alone.push_back({nullptr, random_transform(rng, false), i == 3 ? 0u : 0xffu, true, i % 3});
    shapes.emplace_back(AnalyticShape(i % 3), alone.back().transform, alone.back().mask);
  }
  stream() << shapes.build() << synchronize();
  std::vector<RayQuery> at_shapes = rays_at_shapes(rng, alone, 1000);
  expect_agreement(alone, at_shapes, trace(shapes, at_shapes));
}

TEST_F(Conformance, AnalyticShapesBadInputGivesClearErrors) {
  auto expect_error = [](const std::function<void()> &commands, const std::string &message) {
    try {
      commands();
      ADD_FAILURE() << "accepted; expected an error with \"" << message << "\"";
    } catch (const RuntimeError &e) {
      EXPECT_THAT(e.what(), HasSubstr(message));
    }
  };
  Accel accel = device().create_accel();
  accel.emplace_back(AnalyticShape::SPHERE);
  expect_error([&] { accel.emplace_back(AnalyticShape(7)); },
               "accel instance #1: unknown analytic shape 7");
  // A disk flattened to a line: singular.
  float4x4 flat{1.f};
  flat[1] = float4{0.f};
  accel.emplace_back(AnalyticShape::DISK, flat);
  expect_error([&] { stream() << accel.build() << synchronize(); },
               "accel build: instance #1 has a singular transform");
  accel.pop_back();
  float4x4 nan{1.f};
  nan[3][1] = std::numeric_limits<float>::quiet_NaN();
  accel.emplace_back(AnalyticShape::CYLINDER, nan);
  expect_error([&] { stream() << accel.build() << synchronize(); },
               "accel build: instance #1 has a non-finite transform");
  accel.pop_back();
  // A kind no backend knows, in a hand-made command.
  std::vector<AccelInstance> instances = accel.instances();
  instances.push_back(instances[0]);
  instances[1].kind = AccelInstanceKind(9);
  expect_error(
      [&] {
        stream() << std::make_unique<AccelBuildCommand>(accel.handle(), AccelBuildRequest::FORCE_BUILD,
                                                        instances)
                 << synchronize();
      },
      "accel build: instance #1 has an unknown kind 9");
  // The stream goes on: the unit sphere is hit at t = 2 from (0, 0, -3).
  stream() << accel.build() << synchronize();
  std::vector<TraceResult> hits = trace(accel, {{{0.f, 0.f, -3.f}, {0.f, 0.f, 1.f}, 0.f, 1e30f}});
  EXPECT_EQ(hits[0].instance, 0u);
  EXPECT_EQ(hits[0].primitive, 0u);
  EXPECT_FLOAT_EQ(hits[0].t, 2.f);
  EXPECT_NEAR(hits[0].barycentrics.y, 1.f, 1e-6f) << "theta = pi at the south pole";
}

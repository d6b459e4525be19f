//===- HostBvhTest.cpp - the host BVH builder and its traversal ------------===//
//
// The flattened accel against brute force: the same watertight test over all
// triangles (bit-exact), Moller-Trumbore in double (close), rays aimed at the
// vertices and edges of closed meshes (never a miss), instances against their
// meshes transformed to world space; the rounding details a kernel must share
// (exact edge-function signs, a table of bits, near-first order on ties, the
// closed interval); then the trees' invariants, refit, the layout's words,
// bad input; analytic shapes (spheres, disks, cylinders) against double
// precision, at known points, far away, and as instances among meshes; and
// the time of a 200k-triangle build.
//
//===----------------------------------------------------------------------===//

#include "host_bvh.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <stdexcept>

using namespace luisa::compute::backend;
using testing::HasSubstr;

namespace {

using Vec3 = std::array<float, 3>;
using Transform = std::array<float, 12>;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr Transform kIdentity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};

struct Mesh {
  std::vector<Vec3> vertices;
  std::vector<uint32_t> indices;

  [[nodiscard]] size_t triangle_count() const { return indices.size() / 3; }
  [[nodiscard]] MeshBuildInput input() const {
    return {reinterpret_cast<const std::byte *>(vertices.data()), vertices.size(), sizeof(Vec3),
            indices.data(), triangle_count()};
  }
  [[nodiscard]] std::array<Vec3, 3> triangle(size_t t) const {
    return {vertices[indices[3 * t]], vertices[indices[3 * t + 1]], vertices[indices[3 * t + 2]]};
  }
};

struct Ray {
  Vec3 origin, direction;
  float t_min = 0.0f, t_max = kInf;
};

float uniform(std::mt19937 &rng, float lo, float hi) {
  return std::uniform_real_distribution<float>{lo, hi}(rng);
}

Vec3 random_point(std::mt19937 &rng, float lo, float hi) {
  return {uniform(rng, lo, hi), uniform(rng, lo, hi), uniform(rng, lo, hi)};
}

std::array<double, 3> random_unit(std::mt19937 &rng) {
  std::normal_distribution<double> normal;
  std::array<double, 3> v{normal(rng), normal(rng), normal(rng)};
  double length = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  for (double &x : v)
    x /= length;
  return v;
}

/// n triangles of size 0.01 to 0.2 in the unit cube; with `degenerate`, every
/// 13th has coincident or collinear vertices.
Mesh random_soup(uint32_t seed, size_t n, bool degenerate) {
  std::mt19937 rng{seed};
  Mesh mesh;
  for (size_t t = 0; t < n; ++t) {
    Vec3 c = random_point(rng, 0.0f, 1.0f);
    float size = uniform(rng, 0.01f, 0.2f);
    Vec3 p[3];
    for (Vec3 &v : p)
      for (int k = 0; k < 3; ++k)
        v[k] = c[k] + size * uniform(rng, -1.0f, 1.0f);
    if (degenerate && t % 13 == 5)
      p[2] = p[1]; // two coincident vertices
    if (degenerate && t % 13 == 9)
      for (int k = 0; k < 3; ++k) // collinear: the midpoint of the others
        p[2][k] = 0.5f * p[0][k] + 0.5f * p[1][k];
    for (const Vec3 &v : p) {
      mesh.indices.push_back(uint32_t(mesh.vertices.size()));
      mesh.vertices.push_back(v);
    }
  }
  return mesh;
}

/// Rays from around the unit cube towards points in it, some with zero or
/// negative-zero direction components and some with a finite t_max.
Ray random_ray(std::mt19937 &rng) {
  Ray ray;
  ray.origin = random_point(rng, -1.0f, 2.0f);
  Vec3 target = random_point(rng, 0.0f, 1.0f);
  for (int k = 0; k < 3; ++k)
    ray.direction[k] = target[k] - ray.origin[k];
  uint32_t kind = rng() % 10;
  if (kind == 0)
    ray.direction[rng() % 3] = 0.0f;
  if (kind == 1)
    ray.direction[rng() % 3] = -0.0f;
  if (kind == 2)
    ray.t_max = uniform(rng, 0.2f, 1.0f);
  if (kind == 3)
    ray.t_min = uniform(rng, 0.1f, 0.6f);
  return ray;
}

MeshBuildInput empty_input() { return {}; }

/// A direction from `origin` to a random point inside a random triangle.
Vec3 aim_at_triangle(const Mesh &mesh, std::mt19937 &rng, const Vec3 &origin) {
  auto [v0, v1, v2] = mesh.triangle(rng() % mesh.triangle_count());
  float a = uniform(rng, 0, 1), b = uniform(rng, 0, 1 - a);
  Vec3 d;
  for (int k = 0; k < 3; ++k)
    d[k] = v0[k] + a * (v1[k] - v0[k]) + b * (v2[k] - v0[k]) - origin[k];
  return d;
}

std::vector<BvhWord> single_instance_accel(const HostMeshBvh &bvh, const Transform &transform = kIdentity) {
  HostInstance instance{&bvh, transform, 0xFFu, true};
  return flatten_accel(std::span{&instance, 1});
}

/// The closest hit over all triangles in index order, first found on ties.
HostHit brute_force(const Mesh &mesh, const Ray &ray) {
  HostHit best;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    auto [v0, v1, v2] = mesh.triangle(t);
    auto hit = intersect_triangle(ray.origin, ray.direction, v0, v1, v2, ray.t_min, ray.t_max);
    if (hit && (best.instance == ~0u || hit->t < best.t))
      best = {0, uint32_t(t), hit->bary_u, hit->bary_v, hit->t};
  }
  return best;
}

/// Moller-Trumbore in double.
struct DoubleHit {
  bool plane = false; ///< the ray is not parallel to the triangle
  double t = 0, u = 0, v = 0, cosine = 0;
  [[nodiscard]] double edge_margin() const { return std::min({u, v, 1.0 - u - v}); }
};

DoubleHit moller_trumbore(const std::array<double, 3> &o, const std::array<double, 3> &d,
                          const std::array<std::array<double, 3>, 3> &v) {
  auto sub = [](const std::array<double, 3> &a, const std::array<double, 3> &b) {
    return std::array<double, 3>{a[0] - b[0], a[1] - b[1], a[2] - b[2]};
  };
  auto cross = [](const std::array<double, 3> &a, const std::array<double, 3> &b) {
    return std::array<double, 3>{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                                 a[0] * b[1] - a[1] * b[0]};
  };
  auto dot = [](const std::array<double, 3> &a, const std::array<double, 3> &b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  };
  auto e1 = sub(v[1], v[0]), e2 = sub(v[2], v[0]);
  auto p = cross(d, e2);
  double det = dot(e1, p);
  DoubleHit hit;
  auto n = cross(e1, e2);
  double scale = std::sqrt(dot(n, n) * dot(d, d));
  if (scale == 0.0 || det == 0.0)
    return hit;
  hit.plane = true;
  hit.cosine = std::abs(dot(n, d)) / scale;
  auto s = sub(o, v[0]);
  auto q = cross(s, e1);
  hit.u = dot(s, p) / det;
  hit.v = dot(d, q) / det;
  hit.t = dot(e2, q) / det;
  return hit;
}

std::array<double, 3> to_double(const Vec3 &v) { return {v[0], v[1], v[2]}; }

//===----------------------------------------------------------------------===//
// Tree checks
//===----------------------------------------------------------------------===//

struct Box {
  Vec3 lo, hi;
  [[nodiscard]] bool contains(const Box &other) const {
    for (int k = 0; k < 3; ++k)
      if (!(lo[k] <= other.lo[k] && other.hi[k] <= hi[k]))
        return false;
    return true;
  }
  [[nodiscard]] bool contains(const Vec3 &p) const { return contains(Box{p, p}); }
};

float bits_float(uint32_t bits) { return std::bit_cast<float>(bits); }

Box node_box(std::span<const BvhWord> nodes, uint32_t i) {
  const BvhWord &a = nodes[2 * i], &b = nodes[2 * i + 1];
  return {{bits_float(a.x), bits_float(a.y), bits_float(a.z)}, {bits_float(b.x), bits_float(b.y), bits_float(b.z)}};
}

Vec3 word_point(const BvhWord &w) { return {bits_float(w.x), bits_float(w.y), bits_float(w.z)}; }

struct TreeReport {
  uint32_t max_depth = 0; ///< interior nodes on the longest path
  size_t leaves = 0;
  std::vector<uint32_t> primitives; ///< the leaves' primitives, in depth-first order
};

/// Walks a tree checking its layout: depth-first order (left = next, right =
/// the node after the left subtree, every node reached once), children inside
/// their parent, leaves of 1 to max_leaf primitives, each inside its leaf
/// (`inside(leaf box, primitive)`). A mesh's leaves (`ordered`) hold
/// [0, primitive_count) in order; the top level's are for the caller to check.
TreeReport check_tree(std::span<const BvhWord> nodes, size_t primitive_count, uint32_t max_leaf,
                      const std::function<bool(const Box &, uint32_t)> &inside, bool ordered = true) {
  TreeReport report;
  if (primitive_count == 0) {
    EXPECT_TRUE(nodes.empty());
    return report;
  }
  EXPECT_EQ(nodes.size() % 2, 0u);
  uint32_t node_count = uint32_t(nodes.size() / 2);
  std::function<uint32_t(uint32_t, uint32_t)> visit = [&](uint32_t i, uint32_t depth) -> uint32_t {
    if (i >= node_count) {
      ADD_FAILURE() << "node " << i << " is past the " << node_count << " nodes";
      return node_count;
    }
    Box box = node_box(nodes, i);
    uint32_t a = nodes[2 * i].w, b = nodes[2 * i + 1].w;
    uint32_t count = b >> 2;
    if (count > 0) {
      report.max_depth = std::max(report.max_depth, depth);
      ++report.leaves;
      EXPECT_LE(count, max_leaf) << "leaf " << i;
      EXPECT_EQ(b & 3, 0u) << "leaf " << i;
      for (uint32_t p = a; p < a + count; ++p) {
        report.primitives.push_back(p);
        EXPECT_TRUE(inside(box, p)) << "primitive " << p << " is outside leaf " << i;
      }
      return i + 1;
    }
    EXPECT_LE(b & 3, 2u) << "node " << i;
    EXPECT_TRUE(box.contains(node_box(nodes, i + 1))) << "left child of " << i;
    uint32_t after_left = visit(i + 1, depth + 1);
    EXPECT_EQ(a, after_left) << "right child of " << i;
    if (a >= node_count)
      return node_count;
    EXPECT_TRUE(box.contains(node_box(nodes, a))) << "right child of " << i;
    return visit(a, depth + 1);
  };
  EXPECT_EQ(visit(0, 0), node_count);
  if (ordered) {
    std::vector<uint32_t> all(primitive_count);
    std::iota(all.begin(), all.end(), 0u);
    EXPECT_TRUE(report.primitives == all) << "the leaves do not hold [0, " << primitive_count
                                          << ") once each, in order";
  }
  EXPECT_LE(report.max_depth, kBvhStackSize);
  return report;
}

/// The bottom-level checks, plus: the triangle words are the input's
/// vertices, and every primitive appears exactly once.
TreeReport check_mesh_bvh(const HostMeshBvh &bvh, const Mesh &mesh) {
  EXPECT_EQ(bvh.triangle_count(), mesh.triangle_count());
  EXPECT_EQ(bvh.triangles().size(), 3 * mesh.triangle_count());
  std::vector<int> seen(mesh.triangle_count());
  for (size_t j = 0; j < bvh.triangle_count(); ++j) {
    uint32_t p = bvh.triangles()[3 * j].w;
    if (p >= mesh.triangle_count()) {
      ADD_FAILURE() << "triangle " << j << " names primitive " << p;
      continue;
    }
    ++seen[p];
    auto expected = mesh.triangle(p);
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(word_point(bvh.triangles()[3 * j + c]), expected[c]) << "triangle " << j;
      if (c > 0) {
        EXPECT_EQ(bvh.triangles()[3 * j + c].w, 0u);
      }
    }
  }
  for (size_t p = 0; p < seen.size(); ++p)
    EXPECT_EQ(seen[p], 1) << "primitive " << p << " appears " << seen[p] << " times";
  TreeReport report = check_tree(bvh.nodes(), bvh.triangle_count(), kBvhMaxLeafTriangles,
                                 [&](const Box &box, uint32_t j) {
                                   for (int c = 0; c < 3; ++c)
                                     if (!box.contains(word_point(bvh.triangles()[3 * j + c])))
                                       return false;
                                   return true;
                                 });
  if (bvh.node_count() > 0) {
    Box root = node_box(bvh.nodes(), 0);
    EXPECT_EQ(bvh.bounds_min(), root.lo);
    EXPECT_EQ(bvh.bounds_max(), root.hi);
  }
  return report;
}

/// trace_closest equals brute force: the same t bit for bit, the same
/// primitive unless another one ties at that t, the same barycentrics then;
/// trace_any agrees with whether brute force hits. Returns the hit count.
size_t expect_matches_brute_force(const Mesh &mesh, std::span<const BvhWord> accel, const Ray &ray) {
  HostHit expected = brute_force(mesh, ray);
  HostHit hit = trace_closest(accel, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu);
  EXPECT_EQ(trace_any(accel, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu),
            expected.instance != ~0u);
  EXPECT_EQ(hit.instance, expected.instance);
  if (expected.instance == ~0u || hit.instance == ~0u)
    return 0;
  EXPECT_EQ(hit.t, expected.t);
  if (hit.primitive == expected.primitive) {
    EXPECT_EQ(hit.bary_u, expected.bary_u);
    EXPECT_EQ(hit.bary_v, expected.bary_v);
  } else if (hit.primitive < mesh.triangle_count()) {
    auto [v0, v1, v2] = mesh.triangle(hit.primitive);
    auto own = intersect_triangle(ray.origin, ray.direction, v0, v1, v2, ray.t_min, ray.t_max);
    EXPECT_TRUE(own && own->t == expected.t)
        << "primitive " << hit.primitive << " instead of " << expected.primitive << " without a tie";
  } else {
    ADD_FAILURE() << "primitive " << hit.primitive << " is not in the mesh";
  }
  return 1;
}

//===----------------------------------------------------------------------===//
// Closed meshes
//===----------------------------------------------------------------------===//

Mesh icosphere(int subdivisions) {
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<std::array<double, 3>> points{{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0},
                                            {0, -1, g}, {0, 1, g}, {0, -1, -g}, {0, 1, -g},
                                            {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  std::vector<uint32_t> faces{0, 11, 5, 0, 5, 1,  0, 1,  7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
                              4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
                              6, 8,  3, 8, 9, 4,  9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
  for (auto &p : points) {
    double length = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    for (double &x : p)
      x /= length;
  }
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> midpoints;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      auto key = std::minmax(a, b);
      auto [it, inserted] = midpoints.try_emplace({key.first, key.second}, uint32_t(points.size()));
      if (inserted) {
        std::array<double, 3> m;
        for (int k = 0; k < 3; ++k)
          m[k] = points[a][k] + points[b][k];
        double length = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
        for (double &x : m)
          x /= length;
        points.push_back(m);
      }
      return it->second;
    };
    std::vector<uint32_t> finer;
    for (size_t f = 0; f < faces.size(); f += 3) {
      uint32_t a = faces[f], b = faces[f + 1], c = faces[f + 2];
      uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      finer.insert(finer.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    faces = std::move(finer);
  }
  Mesh mesh;
  for (const auto &p : points)
    mesh.vertices.push_back({float(p[0]), float(p[1]), float(p[2])});
  mesh.indices = faces;
  return mesh;
}

/// The surface of [-1, 1]^3 as an n x n grid of quads per face, vertices
/// shared along the cube's edges.
Mesh cube_grid(int n) {
  Mesh mesh;
  std::map<std::array<int, 3>, uint32_t> ids;
  auto vertex = [&](std::array<int, 3> g) {
    auto [it, inserted] = ids.try_emplace(g, uint32_t(mesh.vertices.size()));
    if (inserted)
      mesh.vertices.push_back({float(-1.0 + 2.0 * g[0] / n), float(-1.0 + 2.0 * g[1] / n),
                               float(-1.0 + 2.0 * g[2] / n)});
    return it->second;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side : {0, n}) {
      int u_axis = (axis + 1) % 3, v_axis = (axis + 2) % 3;
      for (int u = 0; u < n; ++u)
        for (int v = 0; v < n; ++v) {
          auto corner = [&](int du, int dv) {
            std::array<int, 3> g{};
            g[axis] = side;
            g[u_axis] = u + du;
            g[v_axis] = v + dv;
            return vertex(g);
          };
          uint32_t a = corner(0, 0), b = corner(1, 0), c = corner(1, 1), d = corner(0, 1);
          // Alternate the diagonal so that both directions of shared edges occur.
          if ((u + v) % 2 == 0)
            mesh.indices.insert(mesh.indices.end(), {a, b, c, a, c, d});
          else
            mesh.indices.insert(mesh.indices.end(), {a, b, d, b, c, d});
        }
    }
  return mesh;
}

/// Every edge of a closed mesh is shared by exactly two triangles.
void expect_closed(const Mesh &mesh) {
  std::map<std::pair<uint32_t, uint32_t>, int> uses;
  for (size_t t = 0; t < mesh.triangle_count(); ++t)
    for (int c = 0; c < 3; ++c) {
      auto key = std::minmax(mesh.indices[3 * t + c], mesh.indices[3 * t + (c + 1) % 3]);
      ++uses[{key.first, key.second}];
    }
  for (const auto &[edge, count] : uses)
    ASSERT_EQ(count, 2) << "edge " << edge.first << "-" << edge.second;
}

std::array<double, 3> outward_normal(const Mesh &mesh, size_t t) {
  auto [a, b, c] = mesh.triangle(t);
  std::array<double, 3> e1{double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
  std::array<double, 3> e2{double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
  std::array<double, 3> n{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                          e1[0] * e2[1] - e1[1] * e2[0]};
  double centroid_dot = n[0] * (double(a[0]) + b[0] + c[0]) + n[1] * (double(a[1]) + b[1] + c[1]) +
                        n[2] * (double(a[2]) + b[2] + c[2]);
  double length = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (double &x : n)
    x /= centroid_dot < 0 ? -length : length;
  return n;
}

struct Target {
  Vec3 point;
  std::vector<size_t> faces; ///< the triangles the point lies on
};

/// The mesh's vertices, its edges' midpoints and 3 random points per edge
/// (lerped in float), each with the triangles it lies on.
std::vector<Target> vertex_and_edge_targets(const Mesh &mesh, std::mt19937 &rng) {
  std::vector<std::vector<size_t>> vertex_faces(mesh.vertices.size());
  std::map<std::pair<uint32_t, uint32_t>, std::vector<size_t>> edge_faces;
  for (size_t t = 0; t < mesh.triangle_count(); ++t)
    for (int c = 0; c < 3; ++c) {
      uint32_t a = mesh.indices[3 * t + c], b = mesh.indices[3 * t + (c + 1) % 3];
      vertex_faces[a].push_back(t);
      auto key = std::minmax(a, b);
      edge_faces[{key.first, key.second}].push_back(t);
    }
  std::vector<Target> targets;
  for (size_t v = 0; v < mesh.vertices.size(); ++v)
    targets.push_back({mesh.vertices[v], vertex_faces[v]});
  for (const auto &[edge, faces] : edge_faces) {
    const Vec3 &a = mesh.vertices[edge.first], &b = mesh.vertices[edge.second];
    for (int i = 0; i < 4; ++i) {
      float s = i == 0 ? 0.5f : uniform(rng, 0.0f, 1.0f);
      Vec3 p;
      for (int k = 0; k < 3; ++k)
        p[k] = a[k] + s * (b[k] - a[k]);
      targets.push_back({p, faces});
    }
  }
  return targets;
}

/// A ray from outside a convex mesh (centred at the origin) that enters it
/// through `target`: its direction makes an angle of less than ~87 degrees
/// with every face the target lies on. Its direction is target - origin, so
/// the entry is at t ~ 1.
Ray ray_into(const Mesh &mesh, const Target &target, std::mt19937 &rng) {
  std::array<double, 3> p = to_double(target.point);
  double length = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  for (int attempt = 0;; ++attempt) {
    std::array<double, 3> jitter = random_unit(rng), w;
    for (int k = 0; k < 3; ++k)
      w[k] = p[k] / length + 0.8 * jitter[k];
    double w_length = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    bool ok = true;
    for (size_t f : target.faces) {
      auto n = outward_normal(mesh, f);
      ok &= (w[0] * n[0] + w[1] * n[1] + w[2] * n[2]) / w_length > 0.05;
    }
    if (!ok && attempt < 1000)
      continue;
    EXPECT_TRUE(ok) << "no direction into the mesh found";
    Ray ray;
    for (int k = 0; k < 3; ++k) {
      ray.origin[k] = float(p[k] + 3.0 * w[k] / w_length);
      ray.direction[k] = target.point[k] - ray.origin[k];
    }
    return ray;
  }
}

//===----------------------------------------------------------------------===//
// Instances
//===----------------------------------------------------------------------===//

/// translate * rotate(axis, angle) * scale, in double, rounded.
Transform make_transform(std::array<double, 3> axis, double degrees, std::array<double, 3> scale,
                         std::array<double, 3> translate) {
  double length = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  double x = axis[0] / length, y = axis[1] / length, z = axis[2] / length;
  double a = degrees * 3.14159265358979323846 / 180.0, c = std::cos(a), s = std::sin(a), t = 1 - c;
  double r[3][3] = {{t * x * x + c, t * x * y - s * z, t * x * z + s * y},
                    {t * x * y + s * z, t * y * y + c, t * y * z - s * x},
                    {t * x * z - s * y, t * y * z + s * x, t * z * z + c}};
  Transform m{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j)
      m[4 * i + j] = float(r[i][j] * scale[j]);
    m[4 * i + 3] = float(translate[i]);
  }
  return m;
}

std::array<double, 3> world_point(const Transform &m, const Vec3 &p) {
  std::array<double, 3> w;
  for (int r = 0; r < 3; ++r)
    w[r] = double(m[4 * r]) * p[0] + double(m[4 * r + 1]) * p[1] + double(m[4 * r + 2]) * p[2] +
           double(m[4 * r + 3]);
  return w;
}

struct WorldInstance {
  Transform transform;
  uint32_t mask;
};

struct WorldHit {
  HostHit best;
  float second_t = kInf; ///< the nearest hit of another triangle
  /// Some triangle's plane is crossed in range within 1e-4 (barycentric) of
  /// an edge, or inside it at a grazing angle (cosine < 1e-2): the rounding
  /// of the object-space ray may then decide differently.
  bool ambiguous = false;
};

/// The mesh transformed to world space per instance (in double, rounded to
/// float), the watertight test over every triangle.
WorldHit world_brute_force(const Mesh &mesh, std::span<const WorldInstance> instances, const Ray &ray,
                           uint32_t mask) {
  WorldHit result;
  for (size_t i = 0; i < instances.size(); ++i) {
    if ((instances[i].mask & mask) == 0)
      continue;
    for (size_t t = 0; t < mesh.triangle_count(); ++t) {
      auto object = mesh.triangle(t);
      std::array<std::array<double, 3>, 3> exact;
      std::array<Vec3, 3> world;
      for (int c = 0; c < 3; ++c) {
        exact[c] = world_point(instances[i].transform, object[c]);
        world[c] = {float(exact[c][0]), float(exact[c][1]), float(exact[c][2])};
      }
      DoubleHit reference = moller_trumbore(to_double(ray.origin), to_double(ray.direction), exact);
      if (reference.plane && reference.t >= ray.t_min * 0.999 && reference.t <= ray.t_max * 1.001 &&
          (std::abs(reference.edge_margin()) < 1e-4 || (reference.edge_margin() > 0 && reference.cosine < 1e-2)))
        result.ambiguous = true;
      auto hit = intersect_triangle(ray.origin, ray.direction, world[0], world[1], world[2], ray.t_min,
                                    ray.t_max);
      if (!hit)
        continue;
      if (result.best.instance == ~0u || hit->t < result.best.t) {
        if (result.best.instance != ~0u)
          result.second_t = result.best.t;
        result.best = {uint32_t(i), uint32_t(t), hit->bary_u, hit->bary_v, hit->t};
      } else {
        result.second_t = std::min(result.second_t, hit->t);
      }
    }
  }
  return result;
}

template <typename F>
std::string invalid_argument_message(F &&f) {
  try {
    f();
  } catch (const std::invalid_argument &e) {
    return e.what();
  }
  ADD_FAILURE() << "no std::invalid_argument was thrown";
  return {};
}

//===----------------------------------------------------------------------===//
// 1. Random soups against brute force with the same triangle test
//===----------------------------------------------------------------------===//

TEST(HostBvh, RandomSoupsMatchBruteForce) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    for (size_t n : {size_t{1}, size_t{2}, size_t{5}, size_t{33}, size_t{400}, size_t{5000}}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + ", " + std::to_string(n) + " triangles");
      Mesh mesh = random_soup(seed, n, true);
      HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
      check_mesh_bvh(bvh, mesh);
      std::vector<BvhWord> accel = single_instance_accel(bvh);
      std::mt19937 rng{seed * 7919u + uint32_t(n)};
      size_t rays = n >= 5000 ? 300 : 600, hits = 0;
      for (size_t r = 0; r < rays; ++r) {
        Ray ray = random_ray(rng);
        // Sparse soups: aim half the rays at a triangle, or few would hit.
        if (n < 100 && r % 2 == 0) {
          ray.direction = aim_at_triangle(mesh, rng, ray.origin);
          ray.t_min = 0.0f;
          ray.t_max = kInf;
        }
        hits += expect_matches_brute_force(mesh, accel, ray);
        if (testing::Test::HasFailure())
          return;
      }
      EXPECT_GT(hits, rays / 10) << "too few rays hit to mean anything";
    }
  }
}

//===----------------------------------------------------------------------===//
// 2. Against Moller-Trumbore in double
//===----------------------------------------------------------------------===//

TEST(HostBvh, AgreesWithDoublePrecision) {
  Mesh mesh = random_soup(11, 300, false);
  HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
  std::vector<BvhWord> accel = single_instance_accel(bvh);
  std::mt19937 rng{12};
  size_t compared_pairs = 0, compared_closest = 0;
  for (int r = 0; r < 3000; ++r) {
    Ray ray = random_ray(rng);
    // Per triangle: a hit away from the edges (1e-3 barycentric), not grazing
    // (cosine > 1e-2) and not within 1e-3 (relative) of t_min or t_max must
    // be found with t within 1e-4; a clear miss must be missed.
    double closest_t = HUGE_VAL;
    uint32_t closest = ~0u;
    bool ambiguous = false;
    for (size_t t = 0; t < mesh.triangle_count(); ++t) {
      auto tri = mesh.triangle(t);
      DoubleHit reference = moller_trumbore(to_double(ray.origin), to_double(ray.direction),
                                            {to_double(tri[0]), to_double(tri[1]), to_double(tri[2])});
      auto hit = intersect_triangle(ray.origin, ray.direction, tri[0], tri[1], tri[2], ray.t_min, ray.t_max);
      if (!reference.plane)
        continue;
      bool in_range = ray.t_min < reference.t && reference.t < ray.t_max;
      bool clear_of_range = std::abs(reference.t - ray.t_min) > 1e-3 * std::max(1.0, reference.t) &&
                            std::abs(reference.t - ray.t_max) > 1e-3 * reference.t;
      bool clear = std::abs(reference.edge_margin()) > 1e-3 && clear_of_range && reference.cosine > 1e-2;
      if (!clear) {
        ambiguous |= in_range && std::abs(reference.edge_margin()) <= 1e-3;
        continue;
      }
      bool inside = reference.edge_margin() > 0 && in_range;
      ++compared_pairs;
      ASSERT_EQ(hit.has_value(), inside) << "ray " << r << ", triangle " << t;
      if (inside) {
        ASSERT_NEAR(hit->t, reference.t, 1e-4 * reference.t) << "ray " << r << ", triangle " << t;
        EXPECT_NEAR(hit->bary_u, reference.u, 1e-4);
        EXPECT_NEAR(hit->bary_v, reference.v, 1e-4);
        if (reference.t < closest_t) {
          closest_t = reference.t;
          closest = uint32_t(t);
        }
      }
    }
    // The closest hit, where no triangle near an edge could take its place.
    if (ambiguous)
      continue;
    HostHit hit = trace_closest(accel, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu);
    if (closest == ~0u)
      continue;
    ++compared_closest;
    ASSERT_EQ(hit.instance, 0u) << "ray " << r;
    EXPECT_NEAR(hit.t, closest_t, 1e-4 * closest_t) << "ray " << r;
  }
  EXPECT_GT(compared_pairs, 1000u);
  EXPECT_GT(compared_closest, 300u);
}

//===----------------------------------------------------------------------===//
// 3. Watertightness
//===----------------------------------------------------------------------===//

void expect_watertight(const Mesh &mesh, const Transform &transform, uint32_t seed, size_t &rays) {
  expect_closed(mesh);
  HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
  std::vector<BvhWord> accel = single_instance_accel(bvh, transform);
  std::mt19937 rng{seed};
  for (const Target &target : vertex_and_edge_targets(mesh, rng)) {
    for (int i = 0; i < 2; ++i) {
      Ray ray = ray_into(mesh, target, rng);
      // Aim in world space: the target and the origin through the transform.
      auto world_target = world_point(transform, target.point);
      auto world_origin = world_point(transform, ray.origin);
      for (int k = 0; k < 3; ++k) {
        ray.origin[k] = float(world_origin[k]);
        ray.direction[k] = float(world_target[k]) - ray.origin[k];
      }
      ++rays;
      HostHit hit = trace_closest(accel, ray.origin, ray.direction, 0.0f, kInf, 0xFFu);
      ASSERT_EQ(hit.instance, 0u) << "a ray aimed at (" << target.point[0] << ", " << target.point[1]
                                  << ", " << target.point[2] << ") slipped through";
      ASSERT_NEAR(hit.t, 1.0f, 1e-3f) << "it should enter at the target";
      ASSERT_TRUE(trace_any(accel, ray.origin, ray.direction, 0.0f, kInf, 0xFFu));
    }
  }
}

TEST(HostBvh, WatertightOnSharedEdgesAndVertices) {
  size_t rays = 0;
  Mesh sphere = icosphere(3);
  ASSERT_EQ(sphere.triangle_count(), 1280u);
  expect_watertight(sphere, kIdentity, 21, rays);
  Mesh cube = cube_grid(10);
  expect_watertight(cube, kIdentity, 22, rays);
  // Through an instance transform too (the object-space ray is another ray,
  // but still one that crosses the closed surface).
  Transform transform = make_transform({1, 2, 3}, 37, {1.5, 0.75, 2.0}, {3, -2, 5});
  expect_watertight(sphere, transform, 23, rays);
  expect_watertight(cube, transform, 24, rays);
  EXPECT_GT(rays, 20000u);
}

TEST(HostBvh, WatertightForAxisAlignedRaysAlongGridLines) {
  // Rays parallel to an axis through the cube grid's vertices and edges,
  // including those running exactly in the plane of a side face (their slab
  // test meets 0 * inf) and with negative-zero direction components.
  const int n = 10;
  Mesh cube = cube_grid(n);
  HostMeshBvh bvh = HostMeshBvh::build(cube.input());
  std::vector<BvhWord> accel = single_instance_accel(bvh);
  std::vector<float> coordinates;
  for (int i = 0; i <= n; ++i) {
    coordinates.push_back(float(-1.0 + 2.0 * i / n));
    if (i < n)
      coordinates.push_back(float(-1.0 + 2.0 * (i + 0.5) / n));
  }
  size_t rays = 0;
  for (int axis = 0; axis < 3; ++axis)
    for (float sign : {1.0f, -1.0f})
      for (float zero : {0.0f, -0.0f})
        for (float u : coordinates)
          for (float v : coordinates) {
            Ray ray;
            int u_axis = (axis + 1) % 3, v_axis = (axis + 2) % 3;
            ray.origin[axis] = 3.0f * sign;
            ray.origin[u_axis] = u;
            ray.origin[v_axis] = v;
            ray.direction[axis] = -2.5f * sign;
            ray.direction[u_axis] = zero;
            ray.direction[v_axis] = zero;
            ++rays;
            HostHit hit = trace_closest(accel, ray.origin, ray.direction, 0.0f, kInf, 0xFFu);
            ASSERT_EQ(hit.instance, 0u) << "axis " << axis << ", sign " << sign << ", at (" << u << ", "
                                        << v << ")";
            ASSERT_NEAR(hit.t, 0.8f, 1e-6f);
            ASSERT_TRUE(trace_any(accel, ray.origin, ray.direction, 0.0f, kInf, 0xFFu));
          }
  EXPECT_EQ(rays, 6u * 2u * 21u * 21u);
}

TEST(HostBvh, EdgeFunctionsKeepTheirExactSign) {
  // In sheared space (origin 0, direction +z) the edge v1-v2 passes 2^-46
  // beside the origin: Cx * By and Cy * Bx round to the same float, so only
  // the double fallback sees that U < 0. The ray then hits exactly one of the
  // two triangles sharing the edge (without the fallback it would hit both).
  Vec3 o{0, 0, 0}, d{0, 0, 1};
  Vec3 v0{1, -1, 1}, v1{-1, -(1 + 0x1p-23f), 1}, v2{1 + 0x1p-23f, 1 + 0x1p-22f, 1}, v3{-1, 1, 1};
  EXPECT_FALSE(intersect_triangle(o, d, v0, v1, v2, 0, kInf).has_value());
  auto neighbour = intersect_triangle(o, d, v2, v1, v3, 0, kInf);
  ASSERT_TRUE(neighbour.has_value());
  EXPECT_EQ(neighbour->t, 1.0f);
  // The same through the BVH.
  Mesh mesh{{v0, v1, v2, v3}, {0, 1, 2, 2, 1, 3}};
  HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
  HostHit hit = trace_closest(single_instance_accel(bvh), o, d, 0, kInf, 0xFFu);
  EXPECT_EQ(hit.instance, 0u);
  EXPECT_EQ(hit.primitive, 1u);
}

TEST(HostBvh, TheRayIntervalIsClosed) {
  // A hit at exactly t = 1 counts for t_min = 1 and for t_max = 1, not one ulp
  // beyond either.
  Mesh mesh{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 2}};
  HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
  std::vector<BvhWord> accel = single_instance_accel(bvh);
  Vec3 o{0.25f, 0.25f, 1.0f}, d{0.0f, 0.0f, -1.0f};
  const float above = std::nextafter(1.0f, 2.0f), below = std::nextafter(1.0f, 0.0f);
  EXPECT_EQ(trace_closest(accel, o, d, 1.0f, kInf, 0xFFu).t, 1.0f);
  EXPECT_EQ(trace_closest(accel, o, d, 0.0f, 1.0f, 0xFFu).t, 1.0f);
  EXPECT_TRUE(trace_any(accel, o, d, 1.0f, 1.0f, 0xFFu));
  EXPECT_EQ(trace_closest(accel, o, d, above, kInf, 0xFFu).instance, ~0u);
  EXPECT_EQ(trace_closest(accel, o, d, 0.0f, below, 0xFFu).instance, ~0u);
  EXPECT_FALSE(trace_any(accel, o, d, above, kInf, 0xFFu));
}

TEST(HostBvh, TriangleTestBitsAreFixed) {
  // intersect_triangle's exact bits on rays whose direction components tie
  // in magnitude (the choice of kz then matters to the rounding), some with
  // a negative d[kz]. A kernel implementation can check itself against the
  // same table.
  struct Case {
    Vec3 origin, direction, v0, v1, v2;
    uint32_t t, u, v;
  };
  const Case cases[] = {
      {{-0x1.d66e8p+0, -0x1.15696ep+1, 0x1.02da66p+1}, {0x1.f4421p-1, 0x1.f4421p-1, 0x1.32b798p-2}, {0x1.df423p-2, -0x1.a78f8p-4, 0x1.089c3p+1}, {-0x1.ec6f3ap-1, -0x1.785d3cp-1, 0x1.c0aa48p+1}, {0x1.aab6e8p-1, 0x1.a3a11p-3, 0x1.2480cap+1}, 0x40015cefu, 0x3ea95b6du, 0x3ec74e55u},
      {{0x1.6eb2cap+0, -0x1.301e9ep-2, 0x1.f22d08p-1}, {-0x1.c88242p-1, 0x1.1b2ed6p-2, 0x1.c88242p-1}, {-0x1.193cc2p-1, 0x1.1dc32cp-1, 0x1.ab908cp+1}, {-0x1.cf02p-7, 0x1.e2d998p-2, 0x1.609008p+1}, {-0x1.ef9ffcp-2, -0x1.f8c4dp-3, 0x1.187574p+1}, 0x3fffc9f1u, 0x3eaa0a01u, 0x3eae2f0du},
      {{0x1.8459b8p-6, 0x1.68e4cap+0, 0x1.b5a668p+0}, {0x1.be40d4p-4, -0x1.249b2ep-1, 0x1.249b2ep-1}, {0x1.19995p-2, 0x1.3112d4p-1, 0x1.7a939cp+1}, {0x1.68c0cp-4, 0x1.bbfbe8p-2, 0x1.61f92p+1}, {0x1.63a578p-2, -0x1.e4c1f8p-3, 0x1.6cd6d8p+1}, 0x40010eafu, 0x3e9b6088u, 0x3eb1e982u},
      {{0x1.58e6f6p+0, 0x1.03b892p+0, 0x1.102d74p+1}, {-0x1.fa5fp-2, -0x1.fa5fp-2, 0x1.fa5fp-2}, {0x1.88be6p-1, -0x1.b4c154p-2, 0x1.4a0e54p+1}, {-0x1.75f02p-3, 0x1.2355c4p-1, 0x1.f56cfep+1}, {0x1.092b24p-1, -0x1.f4a4ep-5, 0x1.6af3fcp+1}, 0x3ffde995u, 0x3ea478a5u, 0x3ec49b6au},
      {{-0x1.935a6cp+0, -0x1.f15b1ep+0, 0x1.cac0eep+1}, {0x1.dfdc7ep-1, 0x1.dfdc7ep-1, -0x1.b58112p-3}, {-0x1.6d15dp-1, 0x1.596b64p-1, 0x1.9beb86p+1}, {0x1.91e7f4p-1, -0x1.d2ed74p-1, 0x1.3355c4p+1}, {0x1.adb9d4p-1, 0x1.39f2p-8, 0x1.ea1f14p+1}, 0x3fffef7fu, 0x3ea72febu, 0x3eac4235u},
      {{0x1.1b6c0cp+0, 0x1.087d4ep+0, 0x1.0c1b34p+2}, {-0x1.622cc4p-1, -0x1.622cc4p-1, -0x1.622cc4p-1}, {-0x1.dac6bcp-1, -0x1.69ad2p-4, 0x1.367848p+1}, {-0x1.23a1e8p-2, -0x1.e63e64p-2, 0x1.a7ecbcp+1}, {0x1.9cb33p-2, -0x1.fec1f4p-2, 0x1.57b834p+1}, 0x4000166du, 0x3ea9bcf5u, 0x3ea82d22u}
  };
  for (const Case &c : cases) {
    auto hit = intersect_triangle(c.origin, c.direction, c.v0, c.v1, c.v2, 0.0f, 1e30f);
    ASSERT_TRUE(hit.has_value());
    EXPECT_EQ(std::bit_cast<uint32_t>(hit->t), c.t);
    EXPECT_EQ(std::bit_cast<uint32_t>(hit->bary_u), c.u);
    EXPECT_EQ(std::bit_cast<uint32_t>(hit->bary_v), c.v);
  }
}

TEST(HostBvh, TiesGoToTheFirstHitInNearFirstOrder) {
  // 64 coincident triangles: every hit ties, so the winner shows the order.
  // The expected one is the first triangle of the leaf reached by always
  // descending into the near child (every box holds the same triangle).
  Mesh same;
  for (uint32_t t = 0; t < 64; ++t)
    for (const Vec3 &v : {Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}}) {
      same.indices.push_back(uint32_t(same.vertices.size()));
      same.vertices.push_back(v);
    }
  HostMeshBvh bvh = HostMeshBvh::build(same.input());
  std::vector<BvhWord> accel = single_instance_accel(bvh);
  std::set<uint32_t> winners;
  for (float dx : {0.05f, -0.05f, 0.0f, -0.0f})
    for (float dy : {0.05f, -0.05f}) {
      Vec3 o{0.2f, 0.2f, 2.0f}, d{dx, dy, -1.0f};
      uint32_t node = 0;
      while ((bvh.nodes()[2 * node + 1].w >> 2) == 0) {
        uint32_t axis = bvh.nodes()[2 * node + 1].w & 3;
        node = d[axis] < 0 ? bvh.nodes()[2 * node].w : node + 1;
      }
      uint32_t expected = bvh.triangles()[3 * bvh.nodes()[2 * node].w].w;
      HostHit hit = trace_closest(accel, o, d, 0, kInf, 0xFFu);
      EXPECT_EQ(hit.primitive, expected) << "direction (" << dx << ", " << dy << ", -1)";
      winners.insert(hit.primitive);
    }
  EXPECT_GE(winners.size(), 2u) << "the direction's signs should change the winner";

  // Two identical instances tie too: a root and two leaves, and the ray's
  // sign on the root's axis picks the leaf visited first.
  std::vector<HostInstance> twins{{&bvh, kIdentity, 0xFFu, true}, {&bvh, kIdentity, 0xFFu, true}};
  std::vector<BvhWord> twin_accel = flatten_accel(twins);
  ASSERT_EQ(twin_accel[0].y, 3u);
  const BvhWord *top = &twin_accel[twin_accel[0].z];
  uint32_t axis = top[1].w & 3, left = top[2].w, right = top[2 * top[0].w].w;
  EXPECT_EQ(std::set<uint32_t>({left, right}), std::set<uint32_t>({0, 1}));
  for (float sign : {1.0f, -1.0f}) {
    // Towards the triangle in the plane z = 0, with d[axis] of the sign.
    Vec3 o{0.2f, 0.2f, 2.0f}, d{0.05f, 0.05f, -1.0f};
    if (axis == 2) {
      o[2] = -2.0f * sign;
      d[2] = sign;
    } else {
      d[axis] = 0.05f * sign;
    }
    HostHit hit = trace_closest(twin_accel, o, d, 0, kInf, 0xFFu);
    EXPECT_EQ(hit.instance, sign > 0 ? left : right) << "sign " << sign << " on axis " << axis;
  }
}

//===----------------------------------------------------------------------===//
// 4. Instances
//===----------------------------------------------------------------------===//

TEST(HostBvh, InstancesMatchWorldSpaceBruteForce) {
  Mesh mesh = random_soup(31, 300, false);
  HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
  std::vector<WorldInstance> world{
      {make_transform({1, 1, 0}, 30, {1.5, 1.5, 1.5}, {0, 0, 0}), 0x1u},
      {make_transform({0, 1, 1}, 100, {0.7, 0.7, 0.7}, {2, 0.5, 0}), 0x2u},
      {make_transform({1, -1, 2}, -65, {1.0, 2.0, 0.5}, {-1, 2, 1}), 0x104u},
  };
  std::vector<HostInstance> instances;
  for (const WorldInstance &w : world)
    instances.push_back({&bvh, w.transform, w.mask, true});
  std::vector<BvhWord> accel = flatten_accel(instances);
  std::mt19937 rng{32};
  size_t compared = 0, hits = 0, skipped = 0;
  std::set<uint32_t> instances_hit;
  for (int r = 0; r < 2000; ++r) {
    Ray ray;
    ray.origin = random_point(rng, -3.0f, 4.0f);
    Vec3 target = random_point(rng, -1.5f, 3.0f);
    if (r % 2 == 0) { // half of them at a point of a triangle of an instance
      auto object = aim_at_triangle(mesh, rng, Vec3{0, 0, 0});
      auto world_target = world_point(world[rng() % world.size()].transform, object);
      target = {float(world_target[0]), float(world_target[1]), float(world_target[2])};
    }
    for (int k = 0; k < 3; ++k)
      ray.direction[k] = target[k] - ray.origin[k];
    uint32_t mask = std::array<uint32_t, 5>{0xFFu, 0x2u, 0x5u, 0x100u, 0x0u}[r % 5];
    WorldHit expected = world_brute_force(mesh, world, ray, mask);
    if (expected.ambiguous) {
      ++skipped;
      continue;
    }
    ++compared;
    HostHit hit = trace_closest(accel, ray.origin, ray.direction, ray.t_min, ray.t_max, mask);
    ASSERT_EQ(hit.instance, expected.best.instance) << "ray " << r << ", mask " << mask;
    ASSERT_EQ(trace_any(accel, ray.origin, ray.direction, ray.t_min, ray.t_max, mask),
              expected.best.instance != ~0u);
    if (hit.instance == ~0u)
      continue;
    ++hits;
    instances_hit.insert(hit.instance);
    EXPECT_NEAR(hit.t, expected.best.t, 1e-4 * expected.best.t) << "ray " << r;
    if (expected.second_t > expected.best.t * 1.001f) {
      EXPECT_EQ(hit.primitive, expected.best.primitive) << "ray " << r;
    }
    if (mask == 0x100u) {
      EXPECT_EQ(hit.instance, 2u) << "only instance 2 has bit 8";
    }
  }
  EXPECT_LT(skipped, compared / 10);
  EXPECT_GT(hits, 500u);
  EXPECT_EQ(instances_hit, (std::set<uint32_t>{0, 1, 2}));
}

TEST(HostBvh, MasksAndEmptyMeshesNeverHit) {
  Mesh mesh = random_soup(41, 200, false);
  HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
  HostMeshBvh empty = HostMeshBvh::build(empty_input());
  EXPECT_EQ(empty.node_count(), 0u);
  EXPECT_EQ(empty.triangle_count(), 0u);
  EXPECT_EQ(empty.bounds_min()[0], kInf);
  EXPECT_EQ(empty.bounds_max()[2], -kInf);

  // Nothing at all.
  std::vector<BvhWord> none = flatten_accel({});
  ASSERT_EQ(none.size(), 1u);
  EXPECT_EQ(none[0].x, 0u);
  EXPECT_EQ(none[0].y, 0u);
  Vec3 o{0.5f, 0.5f, -2.0f}, d{0.0f, 0.0f, 1.0f};
  EXPECT_EQ(trace_closest(none, o, d, 0, kInf, ~0u).instance, ~0u);
  EXPECT_FALSE(trace_any(none, o, d, 0, kInf, ~0u));

  // Only an empty mesh, even one covering everything, and a masked-out mesh.
  std::vector<HostInstance> hidden{{&empty, kIdentity, 0xFFu, true}, {&bvh, kIdentity, 0u, true}};
  std::vector<BvhWord> hidden_accel = flatten_accel(hidden);
  EXPECT_EQ(hidden_accel[0].x, 2u);
  EXPECT_EQ(hidden_accel[0].y, 0u) << "neither belongs in the top-level tree";

  // An empty instance first, the real one second: same hits, instance 1.
  std::vector<HostInstance> both{{&empty, kIdentity, 0xFFu, true}, {&bvh, kIdentity, 0xFFu, true}};
  std::vector<BvhWord> accel = flatten_accel(both);
  std::vector<BvhWord> alone = single_instance_accel(bvh);
  std::mt19937 rng{42};
  size_t hits = 0;
  for (int r = 0; r < 500; ++r) {
    Ray ray = random_ray(rng);
    EXPECT_EQ(trace_closest(hidden_accel, ray.origin, ray.direction, ray.t_min, ray.t_max, ~0u).instance, ~0u);
    EXPECT_FALSE(trace_any(hidden_accel, ray.origin, ray.direction, ray.t_min, ray.t_max, ~0u));
    HostHit expected = trace_closest(alone, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu);
    HostHit hit = trace_closest(accel, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu);
    if (expected.instance == ~0u) {
      EXPECT_EQ(hit.instance, ~0u);
      continue;
    }
    ++hits;
    EXPECT_EQ(hit.instance, 1u);
    EXPECT_EQ(hit.primitive, expected.primitive);
    EXPECT_EQ(hit.t, expected.t);
    // A ray mask sharing no bit with the instance's sees nothing.
    EXPECT_EQ(trace_closest(accel, ray.origin, ray.direction, ray.t_min, ray.t_max, 0x100u).instance, ~0u);
  }
  EXPECT_GT(hits, 50u);

  // A non-opaque instance is hit by trace_closest but occludes nothing.
  std::vector<HostInstance> glass{{&bvh, kIdentity, 0xFFu, false}};
  std::vector<BvhWord> glass_accel = flatten_accel(glass);
  size_t glass_hits = 0;
  for (int r = 0; r < 200; ++r) {
    Ray ray = random_ray(rng);
    HostHit expected = trace_closest(alone, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu);
    HostHit hit = trace_closest(glass_accel, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu);
    EXPECT_EQ(hit.instance, expected.instance);
    EXPECT_EQ(hit.t, expected.t);
    glass_hits += hit.instance != ~0u;
    EXPECT_FALSE(trace_any(glass_accel, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu));
  }
  EXPECT_GT(glass_hits, 20u);
}

//===----------------------------------------------------------------------===//
// 5. Invariants, layout, refit
//===----------------------------------------------------------------------===//

TEST(HostBvh, TreeInvariantsHoldForAwkwardInputs) {
  // Identical triangles (all centroids coincide: median splits), triangles on
  // one line (a box of no area), and exponentially spread ones (SAH would
  // peel them off one by one: the depth bound must step in).
  std::vector<std::pair<const char *, Mesh>> meshes;
  Mesh same;
  for (int t = 0; t < 1000; ++t) {
    for (const Vec3 &v : {Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}}) {
      same.indices.push_back(uint32_t(same.vertices.size()));
      same.vertices.push_back(v);
    }
  }
  meshes.emplace_back("identical", same);
  Mesh line;
  for (int t = 0; t < 300; ++t) {
    float x = float(t);
    for (const Vec3 &v : {Vec3{x, 0, 0}, Vec3{x + 0.5f, 0, 0}, Vec3{x + 2.0f, 0, 0}}) {
      line.indices.push_back(uint32_t(line.vertices.size()));
      line.vertices.push_back(v);
    }
  }
  meshes.emplace_back("collinear", line);
  // Without the bound this one's SAH tree is 94 interior nodes deep.
  Mesh spread;
  for (float sign : {1.0f, -1.0f})
    for (int axis = 0; axis < 3; ++axis)
      for (double x = 1e-37; x < 1e37; x *= 8) {
        Vec3 p0{0, 0, 0};
        p0[axis] = sign * float(x);
        Vec3 p1 = p0, p2 = p0;
        p1[(axis + 1) % 3] = float(x) * 0.5f;
        p2[(axis + 2) % 3] = float(x) * 0.5f;
        for (const Vec3 &v : {p0, p1, p2}) {
          spread.indices.push_back(uint32_t(spread.vertices.size()));
          spread.vertices.push_back(v);
        }
      }
  meshes.emplace_back("exponential", spread);
  for (const auto &[name, mesh] : meshes) {
    SCOPED_TRACE(name);
    HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
    TreeReport report = check_mesh_bvh(bvh, mesh);
    std::printf("[ info     ] %s: %zu triangles, %zu nodes, %zu leaves, depth %u\n", name,
                mesh.triangle_count(), bvh.node_count(), report.leaves, report.max_depth);
  }
  // The exponential spread still traces like brute force: rays from near a
  // triangle, at its own scale, towards a point of a triangle. Only scales of
  // 1e-12 to 1e12 are aimed at: the watertight test's products of
  // coordinates leave float's range below ~1e-19 and above ~1e19.
  HostMeshBvh bvh = HostMeshBvh::build(spread.input());
  std::vector<BvhWord> accel = single_instance_accel(bvh);
  std::mt19937 rng{51};
  size_t hits = 0;
  for (int r = 0; r < 400; ++r) {
    auto in_range = [&](size_t t) {
      float scale = std::max({std::abs(spread.triangle(t)[0][0]), std::abs(spread.triangle(t)[0][1]),
                              std::abs(spread.triangle(t)[0][2])});
      return scale >= 1e-12f && scale <= 1e12f ? scale : 0.0f;
    };
    size_t from = rng() % spread.triangle_count(), to = rng() % spread.triangle_count();
    float from_scale = in_range(from), to_scale = in_range(to);
    if (from_scale == 0.0f || to_scale == 0.0f) {
      --r;
      continue;
    }
    Ray ray;
    for (int k = 0; k < 3; ++k)
      ray.origin[k] = spread.triangle(from)[0][k] + from_scale * uniform(rng, -2.0f, 2.0f);
    auto [v0, v1, v2] = spread.triangle(r % 2 ? from : to);
    float a = uniform(rng, 0, 1), b = uniform(rng, 0, 1 - a);
    for (int k = 0; k < 3; ++k)
      ray.direction[k] = v0[k] + a * (v1[k] - v0[k]) + b * (v2[k] - v0[k]) - ray.origin[k];
    hits += expect_matches_brute_force(spread, accel, ray);
  }
  EXPECT_GT(hits, 300u);
  // Random targets on the identical triangles (every leaf ties).
  HostMeshBvh same_bvh = HostMeshBvh::build(same.input());
  std::vector<BvhWord> same_accel = single_instance_accel(same_bvh);
  for (int r = 0; r < 200; ++r) {
    Ray ray{{uniform(rng, 0.0f, 0.5f), uniform(rng, 0.0f, 0.5f), 2.0f}, {0.0f, 0.0f, -1.0f}};
    EXPECT_EQ(expect_matches_brute_force(same, same_accel, ray), 1u);
  }
}

TEST(HostBvh, BuildIsDeterministic) {
  // Large enough for parallel binning and parallel subtrees.
  Mesh mesh = random_soup(61, 60000, true);
  HostMeshBvh a = HostMeshBvh::build(mesh.input());
  HostMeshBvh b = HostMeshBvh::build(mesh.input());
  EXPECT_TRUE(a.nodes() == b.nodes());
  EXPECT_TRUE(a.triangles() == b.triangles());
  TreeReport report = check_mesh_bvh(a, mesh);
  EXPECT_LE(report.max_depth, 40u);
}

TEST(HostBvh, AccelLayout) {
  Mesh mesh_a = random_soup(71, 50, false), mesh_b = random_soup(72, 20, false);
  HostMeshBvh a = HostMeshBvh::build(mesh_a.input()), b = HostMeshBvh::build(mesh_b.input());
  HostMeshBvh empty;
  Transform t1 = make_transform({0, 0, 1}, 90, {2, 2, 2}, {5, 0, 0});
  Transform t2 = make_transform({1, 0, 0}, 45, {1, 3, 1}, {0, -4, 1});
  std::vector<HostInstance> instances{{&a, kIdentity, 0xFFu, true},
                                      {&b, t1, 0x3u, false},
                                      {&empty, kIdentity, 0xFFu, true},
                                      {&a, t2, 0x0u, true},
                                      {&a, t1, 0x80000000u, false}};
  std::vector<BvhWord> accel = flatten_accel(instances);
  const BvhWord header = accel[0];
  EXPECT_EQ(header.x, 5u);
  EXPECT_EQ(header.y, 5u) << "3 instances in the top level (not the empty one, not mask 0): 5 nodes";
  EXPECT_EQ(header.z, 1u);
  EXPECT_EQ(header.w, 1u + 2u * header.y);
  size_t meshes_at = header.w + 8 * header.x;
  // Each distinct mesh once, in order of first use: a, then b.
  size_t a_nodes = meshes_at, a_triangles = a_nodes + a.nodes().size();
  size_t b_nodes = a_triangles + a.triangles().size(), b_triangles = b_nodes + b.nodes().size();
  ASSERT_EQ(accel.size(), b_triangles + b.triangles().size());
  EXPECT_TRUE(std::equal(a.nodes().begin(), a.nodes().end(), accel.begin() + a_nodes));
  EXPECT_TRUE(std::equal(a.triangles().begin(), a.triangles().end(), accel.begin() + a_triangles));
  EXPECT_TRUE(std::equal(b.nodes().begin(), b.nodes().end(), accel.begin() + b_nodes));
  EXPECT_TRUE(std::equal(b.triangles().begin(), b.triangles().end(), accel.begin() + b_triangles));

  struct Expected {
    size_t nodes, triangles, count;
  };
  std::vector<Expected> refs{{a_nodes, a_triangles, a.triangle_count()},
                             {b_nodes, b_triangles, b.triangle_count()},
                             {0, 0, 0},
                             {a_nodes, a_triangles, a.triangle_count()},
                             {a_nodes, a_triangles, a.triangle_count()}};
  for (uint32_t i = 0; i < 5; ++i) {
    SCOPED_TRACE("instance " + std::to_string(i));
    const BvhWord *words = &accel[header.w + 8 * i];
    const Transform &m = instances[i].transform;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        EXPECT_EQ(bits_float((&words[r].x)[c]), m[4 * r + c]);
    // World-to-object times object-to-world is the identity (to rounding).
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        double sum = c == 3 ? bits_float((&words[3 + r].x)[3]) : 0.0;
        for (int k = 0; k < 3; ++k)
          sum += double(bits_float((&words[3 + r].x)[k])) * m[4 * k + c];
        EXPECT_NEAR(sum, r == c ? 1.0 : 0.0, 1e-5) << "row " << r << ", column " << c;
      }
    EXPECT_EQ(words[6].x, refs[i].nodes);
    EXPECT_EQ(words[6].y, refs[i].triangles);
    EXPECT_EQ(words[6].z, instances[i].mask);
    EXPECT_EQ(words[6].w, instances[i].opaque ? 1u : 0u);
    EXPECT_EQ(words[7].x, refs[i].count);
    EXPECT_EQ(words[7].y, 0u);
    EXPECT_EQ(words[7].z, 0u);
    EXPECT_EQ(words[7].w, 0u);
  }
  // The top level: every member once, boxes holding the world boxes of the
  // transformed mesh boxes.
  std::span<const BvhWord> top{accel.data() + header.z, 2 * size_t(header.y)};
  TreeReport report = check_tree(
      top, instances.size(), 1,
      [&](const Box &leaf, uint32_t i) {
        if (i >= instances.size())
          return false;
        const HostMeshBvh &mesh = *instances[i].mesh;
        for (int corner = 0; corner < 8; ++corner) {
          Vec3 p{corner & 1 ? mesh.bounds_max()[0] : mesh.bounds_min()[0],
                 corner & 2 ? mesh.bounds_max()[1] : mesh.bounds_min()[1],
                 corner & 4 ? mesh.bounds_max()[2] : mesh.bounds_min()[2]};
          auto w = world_point(instances[i].transform, p);
          for (int r = 0; r < 3; ++r)
            if (!(leaf.lo[r] <= w[r] && w[r] <= leaf.hi[r]))
              return false;
        }
        return true;
      },
      false);
  std::vector<uint32_t> members = report.primitives;
  std::sort(members.begin(), members.end());
  EXPECT_EQ(members, (std::vector<uint32_t>{0, 1, 4}));
}

TEST(HostBvh, RefitMatchesAFreshBuild) {
  Mesh mesh = random_soup(81, 2000, true);
  HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
  std::vector<BvhWord> topology = bvh.nodes();
  // Move every vertex, a few of them far.
  std::mt19937 rng{82};
  for (size_t v = 0; v < mesh.vertices.size(); ++v)
    for (int k = 0; k < 3; ++k)
      mesh.vertices[v][k] += v % 97 == 0 ? uniform(rng, -1.0f, 1.0f) : uniform(rng, -0.05f, 0.05f);
  bvh.refit(mesh.input());
  check_mesh_bvh(bvh, mesh);
  ASSERT_EQ(bvh.nodes().size(), topology.size());
  for (size_t k = 0; k < topology.size(); ++k)
    EXPECT_EQ(bvh.nodes()[k].w, topology[k].w) << "refit changed the tree at word " << k;
  HostMeshBvh fresh = HostMeshBvh::build(mesh.input());
  std::vector<BvhWord> refitted = single_instance_accel(bvh), built = single_instance_accel(fresh);
  size_t hits = 0;
  for (int r = 0; r < 1000; ++r) {
    Ray ray = random_ray(rng);
    HostHit a = trace_closest(refitted, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu);
    HostHit b = trace_closest(built, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu);
    ASSERT_EQ(a.instance, b.instance) << "ray " << r;
    EXPECT_EQ(trace_any(refitted, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu),
              b.instance != ~0u);
    if (a.instance == ~0u)
      continue;
    ++hits;
    EXPECT_EQ(a.t, b.t) << "ray " << r;
    hits += 0 * expect_matches_brute_force(mesh, refitted, ray);
  }
  EXPECT_GT(hits, 100u);

  Mesh fewer = mesh;
  fewer.indices.resize(fewer.indices.size() - 3);
  EXPECT_THAT(invalid_argument_message([&] { bvh.refit(fewer.input()); }),
              HasSubstr("built for 2000 triangles, the input has 1999"));
}

//===----------------------------------------------------------------------===//
// 6. Bad input
//===----------------------------------------------------------------------===//

TEST(HostBvh, BadInputIsRejectedByName) {
  Mesh mesh = random_soup(91, 10, false);
  {
    Mesh bad = mesh;
    bad.indices[3 * 7 + 1] = 30; // triangle 7's second corner
    EXPECT_THAT(invalid_argument_message([&] { (void)HostMeshBvh::build(bad.input()); }),
                HasSubstr("triangle 7 uses vertex index 30 (corner 1), but the mesh has 30 vertices"));
  }
  {
    Mesh bad = mesh;
    bad.vertices[bad.indices[3 * 4 + 2]][1] = std::numeric_limits<float>::quiet_NaN();
    std::string message = invalid_argument_message([&] { (void)HostMeshBvh::build(bad.input()); });
    EXPECT_THAT(message, HasSubstr("vertex " + std::to_string(bad.indices[3 * 4 + 2]) + ", used by triangle 4"));
    EXPECT_THAT(message, HasSubstr("y = nan"));
    bad.vertices[bad.indices[3 * 4 + 2]][1] = 0.5f;
    bad.vertices[bad.indices[3 * 2]][2] = -kInf;
    EXPECT_THAT(invalid_argument_message([&] { (void)HostMeshBvh::build(bad.input()); }),
                HasSubstr("used by triangle 2, has a non-finite coordinate: z = -inf"));
  }
  {
    // A non-finite vertex no triangle uses is fine.
    Mesh spare = mesh;
    spare.vertices.push_back({kInf, 0, 0});
    EXPECT_NO_THROW((void)HostMeshBvh::build(spare.input()));
  }
  for (size_t stride : {size_t{8}, size_t{14}}) {
    MeshBuildInput input = mesh.input();
    input.vertex_stride = stride;
    input.vertex_count = 5;
    EXPECT_THAT(invalid_argument_message([&] { (void)HostMeshBvh::build(input); }),
                HasSubstr("vertex_stride is " + std::to_string(stride) + " bytes"));
  }
  {
    MeshBuildInput input = mesh.input();
    input.vertices = nullptr;
    EXPECT_THAT(invalid_argument_message([&] { (void)HostMeshBvh::build(input); }),
                HasSubstr("vertices is null but vertex_count is 30"));
    input = mesh.input();
    input.indices = nullptr;
    EXPECT_THAT(invalid_argument_message([&] { (void)HostMeshBvh::build(input); }),
                HasSubstr("indices is null but triangle_count is 10"));
  }
  {
    // Refit checks the same things.
    HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
    Mesh bad = mesh;
    bad.indices[3 * 9] = 1000;
    EXPECT_THAT(invalid_argument_message([&] { bvh.refit(bad.input()); }),
                HasSubstr("refit: triangle 9 uses vertex index 1000"));
  }
  {
    // A wider stride reads the float3 at each vertex's start.
    std::vector<float> padded;
    for (const Vec3 &v : mesh.vertices)
      padded.insert(padded.end(), {v[0], v[1], v[2], 123.0f});
    MeshBuildInput input = mesh.input();
    input.vertices = reinterpret_cast<const std::byte *>(padded.data());
    input.vertex_stride = 16;
    HostMeshBvh wide = HostMeshBvh::build(input), plain = HostMeshBvh::build(mesh.input());
    EXPECT_TRUE(wide.nodes() == plain.nodes());
    EXPECT_TRUE(wide.triangles() == plain.triangles());
  }
  HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
  {
    Transform singular = make_transform({0, 1, 0}, 20, {1, 0, 1}, {1, 2, 3});
    std::vector<HostInstance> instances{{&bvh, kIdentity, 0xFFu, true}, {&bvh, singular, 0xFFu, true}};
    std::string message = invalid_argument_message([&] { (void)flatten_accel(instances); });
    EXPECT_THAT(message, HasSubstr("instance 1"));
    EXPECT_THAT(message, HasSubstr("not invertible"));
  }
  {
    Transform tiny = kIdentity;
    tiny[0] = tiny[5] = tiny[10] = 1e-11f; // det 1e-33
    std::vector<HostInstance> instances{{&bvh, kIdentity, 0xFFu, true}, {&bvh, kIdentity, 0xFFu, true},
                                        {&bvh, tiny, 0u, true}};
    EXPECT_THAT(invalid_argument_message([&] { (void)flatten_accel(instances); }),
                HasSubstr("instance 2: the transform is not invertible"));
  }
  {
    // det 1e-28 and an inverse of 1e20: fine.
    Transform small = kIdentity;
    small[0] = 1e-20f;
    small[5] = 1e-20f;
    small[10] = 1e12f;
    std::vector<HostInstance> ok{{&bvh, small, 0xFFu, true}};
    EXPECT_NO_THROW((void)flatten_accel(ok));
    // det 1e-9, but the inverse's 1e39 overflows float.
    Transform overflow = kIdentity;
    overflow[0] = 1e-39f;
    overflow[5] = 1e10f;
    overflow[10] = 1e20f;
    std::vector<HostInstance> bad{{&bvh, overflow, 0xFFu, true}};
    EXPECT_THAT(invalid_argument_message([&] { (void)flatten_accel(bad); }),
                HasSubstr("instance 0: the inverse of the transform is not finite"));
  }
  {
    Transform nan = kIdentity;
    nan[7] = std::numeric_limits<float>::quiet_NaN();
    std::vector<HostInstance> instances{{&bvh, kIdentity, 0xFFu, true}, {&bvh, nan, 0xFFu, true}};
    EXPECT_THAT(invalid_argument_message([&] { (void)flatten_accel(instances); }),
                HasSubstr("instance 1: the transform is not finite (m[1][3] = nan)"));
  }
  {
    std::vector<HostInstance> instances{{&bvh, kIdentity, 0xFFu, true}, {nullptr, kIdentity, 0xFFu, true}};
    EXPECT_THAT(invalid_argument_message([&] { (void)flatten_accel(instances); }),
                HasSubstr("instance 1 has no mesh"));
  }
}

//===----------------------------------------------------------------------===//
// 7. Analytic shapes
//===----------------------------------------------------------------------===//

constexpr double kTwoPi = 6.283185307179586476925286766559;

/// An analytic shape's hit in double precision, and whether the float test
/// may decide otherwise: the ray's line passes within `margin` of the
/// silhouette (sphere, cylinder) or the rim (disk, the cylinder's ends), or
/// a root lies within `margin` (relative) of t_min or t_max.
struct ExactAnalytic {
  bool hit = false;
  double t = 0, u = 0, v = 0;
  bool ambiguous = false;
  /// 1 - (the line's distance from the centre or axis)^2: near 0 the ray
  /// grazes the shape and t is ill-conditioned (1 for the disk).
  double h = 1;
};

double turns(double x, double y) {
  double a = std::atan2(y, x) / kTwoPi;
  return a < 0 ? a + 1 : a;
}

ExactAnalytic exact_analytic(uint32_t kind, const std::array<double, 3> &o, const std::array<double, 3> &d,
                             double t_min, double t_max, double margin) {
  ExactAnalytic result;
  auto near_bound = [&](double t) {
    double scale = std::max(1.0, std::abs(t));
    return std::abs(t - t_min) < margin * scale || std::abs(t - t_max) < margin * scale;
  };
  double length = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  std::vector<double> roots;
  if (kind == kBvhDisk) {
    if (std::abs(d[2]) < 1e-6 * length)
      result.ambiguous = true; // nearly in the plane
    if (d[2] == 0)
      return result;
    roots.push_back(-o[2] / d[2]);
  } else {
    int n = kind == kBvhSphere ? 3 : 2;
    double a = 0, b = 0, c = -1;
    for (int k = 0; k < n; ++k) {
      a += d[k] * d[k];
      b += o[k] * d[k];
      c += o[k] * o[k];
    }
    if (a < 1e-10 * length * length)
      result.ambiguous = true; // nearly parallel to the cylinder's axis
    if (a == 0)
      return result;
    double l2 = 0;
    for (int k = 0; k < n; ++k) {
      double l = o[k] - b / a * d[k];
      l2 += l * l;
    }
    if (std::abs(std::sqrt(l2) - 1) < margin)
      result.ambiguous = true;
    result.h = 1 - l2;
    if (l2 > 1)
      return result;
    double root = std::sqrt(a * (1 - l2));
    double q = b < 0 ? root - b : -(root + b);
    double t0 = q / a, t1 = q != 0 ? c / q : t0;
    roots = {std::min(t0, t1), std::max(t0, t1)};
  }
  for (double t : roots) {
    std::array<double, 3> p{o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]};
    bool in_window = t_min <= t && t <= t_max;
    bool on_shape = true;
    if (kind == kBvhDisk) {
      double r = std::sqrt(p[0] * p[0] + p[1] * p[1]);
      on_shape = r <= 1;
      if (std::abs(r - 1) < margin)
        result.ambiguous |= in_window;
    }
    if (kind == kBvhCylinder) {
      on_shape = 0 <= p[2] && p[2] <= 1;
      if (std::abs(p[2]) < margin || std::abs(p[2] - 1) < margin)
        result.ambiguous |= in_window;
    }
    if (near_bound(t) && on_shape)
      result.ambiguous = true;
    if (result.hit || !in_window || !on_shape)
      continue;
    result.hit = true;
    result.t = t;
    if (kind == kBvhSphere) {
      double r = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
      result.u = turns(p[0], p[1]);
      result.v = std::acos(std::clamp(p[2] / r, -1.0, 1.0)) / (kTwoPi / 2);
    } else if (kind == kBvhDisk) {
      result.u = std::sqrt(p[0] * p[0] + p[1] * p[1]);
      result.v = turns(p[0], p[1]);
    } else {
      result.u = turns(p[0], p[1]);
      result.v = p[2];
    }
  }
  return result;
}

/// |a - b| as fractions of a turn: across the seam 0.999 and 0.001 are 0.002 apart.
double turn_distance(double a, double b) {
  double difference = std::abs(a - b);
  return std::min(difference, 1 - difference);
}

const char *shape_name(uint32_t kind) {
  return kind == kBvhSphere ? "sphere" : kind == kBvhDisk ? "disk" : "cylinder";
}

/// A ray from around the shape towards a point near it; some start inside,
/// some have a window that excludes the near root.
Ray random_analytic_ray(std::mt19937 &rng, uint32_t kind) {
  Ray ray;
  ray.origin = random_point(rng, -3.0f, 3.0f);
  Vec3 target = random_point(rng, -1.2f, 1.2f);
  if (kind != kBvhSphere)
    target[2] = uniform(rng, -0.2f, 1.2f);
  if (rng() % 5 == 0) // from inside the shape's box
    ray.origin = random_point(rng, -0.6f, 0.6f);
  for (int k = 0; k < 3; ++k)
    ray.direction[k] = (target[k] - ray.origin[k]) * uniform(rng, 0.2f, 3.0f);
  uint32_t window = rng() % 6;
  if (window == 0)
    ray.t_min = uniform(rng, 0.0f, 1.0f);
  if (window == 1)
    ray.t_max = uniform(rng, 0.0f, 1.5f);
  if (window == 2 && kind == kBvhDisk)
    ray.direction[rng() % 2] = 0.0f;
  return ray;
}

TEST(HostBvh, AnalyticShapesAgreeWithDoublePrecision) {
  for (uint32_t kind : {kBvhSphere, kBvhDisk, kBvhCylinder}) {
    SCOPED_TRACE(shape_name(kind));
    std::mt19937 rng{200 + kind};
    size_t hits = 0, misses = 0, skipped = 0, inside = 0;
    for (int r = 0; r < 20000; ++r) {
      Ray ray = random_analytic_ray(rng, kind);
      ExactAnalytic want = exact_analytic(kind, to_double(ray.origin), to_double(ray.direction), ray.t_min,
                                          ray.t_max, 1e-4);
      auto got = intersect_analytic(kind, ray.origin, ray.direction, ray.t_min, ray.t_max);
      if (want.ambiguous) {
        ++skipped;
        continue;
      }
      ASSERT_EQ(got.has_value(), want.hit) << "ray " << r << " (t " << want.t << ")";
      if (!got) {
        ++misses;
        continue;
      }
      ++hits;
      float o2 = ray.origin[0] * ray.origin[0] + ray.origin[1] * ray.origin[1] +
                 (kind == kBvhSphere ? ray.origin[2] * ray.origin[2] : 0.0f);
      inside += kind != kBvhDisk && o2 < 1.0f;
      // Grazing rays lose digits of t (the square root of a small H).
      EXPECT_NEAR(got->t, want.t, (want.h > 0.1 ? 1e-5 : 1e-4) * std::max(1.0, want.t)) << "ray " << r;
      EXPECT_GE(got->u, 0.0f);
      EXPECT_LE(got->u, 1.0f);
      EXPECT_GE(got->v, 0.0f);
      EXPECT_LE(got->v, 1.0f);
      if (kind == kBvhDisk) {
        EXPECT_NEAR(got->u, want.u, 1e-5) << "ray " << r;
        if (want.u > 1e-3) {
          EXPECT_LT(turn_distance(got->v, want.v), 1e-4) << "ray " << r << ": v " << got->v << ", want " << want.v;
        }
      } else {
        // The azimuth is meaningless at the sphere's poles.
        if (kind == kBvhCylinder || std::sin(want.v * kTwoPi / 2) > 1e-3) {
          EXPECT_LT(turn_distance(got->u, want.u), 1e-4) << "ray " << r << ": u " << got->u << ", want " << want.u;
        }
        EXPECT_NEAR(got->v, want.v, kind == kBvhSphere ? 1e-4 : 1e-5) << "ray " << r;
      }
    }
    EXPECT_GT(hits, 3000u);
    EXPECT_GT(misses, 3000u);
    EXPECT_LT(skipped, 400u);
    if (kind != kBvhDisk) {
      EXPECT_GT(inside, 100u) << "rays from inside";
    }
  }
}

TEST(HostBvh, AnalyticShapesAtKnownPoints) {
  auto hit = [](uint32_t kind, Vec3 o, Vec3 d, float t_min = 0.0f, float t_max = kInf) {
    return intersect_analytic(kind, o, d, t_min, t_max);
  };
  // Sphere: u = phi / 2pi, v = theta / pi (Mitsuba 3).
  auto h = hit(kBvhSphere, {3, 0, 0}, {-1, 0, 0});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 2.0f);
  EXPECT_FLOAT_EQ(h->u, 0.0f);
  EXPECT_FLOAT_EQ(h->v, 0.5f);
  h = hit(kBvhSphere, {0, 4, 0}, {0, -2, 0}); // t in units of the direction's length
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 1.5f);
  EXPECT_FLOAT_EQ(h->u, 0.25f);
  h = hit(kBvhSphere, {-2, 0, 0}, {1, 0, 0});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->u, 0.5f);
  h = hit(kBvhSphere, {0, -2, 0}, {0, 1, 0});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->u, 0.75f);
  h = hit(kBvhSphere, {0, 0, 5}, {0, 0, -1});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 4.0f);
  EXPECT_FLOAT_EQ(h->u, 0.0f) << "the pole: azimuth 0";
  EXPECT_FLOAT_EQ(h->v, 0.0f);
  h = hit(kBvhSphere, {0, 0, -5}, {0, 0, 1});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->v, 1.0f);
  // From inside: the far side; a window past the near root: the far root.
  h = hit(kBvhSphere, {0, 0, 0}, {1, 0, 0});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 1.0f);
  h = hit(kBvhSphere, {3, 0, 0}, {-1, 0, 0}, 2.5f);
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 4.0f);
  EXPECT_FLOAT_EQ(h->u, 0.5f);
  EXPECT_FALSE(hit(kBvhSphere, {3, 0, 0}, {-1, 0, 0}, 0.0f, 1.99f));
  EXPECT_FALSE(hit(kBvhSphere, {3, 0, 0}, {-1, 0, 0}, 4.01f));
  EXPECT_FALSE(hit(kBvhSphere, {3, 0, 0}, {1, 0, 0})) << "pointing away";
  EXPECT_FALSE(hit(kBvhSphere, {3, 1.001f, 0}, {-1, 0, 0})) << "passing by";
  EXPECT_FALSE(hit(kBvhSphere, {3, 0, 0}, {0, 0, 0})) << "no direction";
  // The closed interval: a hit exactly at t_min and at t_max counts.
  EXPECT_TRUE(hit(kBvhSphere, {3, 0, 0}, {-1, 0, 0}, 2.0f, 2.0f));
  // A tangent ray touches the sphere (D = 0: one root).
  h = hit(kBvhSphere, {3, 1, 0}, {-1, 0, 0});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 3.0f);
  EXPECT_FLOAT_EQ(h->u, 0.25f);

  // Disk: u = the radius, v = phi / 2pi (Mitsuba 3); two-sided.
  h = hit(kBvhDisk, {0.5f, 0, 2}, {0, 0, -1});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 2.0f);
  EXPECT_FLOAT_EQ(h->u, 0.5f);
  EXPECT_FLOAT_EQ(h->v, 0.0f);
  h = hit(kBvhDisk, {0, -0.25f, -1}, {0, 0, 4});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 0.25f);
  EXPECT_FLOAT_EQ(h->u, 0.25f);
  EXPECT_FLOAT_EQ(h->v, 0.75f);
  h = hit(kBvhDisk, {0, 0, 1}, {0, 0, -1});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->u, 0.0f) << "the centre";
  EXPECT_FLOAT_EQ(h->v, 0.0f);
  EXPECT_FALSE(hit(kBvhDisk, {1.01f, 0, 1}, {0, 0, -1})) << "outside the rim";
  EXPECT_FALSE(hit(kBvhDisk, {0, 0, 0}, {1, 0, 0})) << "in the plane";
  EXPECT_FALSE(hit(kBvhDisk, {0, 0, 1}, {0, 0, -1}, 1.5f));

  // Cylinder: u = phi / 2pi, v = z (Mitsuba 3); open ends.
  h = hit(kBvhCylinder, {0, 3, 0.25f}, {0, -1, 0});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 2.0f);
  EXPECT_FLOAT_EQ(h->u, 0.25f);
  EXPECT_FLOAT_EQ(h->v, 0.25f);
  h = hit(kBvhCylinder, {0, 0, 0.5f}, {-2, 0, 0}); // from inside: the wall
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 0.5f);
  EXPECT_FLOAT_EQ(h->u, 0.5f);
  EXPECT_FLOAT_EQ(h->v, 0.5f);
  EXPECT_FALSE(hit(kBvhCylinder, {0, 0, -1}, {0, 0, 1})) << "along the axis, through the open ends";
  EXPECT_FALSE(hit(kBvhCylinder, {0, 3, 1.5f}, {0, -1, 0})) << "above the top";
  // Entering through the open top: the far wall from inside.
  h = hit(kBvhCylinder, {-0.5f, 0, 2}, {1, 0, -1});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 1.5f);
  EXPECT_FLOAT_EQ(h->u, 0.0f);
  EXPECT_FLOAT_EQ(h->v, 0.5f);
  // The near root is below z = 0, the far one on the side.
  h = hit(kBvhCylinder, {-3, 0, -1.5f}, {1, 0, 0.5f});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(h->t, 4.0f);
  EXPECT_FLOAT_EQ(h->v, 0.5f);

  // Not a shape: nothing.
  EXPECT_FALSE(hit(kBvhMesh, {3, 0, 0}, {-1, 0, 0}));
  EXPECT_FALSE(hit(7, {3, 0, 0}, {-1, 0, 0}));
}

TEST(HostBvh, AnalyticShapesStayAccurateFarAway) {
  // A ray from 10^4 radii away. The textbook discriminant B^2 - AC
  // cancels to nothing in float here (10^8 - (10^8 - 0.75)); the
  // formulation of Haines et al. keeps the silhouette and t.
  auto h = intersect_analytic(kBvhSphere, {0.5f, 0, 1e4f}, {0, 0, -1}, 0, kInf);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 1e4 - std::sqrt(0.75), 2e-3);
  h = intersect_analytic(kBvhCylinder, {1e4f, 0.5f, 0.5f}, {-1, 0, 0}, 0, kInf);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 1e4 - std::sqrt(0.75), 2e-3);
  // Random rays from 10^3 to 10^4 radii away at the shapes' silhouettes.
  std::mt19937 rng{230};
  for (uint32_t kind : {kBvhSphere, kBvhCylinder}) {
    size_t hits = 0;
    for (int r = 0; r < 4000; ++r) {
      auto u = random_unit(rng);
      double distance = std::exp(uniform(rng, std::log(1e3f), std::log(1e4f)));
      Vec3 o{float(u[0] * distance), float(u[1] * distance), float(u[2] * distance)};
      if (kind == kBvhCylinder)
        o[2] = uniform(rng, 0.2f, 0.8f);
      Vec3 target = random_point(rng, -1.1f, 1.1f);
      target[2] = kind == kBvhCylinder ? o[2] : target[2];
      Vec3 d{target[0] - o[0], target[1] - o[1], target[2] - o[2]};
      // Rounding o - (B / A) d costs a few ulps of |o| (10^-3 here).
      ExactAnalytic want = exact_analytic(kind, to_double(o), to_double(d), 0, kInf, 1e-2);
      auto got = intersect_analytic(kind, o, d, 0, kInf);
      if (want.ambiguous)
        continue;
      ASSERT_EQ(got.has_value(), want.hit) << shape_name(kind) << " ray " << r;
      if (!got)
        continue;
      ++hits;
      EXPECT_NEAR(got->t, want.t, 4e-6 * want.t) << shape_name(kind) << " ray " << r;
    }
    EXPECT_GT(hits, 1000u) << shape_name(kind);
  }
}

/// Brute force over the instances of a flattened accel with its own float
/// world-to-object rows: what the traversal must find, bit for bit.
HostHit analytic_brute_force(std::span<const BvhWord> accel, const std::vector<HostInstance> &instances,
                             const Ray &ray, uint32_t mask, bool opaque_only) {
  HostHit best;
  for (uint32_t i = 0; i < instances.size(); ++i) {
    const HostInstance &instance = instances[i];
    if ((instance.mask & mask) == 0 || (opaque_only && !instance.opaque))
      continue;
    const BvhWord *rows = &accel[accel[0].w + 8 * i + 3];
    Vec3 o, d;
    for (int r = 0; r < 3; ++r) {
      float m0 = bits_float(rows[r].x), m1 = bits_float(rows[r].y), m2 = bits_float(rows[r].z);
      o[r] = m0 * ray.origin[0] + m1 * ray.origin[1] + m2 * ray.origin[2] + bits_float(rows[r].w);
      d[r] = m0 * ray.direction[0] + m1 * ray.direction[1] + m2 * ray.direction[2];
    }
    auto hit = intersect_analytic(instance.kind, o, d, ray.t_min, ray.t_max);
    if (hit && (best.instance == ~0u || hit->t < best.t))
      best = {i, 0, hit->u, hit->v, hit->t};
  }
  return best;
}

TEST(HostBvh, AnalyticInstancesMatchBruteForce) {
  std::mt19937 rng{240};
  std::vector<HostInstance> instances;
  for (int i = 0; i < 60; ++i) {
    std::array<double, 3> axis{uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, 0.1f, 1)};
    std::array<double, 3> scale{uniform(rng, 0.05f, 0.4f), uniform(rng, 0.05f, 0.4f), uniform(rng, 0.05f, 0.4f)};
    if (i % 3 == 0)
      scale[1] = scale[2] = scale[0]; // uniform scales too
    Vec3 at = random_point(rng, -2.0f, 2.0f);
    HostInstance instance;
    instance.kind = kBvhSphere + uint32_t(i % 3);
    instance.transform = make_transform(axis, uniform(rng, -180, 180), scale, {at[0], at[1], at[2]});
    instance.mask = i % 7 == 0 ? 0x2u : 0x1u;
    instance.opaque = i % 5 != 0;
    instances.push_back(instance);
  }
  std::vector<BvhWord> accel = flatten_accel(instances);
  EXPECT_EQ(accel[0].y, 2 * instances.size() - 1) << "every instance in the top level";
  size_t hits = 0;
  std::set<uint32_t> kinds_hit;
  for (int r = 0; r < 5000; ++r) {
    Ray ray;
    ray.origin = random_point(rng, -4.0f, 4.0f);
    const HostInstance &aim = instances[rng() % instances.size()];
    Vec3 target{aim.transform[3], aim.transform[7], aim.transform[11]};
    for (int k = 0; k < 3; ++k)
      ray.direction[k] = target[k] + uniform(rng, -0.3f, 0.3f) - ray.origin[k];
    if (r % 4 == 1)
      ray.t_max = uniform(rng, 0.3f, 1.0f);
    if (r % 4 == 2)
      ray.t_min = uniform(rng, 0.3f, 1.0f);
    for (uint32_t mask : {0xFFu, 0x2u}) {
      HostHit want = analytic_brute_force(accel, instances, ray, mask, false);
      HostHit got = trace_closest(accel, ray.origin, ray.direction, ray.t_min, ray.t_max, mask);
      ASSERT_EQ(got.instance, want.instance) << "ray " << r << ", mask " << mask;
      EXPECT_EQ(trace_any(accel, ray.origin, ray.direction, ray.t_min, ray.t_max, mask),
                analytic_brute_force(accel, instances, ray, mask, true).instance != ~0u)
          << "ray " << r;
      if (want.instance == ~0u)
        continue;
      ++hits;
      kinds_hit.insert(instances[want.instance].kind);
      EXPECT_EQ(got.primitive, 0u);
      EXPECT_EQ(got.t, want.t);
      EXPECT_EQ(got.bary_u, want.bary_u);
      EXPECT_EQ(got.bary_v, want.bary_v);
    }
  }
  EXPECT_GT(hits, 2000u);
  EXPECT_EQ(kinds_hit, (std::set<uint32_t>{kBvhSphere, kBvhDisk, kBvhCylinder}));
}

TEST(HostBvh, MixedMeshAndAnalyticInstances) {
  // A mesh (a soup in the unit cube) behind a sphere, a disk in front of both.
  Mesh mesh = random_soup(250, 300, false);
  HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
  Transform sphere = make_transform({0, 0, 1}, 0, {0.3, 0.3, 0.3}, {0.5, 0.5, -1});
  Transform disk = make_transform({1, 0, 0}, 0, {0.2, 0.2, 0.2}, {0.5, 0.5, -2});
  std::vector<HostInstance> instances{{&bvh, kIdentity, 0xFFu, true, kBvhMesh},
                                      {nullptr, sphere, 0xFFu, true, kBvhSphere},
                                      {nullptr, disk, 0xFFu, false, kBvhDisk}};
  std::vector<BvhWord> accel = flatten_accel(instances);
  std::vector<BvhWord> alone = single_instance_accel(bvh);
  std::mt19937 rng{251};
  std::array<size_t, 3> counts{};
  for (int r = 0; r < 3000; ++r) {
    Ray ray;
    ray.origin = {uniform(rng, 0.0f, 1.0f), uniform(rng, 0.0f, 1.0f), -4.0f};
    ray.direction = {uniform(rng, -0.05f, 0.05f), uniform(rng, -0.05f, 0.05f), 1.0f};
    HostHit mesh_hit = trace_closest(alone, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu);
    HostHit want = mesh_hit;
    if (mesh_hit.instance != ~0u)
      want.instance = 0;
    HostHit shapes = analytic_brute_force(accel, {{nullptr, kIdentity, 0u, true, kBvhMesh}, instances[1], instances[2]},
                                          ray, 0xFFu, false);
    if (shapes.instance != ~0u && (want.instance == ~0u || shapes.t < want.t))
      want = shapes;
    HostHit got = trace_closest(accel, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu);
    ASSERT_EQ(got.instance, want.instance) << "ray " << r;
    if (got.instance == ~0u)
      continue;
    ++counts[got.instance];
    EXPECT_EQ(got.t, want.t);
    EXPECT_EQ(got.primitive, want.primitive);
    // The disk is not opaque: shadow rays see what is behind it.
    bool occluded = trace_any(accel, ray.origin, ray.direction, ray.t_min, ray.t_max, 0xFFu);
    bool behind = mesh_hit.instance != ~0u ||
                  analytic_brute_force(accel, {{nullptr, kIdentity, 0u, true, kBvhMesh}, instances[1],
                                               {nullptr, disk, 0u, false, kBvhDisk}},
                                       ray, 0xFFu, false)
                          .instance != ~0u;
    EXPECT_EQ(occluded, behind) << "ray " << r;
  }
  EXPECT_GT(counts[0], 100u);
  EXPECT_GT(counts[1], 100u);
  EXPECT_GT(counts[2], 50u);
}

TEST(HostBvh, AnalyticInstanceLayout) {
  Mesh mesh = random_soup(260, 20, false);
  HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
  Transform t = make_transform({0, 1, 0}, 30, {2, 1, 0.5}, {1, 2, 3});
  std::vector<HostInstance> instances{{nullptr, t, 0x3u, false, kBvhSphere},
                                      {&bvh, kIdentity, 0xFFu, true, kBvhMesh},
                                      {&bvh, t, 0xFFu, true, kBvhDisk}, // the mesh is ignored
                                      {nullptr, t, 0x0u, true, kBvhCylinder}};
  std::vector<BvhWord> accel = flatten_accel(instances);
  const BvhWord header = accel[0];
  EXPECT_EQ(header.x, 4u);
  EXPECT_EQ(header.y, 5u) << "3 instances in the top level (not the one of mask 0)";
  // The mesh's data once, right after the instances: analytic shapes have none.
  EXPECT_EQ(accel.size(), header.w + 8 * header.x + bvh.nodes().size() + bvh.triangles().size());
  std::array<uint32_t, 4> flags{0u | kBvhSphere << 1, 1u, 1u | kBvhDisk << 1, 1u | kBvhCylinder << 1};
  for (uint32_t i = 0; i < 4; ++i) {
    SCOPED_TRACE("instance " + std::to_string(i));
    const BvhWord *words = &accel[header.w + 8 * i];
    EXPECT_EQ(words[6].w, flags[i]);
    EXPECT_EQ(words[6].z, instances[i].mask);
    if (i != 1) {
      EXPECT_EQ(words[6].x, 0u);
      EXPECT_EQ(words[6].y, 0u);
      EXPECT_EQ(words[7], (BvhWord{0, 0, 0, 0}));
    }
  }
  // Top-level boxes hold the transformed object boxes of the shapes.
  std::span<const BvhWord> top{accel.data() + header.z, 2 * size_t(header.y)};
  TreeReport report = check_tree(
      top, instances.size(), 1,
      [&](const Box &leaf, uint32_t i) {
        auto box = instances[i].kind == kBvhMesh
                       ? std::array<Vec3, 2>{bvh.bounds_min(), bvh.bounds_max()}
                       : analytic_bounds(instances[i].kind);
        for (int corner = 0; corner < 8; ++corner) {
          Vec3 p{box[corner & 1][0], box[(corner >> 1) & 1][1], box[(corner >> 2) & 1][2]};
          auto w = world_point(instances[i].transform, p);
          for (int r = 0; r < 3; ++r)
            if (!(leaf.lo[r] <= w[r] && w[r] <= leaf.hi[r]))
              return false;
        }
        return true;
      },
      false);
  std::vector<uint32_t> members = report.primitives;
  std::sort(members.begin(), members.end());
  EXPECT_EQ(members, (std::vector<uint32_t>{0, 1, 2}));
  EXPECT_EQ(analytic_bounds(kBvhDisk), (std::array<Vec3, 2>{Vec3{-1, -1, 0}, Vec3{1, 1, 0}}));
  EXPECT_EQ(analytic_bounds(kBvhCylinder), (std::array<Vec3, 2>{Vec3{-1, -1, 0}, Vec3{1, 1, 1}}));

  // Bad input: an unknown kind, a singular transform of a shape.
  std::vector<HostInstance> unknown{{nullptr, kIdentity, 0xFFu, true, kBvhSphere},
                                    {nullptr, kIdentity, 0xFFu, true, 4}};
  EXPECT_THAT(invalid_argument_message([&] { (void)flatten_accel(unknown); }),
              HasSubstr("instance 1 has an unknown kind 4"));
  Transform flat = make_transform({0, 0, 1}, 10, {1, 1, 0}, {0, 0, 0});
  std::vector<HostInstance> singular{{nullptr, flat, 0xFFu, true, kBvhDisk}};
  EXPECT_THAT(invalid_argument_message([&] { (void)flatten_accel(singular); }),
              HasSubstr("instance 0: the transform is not invertible"));
}

//===----------------------------------------------------------------------===//
// 8. A large build
//===----------------------------------------------------------------------===//

TEST(HostBvh, LargeBuild) {
  // 200k small triangles (size 0.002 to 0.04) in the unit cube.
  Mesh mesh = random_soup(101, 200000, false);
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    auto c = mesh.vertices[3 * t];
    for (int corner = 1; corner < 3; ++corner)
      for (int k = 0; k < 3; ++k)
        mesh.vertices[3 * t + corner][k] = c[k] + 0.2f * (mesh.vertices[3 * t + corner][k] - c[k]);
  }
  auto start = std::chrono::steady_clock::now();
  HostMeshBvh bvh = HostMeshBvh::build(mesh.input());
  double build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  start = std::chrono::steady_clock::now();
  std::vector<BvhWord> accel = single_instance_accel(bvh);
  double flatten_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  TreeReport report = check_mesh_bvh(bvh, mesh);
  std::printf("[ info     ] 200000 triangles: build %.1f ms, flatten %.1f ms, %zu nodes, depth %u, %zu words\n",
              build_ms, flatten_ms, bvh.node_count(), report.max_depth, accel.size());
  testing::Test::RecordProperty("build_ms", std::to_string(build_ms));
  std::mt19937 rng{102};
  size_t hits = 0;
  for (int r = 0; r < 12; ++r)
    hits += expect_matches_brute_force(mesh, accel, random_ray(rng));
  EXPECT_GT(hits, 3u);
}

} // namespace

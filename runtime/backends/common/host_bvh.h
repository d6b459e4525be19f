//===- host_bvh.h - a two-level BVH built on the host -------------*- C++ -*-===//
//
// Backends without Embree (OpenCL, Vulkan) trace rays against a BVH that the
// host builds and flattens into one GPU buffer of 16-byte words; a kernel-side
// routine traverses it. This file is the host part: the bottom-level builder
// (binned SAH, oneTBB), the flattening of instances into one accel buffer, and
// a host traversal that is the reference the kernel traversal must match bit
// for bit on the same data.
//
// The flattened layout. Offsets are in 16-byte words (BvhWord) from the start
// of the accel buffer; floats are stored as their bits.
//
//   word 0, header:  x = instance count, y = top-level node count (0: nothing
//                    to hit), z = offset of the top-level nodes, w = offset of
//                    the instance array (no instances: (0, 0, 1, 1), 1 word).
//   top-level nodes  at z (2 words each)
//   instances        at w (8 words each, every instance, in input order)
//   then, for each distinct non-empty mesh (in order of first use), its
//   nodes (2 words each) followed by its triangles (3 words each).
//
// A node is 2 words, A = (lo.x, lo.y, lo.z, a) and B = (hi.x, hi.y, hi.z, b):
// the box is the node's own bounds; b >> 2 is the primitive count and b & 3
// the split axis.
//   count == 0: interior node; its left child is the next node (index + 1),
//               its right child is node a (indices relative to the tree's
//               first node); the left child is the one below the split on
//               the axis.
//   count > 0:  leaf holding primitives [a, a + count) (axis bits 0).
// The root is node 0 of each tree; nodes are in depth-first order, so both
// children of a node come after it. Every root-to-leaf path has at most
// kBvhStackSize interior nodes, so a kBvhStackSize-entry stack per level
// never overflows (the builder switches to median splits when a path would
// grow deeper).
//
// Top level: one instance per leaf (count 1, a = instance index). Instances
// whose mesh is empty or whose mask is 0 are left out of the tree (they still
// have their instance record). A top-level box is the world box of the 8
// transformed corners of the mesh box (of an analytic shape: its object box,
// analytic_bounds), computed in double, widened by 2^-21 times its largest
// coordinate magnitude (the rounding of the world-to-object ray transform)
// and rounded outward to float.
//
// An instance is 8 words:
//   words 0-2: rows of object-to-world (3x4, word r = m[r][0..3])
//   words 3-5: rows of world-to-object (inverted in double, then rounded)
//   word 6:    (mesh node offset, mesh triangle offset, mask, flags), flags
//              bit 0 = opaque, bits 1-2 = the kind: kBvhMesh (0), or the
//              analytic shape kBvhSphere, kBvhDisk or kBvhCylinder, which has
//              no bottom-level data. Offsets are absolute word offsets; both
//              are 0 for an empty mesh and for an analytic shape.
//   word 7:    (mesh triangle count, 0, 0, 0) (count 0 for an analytic shape)
//
// Bottom level (once per mesh, however often it is instanced): the nodes
// (leaf a indexes the mesh's triangle array), then the triangles, 3 words
// each, in object space: word 0 = (v0.xyz, original primitive index),
// word 1 = (v1.xyz, 0), word 2 = (v2.xyz, 0).
//
// The traversal (trace_closest / trace_any; the kernel replicates it, so every
// rounding step below is part of the contract; no fused multiply-add):
//
//   Trees: depth-first with an explicit stack of kBvhStackSize entries per
//   level. Start at the root; test a node's own box when entering it (popped
//   or descended to). At an interior node with split axis k: if
//   direction[k] < 0 push the left child and go to the right one, else push
//   the right child and go to the left one. After a leaf, or a missed box,
//   pop (stop when the stack is empty).
//
//   Box (pbrt-v3's robust slab test): inv = 1 / direction per component
//   (IEEE, so a zero component gives +-inf); per axis t0 = (lo - o) * inv,
//   t1 = (hi - o) * inv, (near, far) = inv < 0 ? (t1, t0) : (t0, t1);
//   tnear = fmax(fmax(fmax(t_min, near.x), near.y), near.z),
//   tfar  = fmin(fmin(fmin(t_current, far.x), far.y), far.z) * kBvhSlabScale
//   (kBvhSlabScale = 1 + 2 * gamma(3), bits 0x3F800003); hit iff
//   tnear <= tfar. fmin/fmax are IEEE minNum/maxNum (std::fmin/std::fmax,
//   OpenCL fmin/fmax, GLSL.std.450 NMin/NMax): they drop a NaN operand. A NaN
//   arises as 0 * inf when the ray has a zero direction component and its
//   origin lies exactly on that slab's plane; the slab then constrains
//   nothing, which is right (the ray runs inside the closed slab). Choosing
//   (near, far) by the sign of inv rather than by min/max is what makes the
//   NaN land in a dropped operand: min(NaN, inf) would instead yield inf and
//   lose the box.
//
//   Instances: skip unless (instance mask & ray mask) != 0. Transform the
//   origin as a point and the direction as a vector (not normalized) by
//   world-to-object, each row as ((m0 * x + m1 * y) + m2 * z) (+ m3 for the
//   point), in float; t is then the same in both spaces.
//
//   Analytic instances (kind != 0): the object-space ray is intersected
//   with the shape (intersect_analytic) in [t_min, t_max]; the hit has
//   primitive 0 and the shape's (u, v) as barycentrics. It is a candidate
//   like a triangle (the same closest/any rules below).
//
//   Triangles: the watertight test of Woop, Benthin and Wald (JCGT 2013), see
//   intersect_triangle. A triangle is a candidate when its t lies in the
//   ray's closed interval [t_min, t_max]. trace_closest keeps the first
//   candidate and replaces it only with a strictly nearer one (so on an exact
//   tie the first found wins); its current t bounds the box tests (initially
//   t_max). trace_any skips non-opaque instances and stops at the first
//   candidate. Whether a triangle is a candidate does not depend on the
//   current t, so the closest hit does not depend on the traversal order
//   except for exact ties.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

namespace luisa::compute::backend {

/// One 16-byte word of the flattened buffer (floats stored as their bits).
struct alignas(16) BvhWord {
  uint32_t x, y, z, w;
  friend bool operator==(const BvhWord &, const BvhWord &) = default;
};
static_assert(sizeof(BvhWord) == 16);

/// Words per node, per instance and per triangle of the layout above.
inline constexpr uint32_t kBvhNodeWords = 2;
inline constexpr uint32_t kBvhInstanceWords = 8;
inline constexpr uint32_t kBvhTriangleWords = 3;
/// The traversal stack of each level (and the bound on interior nodes per path).
inline constexpr uint32_t kBvhStackSize = 64;
/// The most triangles a bottom-level leaf holds.
inline constexpr uint32_t kBvhMaxLeafTriangles = 4;
/// 1 + 2 * gamma(3), gamma(n) = n * eps / (1 - n * eps), eps = 2^-24, in float
/// (bits 0x3F800003): widens tfar in the slab test to cover its rounding.
inline constexpr float kBvhSlabScale =
    1.0f + 2.0f * (3.0f * 0x1p-24f / (1.0f - 3.0f * 0x1p-24f));

/// One mesh as the application holds it.
struct MeshBuildInput {
  const std::byte *vertices = nullptr; ///< a float3 at each vertex's start
  size_t vertex_count = 0;
  size_t vertex_stride = 12; ///< bytes, >= 12 and a multiple of 4
  const uint32_t *indices = nullptr; ///< 3 per triangle
  size_t triangle_count = 0;
};

/// A mesh's bottom-level BVH in flattened form (nodes and triangles in the
/// BvhWord layout above, offsets relative to the mesh's own arrays), plus what
/// the host needs to refit it (the original primitive index in each triangle's
/// first word).
class HostMeshBvh {
public:
  /// An empty mesh.
  HostMeshBvh() = default;

  /// Binned SAH (32 bins per axis, at most 4 triangles per leaf, a leaf where
  /// SAH prefers it), built in parallel with oneTBB. Deterministic: the same
  /// input gives the same words whatever the thread count. Degenerate triangles
  /// are kept: one with coincident vertices never reports a hit (its det is
  /// exactly 0), other zero-area ones only where rounding gives them an area
  /// of a few ulps. Throws std::invalid_argument for an
  /// index >= vertex_count (naming the triangle and the index), a non-finite
  /// coordinate of a vertex some triangle uses (naming the vertex, the
  /// coordinate and the triangle), a vertex_stride below 12 or not a multiple
  /// of 4 (checked when there are vertices), a null pointer with a non-zero
  /// count, or more than 2^32 - 1 triangles.
  [[nodiscard]] static HostMeshBvh build(const MeshBuildInput &input);

  /// Re-reads the vertex positions and recomputes the node boxes, keeping the
  /// tree. The input must have the same triangle count (else
  /// std::invalid_argument) and should have the same indices (other indices
  /// stay correct, only the tree's quality suffers); the checks of build apply.
  void refit(const MeshBuildInput &input);

  [[nodiscard]] size_t triangle_count() const noexcept { return _triangles.size() / kBvhTriangleWords; }
  /// 0 for an empty mesh.
  [[nodiscard]] size_t node_count() const noexcept { return _nodes.size() / kBvhNodeWords; }
  /// The box of all triangles (+inf / -inf for an empty mesh).
  [[nodiscard]] std::array<float, 3> bounds_min() const noexcept { return _bounds_min; }
  [[nodiscard]] std::array<float, 3> bounds_max() const noexcept { return _bounds_max; }
  /// kBvhNodeWords words per node.
  [[nodiscard]] const std::vector<BvhWord> &nodes() const noexcept { return _nodes; }
  /// kBvhTriangleWords words per triangle, in leaf order.
  [[nodiscard]] const std::vector<BvhWord> &triangles() const noexcept { return _triangles; }

private:
  std::vector<BvhWord> _nodes;
  std::vector<BvhWord> _triangles;
  static constexpr float kInf = std::numeric_limits<float>::infinity();
  std::array<float, 3> _bounds_min{kInf, kInf, kInf};
  std::array<float, 3> _bounds_max{-kInf, -kInf, -kInf};
};

/// The kinds of instance (bits 1-2 of an instance record's flags): a mesh, or an
/// analytic shape in object space (the runtime's AnalyticShape plus one):
/// the unit sphere |p| = 1; the unit disk x^2 + y^2 <= 1, z = 0; the open
/// cylinder x^2 + y^2 = 1, 0 <= z <= 1.
inline constexpr uint32_t kBvhMesh = 0;
inline constexpr uint32_t kBvhSphere = 1;
inline constexpr uint32_t kBvhDisk = 2;
inline constexpr uint32_t kBvhCylinder = 3;

/// One instance of a mesh or of an analytic shape in an accel.
struct HostInstance {
  const HostMeshBvh *mesh = nullptr; ///< kind kBvhMesh: must not be null; may be an empty mesh. Else ignored
  std::array<float, 12> transform{}; ///< object-to-world, row-major 3x4 (rows x', y', z')
  uint32_t mask = 0xFFu;             ///< visibility mask (8 bits used, like DXR; all 32 kept)
  bool opaque = true;
  uint32_t kind = kBvhMesh;          ///< kBvhMesh, kBvhSphere, kBvhDisk or kBvhCylinder
};

/// The flattened accel (layout above). Throws std::invalid_argument, naming the
/// instance index, for an unknown kind, a mesh instance with a null mesh, a
/// non-finite transform or a non-invertible one (|det| < 1e-30 or an inverse
/// that is not finite in float); the check applies to every instance,
/// including those left out of the top-level tree.
[[nodiscard]] std::vector<BvhWord> flatten_accel(std::span<const HostInstance> instances);

/// A triangle's hit: the ray parameter and the weights of vertices 1 and 2.
struct TriangleHit {
  float t = 0, bary_u = 0, bary_v = 0;
};

/// The watertight test the traversal applies to each triangle (Woop, Benthin
/// and Wald, JCGT 2013), in float, no fused multiply-add:
///   kz = argmax |d|, exactly |dx| > |dy| ? (|dx| > |dz| ? 0 : 2)
///   : (|dy| > |dz| ? 1 : 2) (ties go to the later axis), kx = (kz + 1) % 3,
///   ky = (kx + 1) % 3, swap kx and ky if d[kz] < 0;
///   Sx = d[kx] / d[kz], Sy = d[ky] / d[kz], Sz = 1 / d[kz];
///   A = v0 - o, B = v1 - o, C = v2 - o;
///   Ax = A[kx] - Sx * A[kz], Ay = A[ky] - Sy * A[kz] (same for B, C);
///   U = Cx * By - Cy * Bx, V = Ax * Cy - Ay * Cx, W = Bx * Ay - By * Ax;
///   each of U, V, W that is exactly 0 is recomputed as
///   float(double(a) * double(b) - double(c) * double(d)) from the same terms
///   (the double products are exact, so the sign is exact);
///   miss if (U < 0 || V < 0 || W < 0) && (U > 0 || V > 0 || W > 0);
///   det = (U + V) + W, miss if det == 0;
///   Az = Sz * A[kz] (same for B, C); T = (U * Az + V * Bz) + W * Cz;
///   with s = the sign bit of det: miss if (T ^ s) < t_min * |det| or
///   (T ^ s) > t_max * |det| (no division yet);
///   t = T / det, u = V / det, v = W / det; miss unless t_min <= t <= t_max.
/// (u, v) weigh vertices 1 and 2; vertex 0 weighs 1 - u - v (= U / det).
/// Range: the edge functions multiply coordinates relative to the origin, so
/// those must lie within about 1e-19 to 1e19 in magnitude; beyond that the
/// products underflow (spurious hits or misses on triangles far smaller than
/// their distance) or overflow (the triangle is never hit).
[[nodiscard]] std::optional<TriangleHit>
intersect_triangle(std::array<float, 3> origin, std::array<float, 3> direction,
                   std::array<float, 3> v0, std::array<float, 3> v1, std::array<float, 3> v2,
                   float t_min, float t_max) noexcept;

/// An analytic shape's hit: the ray parameter and the surface parameters.
struct AnalyticHit {
  float t = 0, u = 0, v = 0;
};

/// The object-space box of analytic shape `kind` (kBvhSphere: [-1, 1]^3;
/// kBvhDisk: [-1, 1]^2 x [0, 0]; kBvhCylinder: [-1, 1]^2 x [0, 1]), as
/// (lo, hi); an empty box (+inf, -inf) for any other kind.
[[nodiscard]] std::array<std::array<float, 3>, 2> analytic_bounds(uint32_t kind) noexcept;

/// The nearest hit with t in [t_min, t_max] of the object-space ray
/// origin + t * direction (direction not normalized) with analytic shape
/// `kind`; nullopt for a miss or another kind. Every backend computes
/// exactly this, in float, no fused multiply-add (the CPU backend calls it
/// from Embree; the DSL traversal spells it out again):
///   dot(a, b) = (a.x * b.x + a.y * b.y) + a.z * b.z (cylinder: x and y only).
///   Sphere and cylinder (the quadratic of Haines, Günther and
///   Akenine-Möller, "Precision Improvements for Ray/Sphere Intersection",
///   Ray Tracing Gems ch. 7, over (x, y, z) for the sphere, (x, y) for the
///   cylinder): A = dot(d, d), miss unless A > 0 (a cylinder ray parallel
///   to the axis misses); B = dot(o, d); C = dot(o, o) - 1;
///   l = o - (B / A) * d per component (the point of the ray's line nearest
///   the centre, or the axis); H = 1 - dot(l, l), miss if H < 0;
///   D = A * H (= B^2 - A C without its cancellation far from the shape);
///   Q = B < 0 ? sqrt(D) - B : -(sqrt(D) + B); the roots q0 = Q / A and
///   q1 = Q != 0 ? C / Q : q0; near = fmin(q0, q1), far = fmax(q0, q1).
///   The hit is near if it is accepted, else far if that is: a root is
///   accepted when t_min <= t <= t_max and, for the cylinder, 0 <= z <= 1
///   with z = o.z + t * d.z. (A ray from inside a sphere hits its far side.)
///   Disk: miss if d.z == 0 (a ray in the plane misses); t = -o.z / d.z, miss
///   unless t_min <= t <= t_max; x = o.x + t * d.x, y = o.y + t * d.y, miss
///   if x * x + y * y > 1.
///   (u, v), from the hit point p = o + t * d (per component; the disk's
///   (x, y) above, z = 0), with a(x, y) = 0 if x == y == 0, else
///   atan2(y, x) * (1 / (2 pi)), plus 1 when negative (in [0, 1]: 1 only
///   where a tiny negative angle rounds up):
///     sphere: u = a(p.x, p.y), v = acos(clamp(p.z / sqrt(dot(p, p)), -1, 1)) * (1 / pi);
///     disk: u = sqrt(x * x + y * y) (the radius), v = a(x, y);
///     cylinder: u = a(p.x, p.y), v = z.
///   These are Mitsuba 3's parameterizations of its sphere, disk and
///   cylinder. sqrt, atan2 and acos are each platform's (a kernel's within
///   the bounds docs/dsl.md states), so kernels match this bit for bit only
///   up to those. Range: the products must stay finite, so the object-space
///   origin and direction should lie within about 1e-18 to 1e18 in magnitude.
[[nodiscard]] std::optional<AnalyticHit>
intersect_analytic(uint32_t kind, std::array<float, 3> origin, std::array<float, 3> direction,
                   float t_min, float t_max) noexcept;

/// Result of a host traversal; instance == ~0u on a miss.
struct HostHit {
  uint32_t instance = ~0u, primitive = ~0u;
  float bary_u = 0, bary_v = 0, t = 0;
};

/// The closest hit in [t_min, t_max] of the instances whose mask shares a bit
/// with `mask`. Throws std::out_of_range if the accel's offsets point outside
/// it and std::invalid_argument if a tree is malformed (a bad axis, a stack
/// overflow); neither happens on flatten_accel's output.
[[nodiscard]] HostHit trace_closest(std::span<const BvhWord> accel, std::array<float, 3> origin,
                                    std::array<float, 3> direction, float t_min, float t_max,
                                    uint32_t mask);

/// Whether any triangle or analytic shape of an opaque instance is hit in [t_min, t_max]
/// (stops at the first one). Non-opaque instances (flags bit 0 clear) do not
/// occlude: shadow rays pass them, as the runtime's AccelInstance documents.
[[nodiscard]] bool trace_any(std::span<const BvhWord> accel, std::array<float, 3> origin,
                             std::array<float, 3> direction, float t_min, float t_max,
                             uint32_t mask);

} // namespace luisa::compute::backend

//===- host_bvh.cpp - a two-level BVH built on the host -------------------===//
//
// The builder bins triangle centroids (32 bins per axis) and splits where the
// surface area heuristic is lowest, in parallel (oneTBB) for large nodes;
// it builds a pointer tree first and flattens it depth-first afterwards, since
// a subtree's size is known only once it is built. The traversal is the
// reference for the kernel's: its rounding is spelled out in host_bvh.h, and
// the target is compiled with -ffp-contract=off so that no multiply-add is
// fused behind its back.
//
//===----------------------------------------------------------------------===//

#include "host_bvh.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_invoke.h>
#include <oneapi/tbb/parallel_reduce.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace luisa::compute::backend {

static_assert(std::bit_cast<uint32_t>(kBvhSlabScale) == 0x3F800003u,
              "1 + 2 * gamma(3) must round to 1 + 3 ulp, the constant host_bvh.h documents");

namespace {

using Vec3 = std::array<float, 3>;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr uint32_t kBinCount = 32;
// SAH costs of one traversal step and one triangle test.
constexpr double kTraversalCost = 1.0;
constexpr double kIntersectionCost = 1.0;
// Below these sizes a node's loops and its subtrees run on one thread: the
// task overhead would outweigh the work.
constexpr uint32_t kParallelRange = 32 * 1024;
constexpr uint32_t kParallelSubtree = 4 * 1024;
constexpr size_t kGrain = 4 * 1024;

std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", value);
  return text;
}

float as_float(uint32_t bits) { return std::bit_cast<float>(bits); }
uint32_t as_bits(float value) { return std::bit_cast<uint32_t>(value); }

struct Aabb {
  Vec3 lo{kInf, kInf, kInf};
  Vec3 hi{-kInf, -kInf, -kInf};

  [[nodiscard]] bool empty() const { return lo[0] > hi[0]; }
  void extend(const Vec3 &p) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  }
  void extend(const Aabb &box) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], box.lo[k]);
      hi[k] = std::max(hi[k], box.hi[k]);
    }
  }
  /// Half the surface area, in double so that huge boxes do not overflow.
  [[nodiscard]] double half_area() const {
    if (empty())
      return 0.0;
    double x = double(hi[0]) - lo[0], y = double(hi[1]) - lo[1], z = double(hi[2]) - lo[2];
    return x * y + y * z + z * x;
  }
  /// Halved before adding, so that coordinates near FLT_MAX do not overflow.
  [[nodiscard]] Vec3 centroid() const {
    return {lo[0] * 0.5f + hi[0] * 0.5f, lo[1] * 0.5f + hi[1] * 0.5f, lo[2] * 0.5f + hi[2] * 0.5f};
  }
};

Aabb node_box(const BvhWord &a, const BvhWord &b) {
  return Aabb{{as_float(a.x), as_float(a.y), as_float(a.z)}, {as_float(b.x), as_float(b.y), as_float(b.z)}};
}

BvhWord point_word(const Vec3 &p, uint32_t w) { return {as_bits(p[0]), as_bits(p[1]), as_bits(p[2]), w}; }

//===----------------------------------------------------------------------===//
// Mesh input
//===----------------------------------------------------------------------===//

Vec3 read_vertex(const MeshBuildInput &input, uint32_t index) {
  Vec3 v;
  // memcpy: the application's vertices need not be float-aligned.
  std::memcpy(v.data(), input.vertices + size_t(index) * input.vertex_stride, sizeof v);
  return v;
}

/// Checks everything build and refit read, in triangle order, so that the
/// first bad triangle is the one named whatever the thread count.
void validate(const MeshBuildInput &input, const char *who) {
  auto fail = [who](const std::string &what) {
    throw std::invalid_argument(std::string{who} + ": " + what);
  };
  if (input.triangle_count > 0 && input.indices == nullptr)
    fail("indices is null but triangle_count is " + std::to_string(input.triangle_count));
  if (input.vertex_count > 0 && input.vertices == nullptr)
    fail("vertices is null but vertex_count is " + std::to_string(input.vertex_count));
  if (input.vertex_count > 0 && (input.vertex_stride < 12 || input.vertex_stride % 4 != 0))
    fail("vertex_stride is " + std::to_string(input.vertex_stride) +
         " bytes; it must be at least 12 (a float3) and a multiple of 4");
  if (input.triangle_count > std::numeric_limits<uint32_t>::max())
    fail(std::to_string(input.triangle_count) +
         " triangles do not fit the 32-bit primitive indices of the layout");
  static constexpr const char *kAxisNames[] = {"x", "y", "z"};
  for (size_t t = 0; t < input.triangle_count; ++t) {
    for (size_t corner = 0; corner < 3; ++corner) {
      uint32_t index = input.indices[3 * t + corner];
      if (index >= input.vertex_count)
        fail("triangle " + std::to_string(t) + " uses vertex index " + std::to_string(index) +
             " (corner " + std::to_string(corner) + "), but the mesh has " +
             std::to_string(input.vertex_count) + " vertices");
      Vec3 v = read_vertex(input, index);
      for (int k = 0; k < 3; ++k)
        if (!std::isfinite(v[k]))
          fail("vertex " + std::to_string(index) + ", used by triangle " + std::to_string(t) +
               ", has a non-finite coordinate: " + kAxisNames[k] + " = " + format_number(v[k]));
    }
  }
}

/// Triangle p of the input as the 3 words of the layout.
void write_triangle(const MeshBuildInput &input, uint32_t p, BvhWord *out) {
  for (size_t corner = 0; corner < 3; ++corner)
    out[corner] = point_word(read_vertex(input, input.indices[3 * size_t(p) + corner]),
                             corner == 0 ? p : 0u);
}

//===----------------------------------------------------------------------===//
// Binned SAH builder
//===----------------------------------------------------------------------===//

struct BuildNode {
  Aabb box;
  uint32_t axis = 0;
  uint32_t begin = 0, count = 0; ///< count > 0: a leaf of [begin, begin + count) of the order
  std::unique_ptr<BuildNode> left, right;
};

struct RangeBounds {
  Aabb boxes, centroids;
  void merge(const RangeBounds &other) {
    boxes.extend(other.boxes);
    centroids.extend(other.centroids);
  }
};

/// Where a centroid falls among the bins of each axis. The bin is computed in
/// double: a float scale would overflow for tiny centroid extents.
struct BinMap {
  std::array<double, 3> origin{}, scale{};
  std::array<bool, 3> usable{};

  [[nodiscard]] uint32_t bin(uint32_t axis, float c) const {
    double f = (double(c) - origin[axis]) * scale[axis];
    return uint32_t(std::clamp(f, 0.0, double(kBinCount - 1)));
  }
};

struct Bins {
  std::array<std::array<Aabb, kBinCount>, 3> boxes{};
  std::array<std::array<uint32_t, kBinCount>, 3> counts{};
  void merge(const Bins &other) {
    for (int axis = 0; axis < 3; ++axis)
      for (uint32_t b = 0; b < kBinCount; ++b) {
        boxes[axis][b].extend(other.boxes[axis][b]);
        counts[axis][b] += other.counts[axis][b];
      }
  }
};

struct Split {
  uint32_t axis = 0, bin = 0; ///< left: bins [0, bin)
  double cost = 0.0;          ///< sum over both sides of half area * count
};

/// Builds a tree over primitive boxes. Bounds, bin counts and the partition
/// are exact, so the tree does not depend on how the work was divided.
class SahBuilder {
public:
  SahBuilder(std::span<const Aabb> boxes, std::span<const Vec3> centroids, uint32_t max_leaf)
      : _boxes{boxes}, _centroids{centroids}, _max_leaf{max_leaf}, _order(boxes.size()) {
    std::iota(_order.begin(), _order.end(), 0u);
  }

  /// The root, or null for no primitives.
  [[nodiscard]] std::unique_ptr<BuildNode> build() {
    if (_order.empty())
      return nullptr;
    return node(0, uint32_t(_order.size()), 0);
  }
  /// The primitives in leaf order (a leaf's begin indexes this).
  [[nodiscard]] const std::vector<uint32_t> &order() const { return _order; }

private:
  std::span<const Aabb> _boxes;
  std::span<const Vec3> _centroids;
  uint32_t _max_leaf;
  std::vector<uint32_t> _order;

  /// Median splits needed to bring n primitives down to leaves.
  [[nodiscard]] uint32_t median_levels(uint64_t n) const {
    uint32_t levels = 0;
    for (; n > _max_leaf; n = (n + 1) / 2)
      ++levels;
    return levels;
  }

  [[nodiscard]] RangeBounds range_bounds(uint32_t begin, uint32_t end) const {
    auto accumulate = [this](const tbb::blocked_range<uint32_t> &range, RangeBounds bounds) {
      for (uint32_t i = range.begin(); i != range.end(); ++i) {
        uint32_t p = _order[i];
        bounds.boxes.extend(_boxes[p]);
        bounds.centroids.extend(_centroids[p]);
      }
      return bounds;
    };
    tbb::blocked_range<uint32_t> range{begin, end, kGrain};
    if (end - begin < kParallelRange)
      return accumulate(range, {});
    return tbb::parallel_reduce(range, RangeBounds{}, accumulate,
                                [](RangeBounds a, const RangeBounds &b) {
                                  a.merge(b);
                                  return a;
                                });
  }

  [[nodiscard]] Bins bin(uint32_t begin, uint32_t end, const BinMap &map) const {
    auto accumulate = [this, &map](const tbb::blocked_range<uint32_t> &range, Bins bins) {
      for (uint32_t i = range.begin(); i != range.end(); ++i) {
        uint32_t p = _order[i];
        for (uint32_t axis = 0; axis < 3; ++axis) {
          if (!map.usable[axis])
            continue;
          uint32_t b = map.bin(axis, _centroids[p][axis]);
          bins.boxes[axis][b].extend(_boxes[p]);
          ++bins.counts[axis][b];
        }
      }
      return bins;
    };
    tbb::blocked_range<uint32_t> range{begin, end, kGrain};
    if (end - begin < kParallelRange)
      return accumulate(range, {});
    return tbb::parallel_reduce(range, Bins{}, accumulate, [](Bins a, const Bins &b) {
      a.merge(b);
      return a;
    });
  }

  /// The cheapest binned split, or none when every centroid coincides. Ties go
  /// to the lower axis, then the lower bin.
  [[nodiscard]] std::optional<Split> best_split(uint32_t begin, uint32_t end, const Aabb &centroids,
                                                BinMap &map) const {
    bool any = false;
    for (int axis = 0; axis < 3; ++axis) {
      double lo = centroids.lo[axis], hi = centroids.hi[axis];
      map.usable[axis] = hi > lo;
      map.origin[axis] = lo;
      map.scale[axis] = map.usable[axis] ? kBinCount / (hi - lo) : 0.0;
      any |= map.usable[axis];
    }
    if (!any)
      return std::nullopt;
    Bins bins = bin(begin, end, map);
    std::optional<Split> best;
    for (uint32_t axis = 0; axis < 3; ++axis) {
      if (!map.usable[axis])
        continue;
      // Right sides first (bins [b, 32)), then sweep the left sides.
      std::array<double, kBinCount> right_area{};
      std::array<uint32_t, kBinCount> right_count{};
      Aabb box;
      uint32_t count = 0;
      for (uint32_t b = kBinCount - 1; b >= 1; --b) {
        box.extend(bins.boxes[axis][b]);
        count += bins.counts[axis][b];
        right_area[b] = box.half_area();
        right_count[b] = count;
      }
      box = {};
      count = 0;
      for (uint32_t b = 1; b < kBinCount; ++b) {
        box.extend(bins.boxes[axis][b - 1]);
        count += bins.counts[axis][b - 1];
        if (count == 0 || right_count[b] == 0)
          continue;
        double cost = box.half_area() * count + right_area[b] * right_count[b];
        if (!best || cost < best->cost)
          best = Split{axis, b, cost};
      }
    }
    return best;
  }

  std::unique_ptr<BuildNode> node(uint32_t begin, uint32_t end, uint32_t depth) {
    auto result = std::make_unique<BuildNode>();
    RangeBounds bounds = range_bounds(begin, end);
    result->box = bounds.boxes;
    uint32_t n = end - begin;
    // Depth bound: SAH splits only while the path, finished by median splits,
    // stays within the traversal stack; a median split keeps
    // depth + median_levels(n) from growing, so no leaf ends up deeper.
    bool median_only = depth + median_levels(n) >= kBvhStackSize;
    if (n <= _max_leaf && (n == 1 || median_only)) {
      result->begin = begin;
      result->count = n;
      return result;
    }
    BinMap map;
    std::optional<Split> split;
    double area = bounds.boxes.half_area();
    // A box of no area (collinear or coincident triangles) gives SAH nothing to
    // weigh: median splits keep such a tree balanced.
    if (!median_only && area > 0.0)
      split = best_split(begin, end, bounds.centroids, map);
    if (n <= _max_leaf) {
      double leaf_cost = kIntersectionCost * n * area;
      if (!split || leaf_cost <= kTraversalCost * area + kIntersectionCost * split->cost) {
        result->begin = begin;
        result->count = n;
        return result;
      }
    }
    uint32_t mid;
    if (split) {
      auto first = _order.begin() + begin, last = _order.begin() + end;
      mid = uint32_t(std::partition(first, last,
                                    [&](uint32_t p) {
                                      return map.bin(split->axis, _centroids[p][split->axis]) <
                                             split->bin;
                                    }) -
                     _order.begin());
      result->axis = split->axis;
    } else {
      result->axis = median_axis(bounds.centroids);
      mid = begin + n / 2;
      uint32_t axis = result->axis;
      // Ties broken by index: the halves are then the same sets every time.
      std::nth_element(_order.begin() + begin, _order.begin() + mid, _order.begin() + end,
                       [&](uint32_t a, uint32_t b) {
                         float ca = _centroids[a][axis], cb = _centroids[b][axis];
                         return ca < cb || (ca == cb && a < b);
                       });
    }
    if (n >= kParallelSubtree) {
      tbb::parallel_invoke([&] { result->left = node(begin, mid, depth + 1); },
                           [&] { result->right = node(mid, end, depth + 1); });
    } else {
      result->left = node(begin, mid, depth + 1);
      result->right = node(mid, end, depth + 1);
    }
    return result;
  }

  static uint32_t median_axis(const Aabb &centroids) {
    uint32_t axis = 0;
    for (uint32_t k = 1; k < 3; ++k)
      if (double(centroids.hi[k]) - centroids.lo[k] > double(centroids.hi[axis]) - centroids.lo[axis])
        axis = k;
    return axis;
  }
};

/// Appends a tree in depth-first order (the recursion is bounded by the
/// builder's depth bound).
void emit(const BuildNode &node, std::vector<BvhWord> &out) {
  size_t index = out.size() / kBvhNodeWords;
  out.push_back(point_word(node.box.lo, 0));
  out.push_back(point_word(node.box.hi, 0));
  if (node.count > 0) {
    out[kBvhNodeWords * index].w = node.begin;
    out[kBvhNodeWords * index + 1].w = node.count << 2;
    return;
  }
  emit(*node.left, out);
  auto right = uint32_t(out.size() / kBvhNodeWords);
  emit(*node.right, out);
  out[kBvhNodeWords * index].w = right;
  out[kBvhNodeWords * index + 1].w = node.axis;
}

std::vector<BvhWord> emit_tree(const BuildNode *root, size_t primitive_count) {
  std::vector<BvhWord> nodes;
  if (root == nullptr)
    return nodes;
  nodes.reserve(kBvhNodeWords * (2 * primitive_count - 1));
  emit(*root, nodes);
  return nodes;
}

//===----------------------------------------------------------------------===//
// Instances
//===----------------------------------------------------------------------===//

float round_down(double x) {
  auto f = float(x);
  return double(f) > x ? std::nextafter(f, -kInf) : f;
}

float round_up(double x) {
  auto f = float(x);
  return double(f) < x ? std::nextafter(f, kInf) : f;
}

/// The world box of the object box [lo, hi] under the object-to-world rows `m`.
Aabb world_box(const Vec3 &lo, const Vec3 &hi, const std::array<float, 12> &m) {
  std::array<double, 3> world_lo{HUGE_VAL, HUGE_VAL, HUGE_VAL}, world_hi{-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (int corner = 0; corner < 8; ++corner) {
    double p[3] = {corner & 1 ? hi[0] : lo[0], corner & 2 ? hi[1] : lo[1], corner & 4 ? hi[2] : lo[2]};
    for (int r = 0; r < 3; ++r) {
      double w = double(m[4 * r]) * p[0] + double(m[4 * r + 1]) * p[1] + double(m[4 * r + 2]) * p[2] +
                 double(m[4 * r + 3]);
      world_lo[r] = std::min(world_lo[r], w);
      world_hi[r] = std::max(world_hi[r], w);
    }
  }
  // Covers the rounding of the ray's world-to-object transform for rays that
  // start near the box (documented in host_bvh.h).
  double magnitude = 0.0;
  for (int r = 0; r < 3; ++r)
    magnitude = std::max({magnitude, std::abs(world_lo[r]), std::abs(world_hi[r])});
  double pad = magnitude * 0x1p-21;
  Aabb box;
  for (int r = 0; r < 3; ++r) {
    box.lo[r] = round_down(world_lo[r] - pad);
    box.hi[r] = round_up(world_hi[r] + pad);
  }
  return box;
}

/// World-to-object rows of instance `index`, inverted in double.
std::array<float, 12> invert_transform(const std::array<float, 12> &m, size_t index) {
  auto fail = [index](const std::string &what) {
    throw std::invalid_argument("flatten_accel: instance " + std::to_string(index) + ": " + what);
  };
  for (size_t k = 0; k < 12; ++k)
    if (!std::isfinite(m[k]))
      fail("the transform is not finite (m[" + std::to_string(k / 4) + "][" + std::to_string(k % 4) +
           "] = " + format_number(m[k]) + ")");
  double a[3][3], t[3];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      a[r][c] = m[4 * r + c];
    t[r] = m[4 * r + 3];
  }
  double cof[3][3] = {
      {a[1][1] * a[2][2] - a[1][2] * a[2][1], a[0][2] * a[2][1] - a[0][1] * a[2][2],
       a[0][1] * a[1][2] - a[0][2] * a[1][1]},
      {a[1][2] * a[2][0] - a[1][0] * a[2][2], a[0][0] * a[2][2] - a[0][2] * a[2][0],
       a[0][2] * a[1][0] - a[0][0] * a[1][2]},
      {a[1][0] * a[2][1] - a[1][1] * a[2][0], a[0][1] * a[2][0] - a[0][0] * a[2][1],
       a[0][0] * a[1][1] - a[0][1] * a[1][0]},
  };
  double det = a[0][0] * cof[0][0] + a[0][1] * cof[1][0] + a[0][2] * cof[2][0];
  if (!(std::abs(det) >= 1e-30))
    fail("the transform is not invertible (det = " + format_number(det) + ")");
  std::array<float, 12> inverse{};
  for (int r = 0; r < 3; ++r) {
    double translation = 0.0;
    for (int c = 0; c < 3; ++c) {
      double entry = cof[r][c] / det;
      inverse[4 * r + c] = float(entry);
      translation -= entry * t[c];
    }
    inverse[4 * r + 3] = float(translation);
  }
  for (float entry : inverse)
    if (!std::isfinite(entry))
      fail("the inverse of the transform is not finite in float (det = " + format_number(det) + ")");
  return inverse;
}

//===----------------------------------------------------------------------===//
// Traversal
//===----------------------------------------------------------------------===//

/// The accel's words with bounds checks: the reference traversal fails loudly
/// on a malformed buffer rather than reading past it.
class AccelReader {
public:
  explicit AccelReader(std::span<const BvhWord> words) : _words{words} {}
  const BvhWord &operator[](uint64_t index) const {
    if (index >= _words.size())
      throw std::out_of_range("trace: accel word " + std::to_string(index) + " is past its end (" +
                              std::to_string(_words.size()) + " words)");
    return _words[index];
  }

private:
  std::span<const BvhWord> _words;
};

struct BoxRay {
  Vec3 origin, direction, inv;
  BoxRay(const Vec3 &o, const Vec3 &d) : origin{o}, direction{d} {
    for (int k = 0; k < 3; ++k)
      inv[k] = 1.0f / d[k];
  }
};

bool hit_box(const BvhWord &a, const BvhWord &b, const BoxRay &ray, float t_min, float t_current) {
  const float lo[3] = {as_float(a.x), as_float(a.y), as_float(a.z)};
  const float hi[3] = {as_float(b.x), as_float(b.y), as_float(b.z)};
  float t_near = t_min, t_far = t_current;
  for (int k = 0; k < 3; ++k) {
    float t0 = (lo[k] - ray.origin[k]) * ray.inv[k];
    float t1 = (hi[k] - ray.origin[k]) * ray.inv[k];
    // By the sign of inv, not min/max: a 0 * inf NaN then falls into an
    // operand that fmax/fmin drop (see host_bvh.h).
    bool flip = ray.inv[k] < 0.0f;
    t_near = std::fmax(t_near, flip ? t1 : t0);
    t_far = std::fmin(t_far, flip ? t0 : t1);
  }
  t_far *= kBvhSlabScale;
  return t_near <= t_far;
}

/// Depth-first traversal of the tree whose node 0 is at word `first_node`;
/// `leaf(a, count)` returns true to stop. Returns whether a leaf stopped it.
template <typename Leaf>
bool traverse(const AccelReader &accel, uint64_t first_node, const BoxRay &ray, float t_min,
              const float &t_current, Leaf &&leaf) {
  uint32_t stack[kBvhStackSize];
  uint32_t size = 0;
  uint32_t node = 0;
  for (;;) {
    const BvhWord &a = accel[first_node + kBvhNodeWords * uint64_t(node)];
    const BvhWord &b = accel[first_node + kBvhNodeWords * uint64_t(node) + 1];
    if (hit_box(a, b, ray, t_min, t_current)) {
      uint32_t count = b.w >> 2;
      if (count == 0) {
        uint32_t axis = b.w & 3;
        if (axis > 2)
          throw std::invalid_argument("trace: node " + std::to_string(node) + " has split axis 3");
        if (size == kBvhStackSize)
          throw std::invalid_argument("trace: a tree is deeper than the traversal stack (" +
                                      std::to_string(kBvhStackSize) + ")");
        uint32_t near = node + 1, far = a.w;
        if (ray.direction[axis] < 0.0f)
          std::swap(near, far);
        stack[size++] = far;
        node = near;
        continue;
      }
      if (leaf(a.w, count))
        return true;
    }
    if (size == 0)
      return false;
    node = stack[--size];
  }
}

/// The ray's part of the watertight test, computed once per ray and instance.
struct ShearedRay {
  Vec3 origin;
  int kx = 0, ky = 0, kz = 0;
  float sx = 0, sy = 0, sz = 0;

  ShearedRay(const Vec3 &o, const Vec3 &d) : origin{o} {
    float x = std::fabs(d[0]), y = std::fabs(d[1]), z = std::fabs(d[2]);
    kz = x > y ? (x > z ? 0 : 2) : (y > z ? 1 : 2);
    kx = (kz + 1) % 3;
    ky = (kx + 1) % 3;
    if (d[kz] < 0.0f)
      std::swap(kx, ky);
    sx = d[kx] / d[kz];
    sy = d[ky] / d[kz];
    sz = 1.0f / d[kz];
  }
};

/// a * b - c * d; an exact 0 is recomputed in double, whose products are exact.
float edge_function(float a, float b, float c, float d) {
  float e = a * b - c * d;
  if (e == 0.0f)
    e = float(double(a) * double(b) - double(c) * double(d));
  return e;
}

std::optional<TriangleHit> watertight(const ShearedRay &ray, const Vec3 &v0, const Vec3 &v1,
                                      const Vec3 &v2, float t_min, float t_max) {
  Vec3 a, b, c;
  for (int k = 0; k < 3; ++k) {
    a[k] = v0[k] - ray.origin[k];
    b[k] = v1[k] - ray.origin[k];
    c[k] = v2[k] - ray.origin[k];
  }
  float ax = a[ray.kx] - ray.sx * a[ray.kz], ay = a[ray.ky] - ray.sy * a[ray.kz];
  float bx = b[ray.kx] - ray.sx * b[ray.kz], by = b[ray.ky] - ray.sy * b[ray.kz];
  float cx = c[ray.kx] - ray.sx * c[ray.kz], cy = c[ray.ky] - ray.sy * c[ray.kz];
  float u = edge_function(cx, by, cy, bx);
  float v = edge_function(ax, cy, ay, cx);
  float w = edge_function(bx, ay, by, ax);
  if ((u < 0.0f || v < 0.0f || w < 0.0f) && (u > 0.0f || v > 0.0f || w > 0.0f))
    return std::nullopt;
  float det = u + v + w;
  if (det == 0.0f)
    return std::nullopt;
  float az = ray.sz * a[ray.kz], bz = ray.sz * b[ray.kz], cz = ray.sz * c[ray.kz];
  float t_scaled = u * az + v * bz + w * cz;
  // The paper's division-free range test (T and det with det's sign
  // removed), against the ray's interval rather than the closest t so far:
  // whether a triangle is a candidate then does not depend on the order.
  float signed_t = as_float(as_bits(t_scaled) ^ (as_bits(det) & 0x80000000u));
  float abs_det = std::fabs(det);
  if (signed_t < t_min * abs_det || signed_t > t_max * abs_det)
    return std::nullopt;
  float t = t_scaled / det;
  if (!(t_min <= t && t <= t_max))
    return std::nullopt;
  return TriangleHit{t, v / det, w / det};
}

struct InstanceRecord {
  const BvhWord *world_to_object; ///< 3 rows
  uint32_t node_offset, triangle_offset, mask, flags, triangle_count, kind;
};

InstanceRecord read_instance(const AccelReader &accel, const BvhWord &header, uint32_t index) {
  if (index >= header.x)
    throw std::invalid_argument("trace: a top-level leaf names instance " + std::to_string(index) +
                                " of " + std::to_string(header.x));
  uint64_t base = header.w + uint64_t(kBvhInstanceWords) * index;
  // Word 7 checked first: the rows at words 3-5 are then inside the accel too.
  const BvhWord &last = accel[base + 7];
  const BvhWord &refs = accel[base + 6];
  if (refs.w >> 3)
    throw std::invalid_argument("trace: instance " + std::to_string(index) + " has flags " +
                                std::to_string(refs.w) + " (bits above 2 set)");
  return {&accel[base + 3], refs.x, refs.y, refs.z, refs.w, last.x, (refs.w >> 1) & 3u};
}

/// The ray in the instance's object space, row by row as host_bvh.h spells it.
std::pair<Vec3, Vec3> to_object(const InstanceRecord &instance, const Vec3 &o, const Vec3 &d) {
  Vec3 origin, direction;
  for (int r = 0; r < 3; ++r) {
    // world_to_object points at 3 consecutive words inside the accel.
    const BvhWord &row = instance.world_to_object[r];
    float m0 = as_float(row.x), m1 = as_float(row.y), m2 = as_float(row.z), m3 = as_float(row.w);
    origin[r] = m0 * o[0] + m1 * o[1] + m2 * o[2] + m3;
    direction[r] = m0 * d[0] + m1 * d[1] + m2 * d[2];
  }
  return {origin, direction};
}

/// Runs `hit(instance, primitive, TriangleHit)` for every candidate the
/// traversal meets, in traversal order; `t_current` bounds the box tests and
/// `hit` returns true to stop.
template <typename Hit>
void trace(std::span<const BvhWord> words, const Vec3 &origin, const Vec3 &direction, float t_min,
           float t_max, uint32_t mask, bool opaque_only, const float &t_current, Hit &&hit) {
  if (words.empty())
    return;
  AccelReader accel{words};
  const BvhWord header = accel[0];
  if (header.y == 0)
    return;
  BoxRay world{origin, direction};
  traverse(accel, header.z, world, t_min, t_current, [&](uint32_t first, uint32_t count) {
    for (uint64_t i = first; i < uint64_t(first) + count; ++i) {
      InstanceRecord instance = read_instance(accel, header, uint32_t(i));
      if ((instance.mask & mask) == 0 || (opaque_only && (instance.flags & 1u) == 0))
        continue;
      if (instance.kind != kBvhMesh) {
        auto [local_origin, local_direction] = to_object(instance, origin, direction);
        if (auto h = intersect_analytic(instance.kind, local_origin, local_direction, t_min, t_max))
          if (hit(uint32_t(i), 0u, TriangleHit{h->t, h->u, h->v}))
            return true;
        continue;
      }
      if (instance.triangle_count == 0)
        continue;
      auto [local_origin, local_direction] = to_object(instance, origin, direction);
      BoxRay local{local_origin, local_direction};
      ShearedRay sheared{local_origin, local_direction};
      bool stop = traverse(accel, instance.node_offset, local, t_min, t_current,
                           [&](uint32_t first_triangle, uint32_t triangles) {
                             for (uint64_t j = first_triangle; j < uint64_t(first_triangle) + triangles; ++j) {
                               uint64_t base = instance.triangle_offset + kBvhTriangleWords * j;
                               const BvhWord &w0 = accel[base], &w1 = accel[base + 1], &w2 = accel[base + 2];
                               Vec3 v0{as_float(w0.x), as_float(w0.y), as_float(w0.z)};
                               Vec3 v1{as_float(w1.x), as_float(w1.y), as_float(w1.z)};
                               Vec3 v2{as_float(w2.x), as_float(w2.y), as_float(w2.z)};
                               if (auto h = watertight(sheared, v0, v1, v2, t_min, t_max))
                                 if (hit(uint32_t(i), w0.w, *h))
                                   return true;
                             }
                             return false;
                           });
      if (stop)
        return true;
    }
    return false;
  });
}

//===----------------------------------------------------------------------===//
// Analytic shapes (host_bvh.h spells out every rounding step)
//===----------------------------------------------------------------------===//

constexpr float kInvTwoPi = 0.159154943091895335768883763372514362f;
constexpr float kInvPi = 0.318309886183790671537767526745028724f;

/// The azimuth of (x, y) as a fraction of a turn in [0, 1].
float azimuth(float x, float y) {
  if (x == 0.0f && y == 0.0f)
    return 0.0f;
  float a = std::atan2(y, x) * kInvTwoPi;
  return a < 0.0f ? a + 1.0f : a;
}

/// The roots of the quadratic of a unit sphere (n = 3) or of the unit
/// cylinder's (x, y) (n = 2), near first; false when the line misses.
bool unit_quadric_roots(const Vec3 &o, const Vec3 &d, int n, float &near, float &far) {
  float a = d[0] * d[0] + d[1] * d[1];
  float b = o[0] * d[0] + o[1] * d[1];
  float c = o[0] * o[0] + o[1] * o[1];
  if (n == 3) {
    a = a + d[2] * d[2];
    b = b + o[2] * d[2];
    c = c + o[2] * o[2];
  }
  c = c - 1.0f;
  if (!(a > 0.0f))
    return false;
  float s = b / a;
  float lx = o[0] - s * d[0], ly = o[1] - s * d[1];
  float l2 = lx * lx + ly * ly;
  if (n == 3) {
    float lz = o[2] - s * d[2];
    l2 = l2 + lz * lz;
  }
  float h = 1.0f - l2;
  if (h < 0.0f)
    return false;
  float root = std::sqrt(a * h);
  float q = b < 0.0f ? root - b : -(root + b);
  float q0 = q / a;
  float q1 = q != 0.0f ? c / q : q0;
  near = std::fmin(q0, q1);
  far = std::fmax(q0, q1);
  return true;
}

} // namespace

std::array<std::array<float, 3>, 2> analytic_bounds(uint32_t kind) noexcept {
  switch (kind) {
  case kBvhSphere: return {{{-1.0f, -1.0f, -1.0f}, {1.0f, 1.0f, 1.0f}}};
  case kBvhDisk: return {{{-1.0f, -1.0f, 0.0f}, {1.0f, 1.0f, 0.0f}}};
  case kBvhCylinder: return {{{-1.0f, -1.0f, 0.0f}, {1.0f, 1.0f, 1.0f}}};
  default: return {{{kInf, kInf, kInf}, {-kInf, -kInf, -kInf}}};
  }
}

std::optional<AnalyticHit> intersect_analytic(uint32_t kind, std::array<float, 3> o,
                                              std::array<float, 3> d, float t_min,
                                              float t_max) noexcept {
  auto inside = [&](float t) { return t_min <= t && t <= t_max; };
  switch (kind) {
  case kBvhSphere: {
    float near, far;
    if (!unit_quadric_roots(o, d, 3, near, far))
      return std::nullopt;
    float t = inside(near) ? near : far;
    if (!inside(t))
      return std::nullopt;
    Vec3 p{o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]};
    float length = std::sqrt((p[0] * p[0] + p[1] * p[1]) + p[2] * p[2]);
    float z = length > 0.0f ? std::clamp(p[2] / length, -1.0f, 1.0f) : 0.0f;
    return AnalyticHit{t, azimuth(p[0], p[1]), std::acos(z) * kInvPi};
  }
  case kBvhDisk: {
    if (d[2] == 0.0f)
      return std::nullopt;
    float t = -o[2] / d[2];
    if (!inside(t))
      return std::nullopt;
    float x = o[0] + t * d[0], y = o[1] + t * d[1];
    float r2 = x * x + y * y;
    if (!(r2 <= 1.0f))
      return std::nullopt;
    return AnalyticHit{t, std::sqrt(r2), azimuth(x, y)};
  }
  case kBvhCylinder: {
    float near, far;
    if (!unit_quadric_roots(o, d, 2, near, far))
      return std::nullopt;
    for (float t : {near, far}) {
      float z = o[2] + t * d[2];
      if (inside(t) && 0.0f <= z && z <= 1.0f)
        return AnalyticHit{t, azimuth(o[0] + t * d[0], o[1] + t * d[1]), z};
    }
    return std::nullopt;
  }
  default:
    return std::nullopt;
  }
}

//===----------------------------------------------------------------------===//
// HostMeshBvh
//===----------------------------------------------------------------------===//

HostMeshBvh HostMeshBvh::build(const MeshBuildInput &input) {
  validate(input, "HostMeshBvh::build");
  HostMeshBvh mesh;
  size_t n = input.triangle_count;
  if (n == 0)
    return mesh;
  std::vector<Aabb> boxes(n);
  std::vector<Vec3> centroids(n);
  tbb::parallel_for(tbb::blocked_range<size_t>{0, n, kGrain}, [&](const tbb::blocked_range<size_t> &range) {
    for (size_t t = range.begin(); t != range.end(); ++t) {
      Aabb box;
      for (size_t corner = 0; corner < 3; ++corner)
        box.extend(read_vertex(input, input.indices[3 * t + corner]));
      boxes[t] = box;
      centroids[t] = box.centroid();
    }
  });
  SahBuilder builder{boxes, centroids, kBvhMaxLeafTriangles};
  std::unique_ptr<BuildNode> root = builder.build();
  mesh._nodes = emit_tree(root.get(), n);
  mesh._triangles.resize(kBvhTriangleWords * n);
  const std::vector<uint32_t> &order = builder.order();
  tbb::parallel_for(tbb::blocked_range<size_t>{0, n, kGrain}, [&](const tbb::blocked_range<size_t> &range) {
    for (size_t i = range.begin(); i != range.end(); ++i)
      write_triangle(input, order[i], &mesh._triangles[kBvhTriangleWords * i]);
  });
  mesh._bounds_min = root->box.lo;
  mesh._bounds_max = root->box.hi;
  return mesh;
}

void HostMeshBvh::refit(const MeshBuildInput &input) {
  validate(input, "HostMeshBvh::refit");
  if (input.triangle_count != triangle_count())
    throw std::invalid_argument("HostMeshBvh::refit: the BVH was built for " +
                                std::to_string(triangle_count()) + " triangles, the input has " +
                                std::to_string(input.triangle_count));
  size_t n = triangle_count();
  tbb::parallel_for(tbb::blocked_range<size_t>{0, n, kGrain}, [&](const tbb::blocked_range<size_t> &range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      BvhWord *words = &_triangles[kBvhTriangleWords * i];
      write_triangle(input, words[0].w, words);
    }
  });
  // Children come after their parent, so a backward sweep sees them first.
  for (size_t i = node_count(); i-- > 0;) {
    BvhWord &a = _nodes[kBvhNodeWords * i], &b = _nodes[kBvhNodeWords * i + 1];
    Aabb box;
    if (uint32_t count = b.w >> 2; count > 0) {
      for (size_t j = a.w; j < size_t(a.w) + count; ++j)
        for (size_t corner = 0; corner < 3; ++corner) {
          const BvhWord &v = _triangles[kBvhTriangleWords * j + corner];
          box.extend(Vec3{as_float(v.x), as_float(v.y), as_float(v.z)});
        }
    } else {
      box = node_box(_nodes[kBvhNodeWords * (i + 1)], _nodes[kBvhNodeWords * (i + 1) + 1]);
      box.extend(node_box(_nodes[kBvhNodeWords * size_t(a.w)], _nodes[kBvhNodeWords * size_t(a.w) + 1]));
    }
    a = point_word(box.lo, a.w);
    b = point_word(box.hi, b.w);
  }
  if (node_count() > 0) {
    Aabb root = node_box(_nodes[0], _nodes[1]);
    _bounds_min = root.lo;
    _bounds_max = root.hi;
  }
}

//===----------------------------------------------------------------------===//
// The accel
//===----------------------------------------------------------------------===//

std::vector<BvhWord> flatten_accel(std::span<const HostInstance> instances) {
  if (instances.size() > std::numeric_limits<uint32_t>::max())
    throw std::invalid_argument("flatten_accel: " + std::to_string(instances.size()) +
                                " instances do not fit the 32-bit instance indices of the layout");
  size_t n = instances.size();
  std::vector<std::array<float, 12>> inverses(n);
  std::vector<const HostMeshBvh *> meshes; // distinct non-empty meshes, in order of first use
  std::unordered_map<const HostMeshBvh *, size_t> mesh_slot;
  std::vector<uint32_t> members; // the instances of the top-level tree
  std::vector<Aabb> boxes;
  std::vector<Vec3> centroids;
  for (size_t i = 0; i < n; ++i) {
    const HostInstance &instance = instances[i];
    if (instance.kind > kBvhCylinder)
      throw std::invalid_argument("flatten_accel: instance " + std::to_string(i) + " has an unknown kind " +
                                  std::to_string(instance.kind) + " (0 mesh, 1 sphere, 2 disk, 3 cylinder)");
    bool analytic = instance.kind != kBvhMesh;
    if (!analytic && instance.mesh == nullptr)
      throw std::invalid_argument("flatten_accel: instance " + std::to_string(i) + " has no mesh (null)");
    inverses[i] = invert_transform(instance.transform, i);
    Vec3 lo, hi;
    if (analytic) {
      auto box = analytic_bounds(instance.kind);
      lo = box[0];
      hi = box[1];
    } else {
      if (instance.mesh->triangle_count() == 0)
        continue;
      if (mesh_slot.emplace(instance.mesh, meshes.size()).second)
        meshes.push_back(instance.mesh);
      lo = instance.mesh->bounds_min();
      hi = instance.mesh->bounds_max();
    }
    if (instance.mask == 0)
      continue;
    members.push_back(uint32_t(i));
    boxes.push_back(world_box(lo, hi, instance.transform));
    centroids.push_back(boxes.back().centroid());
  }

  SahBuilder builder{boxes, centroids, 1};
  std::unique_ptr<BuildNode> root = builder.build();
  std::vector<BvhWord> top = emit_tree(root.get(), members.size());
  // Leaves hold positions in the builder's order; the layout wants instance indices.
  for (size_t k = 0; k < top.size(); k += kBvhNodeWords)
    if (top[k + 1].w >> 2)
      top[k].w = members[builder.order()[top[k].w]];

  uint64_t top_offset = 1;
  uint64_t instance_offset = top_offset + top.size();
  uint64_t size = instance_offset + uint64_t(kBvhInstanceWords) * n;
  std::vector<uint64_t> mesh_offsets(meshes.size());
  for (size_t m = 0; m < meshes.size(); ++m) {
    mesh_offsets[m] = size;
    size += meshes[m]->nodes().size() + meshes[m]->triangles().size();
  }
  if (size > std::numeric_limits<uint32_t>::max())
    throw std::invalid_argument("flatten_accel: the accel would take " + std::to_string(size) +
                                " words; its 32-bit offsets reach 2^32 - 1");

  std::vector<BvhWord> accel;
  accel.reserve(size);
  accel.push_back({uint32_t(n), uint32_t(top.size() / kBvhNodeWords), uint32_t(top_offset),
                   uint32_t(instance_offset)});
  accel.insert(accel.end(), top.begin(), top.end());
  for (size_t i = 0; i < n; ++i) {
    const HostInstance &instance = instances[i];
    for (const std::array<float, 12> &rows : {instance.transform, inverses[i]})
      for (int r = 0; r < 3; ++r)
        accel.push_back({as_bits(rows[4 * r]), as_bits(rows[4 * r + 1]), as_bits(rows[4 * r + 2]),
                         as_bits(rows[4 * r + 3])});
    uint32_t node_offset = 0, triangle_offset = 0;
    bool analytic = instance.kind != kBvhMesh;
    auto triangles = analytic ? 0u : uint32_t(instance.mesh->triangle_count());
    if (triangles > 0) {
      uint64_t offset = mesh_offsets[mesh_slot.at(instance.mesh)];
      node_offset = uint32_t(offset);
      triangle_offset = uint32_t(offset + instance.mesh->nodes().size());
    }
    uint32_t flags = (instance.opaque ? 1u : 0u) | instance.kind << 1;
    accel.push_back({node_offset, triangle_offset, instance.mask, flags});
    accel.push_back({triangles, 0, 0, 0});
  }
  for (const HostMeshBvh *mesh : meshes) {
    accel.insert(accel.end(), mesh->nodes().begin(), mesh->nodes().end());
    accel.insert(accel.end(), mesh->triangles().begin(), mesh->triangles().end());
  }
  return accel;
}

std::optional<TriangleHit> intersect_triangle(std::array<float, 3> origin, std::array<float, 3> direction,
                                              std::array<float, 3> v0, std::array<float, 3> v1,
                                              std::array<float, 3> v2, float t_min, float t_max) noexcept {
  return watertight(ShearedRay{origin, direction}, v0, v1, v2, t_min, t_max);
}

HostHit trace_closest(std::span<const BvhWord> accel, std::array<float, 3> origin,
                      std::array<float, 3> direction, float t_min, float t_max, uint32_t mask) {
  HostHit best;
  bool found = false;
  float t_current = t_max;
  trace(accel, origin, direction, t_min, t_max, mask, false, t_current,
        [&](uint32_t instance, uint32_t primitive, const TriangleHit &hit) {
          // Strictly nearer only: on an exact tie the first found stays.
          if (!found || hit.t < t_current) {
            found = true;
            t_current = hit.t;
            best = {instance, primitive, hit.bary_u, hit.bary_v, hit.t};
          }
          return false;
        });
  return best;
}

bool trace_any(std::span<const BvhWord> accel, std::array<float, 3> origin, std::array<float, 3> direction,
               float t_min, float t_max, uint32_t mask) {
  bool found = false;
  const float t_current = t_max;
  trace(accel, origin, direction, t_min, t_max, mask, true, t_current,
        [&](uint32_t, uint32_t, const TriangleHit &) { return found = true; });
  return found;
}

} // namespace luisa::compute::backend

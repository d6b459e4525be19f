//===- accel_traversal.cpp - two-level BVH traversal in the DSL -----------===//
//
// The traversal OpenCL and Vulkan kernels link (runtime/backends/common/
// accel_traversal.h), written
// once in the DSL against the flattened layout of host_bvh.h and following
// the rules of its host reference: a depth-first walk with an explicit
// stack, near child first, over the top-level tree of instances and, per
// instance, its mesh's tree in object space; pbrt-v3's robust slab test;
// the watertight triangle test of Woop, Benthin and Wald (JCGT 2013); for
// analytic instances (a sphere, disk or cylinder in object space) the
// intersection of host_bvh.h's intersect_analytic, step for step.
// One difference: an edge function that rounds to exactly zero is not
// recomputed in double (that needs f64 on the device). The edge functions of
// a shared edge are exact negations of each other, so a ray through the
// edge still hits one of its triangles; it may then count as a hit of both,
// and the closest hit keeps the first found.
//
//===----------------------------------------------------------------------===//

#include "libraries.h"

#include "host_bvh.h"

#include "device_library.h"

#include "luisa/dsl/syntax.h"



namespace luisa::compute::backend {

namespace {

/// Entries of each level's stack: the builder bounds every path by it.
constexpr uint32_t kStackSize = kBvhStackSize;

Float3 word_xyz(Expr<uint4> w) {
  return make_float3(as<float>(w.x), as<float>(w.y), as<float>(w.z));
}

Float component(Expr<float3> v, Expr<uint> k) {
  return ite(k == 0u, v.x, ite(k == 1u, v.y, v.z));
}

/// pbrt-v3's robust slab test, as host_bvh.h specifies it: (near, far) per
/// axis by the sign of 1/d, so that the NaN of 0 * inf (an origin on a slab
/// plane, a zero direction component) lands in an operand min/max drop.
Bool box_hit(Expr<uint4> lo, Expr<uint4> hi, Expr<float3> o, Expr<float3> inv_d,
             Expr<float> t_min, Expr<float> t_max) {
  Float3 t0 = (word_xyz(lo) - o) * inv_d;
  Float3 t1 = (word_xyz(hi) - o) * inv_d;
  Bool3 flip = inv_d < 0.f;
  Float3 near = ite(flip, t1, t0), far = ite(flip, t0, t1);
  Float t_near = max(max(max(t_min, near.x), near.y), near.z);
  Float t_far = min(min(min(t_max, far.x), far.y), far.z) * kBvhSlabScale;
  return t_near <= t_far;
}

/// Rows as ((m0 x + m1 y) + m2 z) + m3, in this order (host_bvh.h).
Float3 transform_point(Expr<uint4> r0, Expr<uint4> r1, Expr<uint4> r2, Expr<float3> p) {
  auto row = [&](Expr<uint4> r) {
    return ((as<float>(r.x) * p.x + as<float>(r.y) * p.y) + as<float>(r.z) * p.z) + as<float>(r.w);
  };
  return make_float3(row(r0), row(r1), row(r2));
}

Float3 transform_vector(Expr<uint4> r0, Expr<uint4> r1, Expr<uint4> r2, Expr<float3> v) {
  auto row = [&](Expr<uint4> r) {
    return (as<float>(r.x) * v.x + as<float>(r.y) * v.y) + as<float>(r.z) * v.z;
  };
  return make_float3(row(r0), row(r1), row(r2));
}

/// What a traversal keeps: the closest hit so far, or for occlusion
/// queries only whether there is one.
struct TraversalState {
  Var<float> t_best;
  Var<uint> instance;
  Var<uint> primitive;
  Var<float2> barycentrics;
};

/// The depth-first walk of one tree (nodes from `node_base`), near child
/// first; `leaf(lo, hi)` records the code for a leaf the ray's box test
/// reached.
template <typename Leaf>
void walk_tree(const BufferVar<uint4> &words, Expr<uint> node_base, Expr<float3> o,
               Expr<float3> d, Expr<float> t_min, const TraversalState &state, Leaf &&leaf) {
  Float3 inv_d = 1.f / d;
  ArrayVar<uint, kStackSize> stack{uninitialized};
  UInt stack_size = 0u;
  UInt node = 0u;
  $loop {
    UInt4 lo = words.read(node_base + 2u * node);
    UInt4 hi = words.read(node_base + 2u * node + 1u);
    $if (box_hit(lo, hi, o, inv_d, t_min, state.t_best)) {
      $if ((hi.w >> 2u) == 0u) {
        UInt axis = hi.w & 3u;
        UInt left = node + 1u, right = lo.w;
        Bool backwards = component(d, axis) < 0.f;
        stack[stack_size] = ite(backwards, left, right);
        stack_size += 1u;
        node = ite(backwards, right, left);
        $continue;
      };
      leaf(lo, hi);
    };
    $if (stack_size == 0u) { $break; };
    stack_size -= 1u;
    node = stack[stack_size];
  };
}

/// Walks the mesh tree of one instance with the ray in object space. For
/// occlusion queries (`any`), returns true from the callable at the first
/// accepted hit.
void traverse_mesh(const BufferVar<uint4> &words, Expr<uint> node_base, Expr<uint> triangle_base,
                   Expr<float3> o, Expr<float3> d, Expr<float> t_min, Expr<float> t_max,
                   Expr<uint> instance, TraversalState &state, bool any) {
  // The watertight test's shear, once per ray: kz is the dominant axis of
  // d, and swapping kx, ky for a negative d[kz] keeps the winding.
  Float3 ad = abs(d);
  UInt kz = ite(ad.x > ad.y, ite(ad.x > ad.z, Expr<uint>(0u), 2u), ite(ad.y > ad.z, Expr<uint>(1u), 2u));
  UInt kx0 = ite(kz == 2u, 0u, kz + 1u);
  UInt ky0 = ite(kx0 == 2u, 0u, kx0 + 1u);
  Float dz = component(d, kz);
  UInt kx = ite(dz < 0.f, ky0, kx0);
  UInt ky = ite(dz < 0.f, kx0, ky0);
  Float sx = component(d, kx) / dz;
  Float sy = component(d, ky) / dz;
  Float sz = 1.f / dz;

  walk_tree(words, node_base, o, d, t_min, state, [&](Expr<uint4> lo, Expr<uint4> hi) {
    UInt count = hi.w >> 2u;
    $for (p, range(lo.w, lo.w + count).unroll(1)) {
      UInt base = triangle_base + 3u * p;
      UInt4 w0 = words.read(base);
      Float3 a = word_xyz(w0) - o;
      Float3 b = word_xyz(words.read(base + 1u)) - o;
      Float3 c = word_xyz(words.read(base + 2u)) - o;
      Float az = component(a, kz), bz = component(b, kz), cz = component(c, kz);
      Float ax = component(a, kx) - sx * az, ay = component(a, ky) - sy * az;
      Float bx = component(b, kx) - sx * bz, by = component(b, ky) - sy * bz;
      Float cx = component(c, kx) - sx * cz, cy = component(c, ky) - sy * cz;
      Float u = cx * by - cy * bx;
      Float v = ax * cy - ay * cx;
      Float w = bx * ay - by * ax;
      Bool mixed = (u < 0.f | v < 0.f | w < 0.f) & (u > 0.f | v > 0.f | w > 0.f);
      Float det = u + v + w;
      Float t_scaled = u * (sz * az) + v * (sz * bz) + w * (sz * cz);
      Float sign = ite(det < 0.f, Expr<float>(-1.f), 1.f);
      Float t_signed = t_scaled * sign, det_abs = det * sign;
      // Whether the triangle is a candidate depends on the ray's interval
      // only, not on the traversal order (host_bvh.h).
      $if (!mixed & det != 0.f & t_signed >= t_min * det_abs & t_signed <= t_max * det_abs) {
        Float t = t_signed / det_abs;
        // Ties keep the first hit found, in near-first order.
        Bool better = ite(state.instance == ~0u, Expr<bool>(true), t < state.t_best);
        $if (t >= t_min & t <= t_max & better) {
          if (any) {
            $return(true);
          } else {
            state.t_best = t;
            state.instance = instance;
            state.primitive = Expr<uint>(w0.w);
            state.barycentrics = make_float2(v / det, w / det);
          }
        };
      };
    };
  });
}

constexpr float kInvTwoPi = 0.159154943091895335768883763372514362f;
constexpr float kInvPi = 0.318309886183790671537767526745028724f;

/// The azimuth of (x, y) as a fraction of a turn in [0, 1]; 0 at x = y = 0
/// (where GLSL leaves atan2 undefined).
Float azimuth(Expr<float> x, Expr<float> y) {
  Float a = atan2(y, x) * kInvTwoPi;
  a = ite(a < 0.f, a + 1.f, a);
  return ite(x == 0.f & y == 0.f, Expr<float>(0.f), a);
}

/// Intersects the object-space ray with the analytic shape `kind`
/// (kBvhSphere, kBvhDisk or kBvhCylinder) as host_bvh.h's
/// intersect_analytic does, and records the hit like a triangle's.
void intersect_analytic(Expr<uint> kind, Expr<float3> o, Expr<float3> d, Expr<float> t_min,
                        Expr<float> t_max, Expr<uint> instance, TraversalState &state, bool any) {
  Bool sphere = kind == kBvhSphere;
  Bool disk = kind == kBvhDisk;
  // The quadric (Haines et al.): the sphere over (x, y, z), the cylinder
  // over (x, y); zeroed z terms add exact zeros, so the cylinder's sums
  // round as the host's two-term ones.
  Float oz = ite(sphere, o.z, 0.f), dz = ite(sphere, d.z, 0.f);
  Float a = (d.x * d.x + d.y * d.y) + dz * dz;
  Float b = (o.x * d.x + o.y * d.y) + oz * dz;
  Float c = ((o.x * o.x + o.y * o.y) + oz * oz) - 1.f;
  Float s = b / a;
  Float lx = o.x - s * d.x, ly = o.y - s * d.y, lz = oz - s * dz;
  Float h = 1.f - ((lx * lx + ly * ly) + lz * lz);
  Float root = sqrt(a * h);
  Float q = ite(b < 0.f, root - b, -(root + b));
  Float q0 = q / a;
  Float q1 = ite(q != 0.f, c / q, q0);
  Float near = min(q0, q1), far = max(q0, q1);
  Bool line_hits = a > 0.f & !(h < 0.f);
  Float z_near = o.z + near * d.z, z_far = o.z + far * d.z;
  Bool near_ok = line_hits & t_min <= near & near <= t_max &
                 (sphere | (z_near >= 0.f & z_near <= 1.f));
  Bool far_ok = line_hits & t_min <= far & far <= t_max &
                (sphere | (z_far >= 0.f & z_far <= 1.f));
  // The disk: the plane z = 0.
  Float t_disk = -o.z / d.z;
  Float x_disk = o.x + t_disk * d.x, y_disk = o.y + t_disk * d.y;
  Float r2 = x_disk * x_disk + y_disk * y_disk;
  Bool disk_ok = d.z != 0.f & t_min <= t_disk & t_disk <= t_max & r2 <= 1.f;

  Float t = ite(disk, t_disk, ite(near_ok, near, far));
  Bool found = ite(disk, disk_ok, near_ok | far_ok);
  if (any) {
    $if (found) { $return(true); };
    return;
  }
  Bool better = ite(state.instance == ~0u, Expr<bool>(true), t < state.t_best);
  $if (found & better) {
    Float px = o.x + t * d.x, py = o.y + t * d.y, pz = o.z + t * d.z;
    Float length = sqrt((px * px + py * py) + pz * pz);
    Float cos_theta = ite(length > 0.f, clamp(pz / length, -1.f, 1.f), 0.f);
    Float u = ite(disk, sqrt(r2), azimuth(px, py));
    Float v = ite(disk, azimuth(x_disk, y_disk), ite(sphere, acos(cos_theta) * kInvPi, pz));
    state.t_best = t;
    state.instance = instance;
    state.primitive = 0u;
    state.barycentrics = make_float2(u, v);
  };
}

/// The top-level walk; `any` makes it an occlusion query that skips
/// non-opaque instances.
void traverse(const BufferVar<uint4> &words, Expr<float3> o, Expr<float3> d, Expr<float> t_min,
              Expr<float> t_max, Expr<uint> mask, TraversalState &state, bool any) {
  UInt4 header = words.read(0u);
  $if (header.y != 0u & t_min <= t_max) {
    walk_tree(words, header.z, o, d, t_min, state, [&](Expr<uint4> lo, Expr<uint4>) {
      UInt instance = lo.w;
      UInt base = header.w + 8u * instance;
      UInt4 info = words.read(base + 6u);
      Bool skip = (info.z & mask) == 0u;
      if (any)
        skip = skip | (info.w & 1u) == 0u;
      $if (!skip) {
        UInt4 r0 = words.read(base + 3u), r1 = words.read(base + 4u), r2 = words.read(base + 5u);
        Float3 local_o = transform_point(r0, r1, r2, o);
        Float3 local_d = transform_vector(r0, r1, r2, d);
        UInt kind = (info.w >> 1u) & 3u;
        $if (kind == kBvhMesh) {
          traverse_mesh(words, info.x, info.y, local_o, local_d, t_min, t_max, instance, state, any);
        } $else {
          intersect_analytic(kind, local_o, local_d, t_min, t_max, instance, state, any);
        };
      };
    });
  };
}

/// Records the library and renames its callables to their fixed names.
} // namespace

std::string record_accel_traversal() {
  Callable trace_closest = [](BufferVar<uint4> words, Float3 origin, Float3 direction, Float t_min,
                              Float t_max, UInt mask) {
    TraversalState state{t_max, ~0u, 0u, make_float2(0.f)};
    traverse(words, origin, direction, t_min, t_max, mask, state, false);
    Var<luisa::compute::TriangleHit> hit;
    hit.instance = state.instance;
    hit.primitive = state.primitive;
    hit.barycentrics = state.barycentrics;
    hit.t = state.t_best;
    return hit;
  };
  Callable trace_any = [](BufferVar<uint4> words, Float3 origin, Float3 direction, Float t_min,
                          Float t_max, UInt mask) {
    TraversalState state{t_max, ~0u, 0u, make_float2(0.f)};
    traverse(words, origin, direction, t_min, t_max, mask, state, true);
    return Bool{false};
  };
  // An index past the instance count gives the identity (as on the CPU).
  Callable instance_transform = [](BufferVar<uint4> words, UInt index) {
    UInt4 header = words.read(0u);
    UInt base = header.w + 8u * index;
    UInt4 r0 = make_uint4(as<uint>(1.f), 0u, 0u, 0u);
    UInt4 r1 = make_uint4(0u, as<uint>(1.f), 0u, 0u);
    UInt4 r2 = make_uint4(0u, 0u, as<uint>(1.f), 0u);
    $if (index < header.x) {
      r0 = words.read(base);
      r1 = words.read(base + 1u);
      r2 = words.read(base + 2u);
    };
    auto column = [&](auto pick, float w) {
      return make_float4(as<float>(pick(r0)), as<float>(pick(r1)), as<float>(pick(r2)), w);
    };
    return make_float4x4(column([](Expr<uint4> r) { return r.x; }, 0.f),
                         column([](Expr<uint4> r) { return r.y; }, 0.f),
                         column([](Expr<uint4> r) { return r.z; }, 0.f),
                         column([](Expr<uint4> r) { return r.w; }, 1.f));
  };
  // A kernel calling the three links them into one module.
  Kernel1D library = [&](BufferVar<uint4> words, BufferVar<float> sink) {
    Float3 o = make_float3(0.f), d = make_float3(1.f);
    Var<luisa::compute::TriangleHit> hit = trace_closest(words, o, d, 0.f, 1.f, 1u);
    Bool any = trace_any(words, o, d, 0.f, 1.f, 1u);
    Float4x4 m = instance_transform(words, 0u);
    sink.write(0u, hit.t + ite(any, Expr<float>(1.f), 0.f) + m[0][0]);
  };
  return library_bytecode(library.shader_module(), {
      {detail::name_of(*trace_closest.function()), "luisa.accel.trace_closest"},
      {detail::name_of(*trace_any.function()), "luisa.accel.trace_any"},
      {detail::name_of(*instance_transform.function()), "luisa.accel.instance_transform"}});
}

} // namespace luisa::compute::backend

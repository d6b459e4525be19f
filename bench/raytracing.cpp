//===- raytracing.cpp - Mrays/s of accel queries, beside Embree -----------===//
//
// A displaced sphere of 102 400 triangles, traced with coherent rays
// (primary rays of a 512x512 pinhole camera) and incoherent ones (cosine-
// distributed bounces from where the primary rays hit), by a kernel on each
// backend (accel.intersect, one ray per thread) and by Embree itself on the
// host (rtcIntersect1 over the same rays on every core with oneTBB): the
// physical anchor of the CPU backend, which calls Embree from its kernels.
// Rates are the best of several timed passes after a warm-up; one run gives
// every ratio. Then 1000 analytic spheres (accel instances of
// AnalyticShape::SPHERE) under the same primary rays, beside Embree's own
// spheres (RTC_GEOMETRY_TYPE_SPHERE_POINT, one geometry of 1000 points).
//
//   luisa-bench-rays [backends...]     (default: every backend built)
//
//===----------------------------------------------------------------------===//

#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include <embree3/rtcore.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

using namespace luisa;
using namespace luisa::compute;

namespace {

struct RayRecord {
  float3 origin;
  float3 direction;
};

struct HitRecord {
  uint primitive;
  float t;
};

} // namespace

LUISA_STRUCT(RayRecord, origin, direction) {};
LUISA_STRUCT(HitRecord, primitive, t) {};

namespace {

constexpr uint32_t kRings = 200, kSegments = 256;  // 2 * 200 * 256 = 102 400 triangles
constexpr uint32_t kImage = 512;

float3 operator*(float3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
float3 operator+(float3 a, float3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
float3 operator-(float3 a, float3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
float dot3(float3 a, float3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
float3 cross3(float3 a, float3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
float3 normalized(float3 a) { return a * (1.f / std::sqrt(dot3(a, a))); }

/// A sphere whose radius varies with a few octaves of waves: every ray
/// sees silhouettes and self-occlusion, not one convex blob.
void displaced_sphere(std::vector<float3> &vertices, std::vector<Triangle> &triangles) {
  for (uint32_t r = 0; r <= kRings; ++r)
    for (uint32_t s = 0; s < kSegments; ++s) {
      float theta = std::numbers::pi_v<float> * float(r) / float(kRings);
      float phi = 2.f * std::numbers::pi_v<float> * float(s) / float(kSegments);
      float radius = 1.f + 0.08f * std::sin(7.f * theta) * std::cos(5.f * phi) +
                     0.03f * std::sin(23.f * theta + 3.f * phi) + 0.01f * std::cos(61.f * phi);
      vertices.push_back(float3{std::sin(theta) * std::cos(phi), std::cos(theta),
                                std::sin(theta) * std::sin(phi)} *
                         radius);
    }
  for (uint32_t r = 0; r < kRings; ++r)
    for (uint32_t s = 0; s < kSegments; ++s) {
      uint32_t a = r * kSegments + s, b = r * kSegments + (s + 1) % kSegments;
      uint32_t c = a + kSegments, d = b + kSegments;
      triangles.push_back({a, c, b});
      triangles.push_back({b, c, d});
    }
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// 1000 spheres, centres in [-1, 1]^3, radii 0.03 to 0.1 (x, y, z, r).
std::vector<float4> random_spheres() {
  std::mt19937 rng{3};
  std::uniform_real_distribution<float> position{-1.f, 1.f}, radius{0.03f, 0.1f};
  std::vector<float4> spheres;
  for (int i = 0; i < 1000; ++i)
    spheres.push_back({position(rng), position(rng), position(rng), radius(rng)});
  return spheres;
}

/// Embree's native spheres, the anchor of the analytic-sphere rates.
struct EmbreeSpheres {
  RTCDevice device = rtcNewDevice(nullptr);
  RTCScene scene = rtcNewScene(device);

  explicit EmbreeSpheres(const std::vector<float4> &spheres) {
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
    auto *v = static_cast<float4 *>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, sizeof(float4), spheres.size()));
    std::copy(spheres.begin(), spheres.end(), v);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(scene);
  }
  ~EmbreeSpheres() {
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
  }

  void trace(const std::vector<RayRecord> &rays, std::vector<HitRecord> &hits) const {
    hits.resize(rays.size());
    tbb::parallel_for(size_t{0}, rays.size(), [&](size_t i) {
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      RTCRayHit query{};
      query.ray.org_x = rays[i].origin.x;
      query.ray.org_y = rays[i].origin.y;
      query.ray.org_z = rays[i].origin.z;
      query.ray.dir_x = rays[i].direction.x;
      query.ray.dir_y = rays[i].direction.y;
      query.ray.dir_z = rays[i].direction.z;
      query.ray.tnear = 0.f;
      query.ray.tfar = 1e30f;
      query.ray.mask = 0xff;
      query.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene, &context, &query);
      hits[i] = {query.hit.geomID == RTC_INVALID_GEOMETRY_ID ? ~0u : query.hit.primID,
                 query.ray.tfar};
    });
  }
};

struct EmbreeScene {
  RTCDevice device = rtcNewDevice(nullptr);
  RTCScene scene = rtcNewScene(device);
  double build_seconds = 0;

  EmbreeScene(const std::vector<float3> &vertices, const std::vector<Triangle> &triangles) {
    auto start = std::chrono::steady_clock::now();
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto *v = static_cast<float *>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 16, vertices.size()));
    for (size_t i = 0; i < vertices.size(); ++i) {
      v[4 * i] = vertices[i].x;
      v[4 * i + 1] = vertices[i].y;
      v[4 * i + 2] = vertices[i].z;
      v[4 * i + 3] = 0.f;
    }
    auto *t = static_cast<Triangle *>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, triangles.size()));
    std::copy(triangles.begin(), triangles.end(), t);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(scene);
    build_seconds = seconds_since(start);
  }
  ~EmbreeScene() {
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
  }

  void trace(const std::vector<RayRecord> &rays, std::vector<HitRecord> &hits) const {
    hits.resize(rays.size());
    tbb::parallel_for(size_t{0}, rays.size(), [&](size_t i) {
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      RTCRayHit query{};
      query.ray.org_x = rays[i].origin.x;
      query.ray.org_y = rays[i].origin.y;
      query.ray.org_z = rays[i].origin.z;
      query.ray.dir_x = rays[i].direction.x;
      query.ray.dir_y = rays[i].direction.y;
      query.ray.dir_z = rays[i].direction.z;
      query.ray.tnear = 0.f;
      query.ray.tfar = 1e30f;
      query.ray.mask = 0xff;
      query.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene, &context, &query);
      hits[i] = {query.hit.geomID == RTC_INVALID_GEOMETRY_ID ? ~0u : query.hit.primID,
                 query.ray.tfar};
    });
  }
};

/// Primary rays of a pinhole camera looking at the sphere.
std::vector<RayRecord> primary_rays() {
  std::vector<RayRecord> rays;
  float3 eye{0.3f, 0.4f, 3.2f};
  float3 forward = normalized(float3{0.f, 0.f, 0.f} - eye);
  float3 right = normalized(cross3(forward, float3{0.f, 1.f, 0.f}));
  float3 up = cross3(right, forward);
  float tan_half = std::tan(0.5f * 40.f * std::numbers::pi_v<float> / 180.f);
  for (uint32_t y = 0; y < kImage; ++y)
    for (uint32_t x = 0; x < kImage; ++x) {
      float u = (2.f * (float(x) + 0.5f) / float(kImage) - 1.f) * tan_half;
      float v = (1.f - 2.f * (float(y) + 0.5f) / float(kImage)) * tan_half;
      rays.push_back({eye, normalized(forward + right * u + up * v)});
    }
  return rays;
}

/// One diffuse bounce per primary hit (misses bounce off a virtual floor
/// below the sphere, so that every ray is traced).
std::vector<RayRecord> bounce_rays(const std::vector<RayRecord> &primary,
                                   const std::vector<HitRecord> &hits,
                                   const std::vector<float3> &vertices,
                                   const std::vector<Triangle> &triangles) {
  std::mt19937 rng{1};
  std::uniform_real_distribution<float> unit{0.f, 1.f};
  std::vector<RayRecord> rays;
  for (size_t i = 0; i < primary.size(); ++i) {
    float3 position, normal;
    if (hits[i].primitive != ~0u) {
      Triangle t = triangles[hits[i].primitive];
      position = primary[i].origin + primary[i].direction * hits[i].t;
      normal = normalized(cross3(vertices[t.i1] - vertices[t.i0], vertices[t.i2] - vertices[t.i0]));
      if (dot3(normal, primary[i].direction) > 0.f)
        normal = normal * -1.f;
    } else {
      position = float3{2.f * unit(rng) - 1.f, -1.2f, 2.f * unit(rng) - 1.f} * 1.5f;
      normal = float3{0.f, 1.f, 0.f};
    }
    float r = std::sqrt(unit(rng)), phi = 2.f * std::numbers::pi_v<float> * unit(rng);
    float3 a = std::abs(normal.x) > 0.9f ? float3{0.f, 1.f, 0.f} : float3{1.f, 0.f, 0.f};
    float3 s = normalized(cross3(normal, a)), t = cross3(normal, s);
    float3 direction = s * (r * std::cos(phi)) + t * (r * std::sin(phi)) +
                       normal * std::sqrt(std::max(0.f, 1.f - r * r));
    rays.push_back({position + normal * 1e-4f, normalized(direction)});
  }
  return rays;
}

/// Fraction of rays whose hit agrees with Embree's (same primitive, or t
/// within 1e-4 relative: an edge shared by two triangles).
double agreement(const std::vector<HitRecord> &a, const std::vector<HitRecord> &b) {
  size_t same = 0;
  for (size_t i = 0; i < a.size(); ++i)
    same += a[i].primitive == b[i].primitive ||
            (a[i].primitive != ~0u && b[i].primitive != ~0u &&
             std::abs(a[i].t - b[i].t) <= 1e-4f * std::max(1.f, b[i].t));
  return double(same) / double(a.size());
}

template <typename F>
double best_rate(size_t rays, int passes, F &&trace) {
  trace();  // warm-up
  double best = 1e30;
  for (int p = 0; p < passes; ++p) {
    auto start = std::chrono::steady_clock::now();
    trace();
    best = std::min(best, seconds_since(start));
  }
  return double(rays) / best / 1e6;
}

} // namespace

int main(int argc, char **argv) {
  std::vector<std::string> backends;
  for (int i = 1; i < argc; ++i)
    backends.emplace_back(argv[i]);
  Context context{argv[0]};
  if (backends.empty())
    for (const std::string &name : context.installed_backends())
      backends.push_back(name);

  std::vector<float3> vertices;
  std::vector<Triangle> triangles;
  displaced_sphere(vertices, triangles);
  EmbreeScene embree{vertices, triangles};
  std::vector<RayRecord> coherent = primary_rays();
  std::vector<HitRecord> embree_primary;
  embree.trace(coherent, embree_primary);
  std::vector<RayRecord> incoherent = bounce_rays(coherent, embree_primary, vertices, triangles);
  std::vector<HitRecord> embree_bounce;
  embree.trace(incoherent, embree_bounce);
  size_t primary_hits = std::count_if(embree_primary.begin(), embree_primary.end(),
                                      [](const HitRecord &h) { return h.primitive != ~0u; });
  std::printf("mesh: %zu triangles; %zu coherent rays (%.0f%% hit), %zu incoherent rays\n",
              triangles.size(), coherent.size(), 100.0 * double(primary_hits) / double(coherent.size()),
              incoherent.size());
  std::printf("embree (rtcIntersect1, every core): build %.1f ms\n", 1e3 * embree.build_seconds);

  std::vector<HitRecord> scratch;
  double embree_coherent = best_rate(coherent.size(), 5, [&] { embree.trace(coherent, scratch); });
  double embree_incoherent = best_rate(incoherent.size(), 5, [&] { embree.trace(incoherent, scratch); });
  std::printf("  coherent %.2f Mrays/s, incoherent %.2f Mrays/s\n", embree_coherent, embree_incoherent);

  Kernel1D trace_kernel = [](AccelVar accel, BufferVar<RayRecord> rays, BufferVar<HitRecord> hits) {
    UInt i = dispatch_id().x;
    Var<RayRecord> r = rays.read(i);
    Var<TriangleHit> hit = accel.intersect(make_ray(r.origin, r.direction, 0.f, 1e30f));
    Var<HitRecord> out;
    out.primitive = ite(hit->miss(), Expr<uint>(~0u), hit.primitive);
    out.t = hit.t;
    hits.write(i, out);
  };
  for (const std::string &name : backends) {
    Device device = context.create_device(name);
    Stream stream = device.create_stream();
    Buffer<float3> vertex_buffer = device.create_buffer<float3>(vertices.size());
    Buffer<Triangle> triangle_buffer = device.create_buffer<Triangle>(triangles.size());
    stream << vertex_buffer.copy_from(vertices.data()) << triangle_buffer.copy_from(triangles.data())
           << synchronize();
    Mesh mesh = device.create_mesh(vertex_buffer, triangle_buffer);
    Accel accel = device.create_accel();
    accel.emplace_back(mesh);
    auto start = std::chrono::steady_clock::now();
    stream << mesh.build() << accel.build() << synchronize();
    double build = seconds_since(start);
    ShaderOption option;
    option.bounds_checks = false;
    auto shader = device.compile(trace_kernel, option);
    std::printf("%s: build %.1f ms (mesh + accel, from device buffers)\n", name.c_str(), 1e3 * build);
    for (auto [label, rays, reference, embree_rate] :
         {std::tuple{"coherent", &coherent, &embree_primary, embree_coherent},
          std::tuple{"incoherent", &incoherent, &embree_bounce, embree_incoherent}}) {
      Buffer<RayRecord> ray_buffer = device.create_buffer<RayRecord>(rays->size());
      Buffer<HitRecord> hit_buffer = device.create_buffer<HitRecord>(rays->size());
      stream << ray_buffer.copy_from(rays->data()) << synchronize();
      auto n = uint32_t(rays->size());
      double rate = best_rate(rays->size(), 3, [&] {
        stream << shader(accel, ray_buffer, hit_buffer).dispatch(n) << synchronize();
      });
      std::vector<HitRecord> hits(rays->size());
      stream << hit_buffer.copy_to(hits.data()) << synchronize();
      std::printf("  %s %.2f Mrays/s (%.3f of Embree's), %.4f%% of hits as Embree's\n", label, rate,
                  rate / embree_rate, 100.0 * agreement(hits, *reference));
    }
  }

  // 1000 analytic spheres under the primary rays.
  std::vector<float4> spheres = random_spheres();
  EmbreeSpheres embree_spheres{spheres};
  std::vector<HitRecord> embree_sphere_hits;
  embree_spheres.trace(coherent, embree_sphere_hits);
  size_t sphere_hits = std::count_if(embree_sphere_hits.begin(), embree_sphere_hits.end(),
                                     [](const HitRecord &h) { return h.primitive != ~0u; });
  double embree_sphere_rate = best_rate(coherent.size(), 5, [&] { embree_spheres.trace(coherent, scratch); });
  std::printf("spheres: 1000 analytic spheres, %zu coherent rays (%.0f%% hit)\n", coherent.size(),
              100.0 * double(sphere_hits) / double(coherent.size()));
  std::printf("embree (RTC_GEOMETRY_TYPE_SPHERE_POINT, rtcIntersect1, every core)\n  coherent %.2f Mrays/s\n",
              embree_sphere_rate);
  Kernel1D trace_instances = [](AccelVar accel, BufferVar<RayRecord> rays, BufferVar<HitRecord> hits) {
    UInt i = dispatch_id().x;
    Var<RayRecord> r = rays.read(i);
    Var<TriangleHit> hit = accel.intersect(make_ray(r.origin, r.direction, 0.f, 1e30f));
    Var<HitRecord> out;
    out.primitive = hit.instance;
    out.t = hit.t;
    hits.write(i, out);
  };
  for (const std::string &name : backends) {
    Device device = context.create_device(name);
    Stream stream = device.create_stream();
    Accel accel = device.create_accel();
    for (const float4 &s : spheres) {
      float4x4 m{s.w};
      m[3] = float4{s.x, s.y, s.z, 1.f};
      accel.emplace_back(AnalyticShape::SPHERE, m);
    }
    auto start = std::chrono::steady_clock::now();
    stream << accel.build() << synchronize();
    double build = seconds_since(start);
    ShaderOption option;
    option.bounds_checks = false;
    auto shader = device.compile(trace_instances, option);
    Buffer<RayRecord> ray_buffer = device.create_buffer<RayRecord>(coherent.size());
    Buffer<HitRecord> hit_buffer = device.create_buffer<HitRecord>(coherent.size());
    stream << ray_buffer.copy_from(coherent.data()) << synchronize();
    auto n = uint32_t(coherent.size());
    double rate = best_rate(coherent.size(), 3, [&] {
      stream << shader(accel, ray_buffer, hit_buffer).dispatch(n) << synchronize();
    });
    std::vector<HitRecord> hits(coherent.size());
    stream << hit_buffer.copy_to(hits.data()) << synchronize();
    std::printf("%s: build %.1f ms (1000 sphere instances)\n  coherent %.2f Mrays/s (%.3f of Embree's), "
                "%.4f%% of hits as Embree's\n",
                name.c_str(), 1e3 * build, rate, rate / embree_sphere_rate,
                100.0 * agreement(hits, embree_sphere_hits));
  }
  return 0;
}

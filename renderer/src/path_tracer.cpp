//===- path_tracer.cpp - the first-light megakernel path tracer ----------===//
//
// The kernel is recorded for one scene and one set of options: the material
// models it dispatches over, the number of triangles and lights, the depth
// and the filter are constants of the recording, so the compiled code holds
// only what the scene uses.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/path_tracer.h"

#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include <chrono>
#include <limits>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace {

/// A triangle as the kernel reads it: a vertex and two edges (what the
/// intersection test uses), the emitted radiance and the material index.
struct DeviceTriangle {
  luisa::float3 p0, e1, e2, emission;
  luisa::uint material;
};

/// A material as the kernel reads it; `model` is the Polymorphic tag.
struct DeviceMaterial {
  luisa::float3 albedo;
  luisa::uint model;
};

/// An emitting triangle for next-event estimation; `cdf` is the sum of the
/// emitter areas up to and including this one.
struct DeviceEmitter {
  luisa::float3 p0, e1, e2, emission;
  float cdf;
};

} // namespace

LUISA_STRUCT(DeviceTriangle, p0, e1, e2, emission, material) {};
LUISA_STRUCT(DeviceMaterial, albedo, model) {};
LUISA_STRUCT(DeviceEmitter, p0, e1, e2, emission, cdf) {};

namespace luisa::render {

using namespace luisa::compute;

namespace {

constexpr float inv_pi = std::numbers::inv_pi_v<float>;
/// Rays leave a surface this far (in scene units, millimetres for the
/// Cornell box) along its normal, so that they do not hit it again.
constexpr float ray_offset = 1e-2f;

float3 sub(float3 a, float3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
float3 cross_host(float3 a, float3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
float length_host(float3 a) { return std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z); }
float3 normalize_host(float3 a) {
  float l = length_host(a);
  return {a.x / l, a.y / l, a.z / l};
}

/// A PCG random number generator per path (Jarzynski and Olano, "Hash
/// functions for GPU rendering", JCGT 2020): an LCG state with the RXS-M-XS
/// output permutation.
class Sampler {
public:
  explicit Sampler(Expr<uint> seed) : _state{hash(seed)} {}
  static Expr<uint> hash(Expr<uint> v) {
    UInt state = v * 747796405u + 2891336453u;
    UInt word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
  }
  /// A uniform float in [0, 1).
  Float next() {
    _state = _state * 747796405u + 2891336453u;
    UInt word = ((_state >> ((_state >> 28u) + 4u)) ^ _state) * 277803737u;
    return cast<float>(((word >> 22u) ^ word) >> 8u) * 0x1p-24f;
  }
  Float2 next2() {
    Float a = next();
    Float b = next();
    return make_float2(a, b);
  }

private:
  UInt _state;
};

/// The state of a path at a surface interaction, which the material models
/// read and update.
struct Interaction {
  Float3 &position;      // where the ray hit
  Float3 &normal;        // the geometric normal, facing the incoming ray
  Float3 &direction;     // in: the incoming ray; out: the next one
  Float3 &albedo;
  Float3 &throughput;    // the path's weight
  Float3 &radiance;      // what the path has gathered
  Float &bsdf_pdf;       // out: solid-angle pdf of the sampled direction
  Bool &specular;        // out: whether that direction was a delta lobe
  Sampler &sampler;
  /// Adds the light reaching `position` from the emitters by next-event
  /// estimation, for a BSDF `f` (a function of the direction to the
  /// light) with pdf `pdf` of sampling that direction.
  std::function<void(const std::function<Float3(Expr<float3>)> &,
                     const std::function<Float(Expr<float3>)> &)>
      sample_emitters;
};

class SurfaceModel {
public:
  virtual ~SurfaceModel() = default;
  [[nodiscard]] virtual std::string name() const = 0;
  virtual void scatter(Interaction &it) const = 0;
};

/// Lambertian reflection, importance-sampled by the cosine.
class Diffuse final : public SurfaceModel {
public:
  [[nodiscard]] std::string name() const override { return "diffuse"; }
  void scatter(Interaction &it) const override {
    Float3 f = it.albedo * inv_pi;
    Float3 n = it.normal;
    it.sample_emitters([&](Expr<float3>) { return f; },
                       [&](Expr<float3> wi) { return max(dot(n, wi), 0.f) * inv_pi; });
    // A cosine-distributed direction in the frame of n (Duff et al.,
    // "Building an orthonormal basis, revisited", JCGT 2017).
    Float2 u = it.sampler.next2();
    Float r = sqrt(u.x);
    Float phi = 2.f * std::numbers::pi_v<float> * u.y;
    Float z = sqrt(max(1.f - u.x, 0.f));
    Float sign = copysign(1.f, n.z);
    Float a = -1.f / (sign + n.z);
    Float b = n.x * n.y * a;
    Float3 t = make_float3(1.f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    Float3 s = make_float3(b, sign + n.y * n.y * a, -n.y);
    it.direction = normalize(t * (r * cos(phi)) + s * (r * sin(phi)) + n * z);
    it.bsdf_pdf = z * inv_pi;
    it.specular = false;
    it.throughput = it.throughput * it.albedo;
  }
};

/// A perfect mirror whose reflectance is the albedo.
class Mirror final : public SurfaceModel {
public:
  [[nodiscard]] std::string name() const override { return "mirror"; }
  void scatter(Interaction &it) const override {
    it.direction = reflect(it.direction, it.normal);
    it.bsdf_pdf = 0.f;
    it.specular = true;
    it.throughput = it.throughput * it.albedo;
  }
};

uint32_t model_tag(MaterialKind kind) { return static_cast<uint32_t>(kind); }

} // namespace

struct PathTracer::Impl {
  Device &device;
  RenderOptions options;
  Buffer<DeviceTriangle> triangles;
  Buffer<float3> vertices;
  Buffer<Triangle> indices;
  Mesh mesh;
  Accel accel;
  Buffer<DeviceMaterial> materials;
  Buffer<DeviceEmitter> emitters;
  Buffer<float4> sum;
  Buffer<float4> sum_of_squares;
  Buffer<uint> nonfinite;
  Shader<2, uint> shader;
  std::vector<std::string> explanation;
  double compile_seconds = 0.0;

  Impl(Device &device, const Scene &scene, RenderOptions options);
};

PathTracer::Impl::Impl(Device &d, const Scene &scene, RenderOptions o)
    : device{d}, options{o} {
  if (o.resolution.x == 0 || o.resolution.y == 0)
    throw std::invalid_argument("the resolution must not be zero");
  if (o.spp == 0)
    throw std::invalid_argument("the number of samples per pixel must not be zero");
  if (o.max_depth == 0)
    throw std::invalid_argument("the maximum depth must be at least 1");
  if (scene.triangles.empty())
    throw std::invalid_argument("scene '" + scene.name + "' has no triangles");
  std::vector<uint32_t> emitter_indices = scene.emitters();
  if (emitter_indices.empty())
    throw std::invalid_argument("scene '" + scene.name + "' has no emitters");

  // Scene data.
  std::vector<DeviceTriangle> host_triangles;
  for (const SceneTriangle &t : scene.triangles) {
    if (t.material >= scene.materials.size())
      throw std::invalid_argument("a triangle of scene '" + scene.name +
                                  "' has no material " + std::to_string(t.material));
    host_triangles.push_back({t.p0, sub(t.p1, t.p0), sub(t.p2, t.p0), t.emission,
                              t.material});
  }
  std::vector<DeviceMaterial> host_materials;
  for (const Material &m : scene.materials)
    host_materials.push_back({m.albedo, model_tag(m.kind)});
  std::vector<DeviceEmitter> host_emitters;
  float total_area = 0.f;
  for (uint32_t i : emitter_indices) {
    const DeviceTriangle &t = host_triangles[i];
    total_area += 0.5f * length_host(cross_host(t.e1, t.e2));
    host_emitters.push_back({t.p0, t.e1, t.e2, t.emission, total_area});
  }
  size_t pixels = size_t(o.resolution.x) * o.resolution.y;
  triangles = device.create_buffer<DeviceTriangle>(host_triangles.size());
  materials = device.create_buffer<DeviceMaterial>(host_materials.size());
  emitters = device.create_buffer<DeviceEmitter>(host_emitters.size());
  sum = device.create_buffer<float4>(pixels);
  sum_of_squares = device.create_buffer<float4>(pixels);
  nonfinite = device.create_buffer<uint>(1);
  // The geometry for intersection: three vertices per triangle, in scene
  // order, so that a hit's primitive index is the scene triangle's.
  std::vector<float3> host_vertices;
  std::vector<Triangle> host_indices;
  for (const SceneTriangle &t : scene.triangles) {
    uint32_t base = static_cast<uint32_t>(host_vertices.size());
    host_vertices.insert(host_vertices.end(), {t.p0, t.p1, t.p2});
    host_indices.push_back({base, base + 1, base + 2});
  }
  vertices = device.create_buffer<float3>(host_vertices.size());
  indices = device.create_buffer<Triangle>(host_indices.size());
  mesh = device.create_mesh(vertices, indices);
  accel = device.create_accel();
  accel.emplace_back(mesh);
  Stream upload = device.create_stream();
  upload << triangles.copy_from(host_triangles.data())
         << materials.copy_from(host_materials.data())
         << emitters.copy_from(host_emitters.data())
         << vertices.copy_from(host_vertices.data()) << indices.copy_from(host_indices.data())
         << mesh.build() << accel.build() << synchronize();

  // Only the material models the scene uses are compiled.
  Polymorphic<SurfaceModel> models{"SurfaceModel"};
  models.emplace<Diffuse>();
  models.emplace<Mirror>();
  std::vector<uint32_t> used_tags;
  for (MaterialKind kind : scene.used_material_kinds())
    used_tags.push_back(model_tag(kind));
  std::string used_names;
  for (uint32_t tag : used_tags)
    used_names += (used_names.empty() ? "" : ", ") + models.impl(tag)->name();
  explanation.push_back("material models: " + used_names + " (of " +
                        std::to_string(models.size()) + ")" +
                        (used_tags.size() == 1 ? ", no dispatch" : ""));
  explanation.push_back("triangles: " + std::to_string(host_triangles.size()) +
                        " (intersected through an accel), emitters: " +
                        std::to_string(host_emitters.size()));
  explanation.push_back("max depth " + std::to_string(o.max_depth) +
                        ", Russian roulette after " + std::to_string(o.rr_depth) +
                        ", " + (o.filter == PixelFilter::BOX ? "box" : "Gaussian") +
                        " filter");

  const uint32_t emitter_count = static_cast<uint32_t>(host_emitters.size());
  const Camera camera = scene.camera;
  const float3 forward = normalize_host(camera.forward);
  const float3 right = normalize_host(cross_host(forward, camera.up));
  const float3 up = cross_host(right, forward);
  const float tan_half = std::tan(0.5f * camera.fov * std::numbers::pi_v<float> / 180.f);
  const float aspect = float(o.resolution.x) / float(o.resolution.y);

  auto start = std::chrono::steady_clock::now();
  Kernel2D render = [&](UInt sample_index) {
    UInt2 pixel = dispatch_id().xy();
    UInt pixel_index = pixel.y * o.resolution.x + pixel.x;
    Sampler sampler{pixel_index ^ Sampler::hash(sample_index ^ Sampler::hash(o.seed))};
    // The pixel filter, importance-sampled: every sample has weight 1.
    Float2 offset;
    if (o.filter == PixelFilter::BOX) {
      offset = sampler.next2() - 0.5f;
    } else {
      // Box–Muller, rejecting pairs outside the 1.5-pixel truncation.
      $loop {
        Float2 u = sampler.next2();
        Float r = 0.5f * sqrt(-2.f * log(1.f - u.x));
        Float phi = 2.f * std::numbers::pi_v<float> * u.y;
        offset = make_float2(r * cos(phi), r * sin(phi));
        $if (abs(offset.x) <= 1.5f & abs(offset.y) <= 1.5f) { $break; };
      };
    }
    Float2 film = (make_float2(cast<float>(pixel.x), cast<float>(pixel.y)) + 0.5f + offset) /
                  make_float2(float(o.resolution.x), float(o.resolution.y));
    Float2 ndc = make_float2(2.f * film.x - 1.f, 1.f - 2.f * film.y);
    Float3 origin = make_float3(camera.position.x, camera.position.y, camera.position.z);
    Float3 direction = normalize(
        make_float3(forward.x, forward.y, forward.z) +
        make_float3(right.x, right.y, right.z) * (ndc.x * tan_half * aspect) +
        make_float3(up.x, up.y, up.z) * (ndc.y * tan_half));

    Float3 radiance = make_float3(0.f);
    Float3 throughput = make_float3(1.f);
    Float bsdf_pdf = 0.f;
    Bool specular = true; // the camera ray counts as a delta lobe
    // Iteration `depth` follows the ray leaving interaction `depth` (the
    // camera's for 0): its emission still counts after the last
    // interaction, where the path then ends.
    $for (depth, 0u, o.max_depth + 1u) {
      Var<TriangleHit> hit = accel->intersect(make_ray(origin, direction));
      $if (hit->miss()) { $break; };
      Var<DeviceTriangle> tri = triangles->read(hit.primitive);
      Float3 ng = normalize(cross(tri.e1, tri.e2));
      Float cos_in = dot(ng, direction);
      Float3 position = origin + direction * hit.t;
      $if (any(tri.emission > 0.f)) {
        // Emitters emit from their front face and reflect nothing.
        $if (cos_in < 0.f) {
          $if (specular) {
            radiance += throughput * tri.emission;
          } $else {
            Float light_pdf = hit.t * hit.t / (-cos_in * total_area);
            Float weight = bsdf_pdf * bsdf_pdf /
                           (bsdf_pdf * bsdf_pdf + light_pdf * light_pdf);
            radiance += throughput * tri.emission * weight;
          };
        };
        $break;
      };
      $if (depth == o.max_depth) { $break; };
      Float3 normal = ite(cos_in < 0.f, ng, -ng);
      Var<DeviceMaterial> material = materials->read(tri.material);
      Float3 albedo = material.albedo;
      Float3 shading_point = position + normal * ray_offset;
      Interaction it{position, normal, direction, albedo, throughput, radiance,
                     bsdf_pdf, specular, sampler, {}};
      it.sample_emitters = [&](const std::function<Float3(Expr<float3>)> &f,
                               const std::function<Float(Expr<float3>)> &pdf) {
        // An emitter chosen by area, a point uniform on it.
        Float pick = sampler.next() * total_area;
        Var<DeviceEmitter> emitter = emitters->read(0u);
        $for (k, 1u, emitter_count) {
          $if (pick >= emitters->read(k - 1u).cdf) { emitter = emitters->read(k); };
        };
        Float2 u = sampler.next2();
        Float su = sqrt(u.x);
        Float3 q = emitter.p0 + emitter.e1 * (su * (1.f - u.y)) + emitter.e2 * (su * u.y);
        Float3 to_light = q - shading_point;
        Float distance_squared = dot(to_light, to_light);
        Float distance = sqrt(distance_squared);
        Float3 wi = to_light / distance;
        Float cos_light = -dot(normalize(cross(emitter.e1, emitter.e2)), wi);
        Float cos_surface = dot(normal, wi);
        $if (cos_light > 0.f & cos_surface > 0.f) {
          $if (!accel->intersect_any(make_ray(shading_point, wi, 0.f, distance * (1.f - 1e-4f)))) {
            Float light_pdf = distance_squared / (cos_light * total_area);
            Float brdf_pdf = pdf(wi);
            Float weight = light_pdf * light_pdf /
                           (light_pdf * light_pdf + brdf_pdf * brdf_pdf);
            radiance += throughput * f(wi) * emitter.emission *
                        (cos_surface * weight / light_pdf);
          };
        };
      };
      models.dispatch(material.model, used_tags,
                      [&](const SurfaceModel *model) { model->scatter(it); });
      origin = shading_point;
      $if (depth + 1u >= o.rr_depth & depth + 1u < o.max_depth) {
        Float q = max(0.05f, 1.f - reduce_max(throughput));
        $if (sampler.next() < q) { $break; };
        throughput = throughput / (1.f - q);
      };
    };
    // NaN and Inf never reach the film: they are counted instead.
    $if (any(isnan(radiance)) | any(isinf(radiance))) {
      (void)nonfinite->atomic(0u).fetch_add(1u);
    } $else {
      sum->write(pixel_index, sum->read(pixel_index) + make_float4(radiance, 1.f));
      sum_of_squares->write(pixel_index, sum_of_squares->read(pixel_index) +
                                             make_float4(radiance * radiance, 0.f));
    };
  };
  compute::ShaderOption shader_option;
  shader_option.bounds_checks = o.bounds_checks;
  shader = device.compile(render, shader_option);
  compile_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

PathTracer::PathTracer(Device &device, const Scene &scene, RenderOptions options)
    : _impl{std::make_unique<Impl>(device, scene, options)} {}

PathTracer::~PathTracer() = default;

const std::vector<std::string> &PathTracer::explanation() const noexcept {
  return _impl->explanation;
}

double PathTracer::compile_seconds() const noexcept { return _impl->compile_seconds; }

RenderResult PathTracer::render(Stream &stream,
                                const std::function<void(uint32_t, uint32_t)> &progress) {
  Impl &f = *_impl;
  const RenderOptions &o = f.options;
  size_t pixels = size_t(o.resolution.x) * o.resolution.y;
  std::vector<float4> zeros(pixels, float4{0.f, 0.f, 0.f, 0.f});
  uint zero = 0;
  stream << f.sum.copy_from(zeros.data()) << f.sum_of_squares.copy_from(zeros.data())
         << f.nonfinite.copy_from(&zero) << synchronize();
  auto start = std::chrono::steady_clock::now();
  for (uint32_t s = 0; s < o.spp; ++s) {
    stream << f.shader(s).dispatch(o.resolution.x, o.resolution.y) << synchronize();
    if (progress)
      progress(s + 1, o.spp);
  }
  RenderResult result;
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.resolution = o.resolution;
  result.spp = o.spp;
  std::vector<float4> sums(pixels), squares(pixels);
  uint nonfinite = 0;
  stream << f.sum.copy_to(sums.data()) << f.sum_of_squares.copy_to(squares.data())
         << f.nonfinite.copy_to(&nonfinite) << synchronize();
  result.nonfinite_samples = nonfinite;
  result.mean.resize(pixels);
  result.variance.resize(pixels);
  for (size_t i = 0; i < pixels; ++i) {
    // Each pixel's own count: dropped samples are not averaged in.
    float n = sums[i].w;
    if (n == 0.f)
      continue;
    float4 mean{sums[i].x / n, sums[i].y / n, sums[i].z / n, 1.f};
    result.mean[i] = mean;
    float correction = n > 1.f ? n / (n - 1.f) : 0.f;
    result.variance[i] = float4{
        std::max(squares[i].x / n - mean.x * mean.x, 0.f) * correction,
        std::max(squares[i].y / n - mean.y * mean.y, 0.f) * correction,
        std::max(squares[i].z / n - mean.z * mean.z, 0.f) * correction, 0.f};
  }
  return result;
}

} // namespace luisa::render

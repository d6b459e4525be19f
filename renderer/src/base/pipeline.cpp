//===- pipeline.cpp - rendering a scene on a device ------------------------===//
//
// Building: every distinct mesh becomes device buffers (positions,
// triangles, normals, UVs in bindless slots) and a Mesh; every shape
// instance an accel instance and an InstanceRecord; materials, textures and
// lights write their parameters as words and get a (model, offset) record.
// Recording: one kernel per scene, in which every plugin kind with more than
// one model in the scene is a Polymorphic dispatch over those models only.
// Rendering: passes of several samples per pixel; the film holds, per
// pixel, the weighted sums of the integrator's channels (and their squares
// with RenderOptions::moments) and the sum of the filter weights.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/pipeline.h"

#include "device_records.h"
#include "geometry.h"

#include "luisa/render/base/light_sampler.h"

#include <luisa/core/math.h>
#include <luisa/render/image_io.h>
#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <stdexcept>

namespace luisa::render {

using namespace luisa::compute;
using device::GeometryModel;
using device::SurfaceInteraction;

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

float3 to_float3(double3 v) {
  return {static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)};
}

/// Mitsuba's spawn offsets: rays leave a surface (1 + max |p|) * RayEpsilon
/// along the geometric normal, shadow rays end ShadowEpsilon short of their
/// target (math::RayEpsilon = 2^-24 * 1500, ShadowEpsilon = 10x that).
constexpr float ray_epsilon = 0x1p-24f * 1500.f;
constexpr float shadow_epsilon = ray_epsilon * 10.f;

/// Host objects whose methods record one model's code; Polymorphic
/// dispatches over them.
template <typename T>
struct Model {
  explicit Model(const T *representative) : plugin{representative} {}
  virtual ~Model() = default;
  const T *plugin;
};

/// The models of one plugin kind that occur in the scene, by name, each
/// with a representative instance (instances of a model share code).
template <typename T>
class ModelTable {
public:
  explicit ModelTable(std::string interface) : _dispatch{std::move(interface)} {}
  uint32_t tag_of(const T *plugin) {
    std::string name = plugin->model();
    auto it = _tags.find(name);
    if (it != _tags.end())
      return it->second;
    uint32_t tag = _dispatch.template emplace<Model<T>>(plugin);
    _tags.emplace(name, tag);
    _names.push_back(name);
    return tag;
  }
  [[nodiscard]] size_t size() const noexcept { return _names.size(); }
  [[nodiscard]] const std::vector<std::string> &names() const noexcept { return _names; }
  template <typename F>
  void dispatch(Expr<uint> tag, F &&f) const {
    _dispatch.dispatch(tag, [&](const Model<T> *model) { f(model->plugin); });
  }

private:
  Polymorphic<Model<T>> _dispatch;
  std::map<std::string, uint32_t> _tags;
  std::vector<std::string> _names;
};

/// The bounding sphere of the instances' bounding box, as Mitsuba's
/// bbox().bounding_sphere() with its radius grown by (1 + RayEpsilon). The
/// box holds every mesh vertex and the analytic shapes' exact extents: an
/// affinely mapped unit sphere reaches |row i| of the linear part along axis
/// i, a unit disk the length of the row's first two entries, and a
/// cylinder's side lies within its two end disks.
BoundingSphere bounding_sphere(const std::vector<ShapeInstance> &instances) {
  constexpr double huge = std::numeric_limits<double>::infinity();
  double3 lo{huge, huge, huge}, hi{-huge, -huge, -huge};
  auto expand = [&](double3 p, double3 extent) {
    lo = min(lo, p - extent);
    hi = max(hi, p + extent);
  };
  for (const ShapeInstance &instance : instances) {
    const Transform &t = instance.to_world;
    double3 sphere, disk;
    for (int i = 0; i < 3; ++i) {
      disk[i] = std::sqrt(t(i, 0) * t(i, 0) + t(i, 1) * t(i, 1));
      sphere[i] = std::sqrt(disk[i] * disk[i] + t(i, 2) * t(i, 2));
    }
    switch (instance.kind) {
    case GeometryKind::MESH:
      for (float3 p : instance.mesh->positions)
        expand(t.apply_point(double3{p.x, p.y, p.z}), double3{0.0, 0.0, 0.0});
      break;
    case GeometryKind::SPHERE: expand(t.apply_point(double3{0.0, 0.0, 0.0}), sphere); break;
    case GeometryKind::DISK: expand(t.apply_point(double3{0.0, 0.0, 0.0}), disk); break;
    case GeometryKind::CYLINDER:
      expand(t.apply_point(double3{0.0, 0.0, 0.0}), disk);
      expand(t.apply_point(double3{0.0, 0.0, 1.0}), disk);
      break;
    }
  }
  BoundingSphere bounds;
  if (!(lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z)) {
    bounds.radius = ray_epsilon;
    return bounds;
  }
  bounds.center = (lo + hi) * 0.5;
  bounds.radius = std::max<double>(ray_epsilon, length(hi - bounds.center) * (1.0 + ray_epsilon));
  return bounds;
}

std::string join(const std::vector<std::string> &names) {
  std::string s;
  for (const std::string &n : names)
    s += (s.empty() ? "" : ", ") + n;
  return s;
}

} // namespace

size_t RenderResult::channel_index(std::string_view name) const {
  for (size_t i = 0; i < channels.size(); ++i)
    if (channels[i] == name)
      return i;
  throw std::out_of_range("the render has no channel '" + std::string(name) + "'");
}

std::vector<float4> RenderResult::rgb(size_t first) const {
  std::vector<float4> out(pixel_count());
  size_t c = channels.size();
  for (size_t i = 0; i < out.size(); ++i)
    out[i] = float4{pixels[i * c + first], pixels[i * c + first + 1], pixels[i * c + first + 2], 1.f};
  return out;
}

std::vector<float4> RenderResult::rgb_variance(size_t first) const {
  if (variance.empty())
    throw std::logic_error("the render has no variance (RenderOptions::moments)");
  std::vector<float4> out(pixel_count());
  size_t c = channels.size();
  for (size_t i = 0; i < out.size(); ++i)
    out[i] = float4{variance[i * c + first], variance[i * c + first + 1],
                    variance[i * c + first + 2], 0.f};
  return out;
}

struct Pipeline::Impl final : public device::DeviceScene, public EncoderContext {
  Device &device;
  Scene &scene;
  RenderOptions options;
  std::vector<std::string> explanation;
  std::vector<std::string> warnings;
  double build_seconds = 0.0, compile_seconds = 0.0;
  size_t device_bytes = 0;

  // The device scene.
  std::vector<Buffer<float3>> positions, normals;
  std::vector<Buffer<Triangle>> triangles;
  std::vector<Buffer<float2>> uvs;
  std::vector<Buffer<uint>> alias_tables;
  std::vector<Buffer<uint>> word_buffers; // EncoderContext::buffer_slot
  std::vector<Image<float>> images;
  uint32_t next_slot = 0;
  std::vector<Mesh> meshes;
  Accel accel;
  BindlessArray heap;
  Buffer<InstanceRecord> instance_records;
  Buffer<uint> parameters;
  Buffer<uint2> material_records, texture_records, light_records;
  Buffer<uint> light_sampler_words;
  Buffer<float> film;
  Buffer<uint> nonfinite;

  // What the kernel dispatches over.
  std::vector<std::unique_ptr<GeometryModel>> geometry_models;
  std::map<GeometryKind, uint32_t> geometry_tags;
  ModelTable<Material> material_models{"Material"};
  ModelTable<Texture> texture_models{"Texture"};
  ModelTable<Light> light_models{"Light"};
  std::unique_ptr<LightSampler> light_sampler;
  bool non_delta_lights = false;
  /// The environment emitter (at most one) and its index among the lights.
  const Light *environment_light = nullptr;
  uint32_t environment_index = ~0u, environment_offset = 0;
  std::optional<BoundingSphere> bounds;

  // Encoding state.
  std::vector<uint32_t> words;
  std::map<const Texture *, uint32_t> texture_indices;
  std::vector<const Texture *> textures;
  std::map<const Light *, uint32_t> emitter_instances;
  std::map<const Material *, uint32_t> material_indices;
  std::vector<uint32_t> instance_mesh_slots; // per instance (meshes only)
  std::map<std::string, std::optional<uint32_t>> attribute_tables;

  // Rendering.
  std::vector<std::string> channel_names; // the integrator's, then "A" with an rgba film
  uint32_t channel_count = 0;
  uint32_t stride = 0;        // floats per film pixel
  uint32_t samples_per_pass = 1;
  Shader<2, uint, uint> shader;

  Impl(Device &d, Scene &s, const RenderOptions &o);
  void apply_options();
  void build();
  void record();
  RenderResult render(Stream &stream, const std::function<void(uint32_t, uint32_t)> &progress);

  // EncoderContext
  uint32_t texture_index(const Texture *texture) override {
    auto it = texture_indices.find(texture);
    if (it != texture_indices.end())
      return it->second;
    uint32_t index = static_cast<uint32_t>(textures.size());
    texture_indices.emplace(texture, index);
    textures.push_back(texture);
    return index;
  }
  uint32_t emitter_instance(const Light *light) override {
    auto it = emitter_instances.find(light);
    if (it == emitter_instances.end())
      throw SceneError{light->location(), "the area emitter is not on any shape instance"};
    return it->second;
  }
  uint32_t image_slot(const ImageData &image, bool bilinear, uint32_t wrap, bool mip_mapped) override {
    if (image.channel_count() != 4)
      throw std::logic_error("image_slot takes float4 texels");
    Image<float> texture = device.create_image<float>(PixelStorage::FLOAT4, image.size.x, image.size.y);
    Stream stream = device.create_stream();
    stream << texture.copy_from(image.pixels.data()) << synchronize();
    static constexpr compute::Sampler::Address addresses[] = {
        compute::Sampler::Address::REPEAT, compute::Sampler::Address::CLAMP,
        compute::Sampler::Address::MIRROR};
    compute::Sampler sampler{bilinear ? compute::Sampler::Filter::LINEAR : compute::Sampler::Filter::POINT,
                             addresses[std::min(wrap, 2u)]};
    uint32_t slot = next_slot++;
    // The runtime makes the levels (2x2 box filtered, a third more memory).
    heap.emplace_on_update(slot, texture, sampler, TextureOptions{.mip_levels = mip_mapped ? 0u : 1u});
    device_bytes += size_t(image.size.x) * image.size.y * (mip_mapped ? 16u * 4u / 3u : 16u);
    images.push_back(std::move(texture));
    return slot;
  }
  uint32_t buffer_slot(std::span<const uint32_t> data) override {
    Buffer<uint> buffer = device.create_buffer<uint>(std::max<size_t>(data.size(), 1));
    if (!data.empty()) {
      Stream stream = device.create_stream();
      stream << buffer.copy_from(data.data()) << synchronize();
    }
    uint32_t slot = next_slot++;
    heap.emplace_on_update(slot, buffer);
    device_bytes += buffer.size_bytes();
    word_buffers.push_back(std::move(buffer));
    return slot;
  }
  std::optional<uint32_t> mesh_attribute_table(std::string_view name) override {
    auto cached = attribute_tables.find(std::string{name});
    if (cached != attribute_tables.end())
      return cached->second;
    const std::vector<ShapeInstance> &instances = scene.instances();
    std::vector<uint32_t> table(instances.size() * 3u, ~0u);
    std::map<const MeshData *, uint32_t> value_slots;
    bool any = false;
    for (size_t i = 0; i < instances.size(); ++i) {
      const MeshData *mesh = instances[i].mesh.get();
      if (!mesh || instances[i].kind != GeometryKind::MESH)
        continue;
      std::vector<float> values;
      bool per_face = false;
      if (const MeshAttribute *a = mesh->attribute(name)) {
        per_face = a->per_face();
        size_t n = a->values.size() / std::max<uint32_t>(a->dimension, 1u);
        values.resize(n * 3);
        for (size_t k = 0; k < n; ++k)
          for (size_t c = 0; c < 3; ++c)
            values[k * 3 + c] = a->values[k * a->dimension + std::min<size_t>(c, a->dimension - 1)];
      } else if (name == "vertex_color" && !mesh->colors.empty()) {
        for (float3 c : mesh->colors)
          values.insert(values.end(), {c.x, c.y, c.z});
      } else {
        continue;
      }
      auto slot = value_slots.find(mesh);
      if (slot == value_slots.end()) {
        std::vector<uint32_t> bits(values.size());
        for (size_t k = 0; k < values.size(); ++k)
          bits[k] = std::bit_cast<uint32_t>(values[k]);
        slot = value_slots.emplace(mesh, buffer_slot(bits)).first;
      }
      table[i * 3] = slot->second;
      table[i * 3 + 1] = per_face ? 1u : 0u;
      table[i * 3 + 2] = instance_mesh_slots[i] + mesh_slots::TRIANGLES;
      any = true;
    }
    std::optional<uint32_t> result;
    if (any)
      result = buffer_slot(table);
    attribute_tables.emplace(std::string{name}, result);
    return result;
  }
  BoundingSphere scene_bounds() override {
    if (!bounds)
      bounds = bounding_sphere(scene.instances());
    return *bounds;
  }

  // DeviceScene
  Bool intersect(Expr<Ray> ray, SurfaceInteraction &it) const override;
  Var<Ray> spawn_ray(const SurfaceInteraction &it, Expr<float3> wo) const override;
  Bool occluded(const SurfaceInteraction &it, Expr<float3> wo, Expr<float> distance) const override;
  void with_bsdf(const SurfaceInteraction &it, const device::SampledWavelengths &swl,
                 const std::function<void(const device::BSDF &)> &f) const override;
  uint32_t light_count() const noexcept override {
    return static_cast<uint32_t>(scene.lights().size());
  }
  bool has_non_delta_lights() const noexcept override { return non_delta_lights; }
  device::EmitterSample sample_emitter(const SurfaceInteraction &it, Expr<float> u_select,
                                       Expr<float2> u,
                                       const device::SampledWavelengths &swl) const override;
  Float3 emission(const SurfaceInteraction &it, const device::SampledWavelengths &swl) const override;
  Float emitter_pdf(const SurfaceInteraction &it, Expr<float3> ref_p) const override;
  bool has_environment() const noexcept override { return environment_light != nullptr; }
  Float3 environment(Expr<float3> direction, const device::SampledWavelengths &swl) const override;
  Float environment_pdf(Expr<float3> direction) const override;
  Float4 evaluate_texture(Expr<uint> texture, const SurfaceInteraction &it,
                          const device::SampledWavelengths &swl) const override;
  Float4 sample_image(Expr<uint> slot, Expr<float2> uv) const override;
  Float4 sample_image(Expr<uint> slot, Expr<float2> uv, Expr<float> level) const override {
    return heap->tex2d(slot).sample(uv, level);
  }
  device::PositionDifferentials position_differentials(Expr<float3> p, Expr<float3> n) const override;
  Float4 read_image(Expr<uint> slot, Expr<uint2> texel) const override {
    return heap->tex2d(slot).read(texel);
  }
  UInt read_word(Expr<uint> slot, Expr<uint> index) const override {
    return heap->buffer<uint>(slot).read(index);
  }
  device::ShapeSample sample_shape(Expr<uint> instance, Expr<float2> u) const override;
  Float shape_area(Expr<uint> instance) const override;

  Float3 offset_origin(const SurfaceInteraction &it, Expr<float3> wo) const {
    Float3 a = abs(it.p);
    Float magnitude = (1.f + max(max(a.x, a.y), a.z)) * ray_epsilon;
    return it.p + it.ng * copysign(magnitude, dot(it.ng, wo));
  }
  template <typename F>
  void dispatch_geometry(Expr<uint> tag, F &&f) const {
    if (geometry_models.size() == 1) {
      f(*geometry_models.front());
      return;
    }
    $switch (tag) {
      for (uint32_t t = 0; t < geometry_models.size(); ++t)
        $case (t) { f(*geometry_models[t]); };
      $default { unreachable(); };
    };
  }
};

Pipeline::Impl::Impl(Device &d, Scene &s, const RenderOptions &o)
    : device{d}, scene{s}, options{o} {
  apply_options();
  auto start = std::chrono::steady_clock::now();
  build();
  build_seconds = seconds_since(start);
  if (!options.device_scene_only) {
    start = std::chrono::steady_clock::now();
    record();
    compile_seconds = seconds_since(start);
  }
}

void Pipeline::Impl::apply_options() {
  Camera *camera = scene.camera();
  if (options.resolution)
    camera->film()->set_size(*options.resolution);
  if (options.spp)
    camera->sampler()->set_sample_count(*options.spp);
  if (options.seed)
    camera->sampler()->set_seed(*options.seed);
  if (options.max_depth && !scene.integrator()->set_max_depth(*options.max_depth))
    throw std::invalid_argument("--max-depth: the '" + scene.integrator()->plugin() +
                                "' integrator has no maximum depth");
}

void Pipeline::Impl::build() {
  const std::vector<ShapeInstance> &instances = scene.instances();
  if (instances.empty())
    throw SceneError{scene.description().root->location, "the scene has no shapes"};
  if (scene.lights().empty())
    warnings.push_back("the scene has no emitters: it renders black (but for AOVs)");
  Stream stream = device.create_stream();
  // Four slots per distinct mesh, one per emitting mesh instance, and room
  // for the image textures.
  {
    std::set<const MeshData *> distinct;
    size_t slots = 256;
    for (const ShapeInstance &instance : instances)
      if (instance.mesh) {
        if (distinct.insert(instance.mesh.get()).second)
          slots += mesh_slots::COUNT + instance.mesh->attributes.size() +
                   (instance.mesh->colors.empty() ? 0u : 1u);
        slots += instance.emitter ? 1u : 0u;
      }
    // An environment map's image and sampling distribution.
    for (const Light *light : scene.lights())
      slots += light->is_environment() ? 2u : 0u;
    heap = device.create_bindless_array(slots);
  }

  // Meshes, once each, and the instances' records.
  std::map<const MeshData *, std::pair<uint32_t, size_t>> mesh_of; // slot, mesh index
  std::vector<InstanceRecord> records;
  accel = device.create_accel();
  for (uint32_t i = 0; i < instances.size(); ++i) {
    const ShapeInstance &instance = instances[i];
    const Shape *shape = instance.shape;
    std::string problem = analytic_transform_problem(instance.kind, instance.to_world);
    if (!problem.empty())
      throw SceneError{shape->location(), shape->plugin() + " shape: " + problem};
    if (!(std::abs(instance.to_world.determinant3x3()) > 0.0))
      throw SceneError{shape->location(), shape->plugin() + " shape: its to_world is singular"};
    if (!geometry_tags.contains(instance.kind)) {
      geometry_tags.emplace(instance.kind, static_cast<uint32_t>(geometry_models.size()));
      geometry_models.push_back(GeometryModel::create(instance.kind));
    }
    InstanceRecord r{};
    r.geometry = geometry_tags.at(instance.kind);
    r.flags = (instance.flip_normals ? instance_flags::FLIP_NORMALS : 0u) |
              (instance.face_normals ? instance_flags::FACE_NORMALS : 0u);
    r.material = ~0u;
    r.light = ~0u;
    r.alias_slot = ~0u;
    std::vector<double> triangle_areas;
    r.area = static_cast<float>(instance_area(instance, instance.emitter ? &triangle_areas : nullptr));
    r.to_world = instance.to_world.to_float4x4();
    r.to_object = instance.to_world.inverse().to_float4x4();
    float4x4 inverse = r.to_object;
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k)
        r.normal_to_world[c][k] = inverse[k][c];
    if (instance.kind == GeometryKind::MESH) {
      const MeshData &mesh = *instance.mesh;
      if (mesh.triangles.empty() || mesh.positions.empty())
        throw SceneError{shape->location(), shape->plugin() + " shape: the mesh is empty"};
      auto it = mesh_of.find(&mesh);
      if (it == mesh_of.end()) {
        uint32_t slot = next_slot;
        next_slot += mesh_slots::COUNT;
        Buffer<float3> p = device.create_buffer<float3>(mesh.positions.size());
        Buffer<Triangle> t = device.create_buffer<Triangle>(mesh.triangles.size());
        stream << p.copy_from(mesh.positions.data()) << t.copy_from(mesh.triangles.data());
        heap.emplace_on_update(slot + mesh_slots::POSITIONS, p);
        heap.emplace_on_update(slot + mesh_slots::TRIANGLES, t);
        device_bytes += p.size_bytes() + t.size_bytes();
        if (!mesh.normals.empty()) {
          Buffer<float3> n = device.create_buffer<float3>(mesh.normals.size());
          stream << n.copy_from(mesh.normals.data());
          heap.emplace_on_update(slot + mesh_slots::NORMALS, n);
          device_bytes += n.size_bytes();
          normals.push_back(std::move(n));
        }
        if (!mesh.uvs.empty()) {
          Buffer<float2> uv = device.create_buffer<float2>(mesh.uvs.size());
          stream << uv.copy_from(mesh.uvs.data());
          heap.emplace_on_update(slot + mesh_slots::UVS, uv);
          device_bytes += uv.size_bytes();
          uvs.push_back(std::move(uv));
        }
        meshes.push_back(device.create_mesh(p, t));
        stream << meshes.back().build();
        positions.push_back(std::move(p));
        triangles.push_back(std::move(t));
        it = mesh_of.emplace(&mesh, std::pair{slot, meshes.size() - 1}).first;
      }
      r.mesh_slot = it->second.first;
      instance_mesh_slots.resize(instances.size(), ~0u);
      instance_mesh_slots[i] = r.mesh_slot;
      r.triangle_count = static_cast<uint32_t>(mesh.triangles.size());
      if (!mesh.normals.empty())
        r.flags |= instance_flags::HAS_NORMALS;
      if (!mesh.uvs.empty())
        r.flags |= instance_flags::HAS_UVS;
      accel.emplace_back(meshes[it->second.second], r.to_world);
    } else {
      static_assert(uint32_t(GeometryKind::SPHERE) == uint32_t(AnalyticShape::SPHERE) + 1 &&
                    uint32_t(GeometryKind::DISK) == uint32_t(AnalyticShape::DISK) + 1 &&
                    uint32_t(GeometryKind::CYLINDER) == uint32_t(AnalyticShape::CYLINDER) + 1);
      accel.emplace_back(static_cast<AnalyticShape>(static_cast<uint32_t>(instance.kind) - 1u),
                         r.to_world);
    }
    if (instance.emitter) {
      if (!(r.area > 0.f))
        throw SceneError{shape->location(), shape->plugin() + " shape: an emitter of zero area"};
      emitter_instances.emplace(instance.emitter, i);
      if (instance.kind == GeometryKind::MESH) {
        AliasTable table = AliasTable::build(triangle_areas);
        std::vector<uint32_t> alias_words;
        for (size_t k = 0; k < table.alias.size(); ++k) {
          alias_words.push_back(std::bit_cast<uint32_t>(table.threshold[k]));
          alias_words.push_back(table.alias[k]);
        }
        Buffer<uint> alias = device.create_buffer<uint>(alias_words.size());
        stream << alias.copy_from(alias_words.data()) << synchronize();
        r.alias_slot = next_slot++;
        heap.emplace_on_update(r.alias_slot, alias);
        device_bytes += alias.size_bytes();
        alias_tables.push_back(std::move(alias));
      }
    }
    records.push_back(r);
  }

  // Materials: one record per distinct material of the instances.
  std::map<const Material *, uint32_t> &material_index = material_indices;
  std::vector<uint2> material_words;
  for (uint32_t i = 0; i < instances.size(); ++i) {
    const Material *m = instances[i].material;
    if (!m)
      continue;
    auto it = material_index.find(m);
    if (it == material_index.end()) {
      uint32_t offset = static_cast<uint32_t>(words.size());
      ParameterEncoder encoder{words, *this};
      m->encode(encoder);
      material_words.push_back(uint2{material_models.tag_of(m), offset});
      it = material_index.emplace(m, static_cast<uint32_t>(material_words.size() - 1)).first;
    }
    records[i].material = it->second;
  }
  // Lights (area lights encode their instance).
  std::vector<uint2> light_words;
  const std::vector<const Light *> &lights = scene.lights();
  for (uint32_t l = 0; l < lights.size(); ++l) {
    uint32_t offset = static_cast<uint32_t>(words.size());
    ParameterEncoder encoder{words, *this};
    lights[l]->encode(encoder);
    light_words.push_back(uint2{light_models.tag_of(lights[l]), offset});
    non_delta_lights |= !lights[l]->is_delta();
    if (lights[l]->is_environment()) {
      // Mitsuba: "Only one environment emitter can be specified per scene."
      if (environment_light)
        throw SceneError{lights[l]->location(),
                         "a scene can have only one environment emitter (constant, envmap); "
                         "the first is at " + environment_light->location().to_string()};
      environment_light = lights[l];
      environment_index = l;
      environment_offset = offset;
    }
    if (auto it = emitter_instances.find(lights[l]); it != emitter_instances.end())
      records[it->second].light = l;
  }
  // Textures, including those textures reference (the table grows).
  std::vector<uint2> texture_words;
  for (size_t t = 0; t < textures.size(); ++t) {
    uint32_t offset = static_cast<uint32_t>(words.size());
    ParameterEncoder encoder{words, *this};
    textures[t]->encode(encoder);
    texture_words.push_back(uint2{texture_models.tag_of(textures[t]), offset});
  }
  if (!lights.empty())
    light_sampler = LightSampler::create(options.light_sampler, lights);
  else if (options.light_sampler != "uniform" && options.light_sampler != "power")
    throw std::invalid_argument("unknown light sampler '" + options.light_sampler + "'");
  std::vector<uint32_t> sampler_words = light_sampler ? light_sampler->encode() : std::vector<uint32_t>{};

  // Buffers need at least one element.
  auto upload = [&](auto &buffer, const auto &data) {
    using T = typename std::decay_t<decltype(data)>::value_type;
    buffer = device.create_buffer<T>(std::max<size_t>(data.size(), 1));
    if (!data.empty())
      stream << buffer.copy_from(data.data());
    device_bytes += buffer.size_bytes();
  };
  upload(instance_records, records);
  upload(parameters, words);
  upload(material_records, material_words);
  upload(texture_records, texture_words);
  upload(light_records, light_words);
  upload(light_sampler_words, sampler_words);
  stream << accel.build() << heap.update() << synchronize();

  const Camera *camera = scene.camera();
  const Film *film_node = camera->film();
  std::vector<std::string> channels = scene.integrator()->channels();
  channel_names = channels;
  if (film_node->alpha())
    channel_names.emplace_back("A");
  channel_count = static_cast<uint32_t>(channel_names.size());
  stride = channel_count * (options.moments ? 2u : 1u) + 1u;
  uint2 crop = film_node->crop_size();
  size_t pixel_count = size_t(crop.x) * crop.y;
  film = device.create_buffer<float>(pixel_count * stride);
  nonfinite = device.create_buffer<uint>(1);
  device_bytes += film.size_bytes();
  // Several samples per pixel per dispatch keep small images from being
  // dominated by dispatch overhead; about a million samples a pass.
  samples_per_pass = static_cast<uint32_t>(std::clamp<size_t>(
      (size_t(1) << 20) / std::max<size_t>(pixel_count, 1), 1, camera->sampler()->sample_count()));

  std::vector<std::string> geometry;
  for (const auto &g : geometry_models)
    geometry.push_back(std::string(geometry_name(g->kind())));
  const SceneStatistics &stats = scene.statistics();
  explanation.push_back("scene: " + std::to_string(instances.size()) + " shape instances (" +
                        join(geometry) + "), " + std::to_string(stats.triangles) +
                        " triangles in " + std::to_string(meshes.size()) + " meshes, " +
                        std::to_string(lights.size()) + " emitters");
  explanation.push_back("materials: " + std::to_string(material_words.size()) + " of " +
                        std::to_string(material_models.size()) + " model(s): " +
                        join(material_models.names()) +
                        (material_models.size() == 1 ? " (no dispatch)" : ""));
  explanation.push_back("textures: " + std::to_string(texture_words.size()) + " of " +
                        std::to_string(texture_models.size()) + " model(s): " +
                        join(texture_models.names()));
  explanation.push_back(
      environment_light
          ? "environment: " + environment_light->plugin() + " (light " +
                std::to_string(environment_index) +
                "): escaped rays look it up, MIS-weighted against BSDF sampling"
          : "environment: none; escaped rays record no environment lookup");
  if (light_sampler)
    explanation.push_back("emitters: " + join(light_models.names()) + "; selected " +
                          light_sampler->name() +
                          (non_delta_lights ? "; MIS with BSDF sampling" : "; all delta: no MIS"));
  else
    explanation.push_back("emitters: none; no next-event estimation");
  explanation.push_back("sensor: " + camera->describe() + "; film " +
                        std::to_string(film_node->size().x) + "x" +
                        std::to_string(film_node->size().y) +
                        (crop.x != film_node->size().x || crop.y != film_node->size().y
                             ? " cropped to " + std::to_string(crop.x) + "x" + std::to_string(crop.y)
                             : std::string{}) +
                        ", " + film_node->filter()->plugin() + " filter (radius " +
                        std::to_string(film_node->filter()->radius()) + ")" +
                        (film_node->filter()->is_pixel_box() ? ", no splatting" : ", splatted") +
                        "; " + camera->sampler()->plugin() + " sampler, " +
                        std::to_string(camera->sampler()->sample_count()) + " spp");
  explanation.push_back("integrator: " + scene.integrator()->plugin() + ", channels " +
                        join(channel_names) +
                        (film_node->alpha() ? " (A: whether the camera ray hits the scene)" : ""));
  scene.integrator()->explain(explanation);
}

Bool Pipeline::Impl::intersect(Expr<Ray> ray, SurfaceInteraction &it) const {
  Var<Ray> r = ray;
  Var<TriangleHit> hit = accel->intersect(r);
  Bool found = !hit->miss();
  $if (found) {
    Var<InstanceRecord> record = instance_records->read(hit.instance);
    dispatch_geometry(record.geometry, [&](const GeometryModel &geometry) {
      geometry.interaction(heap, record, hit, r, it);
    });
    it.wi = -normalize(r.direction);
    it.t = hit.t;
    it.instance = hit.instance;
    it.primitive = hit.primitive;
    it.material = record.material;
    it.light = record.light;
  };
  return found;
}

Var<Ray> Pipeline::Impl::spawn_ray(const SurfaceInteraction &it, Expr<float3> wo) const {
  return make_ray(offset_origin(it, wo), wo);
}

Bool Pipeline::Impl::occluded(const SurfaceInteraction &it, Expr<float3> wo,
                              Expr<float> distance) const {
  Float3 origin = offset_origin(it, wo);
  Float t_max = ite(isinf(distance), std::numeric_limits<float>::max(),
                    distance * (1.f - shadow_epsilon));
  return accel->intersect_any(make_ray(origin, wo, 0.f, t_max));
}

void Pipeline::Impl::with_bsdf(const SurfaceInteraction &it, const device::SampledWavelengths &swl,
                               const std::function<void(const device::BSDF &)> &f) const {
  Var<uint2> record = material_records->read(it.material);
  material_models.dispatch(record.x, [&](const Material *material) {
    device::ParameterReader reader{parameters.view(), record.y};
    std::unique_ptr<device::BSDF> bsdf = material->closure(reader, it, swl, *this);
    f(*bsdf);
  });
}

device::EmitterSample Pipeline::Impl::sample_emitter(const SurfaceInteraction &it,
                                                     Expr<float> u_select, Expr<float2> u,
                                                     const device::SampledWavelengths &swl) const {
  device::EmitterSample result;
  if (!light_sampler) {
    result.sample.L = make_float3(0.f);
    result.sample.wo = make_float3(0.f, 0.f, 1.f);
    result.sample.pdf = 0.f;
    result.sample.distance = 0.f;
    result.sample.delta = false;
    result.visible = false;
    return result;
  }
  UInt light;
  Float pmf;
  light_sampler->select(light_sampler_words.view(), u_select, light, pmf);
  Var<uint2> record = light_records->read(light);
  light_models.dispatch(record.x, [&](const Light *model) {
    device::ParameterReader reader{parameters.view(), record.y};
    device::LightSample s = model->sample(reader, it, u, swl, *this);
    result.sample.L = s.L;
    result.sample.wo = s.wo;
    result.sample.pdf = s.pdf * pmf;
    result.sample.distance = s.distance;
    result.sample.delta = model->is_delta();
  });
  result.visible = false;
  $if (result.sample.pdf > 0.f & any(result.sample.L > 0.f)) {
    result.visible = !occluded(it, result.sample.wo, result.sample.distance);
  };
  return result;
}

Float3 Pipeline::Impl::emission(const SurfaceInteraction &it,
                                const device::SampledWavelengths &swl) const {
  Float3 L = make_float3(0.f);
  if (!light_sampler)
    return L;
  Var<uint2> record = light_records->read(it.light);
  light_models.dispatch(record.x, [&](const Light *model) {
    if (model->is_delta() || model->is_environment())
      return;
    device::ParameterReader reader{parameters.view(), record.y};
    L = model->evaluate(reader, it, swl, *this);
  });
  return L;
}

Float Pipeline::Impl::emitter_pdf(const SurfaceInteraction &it, Expr<float3> ref_p) const {
  Float pdf = 0.f;
  if (!light_sampler)
    return pdf;
  Var<uint2> record = light_records->read(it.light);
  light_models.dispatch(record.x, [&](const Light *model) {
    if (model->is_delta() || model->is_environment())
      return;
    device::ParameterReader reader{parameters.view(), record.y};
    pdf = model->pdf(reader, it, ref_p, *this);
  });
  return pdf * light_sampler->pmf(light_sampler_words.view(), it.light);
}

// The scene's one environment is known when recording: no dispatch.
Float3 Pipeline::Impl::environment(Expr<float3> direction,
                                   const device::SampledWavelengths &swl) const {
  if (!environment_light)
    throw std::logic_error("environment(): the scene has no environment emitter");
  device::ParameterReader reader{parameters.view(), environment_offset};
  return environment_light->evaluate_direction(reader, direction, swl, *this);
}

Float Pipeline::Impl::environment_pdf(Expr<float3> direction) const {
  if (!environment_light)
    throw std::logic_error("environment_pdf(): the scene has no environment emitter");
  device::ParameterReader reader{parameters.view(), environment_offset};
  Float pdf = environment_light->pdf_direction(reader, direction, *this);
  return pdf * light_sampler->pmf(light_sampler_words.view(), environment_index);
}

Float4 Pipeline::Impl::evaluate_texture(Expr<uint> texture, const SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl) const {
  Float4 value;
  Var<uint2> record = texture_records->read(texture);
  texture_models.dispatch(record.x, [&](const Texture *model) {
    device::ParameterReader reader{parameters.view(), record.y};
    value = model->evaluate(reader, it, swl, *this);
  });
  return value;
}

Float4 Pipeline::Impl::sample_image(Expr<uint> slot, Expr<float2> uv) const {
  return heap->tex2d(slot).sample(uv);
}

device::PositionDifferentials Pipeline::Impl::position_differentials(Expr<float3> p,
                                                                    Expr<float3> n) const {
  const Camera *camera = scene.camera();
  Camera::PixelStep step = camera->pixel_step();
  float4x4 m = camera->to_world().to_float4x4();
  float3 position{m[3].x, m[3].y, m[3].z}, forward = normalize(float3{m[2].x, m[2].y, m[2].z});
  float3 across = normalize(float3{m[0].x, m[0].y, m[0].z});
  float scale = std::max(0.125f, 1.f / std::sqrt(float(camera->sampler()->sample_count())));
  // The camera ray through p: from the camera's position, or for a parallel
  // projection from p's foot on the camera plane.
  Float3 origin = p - forward * dot(p - position, forward);
  if (step.direction > 0.f)
    origin = position;
  Float3 d = normalize(p - origin);
  Float3 x = normalize(across - d * dot(across, d));
  Float3 y = cross(d, x);
  auto towards = [&](Expr<float3> axis) {
    Float3 o = origin + axis * step.origin;
    Float3 direction = d + axis * step.direction;
    Float cos_n = dot(n, direction);
    // Grazing: a footprint too large for any texture, not infinity.
    cos_n = ite(abs(cos_n) < 1e-7f, ite(cos_n < 0.f, Float{-1e-7f}, Float{1e-7f}), cos_n);
    Float t = dot(n, p - o) / cos_n;
    return (o + direction * t - p) * scale;
  };
  return {towards(x), towards(y)};
}

device::ShapeSample Pipeline::Impl::sample_shape(Expr<uint> instance, Expr<float2> u) const {
  Var<InstanceRecord> record = instance_records->read(instance);
  device::ShapeSample result;
  dispatch_geometry(record.geometry, [&](const GeometryModel &geometry) {
    device::ShapeSample s = geometry.sample(heap, record, u);
    result.p = s.p;
    result.n = s.n;
    result.uv = s.uv;
    result.pdf = s.pdf;
    result.primitive = s.primitive;
    result.barycentrics = s.barycentrics;
  });
  return result;
}

Float Pipeline::Impl::shape_area(Expr<uint> instance) const {
  return instance_records->read(instance).area;
}

void Pipeline::Impl::record() {
  const Camera *camera = scene.camera();
  const Film *film_node = camera->film();
  const Filter *filter = film_node->filter();
  const Sampler *sampler = camera->sampler();
  const Integrator *integrator = scene.integrator();
  const uint2 size = film_node->size(), crop_offset = film_node->crop_offset(),
              crop = film_node->crop_size();
  const uint32_t channels = channel_count, film_stride = stride;
  const bool moments = options.moments, splat = !filter->is_pixel_box();
  const float radius = filter->radius();

  Kernel2D render = [&](UInt first_sample, UInt sample_count) {
    UInt2 local = dispatch_id().xy();
    UInt2 pixel = local + make_uint2(crop_offset.x, crop_offset.y);
    UInt pixel_index = local.y * crop.x + local.x;
    // Samples of a box-filtered pixel stay in it: summed here, added once.
    std::vector<Float> sums(splat ? 0u : film_stride);
    $for (s, 0u, sample_count) {
      UInt sample_index = first_sample + s;
      std::unique_ptr<device::SamplerState> state = sampler->start(pixel, sample_index);
      Float2 film_position = make_float2(pixel) + state->next_2d();
      Float2 aperture = make_float2(0.5f);
      if (camera->needs_aperture_sample())
        aperture = state->next_2d();
      device::CameraRay ray = camera->generate_ray(
          film_position / make_float2(float(size.x), float(size.y)), aperture);
      std::vector<Float> values;
      integrator->sample(*this, ray, *state, values);
      // Mitsuba's alpha: whether the camera ray found the scene.
      if (film_node->alpha())
        values.emplace_back(cast<float>(accel->intersect_any(ray.ray)));
      if (values.size() != channels)
        throw std::logic_error("integrator '" + integrator->plugin() + "' wrote " +
                               std::to_string(values.size()) + " channels, not " +
                               std::to_string(channels));
      Bool finite = true;
      for (Float &v : values) {
        v = v * ray.weight;
        finite = finite & !isnan(v) & !isinf(v);
      }
      $if (!finite) {
        (void)nonfinite->atomic(0u).fetch_add(1u);
      } $else {
        if (!splat) {
          for (uint32_t c = 0; c < channels; ++c) {
            sums[c] += values[c];
            if (moments)
              sums[channels + c] += values[c] * values[c];
          }
          sums[film_stride - 1u] += 1.f;
        } else {
          // Mitsuba's ImageBlock::put: every pixel whose centre is within
          // the radius gets the sample with weight f(dx) f(dy).
          Float2 p = film_position - make_float2(crop_offset) - 0.5f;
          Int2 lo = make_int2(ceil(p - radius)), hi = make_int2(floor(p + radius));
          lo = max(lo, make_int2(0));
          hi = min(hi, make_int2(int(crop.x) - 1, int(crop.y) - 1));
          $for (y, lo.y, hi.y + 1) {
            Float wy = filter->evaluate(cast<float>(y) - p.y);
            $for (x, lo.x, hi.x + 1) {
              Float w = wy * filter->evaluate(cast<float>(x) - p.x);
              UInt base = (cast<uint>(y) * crop.x + cast<uint>(x)) * film_stride;
              for (uint32_t c = 0; c < channels; ++c) {
                (void)film->atomic(base + c).fetch_add(values[c] * w);
                if (moments)
                  (void)film->atomic(base + channels + c).fetch_add(values[c] * values[c] * w);
              }
              (void)film->atomic(base + film_stride - 1u).fetch_add(w);
            };
          };
        }
      };
    };
    if (!splat) {
      UInt base = pixel_index * film_stride;
      for (uint32_t c = 0; c < film_stride; ++c)
        film->write(base + c, film->read(base + c) + sums[c]);
    }
  };
  ShaderOption shader_option;
  shader_option.bounds_checks = options.bounds_checks;
  shader = device.compile(render, shader_option);
}

RenderResult Pipeline::Impl::render(Stream &stream,
                                    const std::function<void(uint32_t, uint32_t)> &progress) {
  if (options.device_scene_only)
    throw std::logic_error("a pipeline built with device_scene_only has no render kernel");
  const Film *film_node = scene.camera()->film();
  uint2 crop = film_node->crop_size();
  size_t pixel_count = size_t(crop.x) * crop.y;
  uint32_t spp = scene.camera()->sampler()->sample_count();
  std::vector<float> zeros(pixel_count * stride, 0.f);
  uint zero = 0;
  stream << film.copy_from(zeros.data()) << nonfinite.copy_from(&zero) << synchronize();
  auto start = std::chrono::steady_clock::now();
  for (uint32_t done = 0; done < spp;) {
    uint32_t n = std::min(samples_per_pass, spp - done);
    stream << shader(done, n).dispatch(crop.x, crop.y) << synchronize();
    done += n;
    if (progress)
      progress(done, spp);
  }
  RenderResult result;
  result.seconds = seconds_since(start);
  result.resolution = crop;
  result.spp = spp;
  result.channels = channel_names;
  std::vector<float> sums(pixel_count * stride);
  uint count = 0;
  stream << film.copy_to(sums.data()) << nonfinite.copy_to(&count) << synchronize();
  result.nonfinite_samples = count;
  result.pixels.assign(pixel_count * channel_count, 0.f);
  if (options.moments)
    result.variance.assign(pixel_count * channel_count, 0.f);
  for (size_t i = 0; i < pixel_count; ++i) {
    const float *p = &sums[i * stride];
    float weight = p[stride - 1];
    if (!(weight > 0.f))
      continue;
    for (uint32_t c = 0; c < channel_count; ++c) {
      float mean = p[c] / weight;
      result.pixels[i * channel_count + c] = mean;
      if (options.moments)
        result.variance[i * channel_count + c] =
            std::max(p[channel_count + c] / weight - mean * mean, 0.f);
    }
  }
  return result;
}

Pipeline::Pipeline(Device &device, Scene &scene, const RenderOptions &options)
    : _impl{std::make_unique<Impl>(device, scene, options)} {}
Pipeline::~Pipeline() = default;

RenderResult Pipeline::render(Stream &stream,
                              const std::function<void(uint32_t, uint32_t)> &progress) {
  return _impl->render(stream, progress);
}
const std::vector<std::string> &Pipeline::explanation() const noexcept {
  return _impl->explanation;
}
const std::vector<std::string> &Pipeline::warnings() const noexcept { return _impl->warnings; }
const device::DeviceScene &Pipeline::device_scene() const noexcept { return *_impl; }
uint32_t Pipeline::material_index(const Material *material) const noexcept {
  auto it = _impl->material_indices.find(material);
  return it == _impl->material_indices.end() ? ~0u : it->second;
}
double Pipeline::build_seconds() const noexcept { return _impl->build_seconds; }
double Pipeline::compile_seconds() const noexcept { return _impl->compile_seconds; }
size_t Pipeline::device_bytes() const noexcept { return _impl->device_bytes; }

} // namespace luisa::render

//===- cpu_accel.cpp - meshes, accels and ray queries with Embree ---------===//
//
// Meshes are Embree scenes of one triangle geometry, accels scenes of
// instance geometries, all in robust mode (watertight triangle tests, no
// culling of thin boxes). Analytic shapes are one Embree scene per kind and
// device, of one user geometry whose callbacks intersect the object-space
// ray with host_bvh.h's intersect_analytic (the formulation the other
// backends' traversal shares); instances place them like meshes, so Embree
// transforms the rays. Builds run in the stream's order like any command;
// the ray query functions of ABI.h call rtcIntersect1 / rtcOccluded1.
//
//===----------------------------------------------------------------------===//

#include "cpu_device.h"
#include "../common/geometry_checks.h"
#include "../common/host_bvh.h"
#include "../common/messages.h"

#include "luisa/runtime/error.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>

namespace luisa::compute::cpu {

namespace {

RTCDevice embree(void *device) { return static_cast<RTCDevice>(device); }
RTCScene scene_of(void *scene) { return static_cast<RTCScene>(scene); }
RTCGeometry geometry_of(void *geometry) { return static_cast<RTCGeometry>(geometry); }

/// Throws the Embree device's pending error, if any.
void check_embree(RTCDevice device, const std::string &what) {
  RTCError error = rtcGetDeviceError(device);
  if (error != RTC_ERROR_NONE)
    throw RuntimeError(what + ": Embree error " + std::to_string(int(error)));
}

/// Occlusion queries skip hits on non-opaque instances: the context filter
/// of the mesh scenes, given the accel through the extended context.
struct OcclusionContext {
  RTCIntersectContext context;
  const luisa::cpu::AccelDescriptor *accel;
};

void skip_non_opaque(const RTCFilterFunctionNArguments *args) {
  const auto *extended = reinterpret_cast<const OcclusionContext *>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1)
      continue;
    unsigned instance = RTCHitN_instID(args->hit, args->N, i, 0);
    if (instance < extended->accel->instance_count &&
        (extended->accel->flags[instance] & 1u) == 0)
      args->valid[i] = 0;
  }
}

//===----------------------------------------------------------------------===//
// Analytic shapes as Embree user geometries
//===----------------------------------------------------------------------===//

/// The shape a user geometry's callbacks intersect, as its user pointer.
uint32_t kind_of(void *user) { return uint32_t(reinterpret_cast<uintptr_t>(user)); }

void analytic_box(const RTCBoundsFunctionArguments *args) {
  auto box = backend::analytic_bounds(kind_of(args->geometryUserPtr));
  // A little wider than the shape: a hit the float test accepts just
  // outside it (at a silhouette) is not culled by the box.
  constexpr float pad = 0x1p-20f;
  *args->bounds_o = {box[0][0] - pad, box[0][1] - pad, box[0][2] - pad, 0.0f,
                     box[1][0] + pad, box[1][1] + pad, box[1][2] + pad, 0.0f};
}

/// The shape's hit of an object-space ray (Embree passes the instance's
/// ray transformed, its direction not renormalized: t is the world t).
std::optional<backend::AnalyticHit> analytic_hit(void *user, const RTCRay &ray) {
  return backend::intersect_analytic(kind_of(user), {ray.org_x, ray.org_y, ray.org_z},
                                     {ray.dir_x, ray.dir_y, ray.dir_z}, ray.tnear, ray.tfar);
}

RTCHit candidate_hit(const backend::AnalyticHit &hit, const RTCIntersectContext *context,
                     unsigned primitive, unsigned geometry) {
  RTCHit candidate{};
  candidate.u = hit.u;
  candidate.v = hit.v;
  candidate.primID = primitive;
  candidate.geomID = geometry;
  for (unsigned level = 0; level < RTC_MAX_INSTANCE_LEVEL_COUNT; ++level)
    candidate.instID[level] = context->instID[level];
  return candidate;
}

// The CPU backend traces single rays (rtcIntersect1 / rtcOccluded1), so the
// callbacks see packets of one ray (N == 1) only.
void analytic_intersect(const RTCIntersectFunctionNArguments *args) {
  if (args->N != 1 || args->valid[0] != -1)
    return;
  auto *rayhit = reinterpret_cast<RTCRayHit *>(args->rayhit);
  std::optional<backend::AnalyticHit> hit = analytic_hit(args->geometryUserPtr, rayhit->ray);
  if (!hit)
    return;
  RTCHit candidate = candidate_hit(*hit, args->context, args->primID, args->geomID);
  // Filters (none today for closest hits) see the candidate's distance.
  int valid = -1;
  RTCFilterFunctionNArguments filter{&valid, args->geometryUserPtr, args->context,
                                     reinterpret_cast<RTCRayN *>(&rayhit->ray),
                                     reinterpret_cast<RTCHitN *>(&candidate), 1};
  float previous = rayhit->ray.tfar;
  rayhit->ray.tfar = hit->t;
  rtcFilterIntersection(args, &filter);
  if (valid == -1)
    rayhit->hit = candidate;
  else
    rayhit->ray.tfar = previous;
}

void analytic_occluded(const RTCOccludedFunctionNArguments *args) {
  if (args->N != 1 || args->valid[0] != -1)
    return;
  auto *ray = reinterpret_cast<RTCRay *>(args->ray);
  std::optional<backend::AnalyticHit> hit = analytic_hit(args->geometryUserPtr, *ray);
  if (!hit)
    return;
  RTCHit candidate = candidate_hit(*hit, args->context, args->primID, args->geomID);
  // The context filter (skip_non_opaque) drops hits of non-opaque instances.
  int valid = -1;
  RTCFilterFunctionNArguments filter{&valid, args->geometryUserPtr, args->context,
                                     args->ray, reinterpret_cast<RTCHitN *>(&candidate), 1};
  float previous = ray->tfar;
  ray->tfar = hit->t;
  rtcFilterOcclusion(args, &filter);
  ray->tfar = valid == -1 ? -std::numeric_limits<float>::infinity() : previous;
}

/// A scene of one user geometry of one primitive: the shape `kind`.
RTCScene new_analytic_scene(RTCDevice device, uint32_t kind) {
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(geometry, 1);
  rtcSetGeometryUserData(geometry, reinterpret_cast<void *>(uintptr_t(kind)));
  rtcSetGeometryBoundsFunction(geometry, analytic_box, nullptr);
  rtcSetGeometryIntersectFunction(geometry, analytic_intersect);
  rtcSetGeometryOccludedFunction(geometry, analytic_occluded);
  rtcCommitGeometry(geometry);
  rtcAttachGeometryByID(scene, geometry, 0);
  rtcReleaseGeometry(geometry); // the scene holds it
  rtcCommitScene(scene);
  return scene;
}

} // namespace

void *CpuDevice::analytic_scene(AccelInstanceKind kind) {
  std::lock_guard lock{_analytic_mutex};
  void *&scene = _analytic_scenes[uint32_t(kind) - 1];
  if (!scene) {
    scene = new_analytic_scene(embree(_embree), uint32_t(kind));
    check_embree(embree(_embree), "accel build (analytic shapes)");
  }
  return scene;
}

void CpuDevice::release_analytic_scenes() noexcept {
  for (void *&scene : _analytic_scenes)
    if (scene) {
      rtcReleaseScene(scene_of(scene));
      scene = nullptr;
    }
}

void *create_embree_device() {
  RTCDevice device = rtcNewDevice(nullptr);
  if (!device)
    throw RuntimeError("cannot create the Embree device (error " +
                       std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
  return device;
}

void release_embree_device(void *device) noexcept {
  if (device)
    rtcReleaseDevice(embree(device));
}

CpuMesh::~CpuMesh() {
  if (geometry)
    rtcReleaseGeometry(geometry_of(geometry));
  if (scene)
    rtcReleaseScene(scene_of(scene));
}

CpuAccel::~CpuAccel() {
  for (void *geometry : geometries)
    if (geometry)
      rtcReleaseGeometry(geometry_of(geometry));
  if (scene)
    rtcReleaseScene(scene_of(scene));
}

luisa::cpu::AccelDescriptor CpuAccel::descriptor() const noexcept {
  return {scene, transforms.data(), flags.data(), uint32_t(flags.size()),
          has_non_opaque ? 1u : 0u};
}

ResourceCreationInfo CpuDevice::create_mesh() {
  uint64_t handle = next_handle();
  _meshes.insert(handle, std::make_shared<CpuMesh>());
  return {handle, nullptr};
}

void CpuDevice::destroy_mesh(uint64_t handle) noexcept { _meshes.take(handle); }

ResourceCreationInfo CpuDevice::create_accel() {
  uint64_t handle = next_handle();
  _accels.insert(handle, std::make_shared<CpuAccel>());
  return {handle, nullptr};
}

void CpuDevice::destroy_accel(uint64_t handle) noexcept { _accels.take(handle); }

std::function<void()> CpuDevice::prepare_mesh_build(const MeshBuildCommand &command) {
  std::shared_ptr<CpuMesh> mesh = backend::find_or_throw(_meshes, command.mesh(), "mesh build", "mesh");
  auto vertices = backend::find_or_throw(_buffers, command.vertex_buffer(), "mesh build (vertices)", "buffer");
  auto triangles = backend::find_or_throw(_buffers, command.triangle_buffer(), "mesh build (triangles)", "buffer");
  backend::check_copy_range(vertices->size_bytes, command.vertex_offset(), command.vertex_size(),
                            "mesh build (vertices)");
  backend::check_copy_range(triangles->size_bytes, command.triangle_offset(),
                            command.triangle_size(), "mesh build (triangles)");
  backend::check_mesh_layout(command);
  RTCDevice device = embree(_embree);
  return [device, mesh, vertices, triangles, command = command] {
    size_t vertex_count = command.vertex_size() / command.vertex_stride();
    size_t triangle_count = command.triangle_size() / (3 * sizeof(uint32_t));
    const std::byte *vertex_data = vertices->data + command.vertex_offset();
    const auto *index_data =
        reinterpret_cast<const uint32_t *>(triangles->data + command.triangle_offset());
    backend::check_mesh_content(vertex_data, vertex_count, command.vertex_stride(),
                                index_data, triangle_count);
    std::lock_guard lock{mesh->mutex};
    // A refit keeps Embree's buffers, so both counts must be unchanged.
    bool refit = command.request() == AccelBuildRequest::PREFER_UPDATE && mesh->built &&
                 mesh->triangle_count == triangle_count &&
                 mesh->vertex_count == vertex_count && mesh->geometry;
    if (!refit) {
      if (mesh->geometry)
        rtcReleaseGeometry(geometry_of(mesh->geometry));
      if (mesh->scene)
        rtcReleaseScene(scene_of(mesh->scene));
      mesh->geometry = nullptr;
      RTCScene scene = rtcNewScene(device);
      rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
      mesh->scene = scene;
      if (triangle_count != 0) {
        RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
        // Embree reads 16 bytes per vertex; float4 slots keep that in bounds.
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                4 * sizeof(float), vertex_count);
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(uint32_t), triangle_count);
        rtcAttachGeometryByID(scene, geometry, 0);
        mesh->geometry = geometry;
      }
    }
    if (mesh->geometry) {
      RTCGeometry geometry = geometry_of(mesh->geometry);
      rtcSetGeometryBuildQuality(geometry, refit ? RTC_BUILD_QUALITY_REFIT
                                                 : RTC_BUILD_QUALITY_MEDIUM);
      auto *vertex_slots = static_cast<float *>(rtcGetGeometryBufferData(geometry, RTC_BUFFER_TYPE_VERTEX, 0));
      auto *index_slots = static_cast<uint32_t *>(rtcGetGeometryBufferData(geometry, RTC_BUFFER_TYPE_INDEX, 0));
      for (size_t v = 0; v < vertex_count; ++v) {
        std::memcpy(vertex_slots + 4 * v, vertex_data + v * command.vertex_stride(), 3 * sizeof(float));
        vertex_slots[4 * v + 3] = 0.0f;
      }
      std::memcpy(index_slots, index_data, triangle_count * 3 * sizeof(uint32_t));
      rtcUpdateGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0);
      rtcUpdateGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0);
      rtcCommitGeometry(geometry);
    }
    rtcCommitScene(scene_of(mesh->scene));
    check_embree(device, "mesh build");
    mesh->triangle_count = triangle_count;
    mesh->vertex_count = vertex_count;
    mesh->built = true;
  };
}

std::function<void()> CpuDevice::prepare_accel_build(const AccelBuildCommand &command) {
  std::shared_ptr<CpuAccel> accel = backend::find_or_throw(_accels, command.accel(), "accel build", "accel");
  // Per instance its mesh, or null and the scene of its analytic shape.
  std::vector<std::shared_ptr<CpuMesh>> meshes;
  std::vector<void *> analytic(command.instances().size(), nullptr);
  for (size_t i = 0; i < command.instances().size(); ++i) {
    const AccelInstance &instance = command.instances()[i];
    backend::check_instance_kind(instance, i);
    if (instance.kind != AccelInstanceKind::MESH) {
      backend::check_instance_transform(instance, i);
      analytic[i] = analytic_scene(instance.kind);
      meshes.push_back(nullptr);
      continue;
    }
    std::shared_ptr<CpuMesh> mesh = _meshes.find(instance.mesh);
    if (!mesh)
      throw RuntimeError("accel build: instance #" + std::to_string(i) +
                         " refers to a mesh that was destroyed or never created");
    backend::check_instance_transform(instance, i);
    meshes.push_back(std::move(mesh));
  }
  RTCDevice device = embree(_embree);
  return [device, accel, meshes = std::move(meshes), analytic = std::move(analytic),
          command = command] {
    const std::vector<AccelInstance> &instances = command.instances();
    for (size_t i = 0; i < meshes.size(); ++i)
      if (meshes[i] && !meshes[i]->built)
        throw RuntimeError("accel build: the mesh of instance #" + std::to_string(i) +
                           " was never built (build meshes before the accels that use them)");
    // Instance geometries keep their instanced scene: a refit needs the
    // same mesh or analytic shape at every index.
    bool refit = command.request() == AccelBuildRequest::PREFER_UPDATE && accel->scene &&
                 accel->meshes == meshes && accel->analytic == analytic;
    if (!refit) {
      for (void *geometry : accel->geometries)
        if (geometry)
          rtcReleaseGeometry(geometry_of(geometry));
      accel->geometries.assign(instances.size(), nullptr);
      if (accel->scene)
        rtcReleaseScene(scene_of(accel->scene));
      RTCScene scene = rtcNewScene(device);
      rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
      accel->scene = scene;
      accel->meshes = meshes;
      accel->analytic = analytic;
    }
    accel->transforms.resize(12 * instances.size());
    accel->flags.resize(instances.size());
    accel->has_non_opaque = false;
    for (size_t i = 0; i < instances.size(); ++i) {
      const AccelInstance &instance = instances[i];
      std::memcpy(accel->transforms.data() + 12 * i, instance.transform.data(), 12 * sizeof(float));
      accel->flags[i] = instance.opaque ? 1u : 0u;
      accel->has_non_opaque |= !instance.opaque;
      // Empty meshes and instances no ray can see stay out of the scene.
      bool visible = (analytic[i] || meshes[i]->triangle_count != 0) && instance.mask != 0;
      RTCGeometry geometry = geometry_of(accel->geometries[i]);
      if (!visible) {
        if (geometry) {
          rtcDetachGeometry(scene_of(accel->scene), unsigned(i));
          rtcReleaseGeometry(geometry);
          accel->geometries[i] = nullptr;
        }
        continue;
      }
      if (!geometry) {
        geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
        rtcSetGeometryInstancedScene(geometry, scene_of(analytic[i] ? analytic[i] : meshes[i]->scene));
        rtcAttachGeometryByID(scene_of(accel->scene), geometry, unsigned(i));
        accel->geometries[i] = geometry;
      }
      rtcSetGeometryTransform(geometry, 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, instance.transform.data());
      rtcSetGeometryMask(geometry, instance.mask);
      rtcCommitGeometry(geometry);
    }
    rtcCommitScene(scene_of(accel->scene));
    check_embree(device, "accel build");
  };
}

} // namespace luisa::compute::cpu

using luisa::cpu::AccelDescriptor;

extern "C" void luisa_cpu_trace_closest(const AccelDescriptor *accel, float ox, float oy,
                                        float oz, float dx, float dy, float dz, float t_min,
                                        float t_max, uint32_t mask, luisa::cpu::TraceHit *hit) {
  hit->instance = ~0u;
  if (!accel->scene || !(t_min <= t_max))
    return;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit query{};
  query.ray.org_x = ox;
  query.ray.org_y = oy;
  query.ray.org_z = oz;
  query.ray.dir_x = dx;
  query.ray.dir_y = dy;
  query.ray.dir_z = dz;
  query.ray.tnear = t_min;
  query.ray.tfar = t_max;
  query.ray.mask = mask;
  query.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  query.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(static_cast<RTCScene>(accel->scene), &context, &query);
  if (query.hit.geomID == RTC_INVALID_GEOMETRY_ID)
    return;
  hit->instance = query.hit.instID[0];
  hit->primitive = query.hit.primID;
  hit->u = query.hit.u;
  hit->v = query.hit.v;
  hit->t = query.ray.tfar;
}

extern "C" uint32_t luisa_cpu_trace_any(const AccelDescriptor *accel, float ox, float oy,
                                        float oz, float dx, float dy, float dz, float t_min,
                                        float t_max, uint32_t mask) {
  if (!accel->scene || !(t_min <= t_max))
    return 0;
  luisa::compute::cpu::OcclusionContext extended{};
  rtcInitIntersectContext(&extended.context);
  extended.accel = accel;
  if (accel->has_non_opaque)
    extended.context.filter = luisa::compute::cpu::skip_non_opaque;
  RTCRay ray{};
  ray.org_x = ox;
  ray.org_y = oy;
  ray.org_z = oz;
  ray.dir_x = dx;
  ray.dir_y = dy;
  ray.dir_z = dz;
  ray.tnear = t_min;
  ray.tfar = t_max;
  ray.mask = mask;
  rtcOccluded1(static_cast<RTCScene>(accel->scene), &extended.context, &ray);
  // Embree marks an occluded ray by setting tfar to -inf.
  return ray.tfar < 0.0f && std::isinf(ray.tfar) ? 1u : 0u;
}

extern "C" void luisa_cpu_instance_transform(luisa::cpu::ThreadContext *context,
                                             const AccelDescriptor *accel, uint32_t index,
                                             float *matrix, const char *site) {
  std::fill(matrix, matrix + 16, 0.0f);
  if (index >= accel->instance_count) {
    for (int i = 0; i < 4; ++i)
      matrix[5 * i] = 1.0f;
    return;
  }
  const float *rows = accel->transforms + 12 * size_t(index);
  for (int column = 0; column < 4; ++column)
    for (int row = 0; row < 3; ++row)
      matrix[4 * column + row] = rows[4 * row + column];
  matrix[15] = 1.0f;
}

//===- host_geometry.cpp - meshes and accels built on the host ------------===//

#include "host_geometry.h"
#include "geometry_checks.h"
#include "messages.h"

#include "luisa/runtime/error.h"

#include <stdexcept>

namespace luisa::compute::backend {

// The backend releases its buffers itself when it goes; only accels
// destroyed while it lives give theirs back.
HostGeometry::~HostGeometry() = default;

ResourceCreationInfo HostGeometry::create_mesh() {
  uint64_t handle = _next_handle();
  _meshes.insert(handle, std::make_shared<Mesh>());
  return {handle, nullptr};
}

void HostGeometry::destroy_mesh(uint64_t handle) noexcept { _meshes.take(handle); }

ResourceCreationInfo HostGeometry::create_accel() {
  uint64_t handle = _next_handle();
  _accels.insert(handle, std::make_shared<Accel>());
  return {handle, nullptr};
}

void HostGeometry::destroy_accel(uint64_t handle) noexcept {
  if (std::shared_ptr<Accel> accel = _accels.take(handle))
    if (accel->buffer != invalid_resource_handle)
      _device.destroy_buffer(accel->buffer);
}

bool HostGeometry::involved(CommandList &list) noexcept {
  for (auto &command : list.commands()) {
    if (command->tag() == Command::Tag::MESH_BUILD || command->tag() == Command::Tag::ACCEL_BUILD)
      return true;
    if (command->tag() == Command::Tag::SHADER_DISPATCH)
      for (const auto &arg : static_cast<ShaderDispatchCommand &>(*command).arguments())
        if (arg.tag == ShaderDispatchCommand::Argument::Tag::ACCEL)
          return true;
  }
  return false;
}

void HostGeometry::build_mesh(uint64_t stream, const MeshBuildCommand &command) {
  std::shared_ptr<Mesh> mesh = find_or_throw(_meshes, command.mesh(), "mesh build", "mesh");
  check_mesh_layout(command);
  // The geometry as the commands before this one left it.
  std::vector<std::byte> vertices(command.vertex_size());
  std::vector<uint32_t> indices(command.triangle_size() / sizeof(uint32_t));
  CommandList reads;
  if (!vertices.empty())
    reads << std::make_unique<BufferDownloadCommand>(command.vertex_buffer(), command.vertex_offset(),
                                                     vertices.size(), vertices.data());
  if (!indices.empty())
    reads << std::make_unique<BufferDownloadCommand>(command.triangle_buffer(),
                                                     command.triangle_offset(),
                                                     command.triangle_size(), indices.data());
  _run(stream, std::move(reads));
  _device.synchronize_stream(stream);

  MeshBuildInput input;
  input.vertices = vertices.data();
  input.vertex_stride = command.vertex_stride();
  input.vertex_count = vertices.size() / command.vertex_stride();
  input.indices = indices.data();
  input.triangle_count = indices.size() / 3;
  check_mesh_content(input.vertices, input.vertex_count, input.vertex_stride, input.indices,
                     input.triangle_count);
  std::lock_guard lock{mesh->mutex};
  try {
    if (command.request() == AccelBuildRequest::PREFER_UPDATE && mesh->built &&
        mesh->bvh.triangle_count() == input.triangle_count)
      mesh->bvh.refit(input);
    else
      mesh->bvh = HostMeshBvh::build(input);
  } catch (const std::invalid_argument &e) {
    throw RuntimeError(std::string("mesh build: ") + e.what());
  }
  mesh->built = true;
}

void HostGeometry::build_accel(const AccelBuildCommand &command, CommandList &pending) {
  std::shared_ptr<Accel> accel = find_or_throw(_accels, command.accel(), "accel build", "accel");
  std::vector<std::shared_ptr<Mesh>> meshes;
  std::vector<std::unique_lock<std::mutex>> locks;
  std::vector<HostInstance> instances;
  for (size_t i = 0; i < command.instances().size(); ++i) {
    const AccelInstance &instance = command.instances()[i];
    check_instance_kind(instance, i);
    if (instance.kind != AccelInstanceKind::MESH) {
      check_instance_transform(instance, i);
      instances.push_back({nullptr, instance.transform, instance.mask, instance.opaque,
                           uint32_t(instance.kind)});
      continue;
    }
    std::shared_ptr<Mesh> mesh = _meshes.find(instance.mesh);
    if (!mesh)
      throw RuntimeError("accel build: instance #" + std::to_string(i) +
                         " refers to a mesh that was destroyed or never created");
    check_instance_transform(instance, i);
    bool seen = false;
    for (const auto &m : meshes)
      seen |= m == mesh;
    if (!seen) {
      locks.emplace_back(mesh->mutex);
      meshes.push_back(mesh);
    }
    if (!mesh->built)
      throw RuntimeError("accel build: the mesh of instance #" + std::to_string(i) +
                         " was never built (build meshes before the accels that use them)");
    instances.push_back({&mesh->bvh, instance.transform, instance.mask, instance.opaque});
  }
  std::shared_ptr<std::vector<BvhWord>> words;
  try {
    words = std::make_shared<std::vector<BvhWord>>(flatten_accel(instances));
  } catch (const std::invalid_argument &e) {
    throw RuntimeError(std::string("accel build: ") + e.what());
  }
  std::lock_guard lock{accel->mutex};
  if (words->size() > accel->capacity) {
    // Commands already accepted keep the old buffer alive until they ran.
    if (accel->buffer != invalid_resource_handle)
      _device.destroy_buffer(accel->buffer);
    accel->capacity = words->size() + words->size() / 2;
    accel->buffer = _device.create_buffer(sizeof(BvhWord), accel->capacity).handle;
  }
  accel->size = words->size();
  pending << std::make_unique<BufferUploadCommand>(accel->buffer, 0, words->size() * sizeof(BvhWord),
                                                   words->data());
  // The words live until the list has run.
  pending.add_callback([words] {});
}

void HostGeometry::dispatch(uint64_t stream, CommandList &&list) {
  CommandList pending;
  for (auto &command : list.commands()) {
    switch (command->tag()) {
    case Command::Tag::MESH_BUILD:
      if (!pending.empty())
        _run(stream, pending.commit());
      build_mesh(stream, static_cast<const MeshBuildCommand &>(*command));
      break;
    case Command::Tag::ACCEL_BUILD:
      build_accel(static_cast<const AccelBuildCommand &>(*command), pending);
      break;
    case Command::Tag::SHADER_DISPATCH: {
      auto &dispatch = static_cast<ShaderDispatchCommand &>(*command);
      for (size_t i = 0; i < dispatch.arguments().size(); ++i) {
        const auto &arg = dispatch.arguments()[i];
        if (arg.tag != ShaderDispatchCommand::Argument::Tag::ACCEL)
          continue;
        std::shared_ptr<Accel> accel = _accels.find(arg.handle);
        std::string where = "kernel @" + dispatch.kernel_name() + ": argument #" + std::to_string(i);
        if (!accel)
          throw RuntimeError(where + " is an accel that was destroyed");
        std::lock_guard lock{accel->mutex};
        if (accel->buffer == invalid_resource_handle)
          throw RuntimeError(where + " is an accel that was never built");
        dispatch.bind_storage(i, accel->buffer, accel->capacity * sizeof(BvhWord),
                                    sizeof(BvhWord));
      }
      pending << std::move(command);
      break;
    }
    default:
      pending << std::move(command);
      break;
    }
  }
  for (auto &callback : list.callbacks())
    pending.add_callback(std::move(callback));
  if (!pending.empty())
    _run(stream, std::move(pending));
}

} // namespace luisa::compute::backend

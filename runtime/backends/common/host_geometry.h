//===- host_geometry.h - meshes and accels built on the host ----*- C++ -*-===//
//
// How OpenCL and Vulkan run mesh and accel builds: a mesh build downloads
// its vertex and triangle ranges (after the commands before it in the list
// have completed) and builds a binned-SAH BVH on the host (host_bvh.h); an
// accel build flattens its instances and their meshes' trees into one
// buffer of the backend, uploaded in the list's order. Dispatches get that
// buffer in place of the accel argument; their kernels were lowered to the
// DSL traversal (accel_traversal.h). A command list with mesh builds
// therefore runs in parts: the commands before each mesh build are
// submitted and waited for first.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/rhi/device_interface.h"
#include "host_bvh.h"
#include "resource_table.h"

#include <functional>
#include <memory>
#include <mutex>
#include <vector>

namespace luisa::compute::backend {

class HostGeometry {
public:
  /// `device` is the backend that owns this (it holds the accel buffers);
  /// `run` submits a list without builds on a stream; `next_handle` hands
  /// out the backend's resource handles.
  using Run = std::function<void(uint64_t stream, CommandList &&list)>;
  HostGeometry(DeviceInterface &device, Run run, std::function<uint64_t()> next_handle)
      : _device{device}, _run{std::move(run)}, _next_handle{std::move(next_handle)} {}
  ~HostGeometry();
  HostGeometry(const HostGeometry &) = delete;
  HostGeometry &operator=(const HostGeometry &) = delete;

  /// What the backend's DeviceInterface methods of the same names do.
  [[nodiscard]] ResourceCreationInfo create_mesh();
  void destroy_mesh(uint64_t handle) noexcept;
  [[nodiscard]] ResourceCreationInfo create_accel();
  void destroy_accel(uint64_t handle) noexcept;
  /// Runs `list` on `stream`: builds on the host, everything else through
  /// `run`, in the list's order.
  void dispatch(uint64_t stream, CommandList &&list);
  /// Whether the list has anything this class must see (builds or accel
  /// arguments); other lists go to the backend directly.
  [[nodiscard]] static bool involved(CommandList &list) noexcept;

private:
  struct Mesh {
    std::mutex mutex;
    HostMeshBvh bvh;
    bool built = false;
  };
  struct Accel {
    std::mutex mutex;
    /// The backend buffer of the flattened words and its capacity in words.
    uint64_t buffer = invalid_resource_handle;
    size_t capacity = 0;
    size_t size = 0;
  };

  void build_mesh(uint64_t stream, const MeshBuildCommand &command);
  void build_accel(const AccelBuildCommand &command, CommandList &pending);

  DeviceInterface &_device;
  Run _run;
  std::function<uint64_t()> _next_handle;
  ResourceTable<Mesh> _meshes;
  ResourceTable<Accel> _accels;
};

} // namespace luisa::compute::backend

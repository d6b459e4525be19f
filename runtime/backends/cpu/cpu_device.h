//===- cpu_device.h - the CPU backend ---------------------------*- C++ -*-===//
//
// Kernels are compiled by codegen/cpu and ORC LLJIT; a dispatch runs its
// blocks in parallel on a oneTBB thread pool (every core); a kernel with
// barriers runs each block's threads as fibers (Boost.Context) that switch at
// every barrier. Each stream has a worker thread that runs its command lists
// in order, each list layer by layer (rhi/command_scheduler.h) with the
// commands of a layer in parallel on the pool; streams run concurrently.
// Resources are reference-counted, so a command that was accepted keeps what
// it uses alive until it has run.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/codegen/cpu/ABI.h"
#include "luisa/codegen/cpu/CpuCodegen.h"
#include "luisa/runtime/rhi/device_interface.h"
#include "luisa/runtime/shader_cache.h"
#include "../common/bindless_heap.h"
#include "../common/resource_table.h"

#include <array>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

namespace llvm {
class TargetMachine;
} // namespace llvm

namespace llvm::orc {
class LLJIT;
class JITDylib;
} // namespace llvm::orc

namespace luisa::compute {
class Context;
} // namespace luisa::compute

namespace luisa::compute::cpu {

struct CpuBuffer {
  std::byte *data = nullptr;
  size_t size_bytes = 0;
  size_t element_stride = 0;
  ~CpuBuffer();
};

struct CpuTexture {
  std::byte *data = nullptr;
  PixelStorage storage;
  uint32_t dimension;
  uint32_t size[3];
  [[nodiscard]] size_t size_bytes() const noexcept;
  ~CpuTexture();
};

/// A mesh: an Embree scene of one triangle geometry (robust mode), holding
/// its own copy of the vertices and indices (a build is a snapshot).
struct CpuMesh {
  std::mutex mutex;
  void *scene = nullptr;     // RTCScene
  void *geometry = nullptr;  // RTCGeometry
  size_t triangle_count = 0;
  size_t vertex_count = 0;
  bool built = false;
  ~CpuMesh();
};

/// An accel: the top-level Embree scene over instance geometries, and what
/// kernels read besides (transforms, flags) in the AccelDescriptor layout.
struct CpuAccel {
  void *scene = nullptr;  // RTCScene
  std::vector<void *> geometries;  // RTCGeometry per instance (null: not attached)
  /// Per instance: its mesh (null for an analytic shape) and the scene of
  /// its analytic shape (null for a mesh), as attached.
  std::vector<std::shared_ptr<CpuMesh>> meshes;
  std::vector<void *> analytic;
  std::vector<float> transforms;
  std::vector<uint32_t> flags;
  bool has_non_opaque = false;
  [[nodiscard]] luisa::cpu::AccelDescriptor descriptor() const noexcept;
  ~CpuAccel();
};

struct CpuShader {
  luisa::cpu::KernelInfo info;
  /// How the kernel uses each argument (the IR's usage analysis).
  std::vector<ResourceUsage> usage;
  /// The kernel's symbol and where it was defined, for error messages.
  std::string display_name;
  luisa::cpu::BlockRangeEntry block_entry = nullptr;
  luisa::cpu::ThreadEntry thread_entry = nullptr;
  /// The shader's machine code, released with the shader.
  llvm::orc::LLJIT *jit = nullptr;
  llvm::orc::JITDylib *library = nullptr;
  ~CpuShader();
};

/// What a running dispatch shares with the kernel runtime functions (through
/// ThreadContext::dispatch): where its arguments are, for error reports.
struct DispatchState {
  const CpuShader *shader = nullptr;
  const std::byte *arguments = nullptr;
  /// Which arguments are bound to captured resources.
  std::vector<bool> captured;
  std::vector<std::string> argument_sizes;
  std::atomic<uint64_t> errors{0};
  std::mutex mutex;
  std::string first_error;

  void report(std::string message);
  /// Names the kernel argument whose descriptor is at `descriptor`.
  [[nodiscard]] std::string describe_argument(const void *descriptor) const;
};

class CpuStream {
public:
  explicit CpuStream(const StreamOption &option);
  ~CpuStream();
  [[nodiscard]] bool reorder() const noexcept { return _reorder; }
  void enqueue(std::vector<std::function<void()>> jobs);
  void synchronize();

private:
  void run();

  bool _reorder;
  std::mutex _mutex;
  std::condition_variable _work, _idle;
  std::deque<std::function<void()>> _queue;
  size_t _running = 0;
  bool _stop = false;
  std::exception_ptr _error;
  std::thread _worker;
};

/// A timeline: signals raise the value, waits block until it is reached.
struct CpuEvent {
  std::mutex mutex;
  std::condition_variable reached;
  uint64_t value = 0;
  void signal(uint64_t target);
  void wait(uint64_t target);
};

class CpuDevice final : public DeviceInterface {
public:
  CpuDevice();
  ~CpuDevice() noexcept override;

  std::string_view backend_name() const noexcept override { return "cpu"; }

  BufferCreationInfo create_buffer(size_t element_stride,
                                   size_t element_count) override;
  void destroy_buffer(uint64_t handle) noexcept override;
  ResourceCreationInfo create_texture(PixelStorage storage, uint32_t dimension,
                                      uint32_t width, uint32_t height,
                                      uint32_t depth) override;
  void destroy_texture(uint64_t handle) noexcept override;
  ResourceCreationInfo create_bindless_array(size_t size) override {
    return _bindless->create(size);
  }
  void destroy_bindless_array(uint64_t handle) noexcept override { _bindless->destroy(handle); }
  ResourceCreationInfo create_mesh() override;
  void destroy_mesh(uint64_t handle) noexcept override;
  ResourceCreationInfo create_accel() override;
  void destroy_accel(uint64_t handle) noexcept override;
  ResourceCreationInfo create_stream(const StreamOption &option) override;
  void destroy_stream(uint64_t handle) noexcept override;
  void dispatch(uint64_t stream, CommandList &&list) override;
  void synchronize_stream(uint64_t stream) override;
  ResourceCreationInfo create_event() override;
  void destroy_event(uint64_t handle) noexcept override;
  void signal_event(uint64_t event, uint64_t stream, uint64_t value) override;
  void wait_event(uint64_t event, uint64_t stream, uint64_t value) override;
  void synchronize_event(uint64_t event, uint64_t value) override;
  bool is_event_completed(uint64_t event, uint64_t value) override;
  ResourceCreationInfo create_shader(const ShaderModule &module,
                                     const ShaderOption &option) override;
  void destroy_shader(uint64_t handle) noexcept override;
  std::vector<ResourceUsage> shader_argument_usage(uint64_t handle) const override;
  /// "shader_cache.loaded" (shaders whose object code came from the
  /// on-disk cache), "shader_cache.corrupted" (damaged entries rebuilt).
  std::vector<std::pair<std::string, uint64_t>> statistics() const override {
    return {{"shader_cache.loaded", _objects_loaded.load()},
            {"shader_cache.corrupted", _disk_cache->corrupted()},
            {"scheduler.commands", _scheduled_commands.load()},
            {"scheduler.layers", _scheduled_layers.load()}};
  }

private:
  std::function<void()> prepare(Command &command);
  std::function<void()> prepare_dispatch(ShaderDispatchCommand &command);
  std::function<void()> prepare_mesh_build(const MeshBuildCommand &command);
  std::function<void()> prepare_accel_build(const AccelBuildCommand &command);
  /// The Embree scene (RTCScene) of an analytic shape, made on first use.
  void *analytic_scene(AccelInstanceKind kind);
  void release_analytic_scenes() noexcept;

  uint64_t next_handle() noexcept { return _next_handle.fetch_add(1); }
  /// Bindless arrays as packed heaps (bindless_heap.h).
  /// Buffer slots hold the buffers' host addresses (kernels read in place).
  std::unique_ptr<backend::BindlessHeaps> _bindless = std::make_unique<backend::BindlessHeaps>(
      *this, [this] { return next_handle(); },
      [this](uint64_t resource) { return _buffers.find(resource) || _textures.find(resource); },
      [this](uint64_t buffer) -> uint64_t {
        std::shared_ptr<CpuBuffer> b = _buffers.find(buffer);
        return b ? reinterpret_cast<uintptr_t>(b->data) : 0;
      });

  /// Commands and layers of every list dispatched (statistics()).
  std::atomic<uint64_t> _scheduled_commands{0}, _scheduled_layers{0};

  std::atomic<uint64_t> _next_handle{1};
  // Declared before the tables: shaders release their code from it.
  std::mutex _jit_mutex;
  std::unique_ptr<llvm::orc::LLJIT> _jit;
  std::unique_ptr<llvm::TargetMachine> _target_machine;
  std::string _target_description;
  uint64_t _library_counter = 0;
  /// Object code of compiled kernels (ShaderCache::default_directory()/cpu).
  std::unique_ptr<ShaderCache> _disk_cache;
  std::atomic<uint64_t> _objects_loaded{0};

  /// The Embree device (RTCDevice) every mesh and accel is built on.
  void *_embree = nullptr;
  /// One scene per analytic shape (AccelInstanceKind - 1), shared by every
  /// accel of the device.
  std::mutex _analytic_mutex;
  std::array<void *, 3> _analytic_scenes{};
  backend::ResourceTable<CpuBuffer> _buffers;
  backend::ResourceTable<CpuMesh> _meshes;
  backend::ResourceTable<CpuAccel> _accels;
  backend::ResourceTable<CpuTexture> _textures;
  backend::ResourceTable<CpuStream> _streams;
  backend::ResourceTable<CpuShader> _shaders;
  backend::ResourceTable<CpuEvent> _events;
};

/// The Embree device of a CpuDevice (cpu_accel.cpp).
void *create_embree_device();
void release_embree_device(void *device) noexcept;

/// Runs the blocks [begin, end) of a kernel with barriers.
void run_blocks_with_barriers(const CpuShader &shader, const void *arguments,
                              const luisa::cpu::LaunchConfig &launch,
                              uint32_t begin, uint32_t end);

} // namespace luisa::compute::cpu

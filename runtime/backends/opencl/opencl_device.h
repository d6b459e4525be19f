//===- opencl_device.h - the OpenCL backend ---------------------*- C++ -*-===//
//
// Kernels are printed as OpenCL C 1.2 by codegen/opencl and built by the
// platform's compiler (clBuildProgram); built programs are cached in memory.
// Buffers are cl_mem buffers; images and volumes are cl_mem buffers of
// tightly packed texels that kernels address themselves (the codegen's ABI,
// luisa/codegen/opencl/OpenCLCodegen.h). Each stream is an out-of-order
// command queue, its commands ordered by event wait lists between dependency
// layers, plus a worker thread that waits for each command list to complete,
// then releases what the list used and runs its host callbacks. Resources
// are reference-counted, so a command that was accepted keeps what it uses
// alive until it has completed. See docs/runtime.md, "OpenCL backend".
//
// No MLIR header here: only opencl_compiler.cpp sees the IR and the codegen.
//
//===----------------------------------------------------------------------===//

#pragma once

#ifndef CL_TARGET_OPENCL_VERSION
#define CL_TARGET_OPENCL_VERSION 120
#endif
#include <CL/cl.h>

#include "luisa/runtime/rhi/device_interface.h"
#include "luisa/runtime/shader_cache.h"
#include "../common/bindless_heap.h"
#include "../common/host_geometry.h"
#include "../common/resource_table.h"

#include <array>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

namespace luisa::compute {
class Context;
} // namespace luisa::compute

namespace luisa::compute::opencl {

/// The name of an OpenCL error code ("CL_OUT_OF_RESOURCES").
[[nodiscard]] std::string error_name(cl_int code);

/// Throws a RuntimeError "<what>: <call> failed with <CODE> (<n>)" unless
/// `code` is CL_SUCCESS.
void check(cl_int code, const char *call, const std::string &what = {});

/// The build log of a failed clBuildProgram, then, for each `file:line:col`
/// the log references, the line(s) of `source` it stands for (through the
/// `#line` directives of the source, when the file is a DSL file).
[[nodiscard]] std::string describe_build_log(const std::string &log,
                                             const std::string &source);

/// PoCL caches compiled kernels under $POCL_CACHE_DIR, else ~/.cache/pocl.
/// When POCL_CACHE_DIR is unset (or empty) and LUISA_CACHE_DIR is set, sets
/// POCL_CACHE_DIR to $LUISA_CACHE_DIR/pocl. Called before the first OpenCL
/// call of create_device (PoCL reads it once, when it initialises).
void configure_pocl_cache();

/// One OpenCL platform's device, as device selection lists it.
struct DeviceEntry {
  cl_platform_id platform = nullptr;
  cl_device_id device = nullptr;
  cl_device_type type = 0;
  /// "platform name / device name"
  std::string name;
};

/// Every device of every platform, platforms and devices in the order the
/// ICD loader reports them.
[[nodiscard]] std::vector<DeviceEntry> enumerate_devices();

/// The device `request` names (an index into enumerate_devices() or a
/// case-insensitive substring of its name), else the first GPU, else the
/// first device. `source` says where the request came from (the Context
/// option opencl.device or LUISA_OPENCL_DEVICE) in errors. Throws
/// RuntimeError, listing the devices, when nothing matches.
[[nodiscard]] DeviceEntry select_device(const std::vector<DeviceEntry> &devices,
                                        const char *request,
                                        const std::string &source = "LUISA_OPENCL_DEVICE");

struct OclBuffer {
  cl_mem memory = nullptr;
  /// The size users see; a zero-size buffer still owns a small cl_mem.
  size_t size_bytes = 0;
  size_t element_stride = 0;
  ~OclBuffer();
};

struct OclTexture {
  cl_mem memory = nullptr;
  PixelStorage storage = PixelStorage::BYTE4;
  uint32_t dimension = 2;
  uint32_t size[3] = {1, 1, 1};
  [[nodiscard]] size_t size_bytes() const noexcept;
  ~OclTexture();
};

/// What the backend needs of the codegen's KernelInfo (a copy, so that this
/// header needs no MLIR).
struct OclArgument {
  enum class Kind { Value, Buffer, Image, Volume };
  Kind kind = Kind::Value;
  uint64_t size = 0;
  uint64_t element_stride = 0;
  unsigned pixel_kind = 0;
  unsigned first_parameter = 0;
};

struct OclShader {
  /// "@symbol (defined at file:line)", for error messages.
  std::string display_name;
  std::string entry_name;
  std::array<uint32_t, 3> block_size{1, 1, 1};
  bool uses_barrier = false;
  std::vector<OclArgument> arguments;
  /// How the kernel uses each argument (the IR's usage analysis).
  std::vector<ResourceUsage> usage;
  unsigned dispatch_size_parameter = 0;
  /// With bounds checks (ShaderOption::bounds_checks): the `luisa_errors`
  /// parameter, bound to an ErrorRecord buffer per dispatch, and the
  /// "file:line:col" of each checked access (the record's site ids).
  std::optional<unsigned> errors_parameter;
  std::vector<std::string> sites;
  cl_program program = nullptr;
  cl_kernel kernel = nullptr;
  /// clSetKernelArg + clEnqueueNDRangeKernel must not interleave across
  /// threads on one cl_kernel.
  std::mutex mutex;
  ~OclShader();
};

/// The small cl_mem buffers that bounds-checked dispatches record their
/// errors in (luisa/codegen/opencl/ABI.h, ErrorRecord): created zeroed, and
/// reused while a dispatch leaves them zero (so no fill is needed).
class ErrorRecordPool {
public:
  explicit ErrorRecordPool(cl_context context) : _context{context} {}
  ~ErrorRecordPool();
  ErrorRecordPool(const ErrorRecordPool &) = delete;
  ErrorRecordPool &operator=(const ErrorRecordPool &) = delete;
  /// A zeroed record; throws RuntimeError when it cannot be created.
  cl_mem acquire();
  /// Returns `memory` to the pool when it is still all zero, else releases it.
  void release(cl_mem memory, bool zero);
  /// Releases the pooled buffers.
  void clear();

private:
  cl_context _context;
  std::mutex _mutex;
  std::vector<cl_mem> _free;
};

/// The events an enqueued command waits for (OpenCL's event wait list).
struct WaitList {
  cl_uint count = 0;
  const cl_event *events = nullptr;
};

/// A stream: an out-of-order command queue (in order where the device has
/// none) and a worker thread that completes each command list (waits for it,
/// releases what it used, runs its callbacks) in order. A list's commands
/// are enqueued layer by layer (rhi/command_scheduler.h), each command
/// waiting for the events of the layer before; the first layer waits for
/// the last layer of the list before, for the callbacks before it (a user
/// event) and for the events the stream waits on.
class OclStream {
public:
  OclStream(cl_context context, cl_device_id device, const StreamOption &option);
  ~OclStream();

  [[nodiscard]] bool reorder() const noexcept { return _reorder; }

  /// One command, ready to be enqueued: it enqueues itself on `queue`
  /// after the events of `wait` and returns its event.
  struct Enqueue {
    std::string what;
    std::function<cl_event(cl_command_queue queue, WaitList wait)> run;
    std::vector<std::shared_ptr<void>> keep_alive;
    /// Run by the stream's worker once the command's event completed
    /// without error (null: nothing to do); what it throws becomes the
    /// stream's error, rethrown by the next synchronize().
    std::function<void()> completed;
  };

  /// Enqueues the commands in the layers of `schedule`, then the callbacks
  /// after them; throws if an OpenCL enqueue call fails (what was enqueued
  /// before still completes).
  void submit(std::vector<Enqueue> commands, const CommandSchedule &schedule,
              std::vector<std::function<void()>> callbacks);
  void synchronize();
  /// A marker after everything submitted so far (the caller owns it).
  [[nodiscard]] cl_event enqueue_marker();
  /// What is submitted later waits for `event` (retained here).
  void wait_for(cl_event event);

private:
  /// What the worker completes: a list's events and callbacks.
  struct Pending {
    std::string what;
    cl_event event = nullptr;
    std::function<void()> completed;
  };
  struct Completion {
    std::vector<Pending> events;
    std::vector<std::shared_ptr<void>> keep_alive;
    std::vector<std::function<void()>> callbacks;
    /// Set once the callbacks have run; the next list waits for it.
    cl_event gate = nullptr;
  };

  void run();
  void complete(Completion &completion);
  /// Replaces the events the next command waits for (releasing the old).
  void set_tail(std::vector<cl_event> events);

  bool _reorder;
  cl_context _context;
  cl_command_queue _command_queue = nullptr;
  /// Serialises submissions, so that lists keep their order.
  std::mutex _submit_mutex;
  /// The events the next submitted command waits for (one reference each):
  /// the last layer, the callbacks' gate, waited-for events.
  std::vector<cl_event> _tail;

  std::mutex _mutex;
  std::condition_variable _work, _idle;
  std::deque<Completion> _lists;
  size_t _running = 0;
  bool _stop = false;
  std::exception_ptr _error;
  std::thread _worker;
};

/// A timeline event: the marker of each signal not yet known to be complete.
struct OclEvent {
  std::mutex mutex;
  uint64_t completed = 0;
  std::map<uint64_t, cl_event> signals;
  /// Moves completed signals into `completed` (mutex held).
  void refresh();
  ~OclEvent();
};

class OclDevice final : public DeviceInterface {
public:
  explicit OclDevice(const DeviceEntry &entry);
  ~OclDevice() noexcept override;

  std::string_view backend_name() const noexcept override { return "opencl"; }

  BufferCreationInfo create_buffer(size_t element_stride,
                                   size_t element_count) override;
  void destroy_buffer(uint64_t handle) noexcept override;
  ResourceCreationInfo create_texture(PixelStorage storage, uint32_t dimension,
                                      uint32_t width, uint32_t height,
                                      uint32_t depth) override;
  void destroy_texture(uint64_t handle) noexcept override;
  /// Bindless arrays are packed heaps (bindless_heap.h).
  ResourceCreationInfo create_bindless_array(size_t size) override {
    return _bindless->create(size);
  }
  void destroy_bindless_array(uint64_t handle) noexcept override { _bindless->destroy(handle); }
  /// Meshes and accels are built on the host (host_geometry.h).
  ResourceCreationInfo create_mesh() override { return _geometry->create_mesh(); }
  void destroy_mesh(uint64_t handle) noexcept override { _geometry->destroy_mesh(handle); }
  ResourceCreationInfo create_accel() override { return _geometry->create_accel(); }
  void destroy_accel(uint64_t handle) noexcept override { _geometry->destroy_accel(handle); }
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

  /// "platform name / device name"
  [[nodiscard]] const std::string &device_name() const noexcept {
    return _name;
  }
  /// The built program for (source, options), from the cache or built now;
  /// the caller owns the returned reference. A build failure is a
  /// RuntimeError naming `kernel_name`, with the build log and the lines of
  /// `source` it references.
  cl_program build_program(const std::string &source,
                           const std::string &options,
                           const std::string &kernel_name);
  /// How many programs loaded from the on-disk cache (counted in
  /// programs_built too).
  [[nodiscard]] size_t programs_loaded() const noexcept { return _programs_loaded.load(); }
  [[nodiscard]] const ShaderCache &disk_cache() const noexcept { return *_disk_cache; }
  std::vector<std::pair<std::string, uint64_t>> statistics() const override {
    return {{"shader_cache.loaded", _programs_loaded.load()},
            {"shader_cache.corrupted", _disk_cache->corrupted()},
            {"scheduler.commands", _scheduled_commands.load()},
            {"scheduler.layers", _scheduled_layers.load()}};
  }
  /// How many programs were built, from source or from a cached binary
  /// (not served from the in-memory cache).
  [[nodiscard]] size_t programs_built() const noexcept {
    return _programs_built.load();
  }

private:
  OclStream::Enqueue prepare(Command &command);
  OclStream::Enqueue prepare_dispatch(ShaderDispatchCommand &command);
  /// A zero-filled cl_mem of `bytes` bytes (at least 1).
  cl_mem allocate(size_t bytes, const char *what);

  uint64_t next_handle() noexcept { return _next_handle.fetch_add(1); }
  /// A list without builds or accel arguments, validated and queued.
  void dispatch_now(uint64_t stream, CommandList &&list);
  std::unique_ptr<backend::BindlessHeaps> _bindless =
      std::make_unique<backend::BindlessHeaps>(
          *this, [this] { return next_handle(); },
          [this](uint64_t resource) { return _buffers.find(resource) || _textures.find(resource); });
  std::unique_ptr<backend::HostGeometry> _geometry = std::make_unique<backend::HostGeometry>(
      *this, [this](uint64_t stream, CommandList &&list) { dispatch_now(stream, std::move(list)); },
      [this] { return next_handle(); });

  /// Commands and layers of every list dispatched (statistics()).
  std::atomic<uint64_t> _scheduled_commands{0}, _scheduled_layers{0};

  std::string _name;
  cl_platform_id _platform = nullptr;
  cl_device_id _device = nullptr;
  cl_context _context = nullptr;
  /// For zero-filling new resources.
  cl_command_queue _fill_queue = nullptr;
  std::mutex _fill_mutex;
  size_t _max_work_group_size = 0;
  cl_ulong _local_memory_size = 0;
  std::array<size_t, 3> _max_work_item_sizes{};

  std::atomic<uint64_t> _next_handle{1};

  std::mutex _cache_mutex;
  /// (device name, options, source) -> built program (one reference held).
  std::map<std::string, cl_program> _program_cache;
  std::atomic<size_t> _programs_built{0};
  std::atomic<size_t> _programs_loaded{0};
  /// Program binaries on disk (ShaderCache::default_directory()/opencl),
  /// keyed by device, driver version, build options and source.
  std::unique_ptr<ShaderCache> _disk_cache;
  std::string _driver_version;

  std::shared_ptr<ErrorRecordPool> _error_records;

  backend::ResourceTable<OclBuffer> _buffers;
  backend::ResourceTable<OclTexture> _textures;
  backend::ResourceTable<OclStream> _streams;
  backend::ResourceTable<OclShader> _shaders;
  backend::ResourceTable<OclEvent> _events;
};

} // namespace luisa::compute::opencl

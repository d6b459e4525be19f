//===- device_interface.h - what a backend implements -----------*- C++ -*-===//
//
// The handle-based interface every backend implements (LuisaRender paper,
// section 5). Resources are 64-bit handles; commands reach the device in
// command lists. Errors are RuntimeErrors: bad commands are rejected when the
// list is dispatched, failures while it runs surface at the stream's next
// synchronize().
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/rhi/command.h"
#include "luisa/runtime/rhi/command_scheduler.h"

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace luisa::compute {

struct BufferCreationInfo {
  uint64_t handle = invalid_resource_handle;
  void *native_handle = nullptr;
  size_t element_stride = 0;
  size_t total_size_bytes = 0;
};

struct ResourceCreationInfo {
  uint64_t handle = invalid_resource_handle;
  void *native_handle = nullptr;
};

/// A resource a kernel uses without taking it as a parameter
/// (`buffer->read(i)` in the DSL). Its kernel has one more argument per
/// captured resource, after the declared ones, which every dispatch binds
/// to this resource.
struct CapturedResource {
  enum class Tag : uint8_t { BUFFER, IMAGE, VOLUME, ACCEL, BINDLESS };
  Tag tag = Tag::BUFFER;
  uint64_t handle = invalid_resource_handle;
  /// Buffers: the captured view's byte range and element stride.
  size_t offset_bytes = 0;
  size_t size_bytes = 0;
  size_t stride = 0;

  [[nodiscard]] bool operator==(const CapturedResource &) const noexcept = default;
};

/// A kernel to compile: the module holding it (MLIR bytecode of the luisa
/// dialect, with every callable it calls), its symbol and the resources it
/// captures.
struct ShaderModule {
  std::string kernel_symbol;
  uint32_t dimension = 1;
  std::string bytecode;
  std::vector<CapturedResource> captures;
};

/// The tags a kernel's Polymorphic dispatches over `interface` can take,
/// when the host knows (the materials a scene uses): devirtualization
/// removes the other cases (docs/passes.md).
struct ShaderTagSet {
  std::string interface;
  std::vector<uint32_t> tags;
};

struct ShaderOption {
  /// Fast-math code generation (reassociation, no NaN/Inf guarantees).
  bool fast_math = false;
  /// Check buffer indices and image coordinates at run time and report
  /// accesses out of range as errors (every backend).
  bool bounds_checks = true;
  /// Backend optimization level, 0 to 3.
  uint32_t opt_level = 3;
  /// The IR passes run before code generation (docs/passes.md): "default",
  /// "fast-compile", "none" or a textual pass pipeline. The environment
  /// variable LUISA_PIPELINE, when set, overrides it (for differential
  /// testing).
  std::string pipeline = "default";
  /// Specialization of the kernel's polymorphic dispatches.
  std::vector<ShaderTagSet> tag_sets;
};

struct StreamOption {
  /// Run each command list in dependency layers (rhi/command_scheduler.h),
  /// independent commands concurrently; false runs them strictly in order.
  bool reorder = command_reordering_default();
};

class DeviceInterface {
public:
  virtual ~DeviceInterface() noexcept = default;

  [[nodiscard]] virtual std::string_view backend_name() const noexcept = 0;

  [[nodiscard]] virtual BufferCreationInfo create_buffer(size_t element_stride,
                                                         size_t element_count) = 0;
  virtual void destroy_buffer(uint64_t handle) noexcept = 0;

  /// A 2D (depth 1) or 3D texture.
  [[nodiscard]] virtual ResourceCreationInfo
  create_texture(PixelStorage storage, uint32_t dimension, uint32_t width,
                 uint32_t height, uint32_t depth) = 0;
  virtual void destroy_texture(uint64_t handle) noexcept = 0;

  /// A mesh (bottom-level acceleration structure) and an accel (top-level,
  /// over mesh instances): empty until a MeshBuildCommand or
  /// AccelBuildCommand builds them in a stream.
  [[nodiscard]] virtual ResourceCreationInfo create_mesh() = 0;
  virtual void destroy_mesh(uint64_t handle) noexcept = 0;
  [[nodiscard]] virtual ResourceCreationInfo create_accel() = 0;
  virtual void destroy_accel(uint64_t handle) noexcept = 0;

  /// A bindless array of `size` slots, all empty (bindless.h).
  [[nodiscard]] virtual ResourceCreationInfo create_bindless_array(size_t size) = 0;
  virtual void destroy_bindless_array(uint64_t handle) noexcept = 0;

  /// Streams of one device run concurrently; within a stream, command lists
  /// run in order, each list's commands in dependency layers.
  [[nodiscard]] virtual ResourceCreationInfo create_stream(const StreamOption &option) = 0;
  /// Waits for what the stream has queued, then destroys it.
  virtual void destroy_stream(uint64_t handle) noexcept = 0;
  /// Validates the list and queues it on the stream; throws RuntimeError for
  /// a bad command (nothing of the list runs then).
  virtual void dispatch(uint64_t stream, CommandList &&list) = 0;
  /// Waits for everything queued on the stream; rethrows the first error a
  /// command raised while running.
  virtual void synchronize_stream(uint64_t stream) = 0;

  /// Events order streams: a timeline value that only grows. Signalling
  /// `value` on a stream sets the event to it once everything queued before
  /// on that stream has completed (its callbacks included); waiting for
  /// `value` on a stream holds back what is queued after until the event
  /// has reached it.
  [[nodiscard]] virtual ResourceCreationInfo create_event() = 0;
  virtual void destroy_event(uint64_t handle) noexcept = 0;
  virtual void signal_event(uint64_t event, uint64_t stream, uint64_t value) = 0;
  virtual void wait_event(uint64_t event, uint64_t stream, uint64_t value) = 0;
  /// Blocks the host until the event has reached `value`.
  virtual void synchronize_event(uint64_t event, uint64_t value) = 0;
  [[nodiscard]] virtual bool is_event_completed(uint64_t event, uint64_t value) = 0;

  /// Compiles a kernel; throws RuntimeError when the module is invalid or
  /// uses what the backend cannot run.
  [[nodiscard]] virtual ResourceCreationInfo
  create_shader(const ShaderModule &module, const ShaderOption &option) = 0;
  /// How the kernel of a shader uses each of its arguments (NONE for
  /// values), in argument order; empty when the backend does not know.
  [[nodiscard]] virtual std::vector<ResourceUsage>
  shader_argument_usage(uint64_t shader) const {
    (void)shader;
    return {};
  }
  /// Counters a backend keeps, for tests and tools; empty when it keeps
  /// none. "shader_cache.loaded": shaders whose compiled code came from the
  /// on-disk shader cache; "shader_cache.corrupted": damaged entries
  /// rebuilt; "scheduler.commands" and "scheduler.layers": the commands and
  /// dependency layers of every command list dispatched so far.
  [[nodiscard]] virtual std::vector<std::pair<std::string, uint64_t>> statistics() const {
    return {};
  }
  virtual void destroy_shader(uint64_t handle) noexcept = 0;
};

} // namespace luisa::compute

//===- vulkan_device.h - the Vulkan backend ---------------------*- C++ -*-===//
//
// Kernels are emitted as SPIR-V by codegen/spirv (the kernel ABI is in
// luisa/codegen/spirv/SpirvCodegen.h) and built into compute pipelines,
// with a VkPipelineCache kept in the ShaderCache. Buffers and images are
// sub-allocated from big VkDeviceMemory blocks (MemoryAllocator); host
// copies go through host-visible staging buffers. Each stream has a worker
// thread that records and submits its command lists in order, one command
// buffer per segment of a list with a pipeline barrier only between
// dependency layers (rhi/command_scheduler.h), all submissions of a stream
// chained by its timeline semaphore; the worker does the host side of
// uploads and downloads between segments, releases what a list used and
// runs its callbacks. Events are timeline semaphores. See docs/runtime.md,
// "Vulkan backend".
//
// No MLIR header here: only vulkan_compiler.cpp sees the IR and the codegen.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <vulkan/vulkan.h>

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
#include <utility>
#include <vector>

namespace luisa::compute {
class Context;
} // namespace luisa::compute

namespace luisa::compute::vulkan {

/// The name of a VkResult ("VK_ERROR_OUT_OF_DEVICE_MEMORY").
[[nodiscard]] std::string result_name(VkResult result);

/// Throws a RuntimeError "<what>: <call> failed with <NAME> (<n>)" unless
/// `result` is VK_SUCCESS.
void check(VkResult result, const char *call, const std::string &what = {});

/// Mesa's drivers cache compiled shaders under $MESA_SHADER_CACHE_DIR, else
/// ~/.cache/mesa_shader_cache. When MESA_SHADER_CACHE_DIR is unset (or
/// empty) and LUISA_CACHE_DIR is set, sets it to $LUISA_CACHE_DIR/mesa.
/// Called before the first Vulkan call of create_device.
void configure_mesa_cache();

/// One physical device, as device selection lists it.
struct DeviceEntry {
  VkPhysicalDevice device = VK_NULL_HANDLE;
  VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
  std::string name;
  uint32_t api_version = 0;
};

/// "discrete", "integrated", "virtual", "cpu" or "other".
[[nodiscard]] const char *device_type_name(VkPhysicalDeviceType type);

/// The device `request` names: an index into `devices`, a device type
/// (cpu, integrated, discrete, virtual; the first of that type) or a
/// case-insensitive part of its name; without a request the first discrete
/// GPU, else integrated, virtual, cpu. `source` names where the request came
/// from in errors. Throws RuntimeError, listing the devices, when nothing
/// matches.
[[nodiscard]] DeviceEntry select_device(const std::vector<DeviceEntry> &devices,
                                        const char *request,
                                        const std::string &source = "LUISA_VULKAN_DEVICE");

/// The optional device features kernels may need (KernelInfo::capabilities).
struct Features {
  bool int8 = false, int16 = false, int64 = false, int64_atomics = false;
  bool float16 = false, float64 = false;
  bool storage8 = false, storage16 = false;
  /// Buffers have device addresses: bindless buffer slots hold them.
  bool buffer_device_address = false;
};

/// The capabilities of `capabilities` ("Int8", "Float64", ...) that a device
/// with `features` lacks, each with the feature it misses, comma separated;
/// empty when it has them all.
[[nodiscard]] std::string missing_capabilities(const Features &features,
                                               const std::vector<std::string> &capabilities);

/// A VkInstance, with the validation layer when LUISA_VULKAN_VALIDATION=1
/// asks for it and it is installed.
class Instance {
public:
  Instance();
  ~Instance();
  Instance(const Instance &) = delete;
  Instance &operator=(const Instance &) = delete;
  [[nodiscard]] VkInstance handle() const noexcept { return _instance; }
  [[nodiscard]] bool validation() const noexcept { return _messenger != VK_NULL_HANDLE; }
  /// Validation messages of severity warning or error seen so far.
  [[nodiscard]] uint64_t validation_messages() const noexcept { return _messages.load(); }
  [[nodiscard]] std::vector<DeviceEntry> enumerate_devices() const;

private:
  static VKAPI_ATTR VkBool32 VKAPI_CALL
  on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
             VkDebugUtilsMessageTypeFlagsEXT types,
             const VkDebugUtilsMessengerCallbackDataEXT *data, void *user);
  VkInstance _instance = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT _messenger = VK_NULL_HANDLE;
  std::atomic<uint64_t> _messages{0};
};

class MemoryAllocator;

/// A range of one VkDeviceMemory block.
struct Allocation {
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceSize offset = 0, size = 0;
  /// Host-visible memory: the mapped address of `offset`.
  std::byte *mapped = nullptr;
  uint32_t pool = 0;
  void *block = nullptr;
};

/// Sub-allocates big VkDeviceMemory blocks per memory type (and per linear
/// or optimal tiling, so that bufferImageGranularity never matters):
/// first fit in each block's free ranges, neighbours merged on free, empty
/// blocks released. Requests above half a block get a block of their own.
/// Host-visible blocks stay mapped. Thread-safe.
class MemoryAllocator {
public:
  /// With `device_addresses`, buffer memory is allocated so that buffers
  /// may have device addresses.
  MemoryAllocator(VkDevice device, VkPhysicalDevice physical, bool device_addresses,
                  VkDeviceSize block_size = VkDeviceSize{64} << 20);
  ~MemoryAllocator();
  MemoryAllocator(const MemoryAllocator &) = delete;
  MemoryAllocator &operator=(const MemoryAllocator &) = delete;

  /// Memory for `requirements` of a type with the `required` properties,
  /// preferring one with `preferred` too; throws RuntimeError naming `what`.
  [[nodiscard]] Allocation allocate(const VkMemoryRequirements &requirements,
                                    VkMemoryPropertyFlags required,
                                    VkMemoryPropertyFlags preferred, bool linear,
                                    const std::string &what);
  void free(const Allocation &allocation) noexcept;

  [[nodiscard]] uint64_t blocks() const;
  [[nodiscard]] uint64_t allocations() const;

private:
  struct Block {
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkDeviceSize size = 0;
    std::byte *mapped = nullptr;
    /// offset -> size of each free range.
    std::map<VkDeviceSize, VkDeviceSize> free;
    uint64_t used = 0;
    bool dedicated = false;
  };
  struct Pool {
    uint32_t type = 0;
    bool linear = true;
    std::vector<std::unique_ptr<Block>> blocks;
  };
  Block *new_block(Pool &pool, VkDeviceSize size, bool dedicated, const std::string &what);
  void release(Pool &pool, Block *block) noexcept;

  VkDevice _device;
  bool _device_addresses;
  VkPhysicalDeviceMemoryProperties _properties{};
  VkDeviceSize _block_size;
  mutable std::mutex _mutex;
  std::vector<Pool> _pools;
  uint64_t _allocations = 0;
};

/// A queue and the mutex vkQueueSubmit needs (streams may share a queue).
struct Queue {
  VkQueue queue = VK_NULL_HANDLE;
  std::mutex mutex;
};

/// The logical device and what everything created on it shares; resources
/// hold it, so it outlives them.
struct Core {
  std::shared_ptr<Instance> instance;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  std::string name;
  /// The driver's name and version ("Mesa 22.3.6"), for cache keys.
  std::string driver;
  std::array<uint8_t, VK_UUID_SIZE> pipeline_cache_uuid{};
  VkPhysicalDeviceProperties properties{};
  Features features;
  uint32_t queue_family = 0;
  std::vector<std::unique_ptr<Queue>> queues;
  /// vkQueueWaitIdle on every queue, each under its mutex.
  void wait_queues_idle();
  std::unique_ptr<MemoryAllocator> allocator;

  /// For short work done at once (zero-filling new resources).
  std::mutex immediate_mutex;
  VkCommandPool immediate_pool = VK_NULL_HANDLE;
  VkFence immediate_fence = VK_NULL_HANDLE;

  Core() = default;
  Core(const Core &) = delete;
  Core &operator=(const Core &) = delete;
  ~Core();

  /// Records `record` into a command buffer, submits it and waits.
  void immediate(const std::function<void(VkCommandBuffer)> &record,
                 const std::string &what);
  /// Submits on `queue` under its mutex.
  VkResult submit(Queue &queue, const VkSubmitInfo &info, VkFence fence);
};

/// A VkBuffer with its memory: device buffers, staging buffers, argument
/// buffers.
struct VulkanBuffer {
  std::shared_ptr<Core> core;
  VkBuffer buffer = VK_NULL_HANDLE;
  Allocation memory;
  /// The size users see; the VkBuffer has at least 16 bytes, a multiple of 4.
  size_t size_bytes = 0;
  VkDeviceSize allocated_bytes = 0;
  size_t element_stride = 0;
  /// Where kernels find it (bufferDeviceAddress; else 0).
  VkDeviceAddress device_address = 0;
  ~VulkanBuffer();
};

/// A buffer of `bytes` with `usage`; host-visible (mapped) when `host` is
/// set, else device-local where the device has such memory.
[[nodiscard]] std::shared_ptr<VulkanBuffer>
create_vulkan_buffer(const std::shared_ptr<Core> &core, size_t bytes,
                     VkBufferUsageFlags usage, bool host, const std::string &what);

struct VulkanTexture {
  std::shared_ptr<Core> core;
  VkImage image = VK_NULL_HANDLE;
  Allocation memory;
  PixelStorage storage = PixelStorage::BYTE4;
  uint32_t dimension = 2;
  uint32_t size[3] = {1, 1, 1};
  /// Storage-image views per texel kind (0 float, 1 int, 2 uint); null
  /// where the storage has no such view or the device cannot store it.
  std::array<VkImageView, 3> views{};
  /// The format of each view, for messages.
  std::array<VkFormat, 3> formats{};
  /// The storage's _UINT view as a sampled image: what kernels read the raw
  /// texels through (SpirvCodegen.h, rawBinding).
  VkImageView raw_view = VK_NULL_HANDLE;
  [[nodiscard]] size_t size_bytes() const noexcept;
  ~VulkanTexture();
};

/// The format of a view of `storage` read as texel kind `kind` (0 float:
/// UNORM or SFLOAT; 1 int: SINT; 2 uint: UINT), VK_FORMAT_UNDEFINED where
/// the storage has none.
[[nodiscard]] VkFormat texture_format(PixelStorage storage, unsigned kind);

/// What the backend needs of the codegen's KernelInfo (a copy, so that this
/// header needs no MLIR).
struct VulkanArgument {
  enum class Kind { Value, Buffer, Image, Volume };
  Kind kind = Kind::Value;
  uint64_t size = 0;
  uint64_t alignment = 1;
  uint64_t element_stride = 0;
  unsigned pixel_kind = 0;
  uint32_t offset = 0;
  uint32_t binding = 0;
  /// Float images: the binding of the uint view the kernel reads unorm
  /// storage through (0: none).
  uint32_t raw_binding = 0;
};

struct VulkanKernelInfo {
  std::string name;
  std::array<uint32_t, 3> block_size{1, 1, 1};
  bool uses_barrier = false;
  std::vector<VulkanArgument> arguments;
  uint32_t argument_buffer_size = 16;
  uint64_t shared_memory_bytes = 0;
  std::vector<std::string> capabilities;
  /// With bounds checks: the binding of the error record (0: none) and the
  /// access sites it indexes (SpirvCodegen.h).
  uint32_t errors_binding = 0;
  std::vector<std::string> sites;
};

struct VulkanShader {
  std::shared_ptr<Core> core;
  /// "@symbol (defined at file:line)", for error messages.
  std::string display_name;
  VulkanKernelInfo info;
  /// How the kernel uses each argument (the IR's usage analysis).
  std::vector<ResourceUsage> usage;
  uint32_t buffer_bindings = 0, image_bindings = 0, sampled_bindings = 0;
  VkShaderModule module = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  VkPipelineLayout pipeline_layout = VK_NULL_HANDLE;
  VkPipeline pipeline = VK_NULL_HANDLE;
  ~VulkanShader();
};

/// A timeline event: a timeline semaphore, and the values whose signals
/// were queued and submitted (waits on the device are only submitted after
/// the signal they wait for, so that no queue ever waits for a signal
/// queued behind it).
struct VulkanEvent {
  std::shared_ptr<Core> core;
  VkSemaphore semaphore = VK_NULL_HANDLE;
  std::mutex mutex;
  std::condition_variable submitted_changed;
  /// The highest value a signal was queued (signal_event) or submitted for.
  uint64_t requested = 0, submitted = 0;
  ~VulkanEvent();
  /// Blocks until a signal of at least `value` was submitted.
  void wait_submitted(uint64_t value);
};

/// Hands out the descriptor sets of one command buffer from a pool sized
/// for them; the pool goes with the command buffer.
class DescriptorAllocator {
public:
  DescriptorAllocator(VkDevice device, uint32_t sets, uint32_t buffers, uint32_t images,
                      uint32_t sampled);
  ~DescriptorAllocator();
  DescriptorAllocator(const DescriptorAllocator &) = delete;
  DescriptorAllocator &operator=(const DescriptorAllocator &) = delete;
  [[nodiscard]] VkDescriptorSet allocate(VkDescriptorSetLayout layout, const std::string &what);
  [[nodiscard]] VkDescriptorPool release() noexcept { return std::exchange(_pool, VK_NULL_HANDLE); }

private:
  VkDevice _device;
  VkDescriptorPool _pool = VK_NULL_HANDLE;
};

/// One validated command, ready to be recorded.
struct VulkanCommand {
  std::string what;
  /// Uploads: host bytes copied into `staging` just before the command's
  /// command buffer is submitted (in stream order, so after earlier
  /// downloads and callbacks wrote them).
  const void *upload_source = nullptr;
  /// Downloads: `staging` copied to host memory once the command completed.
  void *download_target = nullptr;
  size_t host_bytes = 0;
  std::shared_ptr<VulkanBuffer> staging;
  /// Records the command; descriptor sets come from `descriptors` (null
  /// when no command of the segment needs one).
  std::function<void(VkCommandBuffer, DescriptorAllocator *descriptors)> record;
  /// Dispatches: the descriptors of its set.
  uint32_t descriptor_sets = 0, descriptor_buffers = 0, descriptor_images = 0,
           descriptor_sampled = 0;
  std::vector<std::shared_ptr<void>> keep_alive;
  /// Run once the command completed (a bounds-check record read back);
  /// what it throws is the stream's error.
  std::function<void()> completed;
};

/// Counters of what the streams did (statistics()).
struct StreamCounters {
  std::atomic<uint64_t> submissions{0}, barriers{0};
};

/// A stream: a worker thread that executes what is queued on it in order,
/// on one of the device's queues. A command list is split into segments
/// after each dependency layer that downloads to the host; each segment is
/// one command buffer with a global memory barrier between its layers, one
/// submission that waits for the stream's previous one (its timeline
/// semaphore). The worker copies upload bytes into staging before it
/// submits a segment, waits for a segment that downloads and copies the
/// bytes out, and waits for a list with callbacks before it runs them, so
/// what comes later sees what the callbacks did.
class VulkanStream {
public:
  VulkanStream(std::shared_ptr<Core> core, Queue &queue, const StreamOption &option,
               std::shared_ptr<StreamCounters> counters);
  ~VulkanStream();

  [[nodiscard]] bool reorder() const noexcept { return _reorder; }

  void submit(std::vector<VulkanCommand> commands, CommandSchedule schedule,
              std::vector<std::function<void()>> callbacks);
  void signal(std::shared_ptr<VulkanEvent> event, uint64_t value);
  void wait(std::shared_ptr<VulkanEvent> event, uint64_t value);
  /// Waits for everything queued; rethrows the first error since the last
  /// synchronize().
  void synchronize();

private:
  struct Job {
    enum class Kind { LIST, SIGNAL, WAIT } kind = Kind::LIST;
    std::vector<VulkanCommand> commands;
    CommandSchedule schedule;
    std::vector<std::function<void()>> callbacks;
    std::shared_ptr<VulkanEvent> event;
    uint64_t value = 0;
  };
  /// What a submission holds until it completed.
  struct InFlight {
    uint64_t value = 0;
    VkCommandBuffer command_buffer = VK_NULL_HANDLE;
    VkDescriptorPool descriptor_pool = VK_NULL_HANDLE;
    std::vector<std::shared_ptr<void>> keep_alive;
    /// The completion hooks of its commands.
    std::vector<std::function<void()>> completed;
  };

  void push(Job job);
  void run();
  void execute(Job &job);
  void execute_list(Job &job);
  /// Submits `command_buffer` (may be null) after the stream's previous
  /// submission, also waiting for `wait`/`signalling` the given semaphore
  /// values; returns the stream's timeline value it signals.
  uint64_t submit_chained(VkCommandBuffer command_buffer,
                          const std::vector<std::pair<VkSemaphore, uint64_t>> &wait,
                          const std::vector<std::pair<VkSemaphore, uint64_t>> &signal,
                          const std::string &what);
  /// Blocks until the stream's timeline reached `value`.
  void wait_value(uint64_t value, const std::string &what);
  /// Releases what completed submissions held (all of it with `all`, after
  /// waiting).
  void retire(bool all);
  void record_error(std::exception_ptr error);

  std::shared_ptr<Core> _core;
  Queue &_queue;
  bool _reorder;
  std::shared_ptr<StreamCounters> _counters;
  VkSemaphore _timeline = VK_NULL_HANDLE;
  /// The timeline value of the last submission (worker only).
  uint64_t _value = 0;
  VkCommandPool _command_pool = VK_NULL_HANDLE;
  std::deque<InFlight> _in_flight;

  std::mutex _mutex;
  std::condition_variable _work, _idle;
  std::deque<Job> _jobs;
  bool _busy = false;
  bool _stop = false;
  std::exception_ptr _error;
  std::thread _worker;
};

class VulkanDevice final : public DeviceInterface {
public:
  VulkanDevice(std::shared_ptr<Instance> instance, const DeviceEntry &entry);
  ~VulkanDevice() noexcept override;

  std::string_view backend_name() const noexcept override { return "vulkan"; }

  BufferCreationInfo create_buffer(size_t element_stride, size_t element_count) override;
  void destroy_buffer(uint64_t handle) noexcept override;
  ResourceCreationInfo create_texture(PixelStorage storage, uint32_t dimension,
                                      uint32_t width, uint32_t height,
                                      uint32_t depth) override;
  void destroy_texture(uint64_t handle) noexcept override;
  /// Bindless arrays are packed heaps, buffers in place where they have
  /// device addresses (bindless_heap.h).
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
  std::vector<std::pair<std::string, uint64_t>> statistics() const override;

  /// A shader from a SPIR-V binary and the code generator's description of
  /// its kernel (what create_shader does after the code generator; public
  /// for tests). `options` is part of the pipeline cache key. Throws
  /// RuntimeError naming `display_name` when the device lacks a capability
  /// the kernel needs, its block or shared memory exceeds the device's
  /// limits, or a Vulkan call fails.
  ResourceCreationInfo create_shader_from_spirv(const std::vector<uint32_t> &spirv,
                                                const VulkanKernelInfo &info,
                                                const std::string &display_name,
                                                std::vector<ResourceUsage> usage,
                                                const std::string &options);

  [[nodiscard]] const std::string &device_name() const noexcept { return _core->name; }
  [[nodiscard]] const Core &core() const noexcept { return *_core; }
  [[nodiscard]] const ShaderCache &disk_cache() const noexcept { return *_disk_cache; }
  /// Pretends the device lacks features (LUISA_VULKAN_DISABLE_FEATURES, for
  /// tests of capability checks).
  void disable_features(const std::string &list);

private:
  struct ArgumentArena;
  VulkanCommand prepare(Command &command, const std::shared_ptr<ArgumentArena> &arena);
  VulkanCommand prepare_dispatch(ShaderDispatchCommand &command,
                                 const std::shared_ptr<ArgumentArena> &arena);
  /// The VkPipelineCache data for `key`: from memory, the disk cache, or
  /// empty.
  std::string pipeline_cache_data(const std::string &key, bool &loaded);

  uint64_t next_handle() noexcept { return _next_handle.fetch_add(1); }
  /// A list without builds or accel arguments, validated and queued.
  void dispatch_now(uint64_t stream, CommandList &&list);
  /// Whether a buffer or texture handle names a live one (bindless slots).
  [[nodiscard]] bool alive(uint64_t resource) const {
    return _buffers.find(resource) || _textures.find(resource);
  }
  std::unique_ptr<backend::BindlessHeaps> _bindless =
      std::make_unique<backend::BindlessHeaps>(*this, [this] { return next_handle(); },
                                               [this](uint64_t resource) { return alive(resource); });
  std::unique_ptr<backend::HostGeometry> _geometry = std::make_unique<backend::HostGeometry>(
      *this, [this](uint64_t stream, CommandList &&list) { dispatch_now(stream, std::move(list)); },
      [this] { return next_handle(); });

  std::shared_ptr<Core> _core;
  std::shared_ptr<StreamCounters> _counters = std::make_shared<StreamCounters>();
  std::atomic<uint64_t> _scheduled_commands{0}, _scheduled_layers{0};
  std::atomic<uint64_t> _pipelines_loaded{0};
  std::atomic<uint64_t> _next_handle{1};
  std::atomic<size_t> _next_queue{0};

  /// Pipeline cache data on disk (ShaderCache::default_directory()/vulkan)
  /// and, once loaded or created, in memory.
  std::unique_ptr<ShaderCache> _disk_cache;
  std::mutex _cache_mutex;
  std::map<std::string, std::string> _pipeline_caches;

  backend::ResourceTable<VulkanBuffer> _buffers;
  backend::ResourceTable<VulkanTexture> _textures;
  backend::ResourceTable<VulkanStream> _streams;
  backend::ResourceTable<VulkanShader> _shaders;
  backend::ResourceTable<VulkanEvent> _events;
};

} // namespace luisa::compute::vulkan

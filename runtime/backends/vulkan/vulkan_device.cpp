//===- vulkan_device.cpp - devices, memory, resources, streams ------------===//

#include "vulkan_device.h"
#include "../common/messages.h"

#include "../common/bounds_record.h"

// Vulkan structures are initialised by their sType alone.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"

#include "luisa/runtime/context.h"
#include "luisa/runtime/error.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <utility>

namespace luisa::compute::vulkan {

using backend::range_text;
using backend::size_text;
using backend::storage_matches;

//===----------------------------------------------------------------------===//
// Errors
//===----------------------------------------------------------------------===//

std::string result_name(VkResult result) {
  switch (result) {
#define LUISA_VK_RESULT(name) \
  case name:                  \
    return #name;
    LUISA_VK_RESULT(VK_SUCCESS)
    LUISA_VK_RESULT(VK_NOT_READY)
    LUISA_VK_RESULT(VK_TIMEOUT)
    LUISA_VK_RESULT(VK_EVENT_SET)
    LUISA_VK_RESULT(VK_EVENT_RESET)
    LUISA_VK_RESULT(VK_INCOMPLETE)
    LUISA_VK_RESULT(VK_ERROR_OUT_OF_HOST_MEMORY)
    LUISA_VK_RESULT(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    LUISA_VK_RESULT(VK_ERROR_INITIALIZATION_FAILED)
    LUISA_VK_RESULT(VK_ERROR_DEVICE_LOST)
    LUISA_VK_RESULT(VK_ERROR_MEMORY_MAP_FAILED)
    LUISA_VK_RESULT(VK_ERROR_LAYER_NOT_PRESENT)
    LUISA_VK_RESULT(VK_ERROR_EXTENSION_NOT_PRESENT)
    LUISA_VK_RESULT(VK_ERROR_FEATURE_NOT_PRESENT)
    LUISA_VK_RESULT(VK_ERROR_INCOMPATIBLE_DRIVER)
    LUISA_VK_RESULT(VK_ERROR_TOO_MANY_OBJECTS)
    LUISA_VK_RESULT(VK_ERROR_FORMAT_NOT_SUPPORTED)
    LUISA_VK_RESULT(VK_ERROR_FRAGMENTED_POOL)
    LUISA_VK_RESULT(VK_ERROR_UNKNOWN)
    LUISA_VK_RESULT(VK_ERROR_OUT_OF_POOL_MEMORY)
    LUISA_VK_RESULT(VK_ERROR_INVALID_EXTERNAL_HANDLE)
    LUISA_VK_RESULT(VK_ERROR_FRAGMENTATION)
    LUISA_VK_RESULT(VK_ERROR_INVALID_OPAQUE_CAPTURE_ADDRESS)
    LUISA_VK_RESULT(VK_PIPELINE_COMPILE_REQUIRED)
    LUISA_VK_RESULT(VK_ERROR_VALIDATION_FAILED_EXT)
    LUISA_VK_RESULT(VK_ERROR_INVALID_SHADER_NV)
#undef LUISA_VK_RESULT
  default:
    return "VkResult " + std::to_string(int(result));
  }
}

void check(VkResult result, const char *call, const std::string &what) {
  if (result == VK_SUCCESS)
    return;
  std::string message = what.empty() ? "" : what + ": ";
  message += std::string(call) + " failed with " + result_name(result) + " (" +
             std::to_string(int(result)) + ")";
  throw RuntimeError(message);
}

void configure_mesa_cache() {
  const char *mesa = std::getenv("MESA_SHADER_CACHE_DIR");
  if (mesa && *mesa)
    return;
  const char *luisa = std::getenv("LUISA_CACHE_DIR");
  if (luisa && *luisa)
    setenv("MESA_SHADER_CACHE_DIR", (std::string(luisa) + "/mesa").c_str(), 1);
}

namespace {

std::string lowercase(std::string s) {
  for (char &c : s)
    c = char(std::tolower((unsigned char)c));
  return s;
}

std::string trimmed(std::string s) {
  while (!s.empty() && std::isspace((unsigned char)s.back()))
    s.pop_back();
  size_t start = 0;
  while (start < s.size() && std::isspace((unsigned char)s[start]))
    ++start;
  return s.substr(start);
}

std::string device_list(const std::vector<DeviceEntry> &devices) {
  std::string list;
  for (size_t i = 0; i < devices.size(); ++i)
    list += "\n  #" + std::to_string(i) + ": " + devices[i].name + " (" +
            device_type_name(devices[i].type) + ")";
  return list;
}

const char *kind_name(VulkanArgument::Kind kind) {
  switch (kind) {
  case VulkanArgument::Kind::Value:
    return "a value";
  case VulkanArgument::Kind::Buffer:
    return "a buffer";
  case VulkanArgument::Kind::Image:
    return "an image";
  case VulkanArgument::Kind::Volume:
    return "a volume";
  }
  return "an argument";
}

int type_rank(VkPhysicalDeviceType type) {
  switch (type) {
  case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
    return 0;
  case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
    return 1;
  case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
    return 2;
  case VK_PHYSICAL_DEVICE_TYPE_CPU:
    return 3;
  default:
    return 4;
  }
}

/// A full memory dependency between whatever came before and after.
void memory_barrier(VkCommandBuffer cb, VkPipelineStageFlags src_stages,
                    VkAccessFlags src, VkPipelineStageFlags dst_stages, VkAccessFlags dst) {
  VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  barrier.srcAccessMask = src;
  barrier.dstAccessMask = dst;
  vkCmdPipelineBarrier(cb, src_stages, dst_stages, 0, 1, &barrier, 0, nullptr, 0,
                       nullptr);
}

constexpr VkPipelineStageFlags work_stages =
    VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
constexpr VkAccessFlags work_writes =
    VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
constexpr VkAccessFlags work_accesses =
    VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT |
    VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;

} // namespace

const char *device_type_name(VkPhysicalDeviceType type) {
  switch (type) {
  case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
    return "discrete";
  case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
    return "integrated";
  case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
    return "virtual";
  case VK_PHYSICAL_DEVICE_TYPE_CPU:
    return "cpu";
  default:
    return "other";
  }
}

//===----------------------------------------------------------------------===//
// Device selection and features
//===----------------------------------------------------------------------===//

DeviceEntry select_device(const std::vector<DeviceEntry> &devices, const char *request,
                          const std::string &source) {
  if (devices.empty())
    throw RuntimeError("no Vulkan device found: the Vulkan loader reports no "
                       "physical device (is an ICD installed in "
                       "/usr/share/vulkan/icd.d, e.g. mesa-vulkan-drivers?)");
  std::string wanted = request ? trimmed(request) : "";
  if (wanted.empty()) {
    // Vulkan 1.2 devices first (the backend needs it), then by type.
    const DeviceEntry *best = nullptr;
    auto rank = [](const DeviceEntry &e) {
      return std::pair{e.api_version < VK_API_VERSION_1_2, type_rank(e.type)};
    };
    for (const DeviceEntry &entry : devices)
      if (!best || rank(entry) < rank(*best))
        best = &entry;
    return *best;
  }
  bool is_index = std::all_of(wanted.begin(), wanted.end(),
                              [](char c) { return std::isdigit((unsigned char)c); });
  if (is_index) {
    size_t index = wanted.size() > 9 ? SIZE_MAX : std::stoul(wanted);
    if (index < devices.size())
      return devices[index];
    throw RuntimeError(source + "=" + wanted + " is not a device index: there are " +
                       std::to_string(devices.size()) +
                       " Vulkan devices:" + device_list(devices));
  }
  std::string needle = lowercase(wanted);
  for (const char *type : {"discrete", "integrated", "virtual", "cpu"})
    if (needle == type) {
      for (const DeviceEntry &entry : devices)
        if (needle == device_type_name(entry.type))
          return entry;
      throw RuntimeError(source + "='" + wanted + "': there is no " + type +
                         " Vulkan device; the devices are:" + device_list(devices));
    }
  for (const DeviceEntry &entry : devices)
    if (lowercase(entry.name).find(needle) != std::string::npos)
      return entry;
  throw RuntimeError(source + "='" + wanted +
                     "' matches no Vulkan device (give an index, a type: cpu, "
                     "integrated, discrete, virtual, or a part of the name); the "
                     "devices are:" +
                     device_list(devices));
}

std::string missing_capabilities(const Features &f,
                                 const std::vector<std::string> &capabilities) {
  std::string missing;
  auto need = [&](const std::string &capability, bool ok, const char *feature) {
    if (!ok)
      missing += (missing.empty() ? "" : ", ") + capability + " (" + feature + ")";
  };
  for (const std::string &c : capabilities) {
    if (c == "Int8")
      need(c, f.int8 && f.storage8, "shaderInt8 and storageBuffer8BitAccess");
    else if (c == "Int16")
      need(c, f.int16 && f.storage16, "shaderInt16 and storageBuffer16BitAccess");
    else if (c == "Float16")
      need(c, f.float16 && f.storage16, "shaderFloat16 and storageBuffer16BitAccess");
    else if (c == "Int64")
      need(c, f.int64, "shaderInt64");
    else if (c == "Float64")
      need(c, f.float64, "shaderFloat64");
    else if (c == "Int64Atomics")
      need(c, f.int64 && f.int64_atomics, "shaderInt64 and shaderBufferInt64Atomics");
    else if (c == "PhysicalStorageBufferAddresses")
      need(c, f.buffer_device_address, "bufferDeviceAddress");
  }
  return missing;
}

//===----------------------------------------------------------------------===//
// Instance
//===----------------------------------------------------------------------===//

VKAPI_ATTR VkBool32 VKAPI_CALL
Instance::on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                     VkDebugUtilsMessageTypeFlagsEXT, const VkDebugUtilsMessengerCallbackDataEXT *data,
                     void *user) {
  if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    ++static_cast<Instance *>(user)->_messages;
    std::fprintf(stderr, "luisa: vulkan validation: %s\n",
                 data && data->pMessage ? data->pMessage : "(no message)");
  }
  return VK_FALSE;
}

Instance::Instance() {
  std::vector<const char *> layers, extensions;
  const char *validation = std::getenv("LUISA_VULKAN_VALIDATION");
  bool want_validation = validation && std::strcmp(validation, "1") == 0;
  if (want_validation) {
    uint32_t count = 0;
    vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> available(count);
    vkEnumerateInstanceLayerProperties(&count, available.data());
    bool found = std::any_of(available.begin(), available.end(), [](const auto &l) {
      return std::strcmp(l.layerName, "VK_LAYER_KHRONOS_validation") == 0;
    });
    if (found) {
      layers.push_back("VK_LAYER_KHRONOS_validation");
      extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    } else {
      want_validation = false;
      std::fprintf(stderr, "luisa: LUISA_VULKAN_VALIDATION=1, but the layer "
                           "VK_LAYER_KHRONOS_validation is not installed (Debian "
                           "package vulkan-validationlayers); running without it\n");
    }
  }
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "luisa";
  app.pEngineName = "luisa";
  app.apiVersion = VK_API_VERSION_1_2;
  VkInstanceCreateInfo info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  info.pApplicationInfo = &app;
  info.enabledLayerCount = uint32_t(layers.size());
  info.ppEnabledLayerNames = layers.data();
  info.enabledExtensionCount = uint32_t(extensions.size());
  info.ppEnabledExtensionNames = extensions.data();
  check(vkCreateInstance(&info, nullptr, &_instance), "vkCreateInstance",
        "creating the Vulkan instance");
  if (want_validation) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(_instance, "vkCreateDebugUtilsMessengerEXT"));
    VkDebugUtilsMessengerCreateInfoEXT messenger{
        VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    messenger.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                                VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    messenger.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                            VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                            VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    messenger.pfnUserCallback = &Instance::on_message;
    messenger.pUserData = this;
    if (create)
      create(_instance, &messenger, nullptr, &_messenger);
  }
}

Instance::~Instance() {
  if (_messenger) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(_instance, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy)
      destroy(_instance, _messenger, nullptr);
  }
  if (_instance)
    vkDestroyInstance(_instance, nullptr);
}

std::vector<DeviceEntry> Instance::enumerate_devices() const {
  uint32_t count = 0;
  check(vkEnumeratePhysicalDevices(_instance, &count, nullptr),
        "vkEnumeratePhysicalDevices", "enumerating Vulkan devices");
  std::vector<VkPhysicalDevice> physical(count);
  VkResult result = vkEnumeratePhysicalDevices(_instance, &count, physical.data());
  if (result != VK_INCOMPLETE)
    check(result, "vkEnumeratePhysicalDevices", "enumerating Vulkan devices");
  std::vector<DeviceEntry> entries;
  for (uint32_t i = 0; i < count; ++i) {
    VkPhysicalDeviceProperties properties{};
    vkGetPhysicalDeviceProperties(physical[i], &properties);
    entries.push_back({physical[i], properties.deviceType, properties.deviceName,
                       properties.apiVersion});
  }
  return entries;
}

//===----------------------------------------------------------------------===//
// Memory
//===----------------------------------------------------------------------===//

MemoryAllocator::MemoryAllocator(VkDevice device, VkPhysicalDevice physical,
                                 bool device_addresses, VkDeviceSize block_size)
    : _device{device}, _device_addresses{device_addresses}, _block_size{block_size} {
  vkGetPhysicalDeviceMemoryProperties(physical, &_properties);
}

MemoryAllocator::~MemoryAllocator() {
  for (Pool &pool : _pools)
    for (auto &block : pool.blocks)
      vkFreeMemory(_device, block->memory, nullptr);
}

MemoryAllocator::Block *MemoryAllocator::new_block(Pool &pool, VkDeviceSize size,
                                                   bool dedicated, const std::string &what) {
  VkMemoryAllocateInfo info{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  info.allocationSize = size;
  info.memoryTypeIndex = pool.type;
  // Buffers (linear pools) may have device addresses.
  VkMemoryAllocateFlagsInfo flags{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_FLAGS_INFO};
  flags.flags = VK_MEMORY_ALLOCATE_DEVICE_ADDRESS_BIT;
  if (_device_addresses && pool.linear)
    info.pNext = &flags;
  auto block = std::make_unique<Block>();
  block->size = size;
  block->dedicated = dedicated;
  check(vkAllocateMemory(_device, &info, nullptr, &block->memory), "vkAllocateMemory",
        "allocating " + std::to_string(size) + " bytes of device memory for " + what);
  if (_properties.memoryTypes[pool.type].propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) {
    void *mapped = nullptr;
    VkResult result = vkMapMemory(_device, block->memory, 0, VK_WHOLE_SIZE, 0, &mapped);
    if (result != VK_SUCCESS) {
      vkFreeMemory(_device, block->memory, nullptr);
      check(result, "vkMapMemory", "mapping memory for " + what);
    }
    block->mapped = static_cast<std::byte *>(mapped);
  }
  block->free.emplace(0, size);
  pool.blocks.push_back(std::move(block));
  return pool.blocks.back().get();
}

Allocation MemoryAllocator::allocate(const VkMemoryRequirements &requirements,
                                     VkMemoryPropertyFlags required,
                                     VkMemoryPropertyFlags preferred, bool linear,
                                     const std::string &what) {
  // The memory types to try: those with the preferred properties first.
  std::vector<uint32_t> types;
  for (int pass = 0; pass < 2; ++pass)
    for (uint32_t t = 0; t < _properties.memoryTypeCount; ++t) {
      VkMemoryPropertyFlags flags = _properties.memoryTypes[t].propertyFlags;
      bool fits = (requirements.memoryTypeBits >> t & 1) &&
                  (flags & required) == required;
      bool preferred_match = (flags & preferred) == preferred;
      if (fits && (pass == 0) == preferred_match)
        types.push_back(t);
    }
  if (types.empty())
    throw RuntimeError("allocating " + what + ": the device has no memory type "
                       "it can use with the properties it needs");
  VkDeviceSize alignment = std::max<VkDeviceSize>(requirements.alignment, 16);
  VkDeviceSize size = (requirements.size + alignment - 1) / alignment * alignment;
  std::lock_guard lock{_mutex};
  std::exception_ptr failure;
  for (uint32_t type : types) {
    auto pool_it = std::find_if(_pools.begin(), _pools.end(), [&](const Pool &p) {
      return p.type == type && p.linear == linear;
    });
    if (pool_it == _pools.end()) {
      _pools.push_back({type, linear, {}});
      pool_it = _pools.end() - 1;
    }
    Pool &pool = *pool_it;
    uint32_t pool_index = uint32_t(pool_it - _pools.begin());
    auto take = [&](Block *block) -> std::optional<Allocation> {
      for (auto it = block->free.begin(); it != block->free.end(); ++it) {
        VkDeviceSize begin = (it->first + alignment - 1) / alignment * alignment;
        VkDeviceSize end = it->first + it->second;
        if (begin + size > end)
          continue;
        VkDeviceSize range_begin = it->first;
        block->free.erase(it);
        if (begin > range_begin)
          block->free.emplace(range_begin, begin - range_begin);
        if (end > begin + size)
          block->free.emplace(begin + size, end - begin - size);
        ++block->used;
        ++_allocations;
        return Allocation{block->memory, begin, size,
                          block->mapped ? block->mapped + begin : nullptr,
                          pool_index, block};
      }
      return std::nullopt;
    };
    try {
      if (size > _block_size / 2) {
        Block *block = new_block(pool, size, true, what);
        return *take(block);
      }
      for (auto &block : pool.blocks)
        if (!block->dedicated)
          if (auto a = take(block.get()))
            return *a;
      return *take(new_block(pool, _block_size, false, what));
    } catch (...) {
      // Out of this type's heap: the next type may have room.
      if (!failure)
        failure = std::current_exception();
    }
  }
  std::rethrow_exception(failure);
}

void MemoryAllocator::release(Pool &pool, Block *block) noexcept {
  vkFreeMemory(_device, block->memory, nullptr);
  pool.blocks.erase(std::find_if(pool.blocks.begin(), pool.blocks.end(),
                                 [&](const auto &b) { return b.get() == block; }));
}

void MemoryAllocator::free(const Allocation &allocation) noexcept {
  if (!allocation.block)
    return;
  std::lock_guard lock{_mutex};
  Pool &pool = _pools[allocation.pool];
  auto *block = static_cast<Block *>(allocation.block);
  --_allocations;
  if (--block->used == 0 && (block->dedicated || pool.blocks.size() > 1)) {
    // Empty: back to the driver, but keep one shared block per pool.
    release(pool, block);
    return;
  }
  VkDeviceSize begin = allocation.offset, size = allocation.size;
  auto next = block->free.lower_bound(begin);
  if (next != block->free.end() && next->first == begin + size) {
    size += next->second;
    next = block->free.erase(next);
  }
  if (next != block->free.begin()) {
    auto previous = std::prev(next);
    if (previous->first + previous->second == begin) {
      begin = previous->first;
      size += previous->second;
      block->free.erase(previous);
    }
  }
  block->free.emplace(begin, size);
}

uint64_t MemoryAllocator::blocks() const {
  std::lock_guard lock{_mutex};
  uint64_t count = 0;
  for (const Pool &pool : _pools)
    count += pool.blocks.size();
  return count;
}

uint64_t MemoryAllocator::allocations() const {
  std::lock_guard lock{_mutex};
  return _allocations;
}

//===----------------------------------------------------------------------===//
// Core
//===----------------------------------------------------------------------===//

Core::~Core() {
  if (device) {
    vkDeviceWaitIdle(device);
    allocator.reset();
    if (immediate_fence)
      vkDestroyFence(device, immediate_fence, nullptr);
    if (immediate_pool)
      vkDestroyCommandPool(device, immediate_pool, nullptr);
    vkDestroyDevice(device, nullptr);
  }
}

void Core::wait_queues_idle() {
  for (auto &queue : queues) {
    std::lock_guard lock{queue->mutex};
    vkQueueWaitIdle(queue->queue);
  }
}

VkResult Core::submit(Queue &queue, const VkSubmitInfo &info, VkFence fence) {
  std::lock_guard lock{queue.mutex};
  return vkQueueSubmit(queue.queue, 1, &info, fence);
}

void Core::immediate(const std::function<void(VkCommandBuffer)> &record,
                     const std::string &what) {
  std::lock_guard lock{immediate_mutex};
  VkCommandBufferAllocateInfo allocate{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  allocate.commandPool = immediate_pool;
  allocate.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  allocate.commandBufferCount = 1;
  VkCommandBuffer cb = VK_NULL_HANDLE;
  check(vkAllocateCommandBuffers(device, &allocate, &cb), "vkAllocateCommandBuffers", what);
  struct Free {
    Core *core;
    VkCommandBuffer cb;
    ~Free() { vkFreeCommandBuffers(core->device, core->immediate_pool, 1, &cb); }
  } free_cb{this, cb};
  VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  check(vkBeginCommandBuffer(cb, &begin), "vkBeginCommandBuffer", what);
  record(cb);
  // What later submissions do sees what this did.
  memory_barrier(cb, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_ACCESS_MEMORY_WRITE_BIT,
                 VK_PIPELINE_STAGE_ALL_COMMANDS_BIT,
                 VK_ACCESS_MEMORY_READ_BIT | VK_ACCESS_MEMORY_WRITE_BIT);
  check(vkEndCommandBuffer(cb), "vkEndCommandBuffer", what);
  check(vkResetFences(device, 1, &immediate_fence), "vkResetFences", what);
  VkSubmitInfo submit_info{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  submit_info.commandBufferCount = 1;
  submit_info.pCommandBuffers = &cb;
  check(submit(*queues.front(), submit_info, immediate_fence), "vkQueueSubmit", what);
  check(vkWaitForFences(device, 1, &immediate_fence, VK_TRUE, UINT64_MAX),
        "vkWaitForFences", what);
}

//===----------------------------------------------------------------------===//
// Buffers and textures
//===----------------------------------------------------------------------===//

VulkanBuffer::~VulkanBuffer() {
  if (buffer)
    vkDestroyBuffer(core->device, buffer, nullptr);
  core->allocator->free(memory);
}

std::shared_ptr<VulkanBuffer> create_vulkan_buffer(const std::shared_ptr<Core> &core,
                                                   size_t bytes, VkBufferUsageFlags usage,
                                                   bool host, const std::string &what) {
  auto buffer = std::make_shared<VulkanBuffer>();
  buffer->core = core;
  buffer->size_bytes = bytes;
  // Never empty, and whole words (vkCmdFillBuffer).
  buffer->allocated_bytes = std::max<VkDeviceSize>(16, (VkDeviceSize(bytes) + 3) / 4 * 4);
  VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  info.size = buffer->allocated_bytes;
  info.usage = usage;
  if (core->features.buffer_device_address)
    info.usage |= VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  check(vkCreateBuffer(core->device, &info, nullptr, &buffer->buffer), "vkCreateBuffer",
        "creating " + what + " of " + std::to_string(bytes) + " bytes on " + core->name);
  VkMemoryRequirements requirements{};
  vkGetBufferMemoryRequirements(core->device, buffer->buffer, &requirements);
  VkMemoryPropertyFlags required =
      host ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT : 0;
  VkMemoryPropertyFlags preferred =
      host ? required | VK_MEMORY_PROPERTY_HOST_CACHED_BIT : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
  buffer->memory = core->allocator->allocate(requirements, required, preferred, true,
                                             what + " of " + std::to_string(bytes) + " bytes");
  check(vkBindBufferMemory(core->device, buffer->buffer, buffer->memory.memory,
                           buffer->memory.offset),
        "vkBindBufferMemory", "creating " + what);
  if (core->features.buffer_device_address) {
    VkBufferDeviceAddressInfo address{VK_STRUCTURE_TYPE_BUFFER_DEVICE_ADDRESS_INFO};
    address.buffer = buffer->buffer;
    buffer->device_address = vkGetBufferDeviceAddress(core->device, &address);
  }
  return buffer;
}

size_t VulkanTexture::size_bytes() const noexcept {
  return size_t(size[0]) * size[1] * size[2] * pixel_storage_size(storage);
}

VulkanTexture::~VulkanTexture() {
  for (VkImageView view : views)
    if (view)
      vkDestroyImageView(core->device, view, nullptr);
  if (raw_view)
    vkDestroyImageView(core->device, raw_view, nullptr);
  if (image)
    vkDestroyImage(core->device, image, nullptr);
  core->allocator->free(memory);
}

VkFormat texture_format(PixelStorage storage, unsigned kind) {
  using S = PixelStorage;
  static constexpr VkFormat formats[][3] = {
      // float, int, uint
      {VK_FORMAT_R8_UNORM, VK_FORMAT_R8_SINT, VK_FORMAT_R8_UINT},
      {VK_FORMAT_R8G8_UNORM, VK_FORMAT_R8G8_SINT, VK_FORMAT_R8G8_UINT},
      {VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_R8G8B8A8_SINT, VK_FORMAT_R8G8B8A8_UINT},
      {VK_FORMAT_R16_UNORM, VK_FORMAT_R16_SINT, VK_FORMAT_R16_UINT},
      {VK_FORMAT_R16G16_UNORM, VK_FORMAT_R16G16_SINT, VK_FORMAT_R16G16_UINT},
      {VK_FORMAT_R16G16B16A16_UNORM, VK_FORMAT_R16G16B16A16_SINT, VK_FORMAT_R16G16B16A16_UINT},
      {VK_FORMAT_UNDEFINED, VK_FORMAT_R32_SINT, VK_FORMAT_R32_UINT},
      {VK_FORMAT_UNDEFINED, VK_FORMAT_R32G32_SINT, VK_FORMAT_R32G32_UINT},
      {VK_FORMAT_UNDEFINED, VK_FORMAT_R32G32B32A32_SINT, VK_FORMAT_R32G32B32A32_UINT},
      // HALF and FLOAT have a uint view only for the raw binding of float
      // images (storage_matches keeps uint images off them).
      {VK_FORMAT_R16_SFLOAT, VK_FORMAT_UNDEFINED, VK_FORMAT_R16_UINT},
      {VK_FORMAT_R16G16_SFLOAT, VK_FORMAT_UNDEFINED, VK_FORMAT_R16G16_UINT},
      {VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_UNDEFINED, VK_FORMAT_R16G16B16A16_UINT},
      {VK_FORMAT_R32_SFLOAT, VK_FORMAT_UNDEFINED, VK_FORMAT_R32_UINT},
      {VK_FORMAT_R32G32_SFLOAT, VK_FORMAT_UNDEFINED, VK_FORMAT_R32G32_UINT},
      {VK_FORMAT_R32G32B32A32_SFLOAT, VK_FORMAT_UNDEFINED, VK_FORMAT_R32G32B32A32_UINT},
  };
  size_t index = size_t(storage);
  if (index > size_t(S::FLOAT4) || kind > 2)
    return VK_FORMAT_UNDEFINED;
  return formats[index][kind];
}

//===----------------------------------------------------------------------===//
// Shaders and events
//===----------------------------------------------------------------------===//

VulkanShader::~VulkanShader() {
  VkDevice device = core->device;
  if (pipeline)
    vkDestroyPipeline(device, pipeline, nullptr);
  if (pipeline_layout)
    vkDestroyPipelineLayout(device, pipeline_layout, nullptr);
  if (set_layout)
    vkDestroyDescriptorSetLayout(device, set_layout, nullptr);
  if (module)
    vkDestroyShaderModule(device, module, nullptr);
}

VulkanEvent::~VulkanEvent() {
  if (semaphore) {
    core->wait_queues_idle();
    vkDestroySemaphore(core->device, semaphore, nullptr);
  }
}

void VulkanEvent::wait_submitted(uint64_t value) {
  std::unique_lock lock{mutex};
  submitted_changed.wait(lock, [&] { return submitted >= value; });
}

DescriptorAllocator::DescriptorAllocator(VkDevice device, uint32_t sets,
                                         uint32_t buffers, uint32_t images, uint32_t sampled)
    : _device{device} {
  std::vector<VkDescriptorPoolSize> sizes;
  if (buffers)
    sizes.push_back({VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, buffers});
  if (images)
    sizes.push_back({VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, images});
  if (sampled)
    sizes.push_back({VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE, sampled});
  VkDescriptorPoolCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  info.maxSets = std::max(sets, 1u);
  info.poolSizeCount = uint32_t(sizes.size());
  info.pPoolSizes = sizes.data();
  check(vkCreateDescriptorPool(device, &info, nullptr, &_pool), "vkCreateDescriptorPool",
        "creating the descriptor pool of a command list");
}

DescriptorAllocator::~DescriptorAllocator() {
  if (_pool)
    vkDestroyDescriptorPool(_device, _pool, nullptr);
}

VkDescriptorSet DescriptorAllocator::allocate(VkDescriptorSetLayout layout,
                                              const std::string &what) {
  VkDescriptorSetAllocateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  info.descriptorPool = _pool;
  info.descriptorSetCount = 1;
  info.pSetLayouts = &layout;
  VkDescriptorSet set = VK_NULL_HANDLE;
  check(vkAllocateDescriptorSets(_device, &info, &set), "vkAllocateDescriptorSets", what);
  return set;
}

//===----------------------------------------------------------------------===//
// Streams
//===----------------------------------------------------------------------===//

VulkanStream::VulkanStream(std::shared_ptr<Core> core, Queue &queue,
                           const StreamOption &option,
                           std::shared_ptr<StreamCounters> counters)
    : _core{std::move(core)}, _queue{queue}, _reorder{option.reorder},
      _counters{std::move(counters)} {
  VkSemaphoreTypeCreateInfo type{VK_STRUCTURE_TYPE_SEMAPHORE_TYPE_CREATE_INFO};
  type.semaphoreType = VK_SEMAPHORE_TYPE_TIMELINE;
  VkSemaphoreCreateInfo info{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
  info.pNext = &type;
  check(vkCreateSemaphore(_core->device, &info, nullptr, &_timeline), "vkCreateSemaphore",
        "creating a stream");
  VkCommandPoolCreateInfo pool{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pool.flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
  pool.queueFamilyIndex = _core->queue_family;
  VkResult result = vkCreateCommandPool(_core->device, &pool, nullptr, &_command_pool);
  if (result != VK_SUCCESS) {
    vkDestroySemaphore(_core->device, _timeline, nullptr);
    check(result, "vkCreateCommandPool", "creating a stream");
  }
  _worker = std::thread{[this] { run(); }};
}

VulkanStream::~VulkanStream() {
  {
    std::unique_lock lock{_mutex};
    _idle.wait(lock, [this] { return _jobs.empty() && !_busy; });
    _stop = true;
  }
  _work.notify_all();
  _worker.join();
  try {
    retire(true);
  } catch (...) {
  }
  // A semaphore whose value was reached may still be in the driver's hands
  // (lavapipe's queue thread touches it after signalling: destroying it
  // at once crashed one run in a few hundred).
  _core->wait_queues_idle();
  vkDestroyCommandPool(_core->device, _command_pool, nullptr);
  vkDestroySemaphore(_core->device, _timeline, nullptr);
}

void VulkanStream::push(Job job) {
  {
    std::lock_guard lock{_mutex};
    _jobs.push_back(std::move(job));
    _busy = true;
  }
  _work.notify_one();
}

void VulkanStream::submit(std::vector<VulkanCommand> commands, CommandSchedule schedule,
                          std::vector<std::function<void()>> callbacks) {
  Job job;
  job.kind = Job::Kind::LIST;
  job.commands = std::move(commands);
  job.schedule = std::move(schedule);
  job.callbacks = std::move(callbacks);
  push(std::move(job));
}

void VulkanStream::signal(std::shared_ptr<VulkanEvent> event, uint64_t value) {
  Job job;
  job.kind = Job::Kind::SIGNAL;
  job.event = std::move(event);
  job.value = value;
  push(std::move(job));
}

void VulkanStream::wait(std::shared_ptr<VulkanEvent> event, uint64_t value) {
  Job job;
  job.kind = Job::Kind::WAIT;
  job.event = std::move(event);
  job.value = value;
  push(std::move(job));
}

void VulkanStream::synchronize() {
  std::unique_lock lock{_mutex};
  _idle.wait(lock, [this] { return _jobs.empty() && !_busy; });
  if (_error)
    std::rethrow_exception(std::exchange(_error, nullptr));
}

void VulkanStream::record_error(std::exception_ptr error) {
  std::lock_guard lock{_mutex};
  if (!_error)
    _error = error;
}

void VulkanStream::wait_value(uint64_t value, const std::string &what) {
  if (value == 0)
    return;
  VkSemaphoreWaitInfo info{VK_STRUCTURE_TYPE_SEMAPHORE_WAIT_INFO};
  info.semaphoreCount = 1;
  info.pSemaphores = &_timeline;
  info.pValues = &value;
  check(vkWaitSemaphores(_core->device, &info, UINT64_MAX), "vkWaitSemaphores", what);
}

uint64_t VulkanStream::submit_chained(
    VkCommandBuffer command_buffer,
    const std::vector<std::pair<VkSemaphore, uint64_t>> &wait,
    const std::vector<std::pair<VkSemaphore, uint64_t>> &signal, const std::string &what) {
  uint64_t next = _value + 1;
  std::vector<VkSemaphore> wait_semaphores, signal_semaphores{_timeline};
  std::vector<uint64_t> wait_values, signal_values{next};
  std::vector<VkPipelineStageFlags> stages;
  // Submissions of one queue may overlap: each waits for the one before.
  if (_value > 0) {
    wait_semaphores.push_back(_timeline);
    wait_values.push_back(_value);
  }
  for (auto [semaphore, value] : wait) {
    wait_semaphores.push_back(semaphore);
    wait_values.push_back(value);
  }
  stages.assign(wait_semaphores.size(), VK_PIPELINE_STAGE_ALL_COMMANDS_BIT);
  for (auto [semaphore, value] : signal) {
    signal_semaphores.push_back(semaphore);
    signal_values.push_back(value);
  }
  VkTimelineSemaphoreSubmitInfo timeline{VK_STRUCTURE_TYPE_TIMELINE_SEMAPHORE_SUBMIT_INFO};
  timeline.waitSemaphoreValueCount = uint32_t(wait_values.size());
  timeline.pWaitSemaphoreValues = wait_values.data();
  timeline.signalSemaphoreValueCount = uint32_t(signal_values.size());
  timeline.pSignalSemaphoreValues = signal_values.data();
  VkSubmitInfo info{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  info.pNext = &timeline;
  info.waitSemaphoreCount = uint32_t(wait_semaphores.size());
  info.pWaitSemaphores = wait_semaphores.data();
  info.pWaitDstStageMask = stages.data();
  info.commandBufferCount = command_buffer ? 1 : 0;
  info.pCommandBuffers = &command_buffer;
  info.signalSemaphoreCount = uint32_t(signal_semaphores.size());
  info.pSignalSemaphores = signal_semaphores.data();
  VkResult result = _core->submit(_queue, info, VK_NULL_HANDLE);
  ++_counters->submissions;
  if (result != VK_SUCCESS) {
    // Keep the timeline going, so that nothing waits for this value forever.
    try {
      wait_value(_value, what);
    } catch (...) {
    }
    VkSemaphoreSignalInfo host{VK_STRUCTURE_TYPE_SEMAPHORE_SIGNAL_INFO};
    host.semaphore = _timeline;
    host.value = next;
    vkSignalSemaphore(_core->device, &host);
    _value = next;
    check(result, "vkQueueSubmit", what);
  }
  _value = next;
  return next;
}

void VulkanStream::retire(bool all) {
  std::exception_ptr failure;
  if (all && !_in_flight.empty()) {
    try {
      wait_value(_value, "waiting for a stream");
    } catch (...) {
      failure = std::current_exception();
    }
  }
  uint64_t completed = 0;
  if (vkGetSemaphoreCounterValue(_core->device, _timeline, &completed) != VK_SUCCESS)
    completed = 0;
  while (!_in_flight.empty() && (failure || _in_flight.front().value <= completed)) {
    InFlight &done = _in_flight.front();
    if (!failure)
      for (auto &hook : done.completed) {
        try {
          hook();
        } catch (...) {
          record_error(std::current_exception());
        }
      }
    if (done.command_buffer)
      vkFreeCommandBuffers(_core->device, _command_pool, 1, &done.command_buffer);
    if (done.descriptor_pool)
      vkDestroyDescriptorPool(_core->device, done.descriptor_pool, nullptr);
    _in_flight.pop_front();
  }
  if (failure)
    std::rethrow_exception(failure);
}

void VulkanStream::run() {
  for (;;) {
    Job job;
    {
      std::unique_lock lock{_mutex};
      if (_jobs.empty()) {
        lock.unlock();
        // Idle: wait for the device, so that synchronize() returns with
        // everything complete and released.
        try {
          retire(true);
        } catch (...) {
          record_error(std::current_exception());
        }
        lock.lock();
        if (_jobs.empty()) {
          _busy = false;
          _idle.notify_all();
          _work.wait(lock, [this] { return _stop || !_jobs.empty(); });
          if (_jobs.empty())
            return;
        }
      }
      job = std::move(_jobs.front());
      _jobs.pop_front();
      _busy = true;
    }
    try {
      execute(job);
    } catch (...) {
      record_error(std::current_exception());
    }
    try {
      retire(false);
    } catch (...) {
      record_error(std::current_exception());
    }
  }
}

void VulkanStream::execute(Job &job) {
  switch (job.kind) {
  case Job::Kind::LIST:
    execute_list(job);
    return;
  case Job::Kind::SIGNAL: {
    VulkanEvent &event = *job.event;
    std::lock_guard lock{event.mutex};
    uint64_t previous = event.submitted;
    // A later value was signalled already: the event gets there anyway
    // (timeline values may only grow).
    if (job.value <= previous)
      return;
    std::vector<std::pair<VkSemaphore, uint64_t>> wait;
    if (previous > 0)
      wait.push_back({event.semaphore, previous});
    std::exception_ptr failure;
    try {
      submit_chained(VK_NULL_HANDLE, wait, {{event.semaphore, job.value}},
                     "signalling an event");
    } catch (...) {
      failure = std::current_exception();
      // Waiters must not hang: signal from the host.
      VkSemaphoreWaitInfo info{VK_STRUCTURE_TYPE_SEMAPHORE_WAIT_INFO};
      info.semaphoreCount = 1;
      info.pSemaphores = &event.semaphore;
      info.pValues = &previous;
      vkWaitSemaphores(_core->device, &info, UINT64_MAX);
      VkSemaphoreSignalInfo host{VK_STRUCTURE_TYPE_SEMAPHORE_SIGNAL_INFO};
      host.semaphore = event.semaphore;
      host.value = job.value;
      vkSignalSemaphore(_core->device, &host);
    }
    event.submitted = job.value;
    event.submitted_changed.notify_all();
    // The semaphore lives until the submission completed.
    _in_flight.push_back({_value, VK_NULL_HANDLE, VK_NULL_HANDLE, {job.event}});
    if (failure)
      std::rethrow_exception(failure);
    return;
  }
  case Job::Kind::WAIT: {
    // Only wait on the device for a signal already submitted: a queue must
    // never wait for a submission queued behind it.
    job.event->wait_submitted(job.value);
    submit_chained(VK_NULL_HANDLE, {{job.event->semaphore, job.value}}, {},
                   "waiting for an event");
    _in_flight.push_back({_value, VK_NULL_HANDLE, VK_NULL_HANDLE, {job.event}});
    return;
  }
  }
}

void VulkanStream::execute_list(Job &job) {
  // What the list uses lives until its last submission completed, whatever
  // happens below.
  auto commands = std::make_shared<std::vector<VulkanCommand>>(std::move(job.commands));
  struct Hold {
    VulkanStream *stream;
    std::shared_ptr<void> commands;
    ~Hold() {
      stream->_in_flight.push_back({stream->_value, VK_NULL_HANDLE, VK_NULL_HANDLE,
                                    {std::move(commands)}});
    }
  } hold{this, commands};
  const CommandSchedule &schedule = job.schedule;
  size_t layers = schedule.layer_count();
  auto downloads = [&](size_t layer) {
    for (uint32_t index : schedule.layer(layer))
      if ((*commands)[index].download_target)
        return true;
    return false;
  };
  std::string what = "a command list";
  for (size_t first = 0; first < layers;) {
    // A segment ends after a layer that downloads: the host copies the
    // bytes out before anything later (an upload from them) runs.
    size_t last = first;
    while (last + 1 < layers && !downloads(last))
      ++last;
    bool has_downloads = false, has_checks = false;
    uint32_t sets = 0, buffers = 0, images = 0, sampled = 0;
    for (size_t l = first; l <= last; ++l)
      for (uint32_t index : schedule.layer(l)) {
        VulkanCommand &command = (*commands)[index];
        if (command.upload_source && command.host_bytes)
          std::memcpy(command.staging->memory.mapped, command.upload_source,
                      command.host_bytes);
        has_downloads = has_downloads || command.download_target;
        has_checks = has_checks || bool(command.completed);
        sets += command.descriptor_sets;
        buffers += command.descriptor_buffers;
        images += command.descriptor_images;
        sampled += command.descriptor_sampled;
      }
    std::optional<DescriptorAllocator> descriptors;
    if (sets)
      descriptors.emplace(_core->device, sets, buffers, images, sampled);
    VkCommandBufferAllocateInfo allocate{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    allocate.commandPool = _command_pool;
    allocate.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    allocate.commandBufferCount = 1;
    VkCommandBuffer cb = VK_NULL_HANDLE;
    check(vkAllocateCommandBuffers(_core->device, &allocate, &cb),
          "vkAllocateCommandBuffers", what);
    InFlight flight{0, cb, VK_NULL_HANDLE, {}};
    try {
      VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
      begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
      check(vkBeginCommandBuffer(cb, &begin), "vkBeginCommandBuffer", what);
      for (size_t l = first; l <= last; ++l) {
        // The only barriers: between dependency layers.
        if (l != first) {
          memory_barrier(cb, work_stages, work_writes, work_stages, work_accesses);
          ++_counters->barriers;
        }
        for (uint32_t index : schedule.layer(l)) {
          VulkanCommand &command = (*commands)[index];
          if (command.record)
            command.record(cb, descriptors ? &*descriptors : nullptr);
        }
      }
      if (has_downloads)
        memory_barrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                       VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
      if (has_checks) {
        // Bounds-check records are read by the host once this completes.
        memory_barrier(cb, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
                       VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
        for (size_t l = first; l <= last; ++l)
          for (uint32_t index : schedule.layer(l))
            if ((*commands)[index].completed)
              flight.completed.push_back(std::move((*commands)[index].completed));
      }
      check(vkEndCommandBuffer(cb), "vkEndCommandBuffer", what);
      if (descriptors)
        flight.descriptor_pool = descriptors->release();
      flight.value = submit_chained(cb, {}, {}, what);
    } catch (...) {
      // Not submitted (or submitted and failed): freed once the timeline
      // passes the current value.
      if (descriptors)
        flight.descriptor_pool = descriptors->release();
      flight.value = _value;
      _in_flight.push_back(std::move(flight));
      throw;
    }
    _in_flight.push_back(std::move(flight));
    if (has_downloads) {
      wait_value(_value, what);
      for (size_t l = first; l <= last; ++l)
        for (uint32_t index : schedule.layer(l)) {
          VulkanCommand &command = (*commands)[index];
          if (command.download_target && command.host_bytes)
            std::memcpy(command.download_target, command.staging->memory.mapped,
                        command.host_bytes);
        }
    }
    first = last + 1;
  }
  if (!job.callbacks.empty()) {
    // Callbacks run after the list completed, and before anything later is
    // submitted.
    wait_value(_value, what);
    std::exception_ptr error;
    for (auto &callback : job.callbacks) {
      try {
        callback();
      } catch (...) {
        if (!error)
          error = std::current_exception();
      }
    }
    if (error)
      std::rethrow_exception(error);
  }
}

//===----------------------------------------------------------------------===//
// Device
//===----------------------------------------------------------------------===//

namespace {

std::string version_text(uint32_t version) {
  return std::to_string(VK_API_VERSION_MAJOR(version)) + "." +
         std::to_string(VK_API_VERSION_MINOR(version)) + "." +
         std::to_string(VK_API_VERSION_PATCH(version));
}

} // namespace

VulkanDevice::VulkanDevice(std::shared_ptr<Instance> instance, const DeviceEntry &entry)
    : _core{std::make_shared<Core>()} {
  Core &core = *_core;
  core.instance = std::move(instance);
  core.physical = entry.device;
  core.name = entry.name;
  if (entry.api_version < VK_API_VERSION_1_2)
    throw RuntimeError("the Vulkan device " + core.name + " supports Vulkan " +
                       version_text(entry.api_version) +
                       "; the vulkan backend needs 1.2 (timeline semaphores, "
                       "scalar block layout)");
  VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
  VkPhysicalDeviceProperties2 properties{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  properties.pNext = &driver;
  vkGetPhysicalDeviceProperties2(core.physical, &properties);
  core.properties = properties.properties;
  std::copy(std::begin(core.properties.pipelineCacheUUID),
            std::end(core.properties.pipelineCacheUUID), core.pipeline_cache_uuid.begin());
  core.driver = std::string(driver.driverName) + " " + driver.driverInfo + " (driver " +
                std::to_string(core.properties.driverVersion) + ", Vulkan " +
                version_text(core.properties.apiVersion) + ")";

  // Features: enable what kernels may use and the device has.
  VkPhysicalDeviceVulkan12Features has12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  VkPhysicalDeviceVulkan11Features has11{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES};
  has11.pNext = &has12;
  VkPhysicalDeviceFeatures2 has{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  has.pNext = &has11;
  vkGetPhysicalDeviceFeatures2(core.physical, &has);
  if (!has12.timelineSemaphore || !has12.scalarBlockLayout)
    throw RuntimeError("the Vulkan device " + core.name + " lacks " +
                       (has12.timelineSemaphore ? "scalarBlockLayout"
                                                : "timeline semaphores") +
                       ", which the vulkan backend needs");
  VkPhysicalDeviceVulkan12Features on12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  VkPhysicalDeviceVulkan11Features on11{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES};
  on11.pNext = &on12;
  VkPhysicalDeviceFeatures2 on{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  on.pNext = &on11;
  const VkPhysicalDeviceFeatures &f = has.features;
  on.features.shaderInt64 = f.shaderInt64;
  on.features.shaderInt16 = f.shaderInt16;
  on.features.shaderFloat64 = f.shaderFloat64;
  on.features.shaderStorageImageReadWithoutFormat = f.shaderStorageImageReadWithoutFormat;
  on.features.shaderStorageImageWriteWithoutFormat = f.shaderStorageImageWriteWithoutFormat;
  on.features.shaderStorageImageExtendedFormats = f.shaderStorageImageExtendedFormats;
  on11.storageBuffer16BitAccess = has11.storageBuffer16BitAccess;
  on11.uniformAndStorageBuffer16BitAccess = has11.uniformAndStorageBuffer16BitAccess;
  on11.variablePointersStorageBuffer = has11.variablePointersStorageBuffer;
  on11.variablePointers = has11.variablePointers;
  on12.storageBuffer8BitAccess = has12.storageBuffer8BitAccess;
  on12.uniformAndStorageBuffer8BitAccess = has12.uniformAndStorageBuffer8BitAccess;
  on12.shaderInt8 = has12.shaderInt8;
  on12.shaderFloat16 = has12.shaderFloat16;
  on12.shaderBufferInt64Atomics = has12.shaderBufferInt64Atomics;
  on12.scalarBlockLayout = VK_TRUE;
  on12.timelineSemaphore = VK_TRUE;
  on12.vulkanMemoryModel = has12.vulkanMemoryModel;
  on12.vulkanMemoryModelDeviceScope = has12.vulkanMemoryModelDeviceScope;
  on12.bufferDeviceAddress = has12.bufferDeviceAddress;
  // Kernels compute the addresses in 64-bit integers.
  core.features.buffer_device_address = has12.bufferDeviceAddress && f.shaderInt64;
  core.features.int8 = has12.shaderInt8;
  core.features.int16 = f.shaderInt16;
  core.features.int64 = f.shaderInt64;
  core.features.float16 = has12.shaderFloat16;
  core.features.float64 = f.shaderFloat64;
  core.features.int64_atomics = has12.shaderBufferInt64Atomics;
  core.features.storage8 = has12.storageBuffer8BitAccess;
  core.features.storage16 = has11.storageBuffer16BitAccess;

  uint32_t family_count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(core.physical, &family_count, nullptr);
  std::vector<VkQueueFamilyProperties> families(family_count);
  vkGetPhysicalDeviceQueueFamilyProperties(core.physical, &family_count, families.data());
  std::optional<uint32_t> family;
  // A compute queue family; one without graphics where there is one (it
  // tends to be the asynchronous compute engine).
  for (int pass = 0; pass < 2 && !family; ++pass)
    for (uint32_t i = 0; i < family_count && !family; ++i)
      if ((families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) &&
          (pass == 1 || !(families[i].queueFlags & VK_QUEUE_GRAPHICS_BIT)))
        family = i;
  if (!family)
    throw RuntimeError("the Vulkan device " + core.name + " has no compute queue");
  core.queue_family = *family;
  uint32_t queue_count = std::min(families[*family].queueCount, 4u);
  std::vector<float> priorities(queue_count, 1.f);
  VkDeviceQueueCreateInfo queue_info{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  queue_info.queueFamilyIndex = *family;
  queue_info.queueCount = queue_count;
  queue_info.pQueuePriorities = priorities.data();
  VkDeviceCreateInfo info{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  info.pNext = &on;
  info.queueCreateInfoCount = 1;
  info.pQueueCreateInfos = &queue_info;
  check(vkCreateDevice(core.physical, &info, nullptr, &core.device), "vkCreateDevice",
        "opening the Vulkan device " + core.name);
  for (uint32_t i = 0; i < queue_count; ++i) {
    core.queues.push_back(std::make_unique<Queue>());
    vkGetDeviceQueue(core.device, *family, i, &core.queues.back()->queue);
  }
  core.allocator = std::make_unique<MemoryAllocator>(core.device, core.physical,
                                                     core.features.buffer_device_address);
  VkCommandPoolCreateInfo pool{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pool.flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
  pool.queueFamilyIndex = *family;
  check(vkCreateCommandPool(core.device, &pool, nullptr, &core.immediate_pool),
        "vkCreateCommandPool", "opening the Vulkan device " + core.name);
  VkFenceCreateInfo fence{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  check(vkCreateFence(core.device, &fence, nullptr, &core.immediate_fence), "vkCreateFence",
        "opening the Vulkan device " + core.name);
  if (const char *disabled = std::getenv("LUISA_VULKAN_DISABLE_FEATURES"))
    disable_features(disabled);
  _disk_cache = std::make_unique<ShaderCache>(ShaderCache::default_directory() / "vulkan");
  // Bindless buffer slots hold device addresses where buffers have them.
  if (core.features.buffer_device_address)
    _bindless = std::make_unique<backend::BindlessHeaps>(
        *this, [this] { return next_handle(); },
        [this](uint64_t resource) { return alive(resource); },
        [this](uint64_t buffer) -> uint64_t {
          std::shared_ptr<VulkanBuffer> b = _buffers.find(buffer);
          return b ? b->device_address : 0;
        });
}

void VulkanDevice::disable_features(const std::string &list) {
  std::string needle = "," + lowercase(list) + ",";
  for (char &c : needle)
    if (std::isspace((unsigned char)c))
      c = ',';
  auto off = [&](const char *name, bool &feature) {
    if (needle.find("," + std::string(name) + ",") != std::string::npos)
      feature = false;
  };
  Features &f = _core->features;
  off("int8", f.int8);
  off("int16", f.int16);
  off("int64", f.int64);
  off("float16", f.float16);
  off("float64", f.float64);
  off("buffer_device_address", f.buffer_device_address);
}

VulkanDevice::~VulkanDevice() noexcept {
  // Streams first (they drain), then what they may have used; the Core goes
  // with the last resource that holds it.
  _streams.clear();
  _shaders.clear();
  _buffers.clear();
  _textures.clear();
  _events.clear();
}

std::vector<std::pair<std::string, uint64_t>> VulkanDevice::statistics() const {
  return {{"shader_cache.loaded", _pipelines_loaded.load()},
          {"shader_cache.corrupted", _disk_cache->corrupted()},
          {"scheduler.commands", _scheduled_commands.load()},
          {"scheduler.layers", _scheduled_layers.load()},
          {"vulkan.submissions", _counters->submissions.load()},
          {"vulkan.barriers", _counters->barriers.load()},
          {"vulkan.memory_blocks", _core->allocator->blocks()},
          {"vulkan.memory_allocations", _core->allocator->allocations()},
          {"vulkan.validation_messages", _core->instance->validation_messages()}};
}

BufferCreationInfo VulkanDevice::create_buffer(size_t element_stride, size_t element_count) {
  size_t bytes = backend::buffer_bytes(element_stride, element_count);
  auto buffer = create_vulkan_buffer(_core, bytes,
                                     VK_BUFFER_USAGE_STORAGE_BUFFER_BIT |
                                         VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
                                         VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                     false, "a buffer");
  buffer->element_stride = element_stride;
  // Zeroed, as on the other backends: directly where the memory is mapped.
  if (buffer->memory.mapped)
    std::memset(buffer->memory.mapped, 0, buffer->allocated_bytes);
  else
    _core->immediate(
        [&](VkCommandBuffer cb) { vkCmdFillBuffer(cb, buffer->buffer, 0, VK_WHOLE_SIZE, 0); },
        "zeroing a buffer of " + std::to_string(bytes) + " bytes");
  uint64_t handle = next_handle();
  BufferCreationInfo info{handle, reinterpret_cast<void *>(buffer->buffer), element_stride,
                          bytes};
  _buffers.insert(handle, std::move(buffer));
  return info;
}

void VulkanDevice::destroy_buffer(uint64_t handle) noexcept {
  // Released here, outside the table's lock.
  _buffers.take(handle);
}

ResourceCreationInfo VulkanDevice::create_texture(PixelStorage storage, uint32_t dimension,
                                                  uint32_t width, uint32_t height,
                                                  uint32_t depth) {
  const char *what = dimension == 2 ? "an image" : "a volume";
  backend::check_texture_request(dimension, width, height, depth);
  const VkPhysicalDeviceLimits &limits = _core->properties.limits;
  uint32_t limit = dimension == 2 ? limits.maxImageDimension2D : limits.maxImageDimension3D;
  if (width > limit || height > limit || depth > (dimension == 2 ? 1 : limit))
    throw RuntimeError(std::string("cannot create ") + what + " of " + std::to_string(width) +
                       " x " + std::to_string(height) + " x " + std::to_string(depth) +
                       " on " + _core->name + ": its limit is " + std::to_string(limit) +
                       " texels per dimension");
  auto texture = std::make_shared<VulkanTexture>();
  texture->core = _core;
  texture->storage = storage;
  texture->dimension = dimension;
  texture->size[0] = width;
  texture->size[1] = height;
  texture->size[2] = depth;
  bool int_storage = storage >= PixelStorage::INT1 && storage <= PixelStorage::INT4;
  VkFormat base = texture_format(storage, int_storage ? 1 : 0);
  if (base == VK_FORMAT_UNDEFINED)
    throw RuntimeError("cannot create an image of an unknown pixel storage");
  std::array<bool, 3> storable{};
  int view_formats = 0;
  for (unsigned kind = 0; kind < 3; ++kind) {
    texture->formats[kind] = texture_format(storage, kind);
    if (texture->formats[kind] == VK_FORMAT_UNDEFINED)
      continue;
    ++view_formats;
    VkFormatProperties properties{};
    vkGetPhysicalDeviceFormatProperties(_core->physical, texture->formats[kind], &properties);
    storable[kind] =
        (properties.optimalTilingFeatures & VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT) != 0;
  }
  bool any_storable = storable[0] || storable[1] || storable[2];
  VkImageCreateInfo info{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  // Views of other numeric types (int and uint views of unorm storage).
  if (view_formats > 1)
    info.flags = VK_IMAGE_CREATE_MUTABLE_FORMAT_BIT | VK_IMAGE_CREATE_EXTENDED_USAGE_BIT;
  info.imageType = dimension == 2 ? VK_IMAGE_TYPE_2D : VK_IMAGE_TYPE_3D;
  info.format = base;
  info.extent = {width, height, depth};
  info.mipLevels = 1;
  info.arrayLayers = 1;
  info.samples = VK_SAMPLE_COUNT_1_BIT;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = VK_IMAGE_USAGE_TRANSFER_SRC_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT |
               VK_IMAGE_USAGE_SAMPLED_BIT | (any_storable ? VK_IMAGE_USAGE_STORAGE_BIT : 0);
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  std::string description = std::string(what) + " of " + std::to_string(width) + " x " +
                            std::to_string(height) +
                            (dimension == 3 ? " x " + std::to_string(depth) : "");
  check(vkCreateImage(_core->device, &info, nullptr, &texture->image), "vkCreateImage",
        "creating " + description + " on " + _core->name);
  VkMemoryRequirements requirements{};
  vkGetImageMemoryRequirements(_core->device, texture->image, &requirements);
  texture->memory = _core->allocator->allocate(
      requirements, 0, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, false, description);
  check(vkBindImageMemory(_core->device, texture->image, texture->memory.memory,
                          texture->memory.offset),
        "vkBindImageMemory", "creating " + description);
  for (unsigned kind = 0; kind < 3; ++kind) {
    if (!storable[kind])
      continue;
    VkImageViewUsageCreateInfo usage{VK_STRUCTURE_TYPE_IMAGE_VIEW_USAGE_CREATE_INFO};
    usage.usage = VK_IMAGE_USAGE_STORAGE_BIT;
    VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    view.pNext = &usage;
    view.image = texture->image;
    view.viewType = dimension == 2 ? VK_IMAGE_VIEW_TYPE_2D : VK_IMAGE_VIEW_TYPE_3D;
    view.format = texture->formats[kind];
    view.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    check(vkCreateImageView(_core->device, &view, nullptr, &texture->views[kind]),
          "vkCreateImageView", "creating " + description);
  }
  {
    // What kernels read the raw texels through.
    VkImageViewUsageCreateInfo usage{VK_STRUCTURE_TYPE_IMAGE_VIEW_USAGE_CREATE_INFO};
    usage.usage = VK_IMAGE_USAGE_SAMPLED_BIT;
    VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    view.pNext = &usage;
    view.image = texture->image;
    view.viewType = dimension == 2 ? VK_IMAGE_VIEW_TYPE_2D : VK_IMAGE_VIEW_TYPE_3D;
    view.format = texture_format(storage, 2);
    view.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    check(vkCreateImageView(_core->device, &view, nullptr, &texture->raw_view),
          "vkCreateImageView", "creating " + description);
  }
  // Layout GENERAL for good, and zeroed like the other backends' textures.
  _core->immediate(
      [&](VkCommandBuffer cb) {
        VkImageMemoryBarrier barrier{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
        barrier.srcAccessMask = 0;
        barrier.dstAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
        barrier.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
        barrier.newLayout = VK_IMAGE_LAYOUT_GENERAL;
        barrier.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
        barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
        barrier.image = texture->image;
        barrier.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT,
                             VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0, nullptr, 1,
                             &barrier);
        VkClearColorValue zero{};
        VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        vkCmdClearColorImage(cb, texture->image, VK_IMAGE_LAYOUT_GENERAL, &zero, 1, &range);
      },
      "zeroing " + description);
  uint64_t handle = next_handle();
  ResourceCreationInfo result{handle, reinterpret_cast<void *>(texture->image)};
  _textures.insert(handle, std::move(texture));
  return result;
}

void VulkanDevice::destroy_texture(uint64_t handle) noexcept {
  // Released here, outside the table's lock.
  _textures.take(handle);
}

ResourceCreationInfo VulkanDevice::create_stream(const StreamOption &option) {
  Queue &queue = *_core->queues[_next_queue.fetch_add(1) % _core->queues.size()];
  auto stream = std::make_shared<VulkanStream>(_core, queue, option, _counters);
  uint64_t handle = next_handle();
  _streams.insert(handle, std::move(stream));
  return {handle, nullptr};
}

void VulkanDevice::destroy_stream(uint64_t handle) noexcept {
  // Released here, outside the table's lock (a stream drains its queue).
  _streams.take(handle);
}

void VulkanDevice::destroy_shader(uint64_t handle) noexcept {
  // Released here, outside the table's lock.
  _shaders.take(handle);
}

std::vector<ResourceUsage> VulkanDevice::shader_argument_usage(uint64_t handle) const {
  std::shared_ptr<VulkanShader> shader = _shaders.find(handle);
  return shader ? shader->usage : std::vector<ResourceUsage>{};
}

void VulkanDevice::synchronize_stream(uint64_t stream_handle) {
  std::shared_ptr<VulkanStream> stream = _streams.find(stream_handle);
  if (!stream)
    throw RuntimeError("synchronizing a stream that was destroyed");
  stream->synchronize();
}

//===----------------------------------------------------------------------===//
// Events
//===----------------------------------------------------------------------===//

ResourceCreationInfo VulkanDevice::create_event() {
  auto event = std::make_shared<VulkanEvent>();
  event->core = _core;
  VkSemaphoreTypeCreateInfo type{VK_STRUCTURE_TYPE_SEMAPHORE_TYPE_CREATE_INFO};
  type.semaphoreType = VK_SEMAPHORE_TYPE_TIMELINE;
  VkSemaphoreCreateInfo info{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
  info.pNext = &type;
  check(vkCreateSemaphore(_core->device, &info, nullptr, &event->semaphore),
        "vkCreateSemaphore", "creating an event");
  uint64_t handle = next_handle();
  _events.insert(handle, std::move(event));
  return {handle, nullptr};
}

void VulkanDevice::destroy_event(uint64_t handle) noexcept {
  // Released here, outside the table's lock.
  _events.take(handle);
}

void VulkanDevice::signal_event(uint64_t event_handle, uint64_t stream_handle,
                                uint64_t value) {
  std::shared_ptr<VulkanStream> stream = _streams.find(stream_handle);
  std::shared_ptr<VulkanEvent> event = _events.find(event_handle);
  if (!stream || !event)
    throw RuntimeError(std::string("signalling ") + (event ? "on a stream" : "an event") +
                       " that was destroyed");
  {
    std::lock_guard lock{event->mutex};
    event->requested = std::max(event->requested, value);
  }
  stream->signal(std::move(event), value);
}

void VulkanDevice::wait_event(uint64_t event_handle, uint64_t stream_handle, uint64_t value) {
  std::shared_ptr<VulkanStream> stream = _streams.find(stream_handle);
  std::shared_ptr<VulkanEvent> event = _events.find(event_handle);
  if (!stream || !event)
    throw RuntimeError(std::string("waiting for ") +
                       (event ? "an event on a stream" : "an event") + " that was destroyed");
  {
    std::lock_guard lock{event->mutex};
    if (value > event->requested)
      throw RuntimeError("waiting for an event value " + std::to_string(value) +
                         " that was never signalled");
  }
  stream->wait(std::move(event), value);
}

void VulkanDevice::synchronize_event(uint64_t event_handle, uint64_t value) {
  std::shared_ptr<VulkanEvent> event = _events.find(event_handle);
  if (!event)
    throw RuntimeError("synchronizing an event that was destroyed");
  {
    std::lock_guard lock{event->mutex};
    if (value > event->requested)
      throw RuntimeError("synchronizing an event value " + std::to_string(value) +
                         " that was never signalled");
  }
  VkSemaphoreWaitInfo info{VK_STRUCTURE_TYPE_SEMAPHORE_WAIT_INFO};
  info.semaphoreCount = 1;
  info.pSemaphores = &event->semaphore;
  info.pValues = &value;
  check(vkWaitSemaphores(_core->device, &info, UINT64_MAX), "vkWaitSemaphores",
        "synchronizing an event");
}

bool VulkanDevice::is_event_completed(uint64_t event_handle, uint64_t value) {
  std::shared_ptr<VulkanEvent> event = _events.find(event_handle);
  if (!event)
    throw RuntimeError("querying an event that was destroyed");
  uint64_t current = 0;
  check(vkGetSemaphoreCounterValue(_core->device, event->semaphore, &current),
        "vkGetSemaphoreCounterValue", "querying an event");
  return current >= value;
}

//===----------------------------------------------------------------------===//
// Command lists
//===----------------------------------------------------------------------===//

/// The argument buffers of one command list, in one host-visible buffer
/// created once the list is validated.
struct VulkanDevice::ArgumentArena {
  std::string bytes;
  std::shared_ptr<VulkanBuffer> buffer;
};

VulkanCommand VulkanDevice::prepare(Command &command,
                                    const std::shared_ptr<ArgumentArena> &arena) {
  auto buffer_or_throw = [&](uint64_t handle, const char *what) {
    return backend::find_or_throw(_buffers, handle, what, "buffer");
  };
  auto check_range = [](const VulkanBuffer &buffer, size_t offset, size_t size, const char *what) {
    backend::check_copy_range(buffer.size_bytes, offset, size, what);
  };
  auto texture_or_throw = [&](uint64_t handle, size_t size, const char *what) {
    auto texture = backend::find_or_throw(_textures, handle, what, "image");
    backend::check_texture_bytes(texture->size_bytes(), size, what);
    return texture;
  };
  auto staging = [&](size_t bytes, VkBufferUsageFlags usage) {
    return create_vulkan_buffer(_core, bytes, usage, true, "a staging buffer");
  };
  auto image_region = [](const VulkanTexture &t) {
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {t.size[0], t.size[1], t.size[2]};
    return region;
  };

  VulkanCommand result;
  switch (command.tag()) {
  case Command::Tag::BUFFER_UPLOAD: {
    auto &c = static_cast<BufferUploadCommand &>(command);
    auto buffer = buffer_or_throw(c.handle(), "buffer upload");
    check_range(*buffer, c.offset(), c.size(), "buffer upload");
    if (c.size() && !c.data())
      throw RuntimeError("buffer upload from a null host pointer");
    result.what = "buffer upload of bytes " + range_text(c.offset(), c.size());
    if (c.size() == 0)
      return result;
    result.staging = staging(c.size(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
    result.upload_source = c.data();
    result.host_bytes = c.size();
    result.record = [src = result.staging->buffer, dst = buffer->buffer,
                     region = VkBufferCopy{0, c.offset(), c.size()}](VkCommandBuffer cb,
                                                                     DescriptorAllocator *) {
      vkCmdCopyBuffer(cb, src, dst, 1, &region);
    };
    result.keep_alive.push_back(std::move(buffer));
    return result;
  }
  case Command::Tag::BUFFER_DOWNLOAD: {
    auto &c = static_cast<BufferDownloadCommand &>(command);
    auto buffer = buffer_or_throw(c.handle(), "buffer download");
    check_range(*buffer, c.offset(), c.size(), "buffer download");
    if (c.size() && !c.data())
      throw RuntimeError("buffer download to a null host pointer");
    result.what = "buffer download of bytes " + range_text(c.offset(), c.size());
    if (c.size() == 0)
      return result;
    result.staging = staging(c.size(), VK_BUFFER_USAGE_TRANSFER_DST_BIT);
    result.download_target = c.data();
    result.host_bytes = c.size();
    result.record = [src = buffer->buffer, dst = result.staging->buffer,
                     region = VkBufferCopy{c.offset(), 0, c.size()}](VkCommandBuffer cb,
                                                                     DescriptorAllocator *) {
      vkCmdCopyBuffer(cb, src, dst, 1, &region);
    };
    result.keep_alive.push_back(std::move(buffer));
    return result;
  }
  case Command::Tag::BUFFER_COPY: {
    auto &c = static_cast<BufferCopyCommand &>(command);
    auto src = buffer_or_throw(c.src_handle(), "buffer copy (source)");
    auto dst = buffer_or_throw(c.dst_handle(), "buffer copy (destination)");
    check_range(*src, c.src_offset(), c.size(), "buffer copy (source)");
    check_range(*dst, c.dst_offset(), c.size(), "buffer copy (destination)");
    result.what = "buffer copy of " + std::to_string(c.size()) + " bytes";
    size_t so = c.src_offset(), dso = c.dst_offset(), size = c.size();
    if (size == 0 || (src == dst && so == dso))
      return result;
    bool overlap = src == dst && so < dso + size && dso < so + size;
    if (!overlap) {
      result.record = [s = src->buffer, d = dst->buffer,
                       region = VkBufferCopy{so, dso, size}](VkCommandBuffer cb,
                                                             DescriptorAllocator *) {
        vkCmdCopyBuffer(cb, s, d, 1, &region);
      };
    } else {
      // Overlapping regions of one buffer (invalid for vkCmdCopyBuffer) go
      // through a temporary, as a memmove: the one barrier inside a command.
      auto temporary = create_vulkan_buffer(
          _core, size, VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
          false, "a temporary copy buffer");
      result.record = [b = src->buffer, t = temporary->buffer, so, dso,
                       size](VkCommandBuffer cb, DescriptorAllocator *) {
        VkBufferCopy in{so, 0, size}, out{0, dso, size};
        vkCmdCopyBuffer(cb, b, t, 1, &in);
        memory_barrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                       VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
        vkCmdCopyBuffer(cb, t, b, 1, &out);
      };
      result.keep_alive.push_back(std::move(temporary));
    }
    result.keep_alive.push_back(std::move(src));
    result.keep_alive.push_back(std::move(dst));
    return result;
  }
  case Command::Tag::TEXTURE_UPLOAD: {
    auto &c = static_cast<TextureUploadCommand &>(command);
    if (!c.data())
      throw RuntimeError("image upload from a null host pointer");
    auto texture = texture_or_throw(c.handle(), c.size(), "image upload");
    result.what = "image upload";
    result.staging = staging(c.size(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
    result.upload_source = c.data();
    result.host_bytes = c.size();
    result.record = [src = result.staging->buffer, image = texture->image,
                     region = image_region(*texture)](VkCommandBuffer cb,
                                                      DescriptorAllocator *) {
      vkCmdCopyBufferToImage(cb, src, image, VK_IMAGE_LAYOUT_GENERAL, 1, &region);
    };
    result.keep_alive.push_back(std::move(texture));
    return result;
  }
  case Command::Tag::TEXTURE_DOWNLOAD: {
    auto &c = static_cast<TextureDownloadCommand &>(command);
    if (!c.data())
      throw RuntimeError("image download to a null host pointer");
    auto texture = texture_or_throw(c.handle(), c.size(), "image download");
    result.what = "image download";
    result.staging = staging(c.size(), VK_BUFFER_USAGE_TRANSFER_DST_BIT);
    result.download_target = c.data();
    result.host_bytes = c.size();
    result.record = [dst = result.staging->buffer, image = texture->image,
                     region = image_region(*texture)](VkCommandBuffer cb,
                                                      DescriptorAllocator *) {
      vkCmdCopyImageToBuffer(cb, image, VK_IMAGE_LAYOUT_GENERAL, dst, 1, &region);
    };
    result.keep_alive.push_back(std::move(texture));
    return result;
  }
  case Command::Tag::MESH_BUILD:
  case Command::Tag::ACCEL_BUILD:
    // HostGeometry::dispatch takes them out of every list.
    throw RuntimeError("a mesh or accel build reached the device queue");
  case Command::Tag::BINDLESS_UPDATE:
    // BindlessHeaps::rewrite takes them out of every list.
    throw RuntimeError("a bindless array update reached the device queue");
  case Command::Tag::SHADER_DISPATCH:
    return prepare_dispatch(static_cast<ShaderDispatchCommand &>(command), arena);
  }
  throw RuntimeError("unknown command");
}

VulkanCommand VulkanDevice::prepare_dispatch(ShaderDispatchCommand &command,
                                             const std::shared_ptr<ArgumentArena> &arena) {
  std::shared_ptr<VulkanShader> shader = _shaders.find(command.shader());
  if (!shader)
    throw RuntimeError("kernel @" + command.kernel_name() + ": the shader was destroyed");
  const VulkanKernelInfo &info = shader->info;
  const auto &arguments = command.arguments();
  auto fail = [&](size_t index, const std::string &message) -> RuntimeError {
    bool captured = index < arguments.size() && arguments[index].captured;
    return RuntimeError("kernel " + shader->display_name + ": argument #" +
                        std::to_string(index) + (captured ? " (a captured resource) " : " ") +
                        message);
  };
  if (arguments.size() != info.arguments.size())
    throw RuntimeError("kernel " + shader->display_name + " takes " +
                       std::to_string(info.arguments.size()) +
                       " arguments, the dispatch passes " + std::to_string(arguments.size()));

  const VkPhysicalDeviceLimits &limits = _core->properties.limits;
  std::string bytes(std::max<uint32_t>(info.argument_buffer_size, 16), '\0');
  auto put = [&](uint32_t offset, const void *data, size_t size) {
    if (size && offset + size <= bytes.size())
      std::memcpy(bytes.data() + offset, data, size);
  };
  std::vector<std::pair<uint32_t, VkBuffer>> buffers;
  std::vector<std::pair<uint32_t, VkImageView>> images, sampled;
  std::vector<std::shared_ptr<void>> keep_alive{shader};
  for (size_t i = 0; i < arguments.size(); ++i) {
    const ShaderDispatchCommand::Argument &arg = arguments[i];
    const VulkanArgument &expected = info.arguments[i];
    switch (expected.kind) {
    case VulkanArgument::Kind::Value: {
      if (arg.tag != ShaderDispatchCommand::Argument::Tag::UNIFORM)
        throw fail(i, "must be a value");
      if (arg.size != expected.size)
        throw fail(i, "has " + std::to_string(arg.size) + " bytes, the kernel expects " +
                          std::to_string(expected.size));
      put(expected.offset, command.uniform_data() + arg.offset, arg.size);
      break;
    }
    case VulkanArgument::Kind::Buffer: {
      if (arg.tag != ShaderDispatchCommand::Argument::Tag::BUFFER)
        throw fail(i, "must be a buffer");
      std::shared_ptr<VulkanBuffer> b = _buffers.find(arg.handle);
      auto failure = [&](const std::string &m) { return fail(i, m); };
      backend::check_buffer_view(arg, b ? &b->size_bytes : nullptr, expected.element_stride,
                                 failure);
      auto [first, count] = backend::element_view(arg, "Vulkan", failure);
      if (b->allocated_bytes > limits.maxStorageBufferRange)
        throw fail(i, "is a buffer of " + std::to_string(b->size_bytes) +
                          " bytes, more than the " +
                          std::to_string(limits.maxStorageBufferRange) +
                          " bytes a storage buffer binding covers on " + _core->name);
      uint32_t view[2] = {uint32_t(first), uint32_t(count)};
      put(expected.offset, view, sizeof(view));
      buffers.push_back({expected.binding, b->buffer});
      keep_alive.push_back(std::move(b));
      break;
    }
    case VulkanArgument::Kind::Image:
    case VulkanArgument::Kind::Volume: {
      if (arg.tag != ShaderDispatchCommand::Argument::Tag::TEXTURE)
        throw fail(i, std::string("must be ") + kind_name(expected.kind));
      std::shared_ptr<VulkanTexture> t = _textures.find(arg.handle);
      if (!t)
        throw fail(i, "is an image that was destroyed");
      uint32_t dimension = expected.kind == VulkanArgument::Kind::Image ? 2 : 3;
      if (t->dimension != dimension)
        throw fail(i, std::string("must be ") + kind_name(expected.kind));
      if (expected.pixel_kind > 2 || !storage_matches(t->storage, expected.pixel_kind))
        throw fail(i, "has a pixel storage the kernel's texel type cannot use");
      VkImageView view = t->views[expected.pixel_kind];
      if (!view)
        throw fail(i, "has a format (VkFormat " +
                          std::to_string(int(t->formats[expected.pixel_kind])) +
                          ") that " + _core->name + " cannot use as a storage image");
      uint32_t desc[4] = {t->size[0], t->size[1], t->size[2], uint32_t(t->storage)};
      put(expected.offset, desc, sizeof(desc));
      images.push_back({expected.binding, view});
      if (expected.raw_binding) {
        // Reads fetch the raw integers through the uint view.
        if (!t->raw_view)
          throw fail(i, "has a storage without a uint view on " + _core->name);
        sampled.push_back({expected.raw_binding, t->raw_view});
      }
      keep_alive.push_back(std::move(t));
      break;
    }
    }
  }

  std::array<uint32_t, 3> size = command.dispatch_size();
  std::array<uint32_t, 3> block = info.block_size;
  if (size[0] == 0 || size[1] == 0 || size[2] == 0)
    throw RuntimeError("kernel " + shader->display_name + ": dispatch size " +
                       size_text(size) + " has no threads");
  std::array<uint32_t, 3> groups{};
  bool whole_blocks = true;
  for (int d = 0; d < 3; ++d) {
    groups[d] = uint32_t((uint64_t(size[d]) + block[d] - 1) / block[d]);
    whole_blocks = whole_blocks && size[d] % block[d] == 0;
  }
  // More blocks than the device dispatches at once go in pieces, each
  // from its base block (vkCmdDispatchBase: the invocation ids count from
  // it, so the kernel sees one dispatch).
  std::array<uint32_t, 3> max_groups{limits.maxComputeWorkGroupCount[0],
                                     limits.maxComputeWorkGroupCount[1],
                                     limits.maxComputeWorkGroupCount[2]};
  if (info.uses_barrier && !whole_blocks)
    throw RuntimeError("kernel " + shader->display_name + ": dispatch size " +
                       size_text(size) + " is not a multiple of the block size " +
                       size_text(block) +
                       "; a kernel with barriers must be dispatched over whole blocks on "
                       "the vulkan backend (the extra threads could not skip a barrier)");

  // This dispatch's argument buffer, at an aligned offset of the list's.
  VkDeviceSize alignment = std::max<VkDeviceSize>(limits.minStorageBufferOffsetAlignment, 16);
  VkDeviceSize offset = (arena->bytes.size() + alignment - 1) / alignment * alignment;
  arena->bytes.resize(offset);
  arena->bytes += bytes;
  // With bounds checks, the kernel's error record: zeroed, in the same
  // host-visible buffer, read back once the dispatch completed.
  constexpr VkDeviceSize record_bytes = luisa::opencl::kErrorRecordSize * sizeof(uint32_t);
  VkDeviceSize record_offset = 0;
  if (info.errors_binding) {
    record_offset = (arena->bytes.size() + alignment - 1) / alignment * alignment;
    arena->bytes.resize(record_offset + record_bytes);
  }

  VulkanCommand result;
  result.what = "kernel " + shader->display_name + " dispatched over " + size_text(size);
  result.descriptor_sets = 1;
  result.descriptor_buffers = uint32_t(1 + buffers.size() + (info.errors_binding ? 1 : 0));
  if (info.errors_binding) {
    std::vector<bool> captured;
    for (const ShaderDispatchCommand::Argument &arg : arguments)
      captured.push_back(arg.captured);
    result.completed = [arena, record_offset, shared = shader, captured = std::move(captured)] {
      const auto *record = reinterpret_cast<const uint32_t *>(
          static_cast<const std::byte *>(arena->buffer->memory.mapped) + record_offset);
      uint64_t count = backend::bounds_error_count(record);
      if (count == 0)
        return;
      std::string message =
          "kernel " + shared->display_name + ": " +
          backend::describe_bounds_error(
              record,
              [&](uint32_t i) -> std::string {
                if (i >= shared->info.arguments.size())
                  return {};
                return "argument #" + std::to_string(i) + " (" +
                       (i < captured.size() && captured[i] ? "a captured resource, " : "") +
                       kind_name(shared->info.arguments[i].kind) + ")";
              },
              shared->info.sites);
      if (count > 1)
        message += " (and " + std::to_string(count - 1) + " more)";
      throw RuntimeError(message);
    };
  }
  result.descriptor_images = uint32_t(images.size());
  result.descriptor_sampled = uint32_t(sampled.size());
  result.keep_alive = std::move(keep_alive);
  result.record = [shader = shader.get(), arena, offset, range = VkDeviceSize(bytes.size()),
                   errors_binding = info.errors_binding, record_offset,
                   buffers = std::move(buffers), images = std::move(images),
                   sampled = std::move(sampled), groups, max_groups,
                   push = std::array<uint32_t, 4>{size[0], size[1], size[2], 0},
                   what = result.what](VkCommandBuffer cb, DescriptorAllocator *descriptors) {
    VkDescriptorSet set = descriptors->allocate(shader->set_layout, what);
    std::vector<VkDescriptorBufferInfo> buffer_infos;
    std::vector<VkDescriptorImageInfo> image_infos;
    buffer_infos.reserve(buffers.size() + 2);
    // Reserved: the writes point into it.
    image_infos.reserve(images.size() + sampled.size());
    std::vector<VkWriteDescriptorSet> writes;
    auto write = [&](uint32_t binding, VkDescriptorType type) -> VkWriteDescriptorSet & {
      VkWriteDescriptorSet &w = writes.emplace_back();
      w = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
      w.dstSet = set;
      w.dstBinding = binding;
      w.descriptorCount = 1;
      w.descriptorType = type;
      return w;
    };
    buffer_infos.push_back({arena->buffer->buffer, offset, range});
    write(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER).pBufferInfo = &buffer_infos.back();
    for (auto [binding, buffer] : buffers) {
      buffer_infos.push_back({buffer, 0, VK_WHOLE_SIZE});
      write(binding, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER).pBufferInfo = &buffer_infos.back();
    }
    if (errors_binding) {
      buffer_infos.push_back({arena->buffer->buffer, record_offset, record_bytes});
      write(errors_binding, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER).pBufferInfo = &buffer_infos.back();
    }
    for (auto [binding, view] : images) {
      image_infos.push_back({VK_NULL_HANDLE, view, VK_IMAGE_LAYOUT_GENERAL});
      write(binding, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE).pImageInfo = &image_infos.back();
    }
    for (auto [binding, view] : sampled) {
      image_infos.push_back({VK_NULL_HANDLE, view, VK_IMAGE_LAYOUT_GENERAL});
      write(binding, VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE).pImageInfo = &image_infos.back();
    }
    vkUpdateDescriptorSets(shader->core->device, uint32_t(writes.size()), writes.data(), 0,
                           nullptr);
    vkCmdBindPipeline(cb, VK_PIPELINE_BIND_POINT_COMPUTE, shader->pipeline);
    vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_COMPUTE, shader->pipeline_layout, 0,
                            1, &set, 0, nullptr);
    vkCmdPushConstants(cb, shader->pipeline_layout, VK_SHADER_STAGE_COMPUTE_BIT, 0,
                       sizeof(push), push.data());
    for (uint32_t z = 0; z < groups[2]; z += max_groups[2])
      for (uint32_t y = 0; y < groups[1]; y += max_groups[1])
        for (uint32_t x = 0; x < groups[0]; x += max_groups[0])
          vkCmdDispatchBase(cb, x, y, z, std::min(max_groups[0], groups[0] - x),
                            std::min(max_groups[1], groups[1] - y),
                            std::min(max_groups[2], groups[2] - z));
  };
  return result;
}

void VulkanDevice::dispatch(uint64_t stream_handle, CommandList &&list) {
  if (_bindless->active())
    _bindless->rewrite(list);
  if (backend::HostGeometry::involved(list))
    _geometry->dispatch(stream_handle, std::move(list));
  else
    dispatch_now(stream_handle, std::move(list));
}

void VulkanDevice::dispatch_now(uint64_t stream_handle, CommandList &&list) {
  std::shared_ptr<VulkanStream> stream = _streams.find(stream_handle);
  if (!stream)
    throw RuntimeError("dispatch to a stream that was destroyed");
  // Every command is validated before anything of the list is queued.
  auto arena = std::make_shared<ArgumentArena>();
  std::vector<VulkanCommand> commands;
  commands.reserve(list.commands().size());
  CommandScheduler scheduler{stream->reorder()};
  for (auto &command : list.commands()) {
    commands.push_back(prepare(*command, arena));
    scheduler.add(*command);
  }
  if (!arena->bytes.empty()) {
    arena->buffer = create_vulkan_buffer(_core, arena->bytes.size(),
                                         VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true,
                                         "the argument buffers of a command list");
    std::memcpy(arena->buffer->memory.mapped, arena->bytes.data(), arena->bytes.size());
    arena->bytes.clear();
  }
  CommandSchedule schedule = scheduler.finish();
  _scheduled_commands += schedule.command_count();
  _scheduled_layers += schedule.layer_count();
  stream->submit(std::move(commands), std::move(schedule), std::move(list.callbacks()));
}

//===----------------------------------------------------------------------===//
// Shaders
//===----------------------------------------------------------------------===//

namespace {

/// Whether `data` is VkPipelineCache data of this device (the header
/// Vulkan defines: size, version, vendor, device, UUID).
bool pipeline_cache_matches(const std::string &data, const Core &core) {
  if (data.size() < 32)
    return false;
  uint32_t header[4];
  std::memcpy(header, data.data(), sizeof(header));
  return header[0] >= 32 && header[1] == VK_PIPELINE_CACHE_HEADER_VERSION_ONE &&
         header[2] == core.properties.vendorID && header[3] == core.properties.deviceID &&
         std::memcmp(data.data() + 16, core.pipeline_cache_uuid.data(), VK_UUID_SIZE) == 0;
}

} // namespace

std::string VulkanDevice::pipeline_cache_data(const std::string &key, bool &loaded) {
  loaded = false;
  {
    std::lock_guard lock{_cache_mutex};
    auto it = _pipeline_caches.find(key);
    if (it != _pipeline_caches.end())
      return it->second;
  }
  std::optional<std::string> data = _disk_cache->load(key);
  if (!data || !pipeline_cache_matches(*data, *_core))
    return {};
  loaded = true;
  return *data;
}

ResourceCreationInfo VulkanDevice::create_shader_from_spirv(const std::vector<uint32_t> &spirv,
                                                            const VulkanKernelInfo &info,
                                                            const std::string &display_name,
                                                            std::vector<ResourceUsage> usage,
                                                            const std::string &options) {
  const VkPhysicalDeviceLimits &limits = _core->properties.limits;
  std::string cannot_run = "cannot run kernel " + display_name + " on " + _core->name;
  std::string missing = missing_capabilities(_core->features, info.capabilities);
  if (!missing.empty())
    throw RuntimeError(cannot_run + ": it needs " + missing +
                       ", which the device does not support");
  uint64_t threads = uint64_t(info.block_size[0]) * info.block_size[1] * info.block_size[2];
  if (threads == 0 || threads > limits.maxComputeWorkGroupInvocations)
    throw RuntimeError(cannot_run + ": its block of " + std::to_string(threads) +
                       " threads exceeds the " +
                       std::to_string(limits.maxComputeWorkGroupInvocations) +
                       " invocations of a workgroup");
  for (int d = 0; d < 3; ++d)
    if (info.block_size[d] > limits.maxComputeWorkGroupSize[d])
      throw RuntimeError(cannot_run + ": its block size " +
                         std::to_string(info.block_size[d]) + " in dimension " +
                         std::to_string(d) + " exceeds the device's " +
                         std::to_string(limits.maxComputeWorkGroupSize[d]));
  if (info.shared_memory_bytes > limits.maxComputeSharedMemorySize)
    throw RuntimeError(cannot_run + ": it uses " + std::to_string(info.shared_memory_bytes) +
                       " bytes of shared memory, more than the device's " +
                       std::to_string(limits.maxComputeSharedMemorySize));
  if (spirv.empty())
    throw RuntimeError("cannot compile kernel " + display_name + " for vulkan: no SPIR-V");

  std::string what = "creating the pipeline of kernel " + display_name;
  auto shader = std::make_shared<VulkanShader>();
  shader->core = _core;
  shader->display_name = display_name;
  shader->info = info;
  shader->usage = std::move(usage);
  VkDevice device = _core->device;

  VkShaderModuleCreateInfo module_info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  module_info.codeSize = spirv.size() * sizeof(uint32_t);
  module_info.pCode = spirv.data();
  check(vkCreateShaderModule(device, &module_info, nullptr, &shader->module),
        "vkCreateShaderModule", what);

  std::vector<VkDescriptorSetLayoutBinding> bindings;
  bindings.push_back({0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT,
                      nullptr});
  for (const VulkanArgument &a : info.arguments) {
    if (a.kind == VulkanArgument::Kind::Value)
      continue;
    bool buffer = a.kind == VulkanArgument::Kind::Buffer;
    if (a.binding == 0 || std::any_of(bindings.begin(), bindings.end(),
                                      [&](const auto &b) { return b.binding == a.binding; }))
      throw RuntimeError("cannot compile kernel " + display_name +
                         " for vulkan: the code generator gave two arguments binding " +
                         std::to_string(a.binding));
    bindings.push_back({a.binding,
                        buffer ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER
                               : VK_DESCRIPTOR_TYPE_STORAGE_IMAGE,
                        1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr});
    (buffer ? shader->buffer_bindings : shader->image_bindings)++;
    if (a.raw_binding) {
      bindings.push_back({a.raw_binding, VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE, 1,
                          VK_SHADER_STAGE_COMPUTE_BIT, nullptr});
      shader->sampled_bindings++;
    }
  }
  if (info.errors_binding) {
    bindings.push_back({info.errors_binding, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1,
                        VK_SHADER_STAGE_COMPUTE_BIT, nullptr});
    shader->buffer_bindings++;
  }
  VkDescriptorSetLayoutCreateInfo set_info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  set_info.bindingCount = uint32_t(bindings.size());
  set_info.pBindings = bindings.data();
  check(vkCreateDescriptorSetLayout(device, &set_info, nullptr, &shader->set_layout),
        "vkCreateDescriptorSetLayout", what);
  VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, 4 * sizeof(uint32_t)};
  VkPipelineLayoutCreateInfo layout_info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  layout_info.setLayoutCount = 1;
  layout_info.pSetLayouts = &shader->set_layout;
  layout_info.pushConstantRangeCount = 1;
  layout_info.pPushConstantRanges = &push;
  check(vkCreatePipelineLayout(device, &layout_info, nullptr, &shader->pipeline_layout),
        "vkCreatePipelineLayout", what);

  // The pipeline cache: keyed by everything the pipeline depends on.
  std::string uuid;
  for (uint8_t byte : _core->pipeline_cache_uuid) {
    static const char digits[] = "0123456789abcdef";
    uuid += digits[byte >> 4];
    uuid += digits[byte & 15];
  }
  std::string_view code{reinterpret_cast<const char *>(spirv.data()),
                        spirv.size() * sizeof(uint32_t)};
  std::string key = ShaderCache::key(
      {"vulkan-pipeline", _core->name, _core->driver, uuid, options, info.name, code});
  bool loaded = false;
  std::string initial = pipeline_cache_data(key, loaded);
  VkPipelineCacheCreateInfo cache_info{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
  cache_info.initialDataSize = initial.size();
  cache_info.pInitialData = initial.data();
  VkPipelineCache cache = VK_NULL_HANDLE;
  if (vkCreatePipelineCache(device, &cache_info, nullptr, &cache) != VK_SUCCESS) {
    // Data the driver refuses: start empty.
    loaded = false;
    initial.clear();
    cache_info.initialDataSize = 0;
    cache_info.pInitialData = nullptr;
    check(vkCreatePipelineCache(device, &cache_info, nullptr, &cache), "vkCreatePipelineCache",
          what);
  }
  struct DestroyCache {
    VkDevice device;
    VkPipelineCache cache;
    ~DestroyCache() { vkDestroyPipelineCache(device, cache, nullptr); }
  } destroy_cache{device, cache};

  VkComputePipelineCreateInfo pipeline_info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  // Dispatches beyond maxComputeWorkGroupCount go in pieces from a base.
  pipeline_info.flags = VK_PIPELINE_CREATE_DISPATCH_BASE_BIT;
  pipeline_info.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  pipeline_info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  pipeline_info.stage.module = shader->module;
  pipeline_info.stage.pName = info.name.c_str();
  pipeline_info.layout = shader->pipeline_layout;
  check(vkCreateComputePipelines(device, cache, 1, &pipeline_info, nullptr, &shader->pipeline),
        "vkCreateComputePipelines", what + " (entry point " + info.name + ")");
  if (loaded)
    ++_pipelines_loaded;
  if (initial.empty()) {
    size_t size = 0;
    if (vkGetPipelineCacheData(device, cache, &size, nullptr) == VK_SUCCESS && size > 0) {
      std::string data(size, '\0');
      if (vkGetPipelineCacheData(device, cache, &size, data.data()) == VK_SUCCESS) {
        data.resize(size);
        _disk_cache->store(key, data);
        initial = std::move(data);
      }
    }
  }
  if (!initial.empty()) {
    std::lock_guard lock{_cache_mutex};
    _pipeline_caches.emplace(key, std::move(initial));
  }

  uint64_t handle = next_handle();
  _shaders.insert(handle, std::move(shader));
  return {handle, nullptr};
}

#ifdef LUISA_VULKAN_NO_CODEGEN
ResourceCreationInfo VulkanDevice::create_shader(const ShaderModule &module,
                                                 const ShaderOption &) {
  throw RuntimeError("cannot compile kernel @" + module.kernel_symbol +
                     " for vulkan: this build has no SPIR-V code generator "
                     "(LuisaCodegenSpirv)");
}
#endif

std::shared_ptr<DeviceInterface> create_device(const Context &context) {
  configure_mesa_cache();
  auto instance = std::make_shared<Instance>();
  std::vector<DeviceEntry> devices = instance->enumerate_devices();
  // The Context option wins over the environment variable.
  std::optional<std::string> option = context.option("vulkan.device");
  DeviceEntry entry =
      option ? select_device(devices, option->c_str(), "the Context option vulkan.device")
             : select_device(devices, std::getenv("LUISA_VULKAN_DEVICE"),
                             "LUISA_VULKAN_DEVICE");
  return std::make_shared<VulkanDevice>(std::move(instance), entry);
}

} // namespace luisa::compute::vulkan

//===- bindless_heap.h - bindless arrays as packed heaps --------*- C++ -*-===//
//
// How every backend implements bindless arrays, the same way on OpenCL 1.2
// (which cannot index an array of buffers or images in a kernel), Vulkan and
// the CPU: an array is one buffer of 32-bit words, the heap, holding a slot
// table and a copy of every resource in a slot. Kernels receive the heap in
// place of the array; luisa-lower-bindless rewrites their bindless ops into
// reads of it and calls of a sampling library written once in the DSL
// (tools/luisa-device-libraries/bindless_library.cpp, recorded at build time). The copies are kept current in stream order: a
// command that uses an array is preceded by a copy of each resource in it
// that a command has written since its last copy (buffers by a buffer copy,
// textures by a packing kernel that stores their texels as float4).
//
// Backends whose kernels can read memory at an address (the CPU: host
// pointers; Vulkan: buffer device addresses) give BindlessHeaps a way to
// find a buffer's address: buffer slots then hold the address instead of a
// copy, the kernels read through it (luisa-lower-bindless addresses=true),
// and the dispatches that use the array read those buffers (for the
// scheduler). A view whose offset is not a multiple of 4 is still copied.
//
// The heap, in words:
//   0        slot count, offset of the sRGB table, the heap's own device
//            address (low, high word; 0 without addresses)
//   4 + 8 s  slot s: kind (0 empty, 1 buffer copy, 2 image, 3 volume,
//            4 buffer by address), offset (buffer copies: the data's byte
//            offset; textures: its word offset; by address: the address's
//            low word), then buffers: size in bytes (by address: then the
//            address's high word); textures: width, height, depth,
//            sampler (filter | address << 1), mip levels, flags (1: sRGB)
//   then     256 words: the linear value (float bits) of each sRGB byte
//   then     the data, each resource at a 16-byte boundary; textures as
//            four words (the float bits of x, y, z, w) per texel, x fastest,
//            level after level (each max(1, size >> level) texels a side)
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/rhi/device_interface.h"
#include "resource_table.h"

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace luisa::compute::backend {

inline constexpr uint32_t kBindlessHeaderWords = 4;
inline constexpr uint32_t kBindlessSlotWords = 8;
inline constexpr uint32_t kBindlessSrgbTableWords = 256;

/// The heap access and sampling callables as MLIR bytecode (the library
/// luisa-lower-bindless links), and the kernels that pack an image (2) or
/// volume (3) of float (0), int (1) or uint (2) texels into a heap (as
/// floats) and make a mip level from the one before:
/// written in the DSL (tools/luisa-device-libraries/bindless_library.cpp),
/// recorded at build time (device_libraries.cpp).
[[nodiscard]] const std::string &bindless_library();
[[nodiscard]] ShaderModule bindless_pack_module(uint32_t dimension, uint32_t texel);
[[nodiscard]] ShaderModule bindless_downsample_module();

class BindlessHeaps {
public:
  /// Whether a buffer or texture handle names a live resource.
  using Alive = std::function<bool(uint64_t resource)>;
  /// The device address of a buffer, by handle (0: none).
  using AddressOf = std::function<uint64_t(uint64_t buffer)>;
  /// With `address_of`, buffer slots hold addresses (kernels must be
  /// lowered with addresses=true).
  BindlessHeaps(DeviceInterface &device, std::function<uint64_t()> next_handle, Alive alive,
                AddressOf address_of = {})
      : _device{device}, _next_handle{std::move(next_handle)}, _alive{std::move(alive)},
        _address_of{std::move(address_of)} {}
  BindlessHeaps(const BindlessHeaps &) = delete;
  BindlessHeaps &operator=(const BindlessHeaps &) = delete;

  [[nodiscard]] ResourceCreationInfo create(size_t size);
  void destroy(uint64_t handle) noexcept;

  /// Rewrites `list` for the backend: updates become uploads of slot tables,
  /// uses of arrays get the copies they need before them and the heap in
  /// place of the array. Every list must pass through here while arrays
  /// exist, so that writes to the resources in them are seen.
  void rewrite(CommandList &list);
  [[nodiscard]] bool active() const noexcept { return _count.load() != 0; }

private:
  struct Slot {
    BindlessModification resource;
    /// Byte offset and size of its copy in the heap.
    size_t heap_offset = 0;
    size_t heap_size = 0;
    /// The resource's write count when it was last copied, plus one (0: never).
    uint64_t copied = 0;
  };
  struct Array {
    std::vector<Slot> slots;
    uint64_t heap = invalid_resource_handle;
    size_t heap_bytes = 0;
    /// The slot table has changed since it was last uploaded.
    bool table_dirty = true;
  };

  void apply(Array &array, const BindlessArrayUpdateCommand &command);
  void prepare_use(Array &array, CommandList &out);

  /// A buffer slot read in place at its address (kind 4).
  [[nodiscard]] bool by_address(const BindlessModification &m) const noexcept {
    return _address_of && m.kind == BindlessModification::Kind::BUFFER && m.offset_bytes % 4 == 0;
  }

  DeviceInterface &_device;
  std::function<uint64_t()> _next_handle;
  Alive _alive;
  AddressOf _address_of;
  std::mutex _mutex;
  std::unordered_map<uint64_t, Array> _arrays;
  std::atomic<size_t> _count{0};
  /// Writes seen per buffer or texture in some array's slots (levels
  /// included), and how many slots hold it: only those are counted, and a
  /// resource no slot holds is forgotten.
  std::unordered_map<uint64_t, uint64_t> _writes;
  std::unordered_map<uint64_t, size_t> _references;
  void reference(const BindlessModification &m, bool add);
  /// The kernels that pack textures (2D, 3D; float, int, uint texels) and
  /// generate mip levels, compiled on first use.
  struct Kernel {
    uint64_t shader = invalid_resource_handle;
    std::vector<ResourceUsage> usage;
  };
  Kernel _pack[2][3];
  Kernel _downsample;
  Kernel &kernel(Kernel &k, const ShaderModule &module);
};

} // namespace luisa::compute::backend

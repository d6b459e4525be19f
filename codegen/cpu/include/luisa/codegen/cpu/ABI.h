//===- ABI.h - how CPU kernels are called -----------------------*- C++ -*-===//
//
// The binary interface between kernels compiled by codegen/cpu and the CPU
// backend that runs them. This header is plain C++ (no LLVM, no MLIR) so that
// the runtime and the code generator share one definition; the code
// generator's offsets are checked against it with static_asserts.
//
// A kernel's arguments travel in one argument buffer: argument i at the
// offset KernelInfo::arguments[i].offset gives, values in the memory layout
// of docs/ir.md, resources as the descriptors below.
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_CODEGEN_CPU_ABI_H
#define LUISA_CODEGEN_CPU_ABI_H

#include <cstddef>
#include <cstdint>

namespace luisa::cpu {

/// A buffer argument: its first element and its length in elements.
struct BufferDescriptor {
  void *data;
  uint64_t size;
};

/// The texel formats of images and volumes: channel count and bits per
/// channel. 8- and 16-bit integer channels are unorm in float images and
/// plain integers in int/uint images (docs/runtime.md).
enum class PixelStorage : uint16_t {
  BYTE1,
  BYTE2,
  BYTE4,
  SHORT1,
  SHORT2,
  SHORT4,
  INT1,
  INT2,
  INT4,
  HALF1,
  HALF2,
  HALF4,
  FLOAT1,
  FLOAT2,
  FLOAT4,
};

/// How the texels of an image are interpreted in kernels.
enum class PixelKind : uint16_t { FLOAT, INT, UINT };

/// An image or volume argument. Texels are stored densely, x fastest.
struct ImageDescriptor {
  void *data;
  uint32_t size[3];
  PixelStorage storage;
  PixelKind kind;
};

/// An accel argument: the backend's Embree scene and, per instance, its
/// object-to-world transform (row-major 3x4) and flags.
struct AccelDescriptor {
  /// The RTCScene of the top level (null when nothing was built).
  void *scene;
  const float *transforms;
  /// Per instance: bit 0 opaque.
  const uint32_t *flags;
  uint32_t instance_count;
  /// Whether some instance is not opaque (occlusion queries filter then).
  uint32_t has_non_opaque;
};

/// What luisa_cpu_trace_closest returns; `instance` is ~0u for a miss.
struct TraceHit {
  uint32_t instance;
  uint32_t primitive;
  float u, v, t;
};

/// The per-thread state a kernel reads its thread queries from. Each vector
/// occupies 16 bytes so that the kernel loads it as a vector<3xi32>.
struct alignas(16) ThreadContext {
  uint32_t thread_id[4];
  uint32_t block_id[4];
  uint32_t dispatch_size[4];
  uint32_t block_size[4];
  uint32_t dispatch_id[4];
  /// This block's shared memory (KernelInfo::sharedMemorySize bytes).
  void *shared;
  /// The backend's state of the dispatch (LaunchConfig::dispatch), for
  /// luisa_cpu_barrier and error reports.
  void *dispatch;
};

/// What a block-range entry needs to know about the dispatch.
struct alignas(16) LaunchConfig {
  uint32_t dispatch_size[4];
  uint32_t block_size[4];
  /// Number of blocks in each dimension.
  uint32_t grid_size[4];
  /// Copied into ThreadContext::dispatch.
  void *dispatch;
};

/// Entry point of a kernel without barriers: runs every thread of the blocks
/// with linear indices [begin, end) (x fastest) one after another.
using BlockRangeEntry = void (*)(const void *arguments,
                                 const LaunchConfig *launch, uint32_t begin,
                                 uint32_t end);

/// Entry point of a kernel with barriers: runs one thread, described by
/// `context`, which the backend runs as a fiber so that luisa_cpu_barrier can
/// switch to the block's other threads.
using ThreadEntry = void (*)(const void *arguments, ThreadContext *context);

namespace abi {
inline constexpr size_t kThreadIdOffset = offsetof(ThreadContext, thread_id);
inline constexpr size_t kBlockIdOffset = offsetof(ThreadContext, block_id);
inline constexpr size_t kDispatchSizeOffset =
    offsetof(ThreadContext, dispatch_size);
inline constexpr size_t kBlockSizeOffset = offsetof(ThreadContext, block_size);
inline constexpr size_t kDispatchIdOffset = offsetof(ThreadContext, dispatch_id);
inline constexpr size_t kSharedOffset = offsetof(ThreadContext, shared);
inline constexpr size_t kDispatchOffset = offsetof(ThreadContext, dispatch);
inline constexpr size_t kThreadContextSize = sizeof(ThreadContext);
inline constexpr size_t kThreadContextAlignment = alignof(ThreadContext);
inline constexpr size_t kLaunchDispatchSizeOffset =
    offsetof(LaunchConfig, dispatch_size);
inline constexpr size_t kLaunchBlockSizeOffset =
    offsetof(LaunchConfig, block_size);
inline constexpr size_t kLaunchGridSizeOffset = offsetof(LaunchConfig, grid_size);
inline constexpr size_t kLaunchDispatchOffset = offsetof(LaunchConfig, dispatch);
inline constexpr size_t kBufferDataOffset = offsetof(BufferDescriptor, data);
inline constexpr size_t kBufferSizeOffset = offsetof(BufferDescriptor, size);
inline constexpr size_t kImageDataOffset = offsetof(ImageDescriptor, data);
inline constexpr size_t kImageSizeOffset = offsetof(ImageDescriptor, size);
inline constexpr size_t kImageStorageOffset = offsetof(ImageDescriptor, storage);

/// The functions compiled kernels call; the CPU backend defines them.
inline constexpr const char *kBarrierFunction = "luisa_cpu_barrier";
inline constexpr const char *kBoundsErrorFunction = "luisa_cpu_bounds_error";
inline constexpr const char *kImageReadFloatFunction =
    "luisa_cpu_image_read_float";
inline constexpr const char *kImageReadIntFunction = "luisa_cpu_image_read_int";
inline constexpr const char *kImageWriteFloatFunction =
    "luisa_cpu_image_write_float";
inline constexpr const char *kImageWriteIntFunction =
    "luisa_cpu_image_write_int";
inline constexpr const char *kTraceClosestFunction = "luisa_cpu_trace_closest";
inline constexpr const char *kTraceAnyFunction = "luisa_cpu_trace_any";
inline constexpr const char *kInstanceTransformFunction =
    "luisa_cpu_instance_transform";
inline constexpr size_t kTraceHitInstanceOffset = offsetof(TraceHit, instance);
inline constexpr size_t kTraceHitPrimitiveOffset = offsetof(TraceHit, primitive);
inline constexpr size_t kTraceHitUOffset = offsetof(TraceHit, u);
inline constexpr size_t kTraceHitTOffset = offsetof(TraceHit, t);
} // namespace abi

} // namespace luisa::cpu

extern "C" {
/// Waits until every thread of the calling thread's block reached it.
void luisa_cpu_barrier(luisa::cpu::ThreadContext *context);
/// Reports a buffer access at `index` past the end of the buffer whose
/// descriptor is `buffer`; `site` is the access's "file:line:col". The
/// access itself is skipped (a read gives zero).
void luisa_cpu_bounds_error(luisa::cpu::ThreadContext *context,
                            const luisa::cpu::BufferDescriptor *buffer,
                            uint32_t index, const char *site);
/// Reads texel (x, y, z) as 4 floats (unorm and half formats are converted).
/// Coordinates outside the image are reported like buffer bounds errors and
/// read zero; writes there are dropped.
void luisa_cpu_image_read_float(luisa::cpu::ThreadContext *context,
                                const luisa::cpu::ImageDescriptor *image,
                                uint32_t x, uint32_t y, uint32_t z,
                                float *texel, const char *site);
/// Reads texel (x, y, z) as 4 32-bit integers.
void luisa_cpu_image_read_int(luisa::cpu::ThreadContext *context,
                              const luisa::cpu::ImageDescriptor *image,
                              uint32_t x, uint32_t y, uint32_t z,
                              int32_t *texel, const char *site);
void luisa_cpu_image_write_float(luisa::cpu::ThreadContext *context,
                                 const luisa::cpu::ImageDescriptor *image,
                                 uint32_t x, uint32_t y, uint32_t z,
                                 const float *texel, const char *site);
/// The closest hit of the ray o + t d, t in [t_min, t_max], among the
/// instances whose mask shares a bit with `mask` (Embree, robust mode).
void luisa_cpu_trace_closest(const luisa::cpu::AccelDescriptor *accel, float ox,
                             float oy, float oz, float dx, float dy, float dz,
                             float t_min, float t_max, uint32_t mask,
                             luisa::cpu::TraceHit *hit);
/// Whether the ray hits an opaque instance (1) or not (0).
uint32_t luisa_cpu_trace_any(const luisa::cpu::AccelDescriptor *accel, float ox,
                             float oy, float oz, float dx, float dy, float dz,
                             float t_min, float t_max, uint32_t mask);
/// Instance `index`'s object-to-world transform as a column-major 4x4
/// matrix; an index past the instance count gives the identity (on every
/// backend).
void luisa_cpu_instance_transform(luisa::cpu::ThreadContext *context,
                                  const luisa::cpu::AccelDescriptor *accel,
                                  uint32_t index, float *matrix, const char *site);
void luisa_cpu_image_write_int(luisa::cpu::ThreadContext *context,
                               const luisa::cpu::ImageDescriptor *image,
                               uint32_t x, uint32_t y, uint32_t z,
                               const int32_t *texel, const char *site);
}

#endif // LUISA_CODEGEN_CPU_ABI_H

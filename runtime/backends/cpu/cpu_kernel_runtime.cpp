//===- cpu_kernel_runtime.cpp - what compiled kernels call ----------------===//
//
// The functions of ABI.h that kernels call (barriers, bounds errors, texel
// access) and the fiber scheduler that gives barriers their meaning: every
// thread of a block is a fiber; a barrier switches back to the scheduler,
// which resumes the block's threads round-robin, so when a thread passes a
// barrier every other thread of the block has reached it (or finished).
//
//===----------------------------------------------------------------------===//

#include "cpu_device.h"

#include <boost/context/fiber.hpp>
#include <boost/context/stack_context.hpp>

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace luisa::compute::cpu {

namespace {

namespace bctx = boost::context;
using luisa::cpu::ImageDescriptor;
using luisa::cpu::PixelKind;
using luisa::cpu::ThreadContext;
using Storage = luisa::cpu::PixelStorage;

//===----------------------------------------------------------------------===//
// Fibers
//===----------------------------------------------------------------------===//

constexpr size_t kFiberStackSize = 256 * 1024;

/// A stack mapped once and reused by every fiber of one thread slot, with a
/// guard page below it so that an overflow faults instead of corrupting.
class SlotStack {
public:
  SlotStack() {
    size_t page = size_t(sysconf(_SC_PAGESIZE));
    _size = kFiberStackSize + page;
    _base = mmap(nullptr, _size, PROT_READ | PROT_WRITE,
                 MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (_base == MAP_FAILED)
      throw std::bad_alloc{};
    mprotect(_base, page, PROT_NONE);
  }
  ~SlotStack() { munmap(_base, _size); }
  SlotStack(const SlotStack &) = delete;
  SlotStack &operator=(const SlotStack &) = delete;

  /// The StackAllocator interface of Boost.Context, over this one stack.
  struct Allocator {
    SlotStack *stack;
    bctx::stack_context allocate() {
      bctx::stack_context context;
      context.size = stack->_size;
      context.sp = static_cast<char *>(stack->_base) + stack->_size;
      return context;
    }
    void deallocate(bctx::stack_context &) noexcept {}
  };

private:
  void *_base;
  size_t _size;
};

struct ThreadSlot {
  alignas(16) ThreadContext context{};
  SlotStack stack;
  bctx::fiber fiber;
  /// The scheduler, while this thread runs.
  bctx::fiber scheduler;
  bool finished = true;
};

struct WorkerState {
  std::vector<std::unique_ptr<ThreadSlot>> slots;
  std::vector<std::array<std::byte, 16>> shared;
  ThreadSlot *current = nullptr;
};

thread_local WorkerState worker;

} // namespace

void run_blocks_with_barriers(const CpuShader &shader, const void *arguments,
                              const luisa::cpu::LaunchConfig &launch,
                              uint32_t begin, uint32_t end) {
  const uint32_t *bs = launch.block_size, *ds = launch.dispatch_size,
                 *grid = launch.grid_size;
  size_t threads = size_t(bs[0]) * bs[1] * bs[2];
  while (worker.slots.size() < threads)
    worker.slots.push_back(std::make_unique<ThreadSlot>());
  size_t shared_chunks = (shader.info.sharedMemorySize + 15) / 16;
  if (worker.shared.size() < shared_chunks)
    worker.shared.resize(shared_chunks);
  luisa::cpu::ThreadEntry entry = shader.thread_entry;

  for (uint32_t linear = begin; linear < end; ++linear) {
    uint32_t block[3] = {linear % grid[0], linear / grid[0] % grid[1],
                         linear / grid[0] / grid[1]};
    uint32_t extent[3];
    for (int d = 0; d < 3; ++d)
      extent[d] = std::min(bs[d], ds[d] - block[d] * bs[d]);
    size_t count = 0;
    for (uint32_t z = 0; z < extent[2]; ++z)
      for (uint32_t y = 0; y < extent[1]; ++y)
        for (uint32_t x = 0; x < extent[0]; ++x) {
          ThreadSlot *slot = worker.slots[count++].get();
          ThreadContext &c = slot->context;
          uint32_t tid[3] = {x, y, z};
          for (int d = 0; d < 3; ++d) {
            c.thread_id[d] = tid[d];
            c.block_id[d] = block[d];
            c.dispatch_size[d] = ds[d];
            c.block_size[d] = bs[d];
            c.dispatch_id[d] = block[d] * bs[d] + tid[d];
          }
          c.shared = worker.shared.data();
          c.dispatch = launch.dispatch;
          slot->finished = false;
          slot->fiber = bctx::fiber(
              std::allocator_arg, SlotStack::Allocator{&slot->stack},
              [slot, entry, arguments](bctx::fiber &&scheduler) {
                slot->scheduler = std::move(scheduler);
                entry(arguments, &slot->context);
                slot->finished = true;
                return std::move(slot->scheduler);
              });
        }
    // Round-robin until every thread finished: one pass moves each thread
    // to its next barrier.
    bool running = true;
    while (running) {
      running = false;
      for (size_t i = 0; i < count; ++i) {
        ThreadSlot *slot = worker.slots[i].get();
        if (slot->finished)
          continue;
        worker.current = slot;
        slot->fiber = std::move(slot->fiber).resume();
        running |= !slot->finished;
      }
    }
    worker.current = nullptr;
  }
}

namespace {

//===----------------------------------------------------------------------===//
// Texels
//===----------------------------------------------------------------------===//

uint32_t channels(Storage s) {
  return pixel_storage_channel_count(static_cast<PixelStorage>(s));
}
size_t texel_size(Storage s) {
  return pixel_storage_size(static_cast<PixelStorage>(s));
}

std::byte *texel_address(const ImageDescriptor *image, uint32_t x, uint32_t y,
                         uint32_t z) {
  size_t index =
      (size_t(z) * image->size[1] + y) * image->size[0] + x;
  return static_cast<std::byte *>(image->data) + index * texel_size(image->storage);
}

bool in_range(ThreadContext *context, const ImageDescriptor *image,
              uint32_t x, uint32_t y, uint32_t z, const char *site) {
  if (x < image->size[0] && y < image->size[1] && z < image->size[2])
    return true;
  auto *state = static_cast<DispatchState *>(context->dispatch);
  std::string coordinate = "(" + std::to_string(x) + ", " + std::to_string(y) +
                           (image->size[2] > 1 || z ? ", " + std::to_string(z) : "") +
                           ")";
  std::string extent = std::to_string(image->size[0]) + " x " +
                       std::to_string(image->size[1]) +
                       (image->size[2] > 1 ? " x " + std::to_string(image->size[2]) : "");
  state->report("texel " + coordinate + " is outside " +
                state->describe_argument(image) + " of " + extent + " at " +
                site);
  return false;
}

/// The 4 channels of a texel as raw 32-bit lanes: floats for float images,
/// integers for int/uint images. Missing channels read (0, 0, 0, 1).
template <typename Lane>
void load(const ImageDescriptor *image, const std::byte *p, Lane *out) {
  Lane defaults[4] = {Lane(0), Lane(0), Lane(0), Lane(1)};
  std::copy(defaults, defaults + 4, out);
  uint32_t n = channels(image->storage);
  bool is_float = image->kind == PixelKind::FLOAT;
  bool is_signed = image->kind == PixelKind::INT;
  for (uint32_t i = 0; i < n; ++i) {
    switch (image->storage) {
    case Storage::BYTE1:
    case Storage::BYTE2:
    case Storage::BYTE4: {
      uint8_t v;
      std::memcpy(&v, p + i, 1);
      if (is_float)
        out[i] = Lane(float(v) / 255.0f);
      else
        out[i] = is_signed ? Lane(int8_t(v)) : Lane(v);
      break;
    }
    case Storage::SHORT1:
    case Storage::SHORT2:
    case Storage::SHORT4: {
      uint16_t v;
      std::memcpy(&v, p + 2 * i, 2);
      if (is_float)
        out[i] = Lane(float(v) / 65535.0f);
      else
        out[i] = is_signed ? Lane(int16_t(v)) : Lane(v);
      break;
    }
    case Storage::INT1:
    case Storage::INT2:
    case Storage::INT4:
    case Storage::FLOAT1:
    case Storage::FLOAT2:
    case Storage::FLOAT4:
      std::memcpy(&out[i], p + 4 * i, 4);
      break;
    case Storage::HALF1:
    case Storage::HALF2:
    case Storage::HALF4: {
      _Float16 v;
      std::memcpy(&v, p + 2 * i, 2);
      out[i] = Lane(float(v));
      break;
    }
    }
  }
}

template <typename Lane>
void store(const ImageDescriptor *image, std::byte *p, const Lane *in) {
  uint32_t n = channels(image->storage);
  bool is_float = image->kind == PixelKind::FLOAT;
  for (uint32_t i = 0; i < n; ++i) {
    switch (image->storage) {
    case Storage::BYTE1:
    case Storage::BYTE2:
    case Storage::BYTE4: {
      uint8_t v;
      if (is_float) {
        float f = std::clamp(float(in[i]), 0.0f, 1.0f);
        v = uint8_t(std::lround(std::isnan(f) ? 0.0f : f * 255.0f));
      } else {
        v = uint8_t(in[i]);
      }
      std::memcpy(p + i, &v, 1);
      break;
    }
    case Storage::SHORT1:
    case Storage::SHORT2:
    case Storage::SHORT4: {
      uint16_t v;
      if (is_float) {
        float f = std::clamp(float(in[i]), 0.0f, 1.0f);
        v = uint16_t(std::lround(std::isnan(f) ? 0.0f : f * 65535.0f));
      } else {
        v = uint16_t(in[i]);
      }
      std::memcpy(p + 2 * i, &v, 2);
      break;
    }
    case Storage::INT1:
    case Storage::INT2:
    case Storage::INT4:
    case Storage::FLOAT1:
    case Storage::FLOAT2:
    case Storage::FLOAT4:
      std::memcpy(p + 4 * i, &in[i], 4);
      break;
    case Storage::HALF1:
    case Storage::HALF2:
    case Storage::HALF4: {
      auto v = _Float16(float(in[i]));
      std::memcpy(p + 2 * i, &v, 2);
      break;
    }
    }
  }
}

} // namespace

} // namespace luisa::compute::cpu

using luisa::compute::cpu::DispatchState;
using luisa::compute::cpu::worker;

extern "C" void luisa_cpu_barrier(luisa::cpu::ThreadContext *) {
  luisa::compute::cpu::ThreadSlot *slot = worker.current;
  slot->scheduler = std::move(slot->scheduler).resume();
}

extern "C" void luisa_cpu_bounds_error(luisa::cpu::ThreadContext *context,
                                       const luisa::cpu::BufferDescriptor *buffer,
                                       uint32_t index, const char *site) {
  auto *state = static_cast<DispatchState *>(context->dispatch);
  state->report("index " + std::to_string(index) + " is out of bounds of " +
                state->describe_argument(buffer) + " of " +
                std::to_string(buffer->size) + " elements at " + site);
}

extern "C" void luisa_cpu_image_read_float(luisa::cpu::ThreadContext *context,
                                           const luisa::cpu::ImageDescriptor *image,
                                           uint32_t x, uint32_t y, uint32_t z,
                                           float *texel, const char *site) {
  using namespace luisa::compute::cpu;
  if (!in_range(context, image, x, y, z, site)) {
    std::fill(texel, texel + 4, 0.0f);
    return;
  }
  load(image, texel_address(image, x, y, z), texel);
}

extern "C" void luisa_cpu_image_read_int(luisa::cpu::ThreadContext *context,
                                         const luisa::cpu::ImageDescriptor *image,
                                         uint32_t x, uint32_t y, uint32_t z,
                                         int32_t *texel, const char *site) {
  using namespace luisa::compute::cpu;
  if (!in_range(context, image, x, y, z, site)) {
    std::fill(texel, texel + 4, 0);
    return;
  }
  load(image, texel_address(image, x, y, z), texel);
}

extern "C" void luisa_cpu_image_write_float(luisa::cpu::ThreadContext *context,
                                            const luisa::cpu::ImageDescriptor *image,
                                            uint32_t x, uint32_t y, uint32_t z,
                                            const float *texel, const char *site) {
  using namespace luisa::compute::cpu;
  if (in_range(context, image, x, y, z, site))
    store(image, texel_address(image, x, y, z), texel);
}

extern "C" void luisa_cpu_image_write_int(luisa::cpu::ThreadContext *context,
                                          const luisa::cpu::ImageDescriptor *image,
                                          uint32_t x, uint32_t y, uint32_t z,
                                          const int32_t *texel, const char *site) {
  using namespace luisa::compute::cpu;
  if (in_range(context, image, x, y, z, site))
    store(image, texel_address(image, x, y, z), texel);
}

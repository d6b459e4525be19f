//===- messages.h - what the backends' errors say -----------------*- C++ -*-===//
//
// Small pieces every backend's validation shares, so that their messages
// read the same: resource requests, byte ranges, dispatch sizes, and
// whether a texture's storage suits a kernel's texel kind.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "resource_table.h"

#include "luisa/runtime/error.h"
#include "luisa/runtime/rhi/command.h"
#include "luisa/runtime/rhi/pixel.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

namespace luisa::compute::backend {

/// The bytes of a buffer of `count` elements of `stride` bytes, or a
/// RuntimeError when that overflows.
[[nodiscard]] inline size_t buffer_bytes(size_t stride, size_t count) {
  if (stride != 0 && count > SIZE_MAX / stride)
    throw RuntimeError("a buffer of " + std::to_string(count) + " elements of " +
                       std::to_string(stride) + " bytes is too large");
  return stride * count;
}

/// A RuntimeError unless (width, height, depth) is a non-empty image
/// (dimension 2, depth 1) or volume (dimension 3).
inline void check_texture_request(uint32_t dimension, uint32_t width, uint32_t height,
                                  uint32_t depth) {
  if (width == 0 || height == 0 || depth == 0 || (dimension != 2 && dimension != 3) ||
      (dimension == 2 && depth != 1))
    throw RuntimeError("cannot create an image or volume of size " + std::to_string(width) +
                       " x " + std::to_string(height) + " x " + std::to_string(depth));
}

/// "[offset, offset + size)".
[[nodiscard]] inline std::string range_text(size_t offset, size_t size) {
  return "[" + std::to_string(offset) + ", " + std::to_string(offset + size) + ")";
}

/// "(x, y, z)".
[[nodiscard]] inline std::string size_text(std::array<uint32_t, 3> size) {
  return "(" + std::to_string(size[0]) + ", " + std::to_string(size[1]) + ", " +
         std::to_string(size[2]) + ")";
}

/// Whether texels of `storage` can be read as `pixel_kind` (0 float, else
/// int or uint): HALF and FLOAT are float-only, INT integer-only.
[[nodiscard]] inline bool storage_matches(PixelStorage storage, unsigned pixel_kind) {
  bool float_only = storage >= PixelStorage::HALF1;
  bool int_only = storage >= PixelStorage::INT1 && storage <= PixelStorage::INT4;
  return pixel_kind == 0 ? !int_only : !float_only;
}

/// The resource of a copy command, or "<what>: the <noun> was destroyed or
/// never created".
template <typename T>
[[nodiscard]] std::shared_ptr<T> find_or_throw(const ResourceTable<T> &table, uint64_t handle,
                                               const char *what, const char *noun) {
  std::shared_ptr<T> resource = table.find(handle);
  if (!resource)
    throw RuntimeError(std::string(what) + ": the " + noun + " was destroyed or never created");
  return resource;
}

/// A copy's byte range must lie inside its buffer.
inline void check_copy_range(size_t buffer_bytes, size_t offset, size_t size, const char *what) {
  if (offset > buffer_bytes || size > buffer_bytes - offset)
    throw RuntimeError(std::string(what) + " of bytes " + range_text(offset, size) +
                       " exceeds the buffer's " + std::to_string(buffer_bytes) + " bytes");
}

/// An image copy moves the whole image.
inline void check_texture_bytes(size_t texture_bytes, size_t size, const char *what) {
  if (size != texture_bytes)
    throw RuntimeError(std::string(what) + " of " + std::to_string(size) +
                       " bytes, the image has " + std::to_string(texture_bytes));
}

/// The checks every backend makes of a buffer argument: the buffer exists
/// (`buffer_bytes` null: destroyed), has the kernel's element stride, and
/// the view lies inside it. `fail(message)` gives the exception to throw.
template <typename Fail>
void check_buffer_view(const ShaderDispatchCommand::Argument &arg, const size_t *buffer_bytes,
                       size_t expected_stride, const Fail &fail) {
  if (!buffer_bytes)
    throw fail("is a buffer that was destroyed");
  if (arg.stride != expected_stride)
    throw fail("has elements of " + std::to_string(arg.stride) + " bytes, the kernel's have " +
               std::to_string(expected_stride));
  if (arg.offset > *buffer_bytes || arg.size > *buffer_bytes - arg.offset)
    throw fail("views bytes " + range_text(arg.offset, arg.size) + " of a buffer of " +
               std::to_string(*buffer_bytes));
}

/// A view must start and end at element boundaries (kernels index and
/// align by element on every backend).
template <typename Fail>
void check_whole_elements(const ShaderDispatchCommand::Argument &arg, const Fail &fail) {
  if (arg.stride == 0 || arg.offset % arg.stride || arg.size % arg.stride)
    throw fail("views bytes " + range_text(arg.offset, arg.size) + ", not whole elements of " +
               std::to_string(arg.stride) + " bytes");
}

/// A view as (first element, element count), for backends whose kernels
/// take element indices (OpenCL, Vulkan): whole elements, below 2^32.
template <typename Fail>
std::pair<size_t, size_t> element_view(const ShaderDispatchCommand::Argument &arg,
                                       const char *api, const Fail &fail) {
  check_whole_elements(arg, fail);
  size_t first = arg.offset / arg.stride, count = arg.size / arg.stride;
  if (first + count > UINT32_MAX)
    throw fail("views elements " + range_text(first, count) + ", beyond the 2^32 elements " +
               api + " kernels index");
  return {first, count};
}

} // namespace luisa::compute::backend

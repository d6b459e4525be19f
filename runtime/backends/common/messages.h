//===- messages.h - what the backends' errors say -----------------*- C++ -*-===//
//
// Small pieces every backend's validation shares, so that their messages
// read the same: byte ranges, dispatch sizes, and whether a texture's
// storage suits a kernel's texel kind.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/rhi/pixel.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace luisa::compute::backend {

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

} // namespace luisa::compute::backend

//===- pixel.h - texel storage formats --------------------------*- C++ -*-===//

#pragma once

#include <cstddef>
#include <cstdint>

namespace luisa::compute {

/// How an image or volume stores its texels: channel count and bits per
/// channel. BYTE and SHORT channels are unsigned normalized in float images
/// and plain integers in int/uint images. The numbering is shared with the
/// backends (codegen/cpu ABI.h).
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

[[nodiscard]] constexpr uint32_t pixel_storage_channel_count(PixelStorage s) noexcept {
  switch (s) {
  case PixelStorage::BYTE1:
  case PixelStorage::SHORT1:
  case PixelStorage::INT1:
  case PixelStorage::HALF1:
  case PixelStorage::FLOAT1:
    return 1;
  case PixelStorage::BYTE2:
  case PixelStorage::SHORT2:
  case PixelStorage::INT2:
  case PixelStorage::HALF2:
  case PixelStorage::FLOAT2:
    return 2;
  default:
    return 4;
  }
}

[[nodiscard]] constexpr size_t pixel_storage_size(PixelStorage s) noexcept {
  size_t channel = 1;
  switch (s) {
  case PixelStorage::BYTE1:
  case PixelStorage::BYTE2:
  case PixelStorage::BYTE4:
    channel = 1;
    break;
  case PixelStorage::SHORT1:
  case PixelStorage::SHORT2:
  case PixelStorage::SHORT4:
  case PixelStorage::HALF1:
  case PixelStorage::HALF2:
  case PixelStorage::HALF4:
    channel = 2;
    break;
  default:
    channel = 4;
    break;
  }
  return channel * pixel_storage_channel_count(s);
}

/// Whether images of texel type T (float, int or uint) may use the storage:
/// HALF and FLOAT are float-only, INT is integer-only.
template <typename T>
[[nodiscard]] constexpr bool pixel_storage_compatible(PixelStorage s) noexcept {
  bool is_float_storage = s >= PixelStorage::HALF1;
  bool is_int_storage = s >= PixelStorage::INT1 && s <= PixelStorage::INT4;
  if constexpr (sizeof(T) == 4 && T(0.5) != T(0))
    return !is_int_storage;
  else
    return !is_float_storage;
}

} // namespace luisa::compute

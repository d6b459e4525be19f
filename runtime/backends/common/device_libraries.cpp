//===- device_libraries.cpp - the device libraries, embedded --------------===//
//
// The DSL device libraries, recorded at build time by
// tools/luisa-device-libraries (so that the runtime does not depend on the
// DSL, DESIGN.md §1) and embedded here as bytes.
//
//===----------------------------------------------------------------------===//

#include "accel_traversal.h"
#include "bindless_heap.h"

#include <cstdint>

namespace luisa::compute::backend {

namespace {
#include "device_libraries.inc"

template <size_t N>
std::string bytes(const unsigned char (&data)[N]) {
  return std::string(reinterpret_cast<const char *>(data), N);
}
} // namespace

const std::string &accel_traversal_library() {
  static const std::string library = bytes(kAccelTraversal);
  return library;
}

const std::string &bindless_library() {
  static const std::string library = bytes(kBindlessLibrary);
  return library;
}

ShaderModule bindless_pack_module(uint32_t dimension, uint32_t texel) {
  const RecordedKernel &k = kBindlessPack[dimension == 2 ? 0 : 1][texel];
  return {k.symbol, k.dimension,
          std::string(reinterpret_cast<const char *>(k.bytecode), k.size), {}};
}

ShaderModule bindless_downsample_module() {
  return {kBindlessDownsample_symbol, kBindlessDownsample_dimension,
          bytes(kBindlessDownsample_bytecode), {}};
}

} // namespace luisa::compute::backend

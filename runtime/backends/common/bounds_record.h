//===- bounds_record.h - the error record of bounds-checked kernels -*- C++ -*-===//
//
// The OpenCL and SPIR-V generators' kernels record their first access out of
// range in the same record (luisa/codegen/opencl/ABI.h); the backends turn it
// into the CPU backend's words: "index 10 is out of bounds of argument #0 (a
// buffer) of 10 elements at main.cpp:42:16".
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/codegen/opencl/ABI.h"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace luisa::compute::backend {

/// How many accesses the record counted (64 bits in two words).
[[nodiscard]] inline uint64_t bounds_error_count(const uint32_t *record) {
  namespace abi = luisa::opencl;
  return uint64_t(record[abi::kErrorCount]) | uint64_t(record[abi::kErrorCountHigh]) << 32;
}

/// The first error of a record; `argument(i)` names kernel argument i
/// ("argument #0 (a buffer)"), `sites` are the kernel's access locations.
[[nodiscard]] inline std::string
describe_bounds_error(const uint32_t *r, const std::function<std::string(uint32_t)> &argument,
                      const std::vector<std::string> &sites) {
  namespace abi = luisa::opencl;
  bool texel = r[abi::kErrorKind] == abi::kErrorKindTexel;
  std::string what = argument(r[abi::kErrorArgument]);
  if (what.empty())
    what = texel ? "an image" : "a buffer";
  uint32_t site = r[abi::kErrorSite];
  std::string at = site < sites.size() ? sites[site] : "<unknown>";
  if (!texel)
    return "index " + std::to_string(r[abi::kErrorIndex]) + " is out of bounds of " + what +
           " of " + std::to_string(r[abi::kErrorSize]) + " elements at " + at;
  uint32_t z = r[abi::kErrorZ], depth = r[abi::kErrorDepth];
  std::string coordinate = "(" + std::to_string(r[abi::kErrorIndex]) + ", " +
                           std::to_string(r[abi::kErrorY]) +
                           (depth > 1 || z ? ", " + std::to_string(z) : "") + ")";
  std::string extent = std::to_string(r[abi::kErrorSize]) + " x " +
                       std::to_string(r[abi::kErrorHeight]) +
                       (depth > 1 ? " x " + std::to_string(depth) : "");
  return "texel " + coordinate + " is outside " + what + " of " + extent + " at " + at;
}

} // namespace luisa::compute::backend

//===- libraries.h - the device libraries luisa-device-libraries records -*- C++ -*-===//
//
// DSL programs the backends link into kernels or dispatch themselves,
// recorded at build time so that the runtime does not depend on the DSL
// (DESIGN.md §1): the ray traversal (accel_traversal.cpp), the bindless
// heap access and sampling library and the heap's packing and mip kernels
// (bindless_library.cpp).
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/rhi/device_interface.h"

#include <string>

namespace luisa::compute::backend {

/// MLIR bytecode of a module holding the traversal callables
/// (runtime/backends/common/accel_traversal.h).
[[nodiscard]] std::string record_accel_traversal();
/// MLIR bytecode of a module holding the heap callables (bindless_heap.h).
[[nodiscard]] std::string record_bindless_library();
/// The kernels that pack an image (2) or volume (3) of float (0), int (1) or
/// uint (2) texels into a heap, and that make a mip level from the one
/// before.
[[nodiscard]] ShaderModule bindless_pack_module(uint32_t dimension, uint32_t texel);
[[nodiscard]] ShaderModule bindless_downsample_module();

} // namespace luisa::compute::backend

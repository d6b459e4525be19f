//===- accel_traversal.h - the ray traversal kernels link -------*- C++ -*-===//
//
// Backends without Embree (OpenCL, Vulkan) trace rays in the kernel: an
// accel becomes the buffer of BvhWords that flatten_accel (host_bvh.h)
// writes, and luisa-lower-ray-queries replaces every ray query with a call
// of this library, written once in the DSL (tools/luisa-device-libraries/
// accel_traversal.cpp) and recorded at build time (device_libraries.cpp):
//
//   luisa.accel.trace_closest(words, origin, direction, t_min, t_max, mask)
//       -> TriangleHit (of a triangle or an analytic shape)
//   luisa.accel.trace_any(words, origin, direction, t_min, t_max, mask) -> i1
//   luisa.accel.instance_transform(words, index) -> float4x4
//
//===----------------------------------------------------------------------===//

#pragma once

#include <string>

namespace luisa::compute::backend {

/// The library as MLIR bytecode of a luisa module holding only the three
/// callables above (and what they call).
[[nodiscard]] const std::string &accel_traversal_library();

} // namespace luisa::compute::backend

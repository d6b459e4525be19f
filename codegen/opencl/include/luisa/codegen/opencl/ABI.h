//===- ABI.h - what bounds-checked OpenCL kernels record --------*- C++ -*-===//
//
// The part of the OpenCL kernel ABI (OpenCLCodegen.h) that the backend reads
// back: the layout of the `luisa_errors` buffer of a kernel translated with
// bounds checks. Plain C++ (no MLIR), shared by the code generator, whose
// preamble (lib/Preamble.h, luisa_record_error) writes these indices, and
// the OpenCL backend.
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_CODEGEN_OPENCL_ABI_H
#define LUISA_CODEGEN_OPENCL_ABI_H

namespace luisa::opencl {

/// The layout of a bounds-checked kernel's `luisa_errors` buffer (uints,
/// zero before the dispatch). Every access out of range counts itself; the
/// first to claim the record (kErrorClaimed 0 -> 1) describes itself in the
/// other fields.
enum ErrorRecord : unsigned {
  /// How many accesses were out of range, low 32 bits...
  kErrorCount = 0,
  /// 1 once an access claimed the record.
  kErrorClaimed = 1,
  /// The kernel argument accessed (its index in KernelInfo::arguments).
  kErrorArgument = 2,
  /// The buffer index, or the texel's x.
  kErrorIndex = 3,
  /// The buffer's size in elements, or the image's width.
  kErrorSize = 4,
  /// The index in KernelInfo::sites of the access's source location.
  kErrorSite = 5,
  /// kErrorKindBuffer or kErrorKindTexel.
  kErrorKind = 6,
  /// The texel's y and z.
  kErrorY = 7,
  kErrorZ = 8,
  /// The image's height and depth.
  kErrorHeight = 9,
  kErrorDepth = 10,
  /// ...and the high 32 bits of the count.
  kErrorCountHigh = 11,
  kErrorRecordSize = 12,
};
enum ErrorKind : unsigned { kErrorKindBuffer = 0, kErrorKindTexel = 1 };

} // namespace luisa::opencl

#endif // LUISA_CODEGEN_OPENCL_ABI_H

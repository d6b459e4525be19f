//===- OpenCLCodegen.h - luisa dialect to OpenCL C 1.2 ----------*- C++ -*-===//
//
// The OpenCL code generator: prints a module of the luisa dialect as
// readable OpenCL C 1.2 source, one `__kernel` per luisa.kernel and one
// function per callable. See docs/codegen.md, "OpenCL".
//
// The kernel ABI (what a backend binds, in this order, for each argument of
// the luisa kernel):
//
//   value of type T  one parameter of T's storage type, by value: exactly
//                    the `size` bytes of the value in the kernel memory
//                    layout (docs/ir.md; bools are one byte)
//   buffer<T>        three parameters: `__global T *data` (the cl_mem),
//                    `uint offset` (the view's first element) and
//                    `uint size` (its element count)
//   image/volume     two parameters: `__global uchar *data` (a cl_mem
//                    buffer holding the texels, rows tightly packed, no
//                    padding) and `uint4 desc` = (width, height, depth,
//                    PixelStorage code of luisa/runtime/rhi/pixel.h)
//
// and then `uint4 luisa_dispatch_size` = (x, y, z, 0), the dispatch size.
// With bounds checks (CodegenOptions::boundsChecks), a kernel that accesses
// a buffer or an image takes one more parameter, `__global uint
// *luisa_errors`: a zeroed buffer of kErrorRecordSize uints where it records
// its accesses out of range (ErrorRecord, luisa/codegen/opencl/ABI.h).
//
// The work-group size is the kernel's block size; the global size is the
// dispatch size rounded up to whole blocks. Kernels without barriers return
// at once in the threads beyond the dispatch size; a kernel with barriers
// must be dispatched over whole blocks (OpenCL 1.2 has no non-uniform
// work-groups).
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_CODEGEN_OPENCL_OPENCLCODEGEN_H
#define LUISA_CODEGEN_OPENCL_OPENCLCODEGEN_H

#include "luisa/codegen/opencl/ABI.h"

#include "mlir/IR/BuiltinOps.h"
#include "mlir/Support/LogicalResult.h"
#include "llvm/ADT/SmallVector.h"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace luisa::opencl {

struct CodegenOptions {
  /// Build with -cl-fast-relaxed-math (see buildOptions).
  bool fastMath = false;
  /// End statements with a `// file:line` comment naming the DSL source
  /// that made them (comments rather than #line, so that the line numbers
  /// of a build log are those of the generated source).
  bool locationComments = true;
  /// Check every buffer index (luisa.buffer_read, buffer_write, atomic,
  /// atomic_cas) against the buffer's size and every texel coordinate
  /// against the image's extent; out of range the access is skipped (a read
  /// or an atomic gives zero) and recorded in the kernel's trailing
  /// `luisa_errors` parameter (ErrorRecord). Off by default here; the
  /// OpenCL backend turns it on with ShaderOption::bounds_checks.
  bool boundsChecks = false;
};

/// One argument of a kernel, as the backend binds it.
struct ArgumentInfo {
  enum class Kind { Value, Buffer, Image, Volume };
  Kind kind = Kind::Value;
  /// Values: the size and alignment of the value in the kernel layout.
  uint64_t size = 0;
  uint64_t alignment = 1;
  /// Buffers: the size of an element in the kernel layout.
  uint64_t elementStride = 0;
  /// Images and volumes: how texels are read (0 float, 1 int, 2 uint).
  unsigned pixelKind = 0;
  /// The index of the argument's first OpenCL kernel parameter.
  unsigned firstParameter = 0;
};

struct KernelInfo {
  /// The luisa.kernel's symbol.
  std::string name;
  /// The `__kernel` function's name in the source.
  std::string entryName;
  unsigned dimension = 1;
  std::array<uint32_t, 3> blockSize{1, 1, 1};
  bool usesBarrier = false;
  llvm::SmallVector<ArgumentInfo> arguments;
  /// The index of the `uint4 luisa_dispatch_size` parameter.
  unsigned dispatchSizeParameter = 0;
  /// With bounds checks, when the kernel accesses a buffer or an image: the
  /// index of the trailing `__global uint *luisa_errors` parameter
  /// (ErrorRecord). None without bounds checks.
  std::optional<unsigned> errorsParameter;
  /// With bounds checks: the "file:line:col" of every checked access of the
  /// module, indexed by ErrorRecord's kErrorSite ("<unknown>" for an access
  /// without a file location).
  std::vector<std::string> sites;
};

/// Prints `module` (which luisa-expand-math may have run on, or not) as
/// OpenCL C. Ops that have no OpenCL equivalent yet (bindless arrays, ray
/// queries) are reported as errors at the op, through the context's
/// diagnostic handler, and the translation fails.
mlir::FailureOr<std::string>
translateToOpenCL(mlir::ModuleOp module, const CodegenOptions &options,
                  llvm::SmallVectorImpl<KernelInfo> *kernels = nullptr);

/// The options clBuildProgram needs for the generated source:
/// "-cl-std=CL1.2 -cl-fp32-correctly-rounded-divide-sqrt", plus
/// "-cl-fast-relaxed-math" for fast math.
std::string buildOptions(const CodegenOptions &options);

/// Registers `--luisa-to-opencl` with luisa-translate.
void registerToOpenCLTranslation();

} // namespace luisa::opencl

#endif // LUISA_CODEGEN_OPENCL_OPENCLCODEGEN_H

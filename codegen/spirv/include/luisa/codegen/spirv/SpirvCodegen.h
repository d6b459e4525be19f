//===- SpirvCodegen.h - luisa dialect to SPIR-V for Vulkan ------*- C++ -*-===//
//
// The SPIR-V code generator: emits a module of the luisa dialect as a SPIR-V
// 1.5 binary for Vulkan 1.2 compute, one GLCompute entry point per
// luisa.kernel (named after the kernel's symbol), callables as functions.
// The binary is built with glslang's spv::Builder (structured control flow
// with selection and loop merges; break, continue and return from nested
// constructs as GLSL has them) and validated in-process by SPIRV-Tools for
// vulkan1.2 with scalar block layout. See docs/codegen.md, "SPIR-V".
//
// The kernel ABI (what a backend binds), descriptor set 0:
//
//   binding 0        the argument buffer: a storage buffer (read-only) of
//                    KernelInfo::argumentBufferSize bytes holding, at each
//                    argument's ArgumentInfo::offset:
//                      value of type T  the value in the kernel memory
//                                       layout (docs/ir.md; bools one byte)
//                      buffer<T>        two uints: the view's first element
//                                       and its element count
//                      image/volume     uint4: width, height, depth and the
//                                       PixelStorage code (pixel.h)
//   binding b        for each buffer argument (ArgumentInfo::binding): a
//                    storage buffer bound to the whole VkBuffer, a runtime
//                    array of the element type with the element stride of
//                    the kernel layout;
//                    for each image/volume argument: a storage image
//                    (2D or 3D, format Unknown) that writes use
//                    (OpImageWrite: the device converts texels), whose
//                    sampled type is float, int or uint as
//                    ArgumentInfo::pixelKind says; the backend binds a
//                    VkImageView whose format has that numeric type (for
//                    int/uint images of BYTE/SHORT/INT storage, the _SINT or
//                    _UINT format of the storage) in VK_IMAGE_LAYOUT_GENERAL;
//                    and at rawBinding a sampled image of the _UINT view of
//                    the same texture, which reads fetch and convert
//                    (reads of texels written earlier in the same dispatch
//                    are not coherent with the writes)
//
// and a push constant block of one uvec4, (dispatch size x, y, z, 0). The
// layouts need the scalarBlockLayout feature (Vulkan 1.2 core, lavapipe and
// every desktop driver have it); 8- and 16-bit types need the device's 8-
// and 16-bit storage features and shaderInt8/Int16/Float16, 64-bit types
// shaderInt64/Float64 (KernelInfo::capabilities lists what a module uses).
//
// The workgroup size is the kernel's block size; the backend dispatches the
// dispatch size rounded up to whole blocks. Threads beyond the dispatch size
// return at once in kernels without barriers; a kernel with barriers must be
// dispatched over whole blocks.
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_CODEGEN_SPIRV_SPIRVCODEGEN_H
#define LUISA_CODEGEN_SPIRV_SPIRVCODEGEN_H

#include "mlir/IR/BuiltinOps.h"
#include "mlir/Support/LogicalResult.h"
#include "llvm/ADT/SmallVector.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace luisa::spirv {

struct CodegenOptions {
  /// Allow reassociation and contraction (no NoContraction decorations).
  bool fastMath = false;
  /// Without fast math: compute the f32 transcendental functions, fmod and
  /// fma with Luisa's precise library (in f64, within the ULP bounds of
  /// docs/dsl.md; needs Float64 and Int64) rather than GLSL.std.450's, whose
  /// accuracy is the driver's. A backend turns it off for a device without
  /// 64-bit types.
  bool preciseMath = true;
  /// Run spirv-opt's performance passes on the validated binary.
  bool optimize = false;
  /// Emit OpLine debug locations back to the DSL source.
  bool debugLocations = true;
  /// Check every buffer index (reads, writes, atomics) against the view's
  /// size and every texel coordinate against the image's extent; out of
  /// range the access is skipped (a read or an atomic gives zero) and
  /// recorded in the kernel's error record (KernelInfo::errorsBinding), the
  /// same record as the OpenCL generator's (luisa/codegen/opencl/ABI.h).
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
  /// The byte offset of the argument's entry in the argument buffer.
  uint32_t offset = 0;
  /// Buffers, images and volumes: the descriptor binding of its storage
  /// buffer or storage image (set 0; binding 0 is the argument buffer).
  uint32_t binding = 0;
  /// Images and volumes: the binding of a sampled image (sampled type uint)
  /// that the backend binds to the _UINT view of the texture's storage
  /// (R8G8B8A8_UINT for BYTE4, R32_UINT for FLOAT1, …): every read fetches
  /// the raw integers there (OpImageFetch, which needs no format) and
  /// converts them as the storage says, exactly.
  uint32_t rawBinding = 0;
};

struct KernelInfo {
  /// The luisa.kernel's symbol, also the entry point's name.
  std::string name;
  unsigned dimension = 1;
  std::array<uint32_t, 3> blockSize{1, 1, 1};
  bool usesBarrier = false;
  llvm::SmallVector<ArgumentInfo> arguments;
  /// Bytes of the argument buffer (at least 16).
  uint32_t argumentBufferSize = 16;
  /// Bytes of workgroup (shared) memory the kernel declares.
  uint64_t sharedMemoryBytes = 0;
  /// With bounds checks, for a kernel with buffer or image arguments: the
  /// binding of a storage buffer of kErrorRecordSize uints (zero before the
  /// dispatch) where out-of-range accesses count themselves and the first
  /// describes itself (0: none). Argument indices in the record are
  /// indices into `arguments`.
  uint32_t errorsBinding = 0;
  /// With bounds checks: "file:line:col" of every checked access of the
  /// module, indexed by the record's kErrorSite.
  std::vector<std::string> sites;
  /// Device features the module needs beyond Vulkan 1.2 compute:
  /// "Int8", "Int16", "Float16", "Int64", "Float64" (SPIR-V capability
  /// names).
  std::vector<std::string> capabilities;
};

/// Emits `module` (which luisa-expand-math may have run on, or not) as a
/// SPIR-V binary and validates it. Ops that have no SPIR-V lowering yet
/// (bindless arrays, ray queries) are reported as errors at the op, through
/// the context's diagnostic handler, and the translation fails; so does a
/// module the validator rejects (an internal error, with its message).
mlir::FailureOr<std::vector<uint32_t>>
translateToSpirv(mlir::ModuleOp module, const CodegenOptions &options,
                 llvm::SmallVectorImpl<KernelInfo> *kernels = nullptr);

/// SPIR-V assembly of `binary` (spirv-dis's), or the disassembler's error.
std::string disassemble(const std::vector<uint32_t> &binary);

/// Validates `binary` for vulkan1.2 with scalar block layout; on failure
/// returns false and sets `message`.
bool validate(const std::vector<uint32_t> &binary, std::string &message);

/// Registers `--luisa-to-spirv` with luisa-translate (a binary;
/// `--luisa-spirv-text` writes the disassembly instead).
void registerToSpirvTranslation();

} // namespace luisa::spirv

#endif // LUISA_CODEGEN_SPIRV_SPIRVCODEGEN_H

//===- CpuCodegen.h - luisa dialect to LLVM IR ------------------*- C++ -*-===//
//
// The CPU code generator: lowers a module of the luisa dialect to the LLVM
// dialect (the convert-luisa-to-llvm pass), translates it to LLVM IR, adds
// the entry points of ABI.h for every kernel and optimizes the result. See
// docs/codegen.md.
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_CODEGEN_CPU_CPUCODEGEN_H
#define LUISA_CODEGEN_CPU_CPUCODEGEN_H

#include "mlir/IR/BuiltinOps.h"
#include "mlir/Pass/Pass.h"
#include "llvm/ADT/SmallVector.h"

#include <array>
#include <memory>
#include <string>

namespace llvm {
class LLVMContext;
class Module;
class TargetMachine;
} // namespace llvm

namespace luisa::cpu {

struct CodegenOptions {
  /// Attach fast-math flags to every floating-point operation (except the
  /// NaN and infinity tests, which keep their meaning).
  bool fastMath = false;
  /// LLVM optimization level, 0 to 3.
  unsigned optLevel = 3;
  /// Check every buffer index and report accesses out of range through
  /// luisa_cpu_bounds_error instead of touching memory there.
  bool boundsChecks = true;
};

/// What the runtime needs to know about one argument of a kernel.
struct ArgumentInfo {
  enum class Kind { Value, Buffer, Image, Volume, Bindless, Accel };
  Kind kind = Kind::Value;
  /// Offset in the argument buffer, size and alignment there.
  uint64_t offset = 0;
  uint64_t size = 0;
  uint64_t alignment = 1;
  /// Buffers: the size of an element in the kernel's layout.
  uint64_t elementStride = 0;
  /// Images and volumes: how texels are read (0 float, 1 int, 2 uint).
  unsigned pixelKind = 0;
};

/// A compiled kernel's interface: its entry point and its argument layout.
struct KernelInfo {
  std::string name;
  /// The symbol of the entry point: a BlockRangeEntry or, when the kernel
  /// uses barriers, a ThreadEntry (see ABI.h).
  std::string entrySymbol;
  bool usesBarrier = false;
  unsigned dimension = 1;
  std::array<uint32_t, 3> blockSize{1, 1, 1};
  uint64_t sharedMemorySize = 0;
  llvm::SmallVector<ArgumentInfo> arguments;
  uint64_t argumentBufferSize = 0;
  uint64_t argumentBufferAlignment = 1;
};

/// The pass that lowers the luisa dialect (after luisa-expand-math) to the
/// LLVM dialect: kernels become `luisa.kernel.<name>` thread functions,
/// callables `luisa.callable.<name>`, each with a trailing context pointer.
std::unique_ptr<mlir::Pass> createConvertLuisaToLLVMPass(bool fastMath = false,
                                                         bool boundsChecks = false);
void registerConvertLuisaToLLVMPass();

/// Collects the interface of every kernel in a luisa module.
llvm::SmallVector<KernelInfo> getKernelInfo(mlir::ModuleOp module);

/// Lowers a luisa module to LLVM IR with entry points, unoptimized. The module
/// is modified (lowered to the LLVM dialect). Errors are reported through
/// the context's diagnostic handler at the offending op.
std::unique_ptr<llvm::Module> translateToLLVMIR(mlir::ModuleOp module,
                                                llvm::LLVMContext &llvmContext,
                                                const CodegenOptions &options);

/// Runs LLVM's -O<level> pipeline for the given target machine (or the
/// host's, when null) over the module.
void optimizeModule(llvm::Module &module, unsigned optLevel,
                    llvm::TargetMachine *targetMachine);

/// Registers the `--luisa-to-llvmir` translation of luisa-translate.
void registerToLLVMIRTranslation();

} // namespace luisa::cpu

#endif // LUISA_CODEGEN_CPU_CPUCODEGEN_H

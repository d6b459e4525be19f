//===- luisa-opt.cpp - the luisa IR optimizer driver ----------------------===//
//
// MlirOptMain over the luisa dialect, the upstream dialects its kernels use
// and the generic MLIR passes. Reads .lir text or .lirb bytecode (detected by
// the bytecode magic), writes text or, with --emit-bytecode, bytecode.
//
// Bytecode input is first read once in a child process (see
// luisa::ir::checkBytecodeIsolated): corrupted files that would crash or
// silently fail MLIR 19's bytecode reader become located errors; only then
// does MlirOptMain run.
//
//===----------------------------------------------------------------------===//

#include "luisa/codegen/cpu/CpuCodegen.h"
#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/ModuleIO.h"
#include "luisa/passes/Passes.h"

#include "mlir/Dialect/ControlFlow/IR/ControlFlow.h"
#include "mlir/Dialect/Func/IR/FuncOps.h"
#include "mlir/Dialect/LLVMIR/LLVMDialect.h"
#include "mlir/IR/DialectRegistry.h"
#include "mlir/Support/FileUtilities.h"
#include "mlir/Tools/mlir-opt/MlirOptMain.h"
#include "mlir/Transforms/Passes.h"
#include "llvm/Support/InitLLVM.h"
#include "llvm/Support/MemoryBuffer.h"
#include "llvm/Support/SourceMgr.h"
#include "llvm/Support/ToolOutputFile.h"

using namespace mlir;

namespace {

/// Prints what the luisa passes counted, for -mlir-pass-statistics: Debian's
/// LLVM is built without statistics, so MLIR's own report is empty.
void printLuisaPassStatistics() {
  auto passes = luisa::ir::takePassCounters();
  if (passes.empty())
    return;
  llvm::errs() << "===-------------------------------------------------------------"
                  "------------===\n"
               << "                       ... Luisa pass statistics ...\n"
               << "===-------------------------------------------------------------"
                  "------------===\n";
  for (const auto &[pass, counters] : passes) {
    llvm::errs() << "'" << pass << "'\n";
    for (const luisa::ir::PassCounter &c : counters)
      llvm::errs() << "  (S) " << c.value << " " << c.name << " - " << c.description << "\n";
  }
}

} // namespace

int main(int argc, char **argv) {
  llvm::InitLLVM initLLVM(argc, argv);
  registerTransformsPasses();
  luisa::ir::registerLuisaPasses();
  luisa::ir::registerPipelines();
  luisa::cpu::registerConvertLuisaToLLVMPass();
  DialectRegistry registry;
  luisa::ir::registerLuisaDialects(registry);
  registry.insert<LLVM::LLVMDialect, cf::ControlFlowDialect, func::FuncDialect>();

  auto [inputFilename, outputFilename] = registerAndParseCLIOptions(
      argc, argv, "Luisa kernel IR optimizer driver\n", registry);
  MlirOptMainConfig config = MlirOptMainConfig::createFromCLOptions();
  bool statistics = false;
  for (int i = 1; i < argc; ++i)
    if (llvm::StringRef(argv[i]).ltrim('-').starts_with("mlir-pass-statistics"))
      statistics = true;

  if (config.shouldShowDialects())
    return asMainReturnCode(
        MlirOptMain(argc, argv, inputFilename, outputFilename, registry));

  std::string errorMessage;
  std::unique_ptr<llvm::MemoryBuffer> input =
      openInputFile(inputFilename, &errorMessage);
  if (!input) {
    llvm::errs() << errorMessage << "\n";
    return 1;
  }
  if (luisa::ir::isBytecode(input->getBuffer())) {
    if (failed(luisa::ir::checkBytecodeIsolated(*input, registry, llvm::errs())))
      return 1;
  } else if (std::optional<size_t> offset =
                 luisa::ir::findExcessiveNesting(input->getBuffer())) {
    llvm::SourceMgr sourceMgr;
    sourceMgr.AddNewSourceBuffer(
        llvm::MemoryBuffer::getMemBuffer(input->getMemBufferRef(),
                                         /*RequiresNullTerminator=*/false),
        llvm::SMLoc());
    sourceMgr.PrintMessage(
        llvm::SMLoc::getFromPointer(input->getBufferStart() + *offset),
        llvm::SourceMgr::DK_Error,
        "brackets nest deeper than " + llvm::Twine(luisa::ir::kMaxTextNesting) +
            " levels; the input is not a plausible kernel");
    return 1;
  }

  std::unique_ptr<llvm::ToolOutputFile> output =
      openOutputFile(outputFilename, &errorMessage);
  if (!output) {
    llvm::errs() << errorMessage << "\n";
    return 1;
  }
  LogicalResult result = MlirOptMain(output->os(), std::move(input), registry, config);
  if (statistics)
    printLuisaPassStatistics();
  if (failed(result))
    return 1;
  output->keep();
  return 0;
}

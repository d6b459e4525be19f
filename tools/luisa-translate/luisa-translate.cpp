//===- luisa-translate.cpp - the luisa code generator driver --------------===//
//
// Translates .lir / .lirb modules with one of the registered code
// generators:
//
//   luisa-translate --luisa-to-llvmir kernel.lir [--luisa-opt-level=3]
//
// Like luisa-opt it supports -split-input-file and -verify-diagnostics, and
// checks bytecode in a child process first (see luisa::ir::checkBytecodeIsolated)
// so that corrupted input is a located error, never a crash.
//
//===----------------------------------------------------------------------===//

#include "luisa/codegen/cpu/CpuCodegen.h"
#include "luisa/codegen/opencl/OpenCLCodegen.h"
#include "luisa/codegen/spirv/SpirvCodegen.h"
#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/ModuleIO.h"

#include "mlir/IR/AsmState.h"
#include "mlir/IR/Diagnostics.h"
#include "mlir/IR/DialectRegistry.h"
#include "mlir/IR/MLIRContext.h"
#include "mlir/Support/FileUtilities.h"
#include "mlir/Support/ToolUtilities.h"
#include "mlir/Tools/mlir-translate/Translation.h"
#include "llvm/Support/CommandLine.h"
#include "llvm/Support/InitLLVM.h"
#include "llvm/Support/MemoryBuffer.h"
#include "llvm/Support/SourceMgr.h"
#include "llvm/Support/ToolOutputFile.h"

using namespace mlir;

int main(int argc, char **argv) {
  llvm::InitLLVM initLLVM(argc, argv);
  luisa::cpu::registerToLLVMIRTranslation();
  luisa::opencl::registerToOpenCLTranslation();
  luisa::spirv::registerToSpirvTranslation();

  static llvm::cl::opt<std::string> inputFilename(
      llvm::cl::Positional, llvm::cl::desc("<input file>"), llvm::cl::init("-"));
  static llvm::cl::opt<std::string> outputFilename(
      "o", llvm::cl::desc("Output filename"), llvm::cl::value_desc("filename"),
      llvm::cl::init("-"));
  static llvm::cl::opt<bool> splitInputFile(
      "split-input-file",
      llvm::cl::desc("Split the input on '// -----' and translate each chunk"));
  static llvm::cl::opt<bool> verifyDiagnostics(
      "verify-diagnostics",
      llvm::cl::desc("Check that emitted diagnostics match expected-* lines"));
  llvm::cl::opt<const Translation *, false, TranslationParser> translation(
      llvm::cl::desc("Translation to perform"), llvm::cl::Required);
  registerAsmPrinterCLOptions();
  registerMLIRContextCLOptions();
  llvm::cl::ParseCommandLineOptions(argc, argv, "Luisa code generator driver\n");

  std::string errorMessage;
  std::unique_ptr<llvm::MemoryBuffer> input =
      openInputFile(inputFilename, &errorMessage);
  if (!input) {
    llvm::errs() << errorMessage << "\n";
    return 1;
  }
  DialectRegistry registry;
  luisa::ir::registerLuisaDialects(registry);
  if (luisa::ir::isBytecode(input->getBuffer())) {
    if (failed(luisa::ir::checkBytecodeIsolated(*input, registry, llvm::errs())))
      return 1;
  } else if (std::optional<size_t> offset =
                 luisa::ir::findExcessiveNesting(input->getBuffer())) {
    llvm::SourceMgr sourceMgr;
    sourceMgr.AddNewSourceBuffer(
        llvm::MemoryBuffer::getMemBuffer(input->getMemBufferRef(), false),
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

  auto processChunk = [&](std::unique_ptr<llvm::MemoryBuffer> chunk,
                          llvm::raw_ostream &os) -> LogicalResult {
    MLIRContext context(registry);
    context.printOpOnDiagnostic(!verifyDiagnostics);
    auto sourceMgr = std::make_shared<llvm::SourceMgr>();
    sourceMgr->AddNewSourceBuffer(std::move(chunk), llvm::SMLoc());
    if (verifyDiagnostics) {
      SourceMgrDiagnosticVerifierHandler handler(*sourceMgr, &context);
      (void)(*translation)(sourceMgr, os, &context);
      return handler.verify();
    }
    SourceMgrDiagnosticHandler handler(*sourceMgr, &context);
    return (*translation)(sourceMgr, os, &context);
  };
  if (failed(splitAndProcessBuffer(std::move(input), processChunk, output->os(),
                                   splitInputFile ? kDefaultSplitMarker : "",
                                   kDefaultSplitMarker)))
    return 1;
  output->keep();
  return 0;
}

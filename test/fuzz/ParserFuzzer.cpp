//===- ParserFuzzer.cpp - libFuzzer target for reading luisa IR -----------===//
//
// Feeds arbitrary bytes to the parser, the verifier and the bytecode reader,
// the way every tool reads a .lir or .lirb file: bytecode first through
// luisa::ir::checkBytecodeIsolated, then luisa::ir::parseModule.
// Beyond "no crash", a module that parses must also survive the round trips
// the tools promise: print -> parse, and bytecode write -> read -> print
// giving the same text. A broken promise traps, so libFuzzer reports it.
//
// Run it with `make fuzz` (scripts/fuzz.sh); see docs/testing.md.
//
//===----------------------------------------------------------------------===//

#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/ModuleIO.h"

#include "mlir/IR/Diagnostics.h"
#include "mlir/IR/MLIRContext.h"
#include "llvm/Support/MemoryBuffer.h"
#include "llvm/Support/SourceMgr.h"
#include "llvm/Support/raw_ostream.h"

#include <cstdint>
#include <cstdlib>

using namespace mlir;

namespace {

const DialectRegistry &getRegistry() {
  static DialectRegistry *registry = [] {
    auto *r = new DialectRegistry();
    luisa::ir::registerLuisaDialects(*r);
    return r;
  }();
  return *registry;
}

MLIRContext &getContext() {
  static MLIRContext *context = [] {
    auto *ctx = new MLIRContext(getRegistry(), MLIRContext::Threading::DISABLED);
    ctx->loadAllAvailableDialects();
    // Diagnostics are expected on bad input; keep the fuzzer's output quiet
    // unless LUISA_FUZZ_VERBOSE is set (to see why a broken promise broke).
    bool verbose = std::getenv("LUISA_FUZZ_VERBOSE") != nullptr;
    ctx->getDiagEngine().registerHandler([verbose](Diagnostic &diag) {
      if (verbose)
        llvm::errs() << diag.getLocation() << ": " << diag.str() << "\n";
      return success();
    });
    return ctx;
  }();
  return *context;
}

OwningOpRef<ModuleOp> parse(StringRef data, StringRef name) {
  llvm::SourceMgr sourceMgr;
  sourceMgr.AddNewSourceBuffer(llvm::MemoryBuffer::getMemBufferCopy(data, name),
                               llvm::SMLoc());
  return luisa::ir::parseModule(sourceMgr, &getContext());
}

std::string print(ModuleOp module) {
  std::string text;
  llvm::raw_string_ostream os(text);
  module.print(os, OpPrintingFlags().enableDebugInfo());
  return text;
}

[[noreturn]] void brokenPromise(const char *what, StringRef text) {
  llvm::errs() << "luisa-ir-fuzzer: " << what << "\n" << text << "\n";
  std::abort();
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  StringRef input(reinterpret_cast<const char *>(data), size);
  if (luisa::ir::isBytecode(input)) {
    // Untrusted bytecode goes through the same isolation as in the tools:
    // MLIR 19's reader can corrupt the heap on malformed files, which would
    // poison every later input of this process.
    auto buffer = llvm::MemoryBuffer::getMemBuffer(input, "fuzz-input",
                                                   /*RequiresNullTerminator=*/false);
    std::string diagnostics;
    llvm::raw_string_ostream os(diagnostics);
    if (failed(luisa::ir::checkBytecodeIsolated(*buffer, getRegistry(), os))) {
      if (os.str().find("error: ") == std::string::npos)
        brokenPromise("bytecode rejected without a diagnostic", os.str());
      return 0;
    }
  }
  OwningOpRef<ModuleOp> module = parse(input, "fuzz-input");
  if (!module)
    return 0;

  std::string text = print(*module);
  OwningOpRef<ModuleOp> reparsed = parse(text, "printed");
  if (!reparsed)
    brokenPromise("printed IR does not parse back", text);
  if (print(*reparsed) != text)
    brokenPromise("printed IR does not print back identically", text);

  std::string bytecode;
  llvm::raw_string_ostream os(bytecode);
  if (failed(luisa::ir::writeModule(*module, os, /*bytecode=*/true)))
    brokenPromise("bytecode writer failed", text);
  OwningOpRef<ModuleOp> fromBytecode = parse(os.str(), "bytecode");
  if (!fromBytecode)
    brokenPromise("written bytecode does not read back", text);
  if (print(*fromBytecode) != text)
    brokenPromise("bytecode round trip changed the module", text);
  return 0;
}

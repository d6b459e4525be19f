//===- ModuleIO.h - reading and writing luisa modules ------------*- C++ -*-===//
//
// The one way every tool and the runtime read .lir text and .lirb bytecode.
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_IR_MODULEIO_H
#define LUISA_IR_MODULEIO_H

#include "mlir/IR/BuiltinOps.h"
#include "mlir/IR/OwningOpRef.h"

#include <optional>

namespace llvm {
class SourceMgr;
class raw_ostream;
} // namespace llvm

namespace llvm {
class MemoryBuffer;
} // namespace llvm

namespace mlir {
class DialectRegistry;
class MLIRContext;
class ParserConfig;
} // namespace mlir

namespace luisa::ir {

/// True when `data` starts with the MLIR bytecode magic ("ML\xEFR").
bool isBytecode(llvm::StringRef data);

/// How deeply brackets may nest in textual IR that the tools accept.
constexpr unsigned kMaxTextNesting = 512;

/// The first place where brackets in textual IR nest deeper than
/// kMaxTextNesting (string literals and comments skipped), or nothing. MLIR's
/// parser, verifier and printer recurse once per level, so deeper input would
/// overflow the stack instead of failing with a diagnostic.
std::optional<size_t> findExcessiveNesting(llvm::StringRef text);

/// Installs the guards `parseModule` relies on into `config`: a bound on how
/// deeply attribute and type references may nest while bytecode is read.
/// MLIR 19's bytecode reader resolves those references recursively without
/// a bound, so a cycle in a corrupted file would otherwise overflow the stack.
void guardBytecodeReader(mlir::ParserConfig &config);

/// Parses the main buffer of `sourceMgr`, text or bytecode (recognised by its
/// magic), into a module, rejects ops nested deeper than kMaxTextNesting and
/// verifies it. Every failure is reported through
/// the context's diagnostics, located in the input, and returns null: a
/// corrupted file never crashes the reader and never fails silently.
mlir::OwningOpRef<mlir::ModuleOp> parseModule(llvm::SourceMgr &sourceMgr,
                                              mlir::MLIRContext *context,
                                              bool verifyAfterParse = true);

/// Reads `buffer` as bytecode in a child process and reports whether it is
/// readable, printing the reader's diagnostics to `diagnostics`. Tools call
/// this before reading a bytecode file they were handed: MLIR 19's bytecode
/// reader can corrupt its heap on some malformed files (found by our fuzzer),
/// and a crash in the child becomes a located error in the parent. Needs
/// POSIX fork(); elsewhere it reads in-process with the guards above. Call
/// it before the process starts threads (as the tools do): a child forked
/// from a multithreaded process may block on a lock another thread held.
mlir::LogicalResult checkBytecodeIsolated(const llvm::MemoryBuffer &buffer,
                                          const mlir::DialectRegistry &registry,
                                          llvm::raw_ostream &diagnostics);

/// Writes `module` as text or, with `bytecode`, as MLIR bytecode.
mlir::LogicalResult writeModule(mlir::ModuleOp module, llvm::raw_ostream &os,
                                bool bytecode);

} // namespace luisa::ir

#endif // LUISA_IR_MODULEIO_H

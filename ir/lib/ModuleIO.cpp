//===- ModuleIO.cpp - reading and writing luisa modules -------------------===//

#include "luisa/ir/ModuleIO.h"

#include "mlir/Bytecode/BytecodeReader.h"
#include "mlir/Bytecode/BytecodeWriter.h"
#include "mlir/IR/Diagnostics.h"
#include "mlir/IR/DialectRegistry.h"
#include "mlir/IR/MLIRContext.h"
#include "mlir/IR/Verifier.h"
#include "mlir/Parser/Parser.h"
#include "llvm/Support/MemoryBuffer.h"
#include "llvm/Support/SourceMgr.h"
#include "llvm/Support/raw_ostream.h"

#include <csignal>
#include <cstdio>
#include <string>

#if defined(__unix__) || defined(__APPLE__)
#include <sys/wait.h>
#include <unistd.h>
#define LUISA_HAVE_FORK 1
#endif

using namespace mlir;

namespace {

/// How far (in bytes of stack) attribute and type resolution may recurse while
/// bytecode is read. Legitimate nesting needs a few KiB; a reference cycle
/// grows without bound and is cut off here, far below any thread's stack size.
constexpr std::ptrdiff_t kMaxBytecodeNestingBytes = 256 * 1024;

/// The stack address at which the current thread started reading bytecode,
/// or null when it is not reading any.
thread_local const char *bytecodeReadBase = nullptr;

/// The current stack position. The frame address, not the address of a
/// local: AddressSanitizer may move locals to a heap-allocated fake stack.
inline const char *currentStackPosition() {
  return static_cast<const char *>(__builtin_frame_address(0));
}

struct BytecodeReadScope {
  BytecodeReadScope() {
    previous = bytecodeReadBase;
    bytecodeReadBase = currentStackPosition();
  }
  ~BytecodeReadScope() { bytecodeReadBase = previous; }
  const char *previous;
};

template <typename T>
LogicalResult checkNesting(DialectBytecodeReader &reader, StringRef dialect,
                           T &) {
  if (!bytecodeReadBase)
    return success();
  std::ptrdiff_t depth = bytecodeReadBase - currentStackPosition();
  if (depth > kMaxBytecodeNestingBytes)
    return reader.emitError()
           << "malformed bytecode: attribute and type references of dialect '"
           << dialect << "' nest too deeply (a reference cycle?)";
  // Success without an entry: the dialect's own reader runs next.
  return success();
}

} // namespace

std::optional<size_t> luisa::ir::findExcessiveNesting(StringRef text) {
  unsigned depth = 0;
  for (size_t i = 0, e = text.size(); i < e; ++i) {
    char c = text[i];
    if (c == '"') {
      for (++i; i < e && text[i] != '"' && text[i] != '\n'; ++i)
        if (text[i] == '\\')
          ++i;
    } else if (c == '-' && i + 1 < e && text[i + 1] == '>') {
      ++i; // The arrow of a function type closes nothing.
    } else if (c == '/' && i + 1 < e && text[i + 1] == '/') {
      while (i < e && text[i] != '\n')
        ++i;
    } else if (c == '{' || c == '(' || c == '[' || c == '<') {
      if (++depth > kMaxTextNesting)
        return i;
    } else if ((c == '}' || c == ')' || c == ']' || c == '>') && depth > 0) {
      --depth;
    }
  }
  return std::nullopt;
}

/// The deepest nesting of ops in regions below `root`, computed without
/// recursion (MLIR's own walks recurse and would overflow on what they are
/// being asked to judge).
static size_t regionDepth(Operation *root) {
  size_t deepest = 0;
  SmallVector<std::pair<Operation *, size_t>> work{{root, 0}};
  while (!work.empty()) {
    auto [op, depth] = work.pop_back_val();
    deepest = std::max(deepest, depth);
    for (Region &region : op->getRegions())
      for (Block &block : region)
        for (Operation &nested : block)
          if (nested.getNumRegions() != 0)
            work.push_back({&nested, depth + 1});
  }
  return deepest;
}

bool luisa::ir::isBytecode(StringRef data) {
  return data.starts_with(StringRef("ML\xEFR", 4));
}

void luisa::ir::guardBytecodeReader(ParserConfig &config) {
  BytecodeReaderConfig &bytecode = config.getBytecodeReaderConfig();
  bytecode.attachAttributeCallback(
      [](DialectBytecodeReader &reader, StringRef dialect, Attribute &entry) {
        return checkNesting(reader, dialect, entry);
      });
  bytecode.attachTypeCallback(
      [](DialectBytecodeReader &reader, StringRef dialect, Type &entry) {
        return checkNesting(reader, dialect, entry);
      });
}

OwningOpRef<ModuleOp> luisa::ir::parseModule(llvm::SourceMgr &sourceMgr,
                                             MLIRContext *context,
                                             bool verifyAfterParse) {
  const llvm::MemoryBuffer *buffer =
      sourceMgr.getMemoryBuffer(sourceMgr.getMainFileID());
  bool sawError = false;
  ScopedDiagnosticHandler errorObserver(context, [&](Diagnostic &diag) {
    if (diag.getSeverity() == DiagnosticSeverity::Error)
      sawError = true;
    return failure(); // Let the enclosing handlers report it.
  });

  if (!isBytecode(buffer->getBuffer())) {
    if (std::optional<size_t> offset =
            findExcessiveNesting(buffer->getBuffer())) {
      llvm::SMLoc loc =
          llvm::SMLoc::getFromPointer(buffer->getBufferStart() + *offset);
      auto [line, column] = sourceMgr.getLineAndColumn(loc);
      emitError(FileLineColLoc::get(context, buffer->getBufferIdentifier(),
                                    line, column))
          << "brackets nest deeper than " << kMaxTextNesting
          << " levels; the input is not a plausible kernel";
      return {};
    }
  }

  // Verification recurses over the nesting, so it waits for the depth check.
  ParserConfig config(context, /*verifyAfterParse=*/false);
  guardBytecodeReader(config);
  OwningOpRef<ModuleOp> module;
  {
    BytecodeReadScope scope;
    module = parseSourceFile<ModuleOp>(sourceMgr, config);
  }
  if (module && regionDepth(module->getOperation()) > kMaxTextNesting) {
    emitError(FileLineColLoc::get(context, buffer->getBufferIdentifier(), 0, 0))
        << "ops nest deeper than " << kMaxTextNesting
        << " levels; the input is not a plausible kernel";
    return {};
  }
  if (module && verifyAfterParse && failed(verify(*module)))
    return {};
  if (!module && !sawError) {
    // MLIR 19's bytecode reader rejects some corrupted files without a word.
    emitError(FileLineColLoc::get(context, buffer->getBufferIdentifier(), 0, 0))
        << (isBytecode(buffer->getBuffer()) ? "malformed bytecode"
                                            : "malformed input")
        << ": the file could not be read";
  }
  return module;
}

/// Parses `buffer` in this process, printing diagnostics to `os`.
static bool parseBytecodeHere(const llvm::MemoryBuffer &buffer,
                              const DialectRegistry &registry,
                              llvm::raw_ostream &os) {
  MLIRContext context(registry, MLIRContext::Threading::DISABLED);
  context.allowUnregisteredDialects(true);
  llvm::SourceMgr sourceMgr;
  sourceMgr.AddNewSourceBuffer(
      llvm::MemoryBuffer::getMemBuffer(buffer.getBuffer(),
                                       buffer.getBufferIdentifier(),
                                       /*RequiresNullTerminator=*/false),
      llvm::SMLoc());
  SourceMgrDiagnosticHandler handler(sourceMgr, &context, os);
  return static_cast<bool>(
      luisa::ir::parseModule(sourceMgr, &context, /*verifyAfterParse=*/false));
}

LogicalResult
luisa::ir::checkBytecodeIsolated(const llvm::MemoryBuffer &buffer,
                                 const DialectRegistry &registry,
                                 llvm::raw_ostream &diagnostics) {
#ifdef LUISA_HAVE_FORK
  int pipeFds[2];
  if (pipe(pipeFds) != 0)
    return success(parseBytecodeHere(buffer, registry, diagnostics));
  fflush(nullptr);
  // waitpid needs the child to stay a zombie until it is reaped.
  struct sigaction defaultChild = {}, savedChild = {};
  defaultChild.sa_handler = SIG_DFL;
  sigemptyset(&defaultChild.sa_mask);
  sigaction(SIGCHLD, &defaultChild, &savedChild);
  pid_t child = fork();
  if (child < 0) {
    sigaction(SIGCHLD, &savedChild, nullptr);
    close(pipeFds[0]);
    close(pipeFds[1]);
    return success(parseBytecodeHere(buffer, registry, diagnostics));
  }
  if (child == 0) {
    // A crash here must end the child quietly; the parent reports it.
    for (int signal : {SIGSEGV, SIGABRT, SIGBUS, SIGILL, SIGFPE, SIGALRM})
      std::signal(signal, SIG_DFL);
    alarm(60); // A reader that hangs is killed too.
    close(pipeFds[0]);
    dup2(pipeFds[1], STDERR_FILENO);
    llvm::raw_fd_ostream os(pipeFds[1], /*shouldClose=*/false);
    os.SetUnbuffered(); // Keep what was printed before a crash.
    bool ok = parseBytecodeHere(buffer, registry, os);
    os.flush();
    _exit(ok ? 0 : 1);
  }
  close(pipeFds[1]);
  std::string output;
  char chunk[4096];
  ssize_t count;
  while ((count = read(pipeFds[0], chunk, sizeof(chunk))) > 0 ||
         (count < 0 && errno == EINTR))
    if (count > 0)
      output.append(chunk, count);
  close(pipeFds[0]);
  int status = 0;
  pid_t waited;
  while ((waited = waitpid(child, &status, 0)) < 0 && errno == EINTR) {
  }
  sigaction(SIGCHLD, &savedChild, nullptr);
  if (waited != child) {
    diagnostics << output << buffer.getBufferIdentifier()
                << ":0:0: error: malformed bytecode: could not learn whether "
                   "the bytecode reader succeeded\n";
    return failure();
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) <= 1) {
    diagnostics << output;
    if (WEXITSTATUS(status) == 0)
      return success();
    // A failure must say so, located, even when the reader did not (or a
    // sanitizer ended the child with status 1).
    if (output.find(": error: ") == std::string::npos)
      diagnostics << buffer.getBufferIdentifier()
                  << ":0:0: error: malformed bytecode: the file could not be "
                     "read\n";
    return failure();
  }
  // Keep the reader's own diagnostics; drop what the C library printed while
  // the child went down.
  SmallVector<StringRef> lines;
  StringRef(output).split(lines, '\n');
  for (StringRef line : lines)
    if (line.contains(": error: ") || line.contains(": note: "))
      diagnostics << line << "\n";
  diagnostics << buffer.getBufferIdentifier() << ":0:0: error: malformed "
              << "bytecode: ";
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM)
    diagnostics << "reading it did not finish\n";
  else if (WIFSIGNALED(status))
    diagnostics << "the bytecode reader crashed on it (signal "
                << WTERMSIG(status) << ")\n";
  else
    diagnostics << "the bytecode reader failed abnormally (exit status "
                << WEXITSTATUS(status) << ")\n";
  return failure();
#else
  return success(parseBytecodeHere(buffer, registry, diagnostics));
#endif
}

LogicalResult luisa::ir::writeModule(ModuleOp module, llvm::raw_ostream &os,
                                     bool bytecode) {
  if (bytecode)
    return writeBytecodeToFile(module, os);
  module.print(os);
  return success();
}

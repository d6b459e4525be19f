//===- device_library.cpp - callables recorded in the DSL for kernels -----===//

#include "device_library.h"

#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/LuisaOps.h"
#include "luisa/ir/ModuleIO.h"

#include "mlir/Bytecode/BytecodeWriter.h"
#include "mlir/IR/SymbolTable.h"
#include "llvm/Support/MemoryBuffer.h"
#include "llvm/Support/SourceMgr.h"
#include "llvm/Support/raw_ostream.h"

#include <stdexcept>

namespace luisa::compute::backend {

std::string library_bytecode(const ShaderModule &module,
                             const std::vector<std::pair<std::string_view, std::string_view>> &renames) {
  mlir::DialectRegistry registry;
  luisa::ir::registerLuisaDialects(registry);
  mlir::MLIRContext context{registry, mlir::MLIRContext::Threading::DISABLED};
  llvm::SourceMgr sources;
  sources.AddNewSourceBuffer(llvm::MemoryBuffer::getMemBuffer(module.bytecode, module.kernel_symbol,
                                                              /*RequiresNullTerminator=*/false),
                             llvm::SMLoc());
  mlir::OwningOpRef<mlir::ModuleOp> parsed = luisa::ir::parseModule(sources, &context);
  if (!parsed)
    throw std::logic_error("the device library @" + module.kernel_symbol + " does not parse");
  for (auto [recorded, fixed] : renames) {
    auto callable = parsed->lookupSymbol<luisa::ir::CallableOp>(llvm::StringRef(recorded));
    if (!callable || mlir::failed(mlir::SymbolTable::replaceAllSymbolUses(
                         callable, mlir::StringAttr::get(&context, llvm::StringRef(fixed)), *parsed)))
      throw std::logic_error("cannot rename @" + std::string(recorded) + " in a device library");
    mlir::SymbolTable::setSymbolName(callable, llvm::StringRef(fixed));
  }
  parsed->lookupSymbol<luisa::ir::KernelOp>(module.kernel_symbol).erase();
  std::string bytecode;
  llvm::raw_string_ostream os{bytecode};
  if (mlir::failed(mlir::writeBytecodeToFile(*parsed, os)))
    throw std::logic_error("cannot write the device library @" + module.kernel_symbol);
  return bytecode;
}

} // namespace luisa::compute::backend

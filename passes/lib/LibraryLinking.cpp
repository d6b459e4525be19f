//===- LibraryLinking.cpp - lowering through a library of callables -------===//

#include "LibraryLinking.h"

#include "luisa/ir/ModuleIO.h"

#include "mlir/IR/SymbolTable.h"
#include "mlir/Interfaces/FunctionInterfaces.h"
#include "llvm/Support/MemoryBuffer.h"
#include "llvm/Support/SourceMgr.h"

using namespace mlir;

namespace luisa::ir::linking {

bool usesResource(ModuleOp module, llvm::function_ref<bool(Operation *)> isUse,
                  llvm::function_ref<bool(Type)> isResource) {
  bool found = false;
  module.walk([&](Operation *op) {
    found = isUse(op);
    if (auto function = dyn_cast<FunctionOpInterface>(op))
      found |= llvm::any_of(function.getArgumentTypes(), isResource);
    return found ? WalkResult::interrupt() : WalkResult::advance();
  });
  return found;
}

LogicalResult findCallables(ModuleOp library, ArrayRef<StringRef> names,
                            StringRef what,
                            llvm::StringMap<CallableOp> &callables,
                            std::string &error) {
  for (StringRef name : names) {
    auto callable = library.lookupSymbol<CallableOp>(name);
    if (!callable) {
      error = ("the " + what + " library lacks @" + name).str();
      return failure();
    }
    callables[name] = callable;
  }
  return success();
}

void linkLibrary(ModuleOp module, ModuleOp library,
                 llvm::function_ref<bool(Type)> isResource, Type storage) {
  SymbolTable symbols{module};
  OpBuilder b{module.getContext()};
  b.setInsertionPointToEnd(module.getBody());
  for (Operation &op : library.getBody()->getOperations()) {
    auto symbol = dyn_cast<SymbolOpInterface>(op);
    if (symbol && !symbols.lookup(symbol.getName()))
      b.clone(op);
  }
  for (Operation &op : module.getBody()->getOperations()) {
    auto function = dyn_cast<FunctionOpInterface>(op);
    if (!function || function.isExternal())
      continue;
    SmallVector<Type> inputs(function.getArgumentTypes());
    bool changed = false;
    for (auto [index, type] : llvm::enumerate(inputs))
      if (isResource(type)) {
        type = storage;
        function.getArgument(index).setType(storage);
        changed = true;
      }
    if (changed)
      function.setType(FunctionType::get(module.getContext(), inputs,
                                         function.getResultTypes()));
  }
}

CallOp callLibrary(OpBuilder &b, Location loc, CallableOp callee,
                   ValueRange operands) {
  return b.create<CallOp>(loc, callee.getFunctionType().getResults(),
                          FlatSymbolRefAttr::get(callee.getSymNameAttr()),
                          operands);
}

LogicalResult lowerWithLibraryFile(
    ModuleOp module, StringRef pass, StringRef path, StringRef needs,
    llvm::function_ref<LogicalResult(ModuleOp, ModuleOp, std::string &)>
        lower) {
  if (path.empty())
    return module.emitError() << pass << ": " << needs;
  auto buffer = llvm::MemoryBuffer::getFile(path, /*IsText=*/false,
                                            /*RequiresNullTerminator=*/false);
  if (!buffer)
    return module.emitError() << pass << ": cannot read the library '" << path
                              << "': " << buffer.getError().message();
  llvm::SourceMgr sources;
  sources.AddNewSourceBuffer(std::move(*buffer), llvm::SMLoc());
  OwningOpRef<ModuleOp> library = parseModule(sources, module.getContext());
  if (!library)
    return failure();
  std::string message;
  if (failed(lower(module, *library, message)))
    return module.emitError() << pass << ": " << message;
  return success();
}

} // namespace luisa::ir::linking

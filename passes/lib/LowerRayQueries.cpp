//===- LowerRayQueries.cpp - ray queries through a traversal library ------===//
//
// luisa-lower-ray-queries: replaces !luisa.accel by the storage the
// traversal library takes and the ray query ops by calls of the library,
// for backends that trace rays in the kernel. See docs/passes.md.
//
//===----------------------------------------------------------------------===//

#include "luisa/passes/Passes.h"

#include "luisa/ir/LuisaOps.h"
#include "luisa/ir/ModuleIO.h"

#include "mlir/IR/Builders.h"
#include "mlir/IR/SymbolTable.h"
#include "llvm/Support/MemoryBuffer.h"
#include "llvm/Support/SourceMgr.h"

namespace luisa::ir {
#define GEN_PASS_DEF_LOWERRAYQUERIES
#include "luisa/passes/Passes.h.inc"
} // namespace luisa::ir

using namespace mlir;
using namespace luisa::ir;

namespace {

constexpr llvm::StringLiteral kTraceClosest = "luisa.accel.trace_closest";
constexpr llvm::StringLiteral kTraceAny = "luisa.accel.trace_any";
constexpr llvm::StringLiteral kInstanceTransform = "luisa.accel.instance_transform";

bool usesAccel(ModuleOp module) {
  bool found = false;
  module.walk([&](Operation *op) {
    if (isa<TraceClosestOp, TraceAnyOp, InstanceTransformOp>(op))
      found = true;
    if (auto function = dyn_cast<FunctionOpInterface>(op))
      for (Type type : function.getArgumentTypes())
        found |= isa<AccelType>(type);
    return found ? WalkResult::interrupt() : WalkResult::advance();
  });
  return found;
}

} // namespace

LogicalResult luisa::ir::lowerRayQueries(ModuleOp module, ModuleOp library, std::string &error) {
  if (!usesAccel(module))
    return success();
  auto closest = library.lookupSymbol<CallableOp>(kTraceClosest);
  auto any = library.lookupSymbol<CallableOp>(kTraceAny);
  auto transform = library.lookupSymbol<CallableOp>(kInstanceTransform);
  if (!closest || !any || !transform) {
    error = "the traversal library lacks @" +
            std::string(!closest ? kTraceClosest : !any ? kTraceAny : kInstanceTransform);
    return failure();
  }
  Type storage = closest.getFunctionType().getInput(0);

  // The library's callables (and what they call) join the module once.
  SymbolTable symbols{module};
  OpBuilder b{module.getContext()};
  b.setInsertionPointToEnd(module.getBody());
  for (Operation &op : library.getBody()->getOperations()) {
    auto symbol = dyn_cast<SymbolOpInterface>(op);
    if (!symbol || symbols.lookup(symbol.getName()))
      continue;
    b.clone(op);
  }

  // Accel parameters take the library's storage type.
  for (Operation &op : module.getBody()->getOperations()) {
    auto function = dyn_cast<FunctionOpInterface>(op);
    if (!function || function.isExternal())
      continue;
    SmallVector<Type> inputs(function.getArgumentTypes());
    bool changed = false;
    for (auto [index, type] : llvm::enumerate(inputs))
      if (isa<AccelType>(type)) {
        type = storage;
        function.getArgument(index).setType(storage);
        changed = true;
      }
    if (changed)
      function.setType(FunctionType::get(module.getContext(), inputs, function.getResultTypes()));
  }

  auto call = [&](Operation *op, CallableOp callee) {
    OpBuilder at{op};
    return at.create<CallOp>(op->getLoc(), callee.getFunctionType().getResults(),
                             FlatSymbolRefAttr::get(callee.getSymNameAttr()),
                             op->getOperands());
  };
  SmallVector<Operation *> queries;
  module.walk([&](Operation *op) {
    if (isa<TraceClosestOp, TraceAnyOp, InstanceTransformOp>(op))
      queries.push_back(op);
  });
  for (Operation *op : queries) {
    if (auto trace = dyn_cast<TraceClosestOp>(op)) {
      Value hit = call(op, closest).getResult(0);
      OpBuilder at{op};
      for (unsigned member = 0; member < 4; ++member)
        op->getResult(member).replaceAllUsesWith(
            at.create<ExtractOp>(op->getLoc(), hit, member).getResult());
    } else {
      op->replaceAllUsesWith(call(op, isa<TraceAnyOp>(op) ? any : transform)->getResults());
    }
    op->erase();
  }
  return success();
}

namespace {

struct LowerRayQueriesPass : luisa::ir::impl::LowerRayQueriesBase<LowerRayQueriesPass> {
  using LowerRayQueriesBase::LowerRayQueriesBase;

  void runOnOperation() override {
    ModuleOp module = getOperation();
    if (!usesAccel(module))
      return;
    if (library.empty()) {
      module.emitError("luisa-lower-ray-queries: the module traces rays; pass "
                       "library=<file> with the traversal callables");
      return signalPassFailure();
    }
    std::string message;
    auto buffer = llvm::MemoryBuffer::getFile(library, /*IsText=*/false,
                                              /*RequiresNullTerminator=*/false);
    if (!buffer) {
      module.emitError("luisa-lower-ray-queries: cannot read the library '")
          << library << "': " << buffer.getError().message();
      return signalPassFailure();
    }
    llvm::SourceMgr sources;
    sources.AddNewSourceBuffer(std::move(*buffer), llvm::SMLoc());
    OwningOpRef<ModuleOp> parsed = parseModule(sources, module.getContext());
    if (!parsed)
      return signalPassFailure();
    if (failed(lowerRayQueries(module, *parsed, message))) {
      module.emitError("luisa-lower-ray-queries: ") << message;
      return signalPassFailure();
    }
  }
};

} // namespace

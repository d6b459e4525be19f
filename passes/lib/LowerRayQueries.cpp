//===- LowerRayQueries.cpp - ray queries through a traversal library ------===//
//
// luisa-lower-ray-queries: replaces !luisa.accel by the storage the
// traversal library takes and the ray query ops by calls of the library,
// for backends that trace rays in the kernel. See docs/passes.md.
//
//===----------------------------------------------------------------------===//

#include "luisa/passes/Passes.h"

#include "LibraryLinking.h"

namespace luisa::ir {
#define GEN_PASS_DEF_LOWERRAYQUERIES
#include "luisa/passes/Passes.h.inc"
} // namespace luisa::ir

using namespace mlir;
using namespace luisa::ir;

namespace {

constexpr llvm::StringLiteral kTraceClosest = "luisa.accel.trace_closest";
constexpr llvm::StringLiteral kTraceAny = "luisa.accel.trace_any";
constexpr llvm::StringLiteral kInstanceTransform =
    "luisa.accel.instance_transform";

bool isRayQuery(Operation *op) {
  return isa<TraceClosestOp, TraceAnyOp, InstanceTransformOp>(op);
}
bool isAccel(Type type) { return isa<AccelType>(type); }

} // namespace

LogicalResult luisa::ir::lowerRayQueries(ModuleOp module, ModuleOp library,
                                         std::string &error) {
  if (!linking::usesResource(module, isRayQuery, isAccel))
    return success();
  llvm::StringMap<CallableOp> callables;
  if (failed(linking::findCallables(
          library, {kTraceClosest, kTraceAny, kInstanceTransform}, "traversal",
          callables, error)))
    return failure();
  // Accel parameters take the storage the traversal takes (the ops below
  // are rewritten through their generic operands).
  linking::linkLibrary(module, library, isAccel,
                       callables[kTraceClosest].getFunctionType().getInput(0));

  SmallVector<Operation *> queries;
  module.walk([&](Operation *op) {
    if (isRayQuery(op))
      queries.push_back(op);
  });
  for (Operation *op : queries) {
    OpBuilder b{op};
    if (isa<TraceClosestOp>(op)) {
      Value hit =
          linking::callLibrary(b, op->getLoc(), callables[kTraceClosest],
                               op->getOperands())
              .getResult(0);
      for (unsigned member = 0; member < 4; ++member)
        op->getResult(member).replaceAllUsesWith(
            b.create<ExtractOp>(op->getLoc(), hit, member).getResult());
    } else {
      CallableOp callee =
          callables[isa<TraceAnyOp>(op) ? kTraceAny : kInstanceTransform];
      op->replaceAllUsesWith(
          linking::callLibrary(b, op->getLoc(), callee, op->getOperands())
              ->getResults());
    }
    op->erase();
  }
  return success();
}

namespace {

struct LowerRayQueriesPass
    : luisa::ir::impl::LowerRayQueriesBase<LowerRayQueriesPass> {
  using LowerRayQueriesBase::LowerRayQueriesBase;

  void runOnOperation() override {
    ModuleOp module = getOperation();
    if (linking::usesResource(module, isRayQuery, isAccel) &&
        failed(linking::lowerWithLibraryFile(
            module, "luisa-lower-ray-queries", library,
            "the module traces rays; pass library=<file> with the traversal "
            "callables",
            lowerRayQueries)))
      signalPassFailure();
  }
};

} // namespace

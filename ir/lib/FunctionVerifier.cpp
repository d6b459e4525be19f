//===- FunctionVerifier.cpp - rules for kernel and callable bodies --------===//
//
// These rules are what lets every code generator assume a closed world: a
// fixed set of types and ops, references that always name a variable, and
// resources that always name a kernel argument.
//
//===----------------------------------------------------------------------===//

#include "FunctionVerifier.h"

#include "luisa/ir/LuisaOps.h"

using namespace mlir;
using namespace luisa::ir;

LogicalResult luisa::ir::verifyFunctionSignature(FunctionOpInterface function,
                                                 bool isKernel) {
  for (auto [index, type] : llvm::enumerate(function.getArgumentTypes())) {
    if (isa<RefType>(type)) {
      if (isKernel)
        return function.emitOpError()
               << "argument #" << index << " has reference type " << type
               << "; kernels take values and resources";
      continue;
    }
    if (!isValueType(type) && !isResourceType(type))
      return function.emitOpError()
             << "argument #" << index << " has type " << type
             << ", which is not a Luisa value, resource or reference type";
  }
  for (auto [index, type] : llvm::enumerate(function.getResultTypes()))
    if (!isValueType(type))
      return function.emitOpError()
             << "result #" << index << " has type " << type
             << "; callables return values only (no references or resources)";
  return success();
}

/// The upstream ops the kernel language uses besides all of `arith` and `math`:
/// the element-wise and shuffling subset of `vector`.
static bool isAllowedVectorOp(Operation *op) {
  return isa<vector::BroadcastOp, vector::ExtractOp, vector::InsertOp,
             vector::ExtractElementOp, vector::InsertElementOp,
             vector::ShuffleOp, vector::FromElementsOp, vector::ReductionOp,
             vector::SplatOp, vector::FMAOp>(op);
}

static bool isAllowedOp(Operation *op) {
  Dialect *dialect = op->getDialect();
  if (!dialect)
    return false;
  if (isa<LuisaDialect, arith::ArithDialect, math::MathDialect>(dialect))
    return !isa<KernelOp, CallableOp>(op);
  return isAllowedVectorOp(op);
}

static bool mayProduceReference(Operation *op) {
  return isa<VarOp, SharedOp, MemberOp, IndexOp>(op);
}

LogicalResult luisa::ir::verifyFunctionBody(FunctionOpInterface function,
                                            bool isKernel) {
  Region &body = function.getFunctionBody();
  if (body.empty())
    return success(); // Reported by the region constraint.
  Block &entry = body.front();
  if (!entry.empty() && !isa<ReturnOp, UnreachableOp>(entry.back()) &&
      entry.back().hasTrait<OpTrait::IsTerminator>())
    return entry.back().emitOpError()
           << "cannot end the body of '" << function->getName()
           << "'; expected 'luisa.return' or 'luisa.unreachable'";

  bool failed = false;
  function->walk([&](Operation *op) {
    if (op == function.getOperation())
      return;
    if (!isAllowedOp(op)) {
      op->emitOpError() << "is not part of the kernel language; only luisa, "
                           "arith, math and the element-wise vector ops may "
                           "appear in a '"
                        << function->getName() << "'";
      failed = true;
      return;
    }
    for (auto [index, result] : llvm::enumerate(op->getResults())) {
      Type type = result.getType();
      if (!isLuisaType(type)) {
        op->emitOpError() << "result #" << index << " has type " << type
                          << ", which is not a Luisa type";
        failed = true;
      } else if (isResourceType(type)) {
        op->emitOpError() << "produces a value of resource type " << type
                          << "; resources may only be kernel or callable "
                             "arguments";
        failed = true;
      } else if (isa<RefType>(type) && !mayProduceReference(op)) {
        op->emitOpError() << "produces a reference of type " << type
                          << "; only 'luisa.var', 'luisa.shared', "
                             "'luisa.member' and 'luisa.index' may";
        failed = true;
      }
    }
  });
  return failure(failed);
}

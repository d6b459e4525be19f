//===- ScopeNarrowing.cpp - variables into the innermost region they need -===//
//
// luisa-narrow-scopes: moves each luisa.var into the innermost region that
// holds all its uses (through the references luisa.member and luisa.index
// derive from it), when that keeps the program's meaning. See
// docs/passes.md for the conditions.
//
//===----------------------------------------------------------------------===//

#include "luisa/passes/Passes.h"

#include "luisa/ir/LuisaOps.h"

#include "llvm/ADT/SetVector.h"

namespace luisa::ir {
#define GEN_PASS_DEF_NARROWSCOPES
#include "luisa/passes/Passes.h.inc"
} // namespace luisa::ir

using namespace mlir;
using namespace luisa::ir;

namespace {

/// The ops that use the variable, directly or through derived references.
llvm::SetVector<Operation *> usesOf(VarOp var) {
  llvm::SetVector<Operation *> uses;
  SmallVector<Value> refs{var.getResult()};
  while (!refs.empty()) {
    Value ref = refs.pop_back_val();
    for (Operation *user : ref.getUsers()) {
      uses.insert(user);
      if (isa<MemberOp, IndexOp>(user))
        refs.push_back(user->getResult(0));
    }
  }
  return uses;
}

/// The innermost region that holds every op of `ops`.
Region *commonRegion(ArrayRef<Operation *> ops) {
  Region *region = ops.front()->getParentRegion();
  for (Operation *op : ops.drop_front())
    while (region && !region->isAncestor(op->getParentRegion()))
      region = region->getParentRegion();
  return region;
}

struct NarrowScopesPass : luisa::ir::impl::NarrowScopesBase<NarrowScopesPass> {
  using NarrowScopesBase::NarrowScopesBase;
  uint64_t moved = 0;

  void runOnOperation() override {
    moved = 0;
    SmallVector<VarOp> vars;
    getOperation()->walk([&](VarOp var) { vars.push_back(var); });
    for (VarOp var : vars)
      if (narrow(var))
        ++moved;
    publishPassCounters(getArgument(),
                        {{"moved", "variables moved into a narrower region", moved}});
    if (report)
      mlir::emitRemark(getOperation()->getLoc()) << "luisa-narrow-scopes: " << moved
                                   << " variables moved";
  }

  bool narrow(VarOp var) {
    llvm::SetVector<Operation *> uses = usesOf(var);
    if (uses.empty())
      return false;
    Region *target = commonRegion(uses.getArrayRef());
    Region *home = var->getParentRegion();
    if (!target || target == home || !home->isAncestor(target))
      return false;
    // Each loop between home and target would run the variable's
    // initialization once per iteration: allowed only when every iteration
    // overwrites the whole variable before anything else touches it, so that
    // no value is carried across iterations and no zero is observed.
    for (Region *r = target; r != home; r = r->getParentRegion()) {
      Operation *owner = r->getParentOp();
      if (!isa<ForOp, LoopOp>(owner))
        continue;
      Block &body = r->front();
      Operation *first = nullptr;
      for (Operation &op : body)
        if (llvm::any_of(uses, [&](Operation *use) { return op.isAncestor(use); })) {
          first = &op;
          break;
        }
      auto store = dyn_cast_or_null<StoreOp>(first);
      if (!store || store.getRef() != var.getResult())
        return false;
    }
    // Just before the first op of the target block that uses the variable.
    Block &block = target->front();
    for (Operation &op : block)
      if (llvm::any_of(uses, [&](Operation *use) { return op.isAncestor(use); })) {
        var->moveBefore(&op);
        return true;
      }
    return false;
  }
};

} // namespace

//===- LoopPasses.cpp - unrolling and loop-invariant code motion ---------===//
//
// luisa-unroll: full unrolling of luisa.for loops with a constant trip count
// within an op budget, partial unrolling by a factor, the DSL's unroll
// hints. luisa-licm: hoists speculatable, side-effect-free ops out of
// luisa.for and luisa.loop. The safety conditions are in docs/passes.md.
//
//===----------------------------------------------------------------------===//

#include "luisa/passes/Passes.h"

#include "luisa/ir/LuisaOps.h"

#include "mlir/Dialect/Arith/IR/Arith.h"
#include "mlir/IR/IRMapping.h"
#include "mlir/IR/Matchers.h"
#include "mlir/Interfaces/SideEffectInterfaces.h"

namespace luisa::ir {
#define GEN_PASS_DEF_UNROLL
#define GEN_PASS_DEF_LOOPINVARIANTCODEMOTION
#include "luisa/passes/Passes.h.inc"
} // namespace luisa::ir

using namespace mlir;
using namespace luisa::ir;

namespace {

/// Whether a break or continue inside `loop`'s body leaves or restarts
/// `loop` itself (rather than a nested loop or switch).
bool hasExitsOf(ForOp loop) {
  bool found = false;
  std::function<void(Region &, bool, bool)> visit = [&](Region &region,
                                                        bool inLoop, bool inSwitch) {
    for (Operation &op : region.getOps()) {
      if (isa<BreakOp>(op) && !inLoop && !inSwitch)
        found = true;
      if (isa<ContinueOp>(op) && !inLoop)
        found = true;
      bool nestedLoop = inLoop || isa<LoopOp, ForOp>(op);
      bool nestedSwitch = inSwitch || isa<SwitchOp>(op);
      for (Region &nested : op.getRegions())
        visit(nested, nestedLoop, nestedSwitch);
    }
  };
  visit(loop.getBody(), false, false);
  return found;
}

/// The ops of `loop`'s body, nested ones included.
uint64_t bodySize(ForOp loop) {
  uint64_t count = 0;
  loop.getBody().walk([&](Operation *) { ++count; });
  return count;
}

bool endsNormally(ForOp loop) { return isa<YieldOp>(loop.getBody().front().back()); }

/// Clones the body before `loop` with the induction variable replaced.
void cloneBody(OpBuilder &builder, ForOp loop, Value inductionValue) {
  IRMapping mapping;
  mapping.map(loop.getInductionVar(), inductionValue);
  for (Operation &op : loop.getBody().front().without_terminator())
    builder.clone(op, mapping);
}

Value constantOf(OpBuilder &builder, Location loc, Type type, const APInt &value) {
  return builder.create<arith::ConstantOp>(loc, builder.getIntegerAttr(type, value));
}

struct UnrollPass : luisa::ir::impl::UnrollBase<UnrollPass> {
  using UnrollBase::UnrollBase;
  uint64_t fullyUnrolled = 0, partiallyUnrolled = 0;

  void runOnOperation() override {
    fullyUnrolled = partiallyUnrolled = 0;
    // Innermost loops first, so that a budget sees what nested unrolling
    // made of a body.
    SmallVector<ForOp> loops;
    getOperation()->walk<WalkOrder::PostOrder>([&](ForOp loop) { loops.push_back(loop); });
    for (ForOp loop : loops) {
      std::optional<uint32_t> hint = loop.getUnroll();
      if (hint && *hint == 1)
        continue;
      if (!endsNormally(loop) || hasExitsOf(loop))
        continue;
      std::optional<uint64_t> trips = loop.getConstantTripCount();
      bool hintedFull = hint && *hint == 0;
      if (trips && (hintedFull || (!hint && *trips * bodySize(loop) <= maxOps))) {
        unrollFully(loop, *trips);
        ++fullyUnrolled;
        continue;
      }
      uint32_t f = hint && *hint > 1 ? *hint : factor.getValue();
      if (f > 1 && (!trips || *trips >= f) && unrollByFactor(loop, f))
        ++partiallyUnrolled;
    }
    publishPassCounters(getArgument(),
                        {{"fully-unrolled", "loops unrolled completely", fullyUnrolled},
                         {"partially-unrolled", "loops unrolled by a factor",
                          partiallyUnrolled}});
    if (report)
      mlir::emitRemark(getOperation()->getLoc()) << "luisa-unroll: " << fullyUnrolled
                                   << " loops unrolled fully, " << partiallyUnrolled
                                   << " by a factor";
  }

  void unrollFully(ForOp loop, uint64_t trips) {
    OpBuilder builder(loop);
    Location loc = loop.getLoc();
    Type type = loop.getInductionVar().getType();
    APInt lower, step;
    matchPattern(loop.getLowerBound(), m_ConstantInt(&lower));
    matchPattern(loop.getStep(), m_ConstantInt(&step));
    APInt value = lower;
    for (uint64_t k = 0; k < trips; ++k) {
      cloneBody(builder, loop, constantOf(builder, loc, type, value));
      value += step;
    }
    loop.erase();
  }

  /// for i = lb .. ub step s  becomes
  ///   n = trip count, m = n / F
  ///   for unsigned j = 0 to m step 1 { F copies at lb + (j F + k) s }
  ///   for i = lb + m F s .. ub step s   (the remainder, the original loop)
  /// in wrapping arithmetic, which gives every copy the original value.
  bool unrollByFactor(ForOp loop, uint32_t f) {
    APInt stepValue;
    if (!matchPattern(loop.getStep(), m_ConstantInt(&stepValue)) || stepValue.isZero())
      return false;
    OpBuilder b(loop);
    Location loc = loop.getLoc();
    Type type = loop.getInductionVar().getType();
    unsigned width = type.getIntOrFloatBitWidth();
    bool ascending = loop.getIsUnsigned() || stepValue.isStrictlyPositive();
    Value lb = loop.getLowerBound(), ub = loop.getUpperBound(), step = loop.getStep();
    APInt magnitude = ascending ? stepValue : -stepValue;
    Value stride = constantOf(b, loc, type, magnitude);
    Value zero = constantOf(b, loc, type, APInt(width, 0));
    Value one = constantOf(b, loc, type, APInt(width, 1));
    using P = arith::CmpIPredicate;
    P runs = ascending ? (loop.getIsUnsigned() ? P::ult : P::slt) : P::sgt;
    Value any = b.create<arith::CmpIOp>(loc, runs, lb, ub);
    Value distance = ascending ? b.create<arith::SubIOp>(loc, ub, lb).getResult()
                               : b.create<arith::SubIOp>(loc, lb, ub).getResult();
    Value whole = b.create<arith::DivUIOp>(loc, distance, stride);
    Value rest = b.create<arith::RemUIOp>(loc, distance, stride);
    Value partial = b.create<arith::CmpIOp>(loc, P::ne, rest, zero);
    Value extra = b.create<arith::ExtUIOp>(loc, type, partial);
    Value count = b.create<arith::AddIOp>(loc, whole, extra);
    Value trips = b.create<arith::SelectOp>(loc, any, count, zero);
    Value factorValue = constantOf(b, loc, type, APInt(width, f));
    Value blocks = b.create<arith::DivUIOp>(loc, trips, factorValue);
    Value blockStride = constantOf(b, loc, type, stepValue * APInt(width, f));

    auto main = b.create<ForOp>(loc, zero, blocks, one, /*isUnsigned=*/true);
    main.setUnrollAttr(b.getI32IntegerAttr(1));
    {
      OpBuilder inner = OpBuilder::atBlockBegin(&main.getBody().front());
      Value j = main.getInductionVar();
      Value offset = inner.create<arith::MulIOp>(loc, j, blockStride);
      Value base = inner.create<arith::AddIOp>(loc, lb, offset);
      for (uint32_t k = 0; k < f; ++k) {
        Value iv = base;
        if (k > 0) {
          Value shift = constantOf(inner, loc, type, stepValue * APInt(width, k));
          iv = inner.create<arith::AddIOp>(loc, base, shift);
        }
        cloneBody(inner, loop, iv);
      }
    }
    Value done = b.create<arith::MulIOp>(loc, blocks, blockStride);
    Value remainderStart = b.create<arith::AddIOp>(loc, lb, done);
    loop.getLowerBoundMutable().assign(remainderStart);
    // The remainder runs fewer than F times: never unroll it again.
    loop.setUnrollAttr(b.getI32IntegerAttr(1));
    (void)step;
    return true;
  }
};

/// Whether `op` may be executed earlier and more or fewer times.
bool isHoistable(Operation *op) {
  return op->getNumRegions() == 0 && isMemoryEffectFree(op) && isSpeculatable(op) &&
         !op->hasTrait<OpTrait::IsTerminator>();
}

struct LoopInvariantCodeMotionPass
    : luisa::ir::impl::LoopInvariantCodeMotionBase<LoopInvariantCodeMotionPass> {
  using LoopInvariantCodeMotionBase::LoopInvariantCodeMotionBase;
  uint64_t hoisted = 0;

  void runOnOperation() override {
    hoisted = 0;
    // Inner loops first: what leaves an inner loop may leave the outer one.
    SmallVector<Operation *> loops;
    getOperation()->walk<WalkOrder::PostOrder>([&](Operation *op) {
      if (isa<ForOp, LoopOp>(op))
        loops.push_back(op);
    });
    for (Operation *loop : loops) {
      bool changed = true;
      while (changed) {
        changed = false;
        SmallVector<Operation *> candidates;
        loop->getRegion(0).walk([&](Operation *op) {
          if (!isHoistable(op))
            return;
          for (Value operand : op->getOperands())
            if (loop->isAncestor(operand.getParentRegion()->getParentOp()))
              return;
          candidates.push_back(op);
        });
        for (Operation *op : candidates) {
          op->moveBefore(loop);
          ++hoisted;
          changed = true;
        }
      }
    }
    publishPassCounters(getArgument(),
                        {{"hoisted", "ops moved out of a loop (once per loop left)", hoisted}});
    if (report)
      mlir::emitRemark(getOperation()->getLoc()) << "luisa-licm: " << hoisted << " hoisting moves (an op leaving a nest of N loops counts N)";
  }
};

} // namespace

//===- Devirtualize.cpp - prune and collapse polymorphic switches --------===//
//
// luisa-devirtualize: removes the cases of luisa.switch that its value
// cannot take (constants, value ranges of the arithmetic that computes it,
// and the tag sets a kernel is specialized to), collapses switches left
// with one reachable case into that case's code, and inlines the calls that
// collapsing made unconditional. See docs/passes.md.
//
//===----------------------------------------------------------------------===//

#include "luisa/passes/Passes.h"

#include "luisa/ir/LuisaOps.h"

#include "mlir/Dialect/Arith/IR/Arith.h"
#include "mlir/IR/IRMapping.h"
#include "mlir/IR/Matchers.h"
#include "mlir/IR/PatternMatch.h"

#include <optional>

namespace luisa::ir {
#define GEN_PASS_DEF_DEVIRTUALIZE
#include "luisa/passes/Passes.h.inc"
} // namespace luisa::ir

using namespace mlir;
using namespace luisa::ir;

namespace {

/// What a switch value can be: a closed unsigned range, or an explicit set.
struct ValueSet {
  std::optional<llvm::SmallVector<uint64_t>> values; // exact set, if known
  uint64_t lo = 0, hi = UINT64_MAX;                  // unsigned range
  bool contains(uint64_t v) const {
    if (values)
      return llvm::is_contained(*values, v);
    return v >= lo && v <= hi;
  }
};

ValueSet possibleValues(Value value, unsigned depth = 0) {
  ValueSet all;
  unsigned width = value.getType().getIntOrFloatBitWidth();
  all.hi = width >= 64 ? UINT64_MAX : (uint64_t(1) << width) - 1;
  if (depth > 8)
    return all;
  APInt c;
  if (matchPattern(value, m_ConstantInt(&c))) {
    ValueSet s;
    s.values = llvm::SmallVector<uint64_t>{c.getZExtValue()};
    return s;
  }
  Operation *def = value.getDefiningOp();
  if (!def)
    return all;
  auto constantOperand = [&](unsigned i) -> std::optional<uint64_t> {
    APInt v;
    if (matchPattern(def->getOperand(i), m_ConstantInt(&v)))
      return v.getZExtValue();
    return std::nullopt;
  };
  ValueSet s = all;
  if (isa<arith::AndIOp>(def)) {
    for (unsigned i = 0; i < 2; ++i)
      if (auto mask = constantOperand(i))
        s.hi = std::min(s.hi, *mask);
    return s;
  }
  if (isa<arith::RemUIOp>(def)) {
    if (auto divisor = constantOperand(1); divisor && *divisor > 0)
      s.hi = *divisor - 1;
    return s;
  }
  if (isa<arith::MinUIOp>(def)) {
    for (unsigned i = 0; i < 2; ++i)
      if (auto bound = constantOperand(i))
        s.hi = std::min(s.hi, *bound);
    return s;
  }
  if (isa<arith::ShRUIOp>(def)) {
    if (auto shift = constantOperand(1); shift && *shift < width)
      s.hi = all.hi >> *shift;
    return s;
  }
  if (auto ext = dyn_cast<arith::ExtUIOp>(def)) {
    ValueSet inner = possibleValues(ext.getIn(), depth + 1);
    if (inner.values)
      return inner;
    unsigned from = ext.getIn().getType().getIntOrFloatBitWidth();
    s.hi = std::min(inner.hi, from >= 64 ? UINT64_MAX : (uint64_t(1) << from) - 1);
    s.lo = inner.lo;
    return s;
  }
  // The DSL keeps values in variables: a variable that is only initialized
  // and read holds its initializer.
  if (auto load = dyn_cast<LoadOp>(def)) {
    auto var = load.getRef().getDefiningOp<VarOp>();
    if (var && var.getInit() &&
        llvm::all_of(var->getUsers(), [](Operation *user) { return isa<LoadOp>(user); }))
      return possibleValues(var.getInit(), depth + 1);
    return all;
  }
  if (auto select = dyn_cast<arith::SelectOp>(def)) {
    ValueSet a = possibleValues(select.getTrueValue(), depth + 1);
    ValueSet b = possibleValues(select.getFalseValue(), depth + 1);
    if (a.values && b.values) {
      ValueSet u;
      u.values = *a.values;
      for (uint64_t v : *b.values)
        if (!llvm::is_contained(*u.values, v))
          u.values->push_back(v);
      return u;
    }
    s.lo = std::min(a.lo, b.lo);
    s.hi = std::max(a.hi, b.hi);
    return s;
  }
  return all;
}

/// Whether a luisa.break inside `region` (not nested in a loop or switch
/// of its own) would leave the switch owning `region`, other than the
/// region's own terminator.
bool hasInnerBreaks(Region &region) {
  bool found = false;
  std::function<void(Region &, bool)> visit = [&](Region &r, bool top) {
    for (Operation &op : r.getOps()) {
      if (isa<BreakOp>(op) && !(top && &op == &r.front().back()))
        found = true;
      if (isa<LoopOp, ForOp, SwitchOp>(op))
        continue;
      for (Region &nested : op.getRegions())
        visit(nested, false);
    }
  };
  visit(region, true);
  return found;
}

/// A callable whose only return is its body's terminator can be inlined by
/// cloning the body.
bool isInlinable(CallableOp callee) {
  Block &body = callee.getBody().front();
  if (!isa<ReturnOp>(body.back()))
    return false;
  bool nestedReturn = false;
  callee.getBody().walk([&](ReturnOp r) {
    if (r.getOperation() != &body.back())
      nestedReturn = true;
  });
  return !nestedReturn;
}

struct DevirtualizePass : luisa::ir::impl::DevirtualizeBase<DevirtualizePass> {
  using DevirtualizeBase::DevirtualizeBase;
  uint64_t casesRemoved = 0, switchesCollapsed = 0, callsInlined = 0;

  void runOnOperation() override {
    casesRemoved = switchesCollapsed = callsInlined = 0;
    ModuleOp module = getOperation();
    // Switches inside other switches' cases collapse first.
    SmallVector<SwitchOp> switches;
    module.walk<WalkOrder::PostOrder>([&](SwitchOp s) { switches.push_back(s); });
    SmallVector<CallOp> unconditional;
    for (SwitchOp s : switches)
      process(s, unconditional);
    for (CallOp call : unconditional)
      inlineCall(call);
    publishPassCounters(getArgument(),
                        {{"cases-removed", "switch cases removed", casesRemoved},
                         {"switches-collapsed", "switches replaced by one case",
                          switchesCollapsed},
                         {"calls-inlined", "calls inlined after collapsing", callsInlined}});
    if (report)
      mlir::emitRemark(module.getLoc()) << "luisa-devirtualize: " << casesRemoved
                          << " cases removed, " << switchesCollapsed
                          << " switches collapsed, " << callsInlined << " calls inlined";
  }

  /// The tag values a kernel is specialized to for an interface:
  /// `luisa.tag_sets = {Material = array<i64: 0, 2>}` on the kernel.
  std::optional<llvm::SmallVector<uint64_t>> tagSet(SwitchOp s) {
    auto interface = s.getInterface();
    if (!interface)
      return std::nullopt;
    Operation *function = s->getParentOfType<KernelOp>();
    if (!function)
      return std::nullopt;
    auto sets = function->getAttrOfType<DictionaryAttr>("luisa.tag_sets");
    if (!sets)
      return std::nullopt;
    auto tags = dyn_cast_or_null<DenseI64ArrayAttr>(sets.get(*interface));
    if (!tags)
      return std::nullopt;
    llvm::SmallVector<uint64_t> result;
    for (int64_t t : tags.asArrayRef())
      result.push_back(uint64_t(t));
    return result;
  }

  void process(SwitchOp s, SmallVectorImpl<CallOp> &unconditional) {
    ValueSet possible = possibleValues(s.getValue());
    // A small range is as good as a set: it may prove the default dead.
    if (!possible.values && possible.hi - possible.lo < 64) {
      possible.values.emplace();
      for (uint64_t v = possible.lo; v <= possible.hi; ++v)
        possible.values->push_back(v);
    }
    unsigned width = s.getValue().getType().getIntOrFloatBitWidth();
    uint64_t mask = width >= 64 ? UINT64_MAX : (uint64_t(1) << width) - 1;
    std::optional<llvm::SmallVector<uint64_t>> tags = tagSet(s);
    auto reachable = [&](int64_t value) {
      uint64_t v = uint64_t(value) & mask;
      return possible.contains(v) && (!tags || llvm::is_contained(*tags, v));
    };
    // The cases to keep, and whether the default can still run: it cannot
    // when the possible values are a set the cases cover.
    SmallVector<unsigned> kept;
    for (auto [i, value] : llvm::enumerate(s.getCases()))
      if (reachable(value))
        kept.push_back(i);
    std::optional<llvm::SmallVector<uint64_t>> finite = possible.values;
    if (tags && !finite)
      finite = *tags;
    bool defaultReachable = true;
    if (finite) {
      defaultReachable = false;
      for (uint64_t v : *finite)
        if ((!tags || llvm::is_contained(*tags, v)) && possible.contains(v) &&
            !llvm::any_of(s.getCases(),
                          [&](int64_t c) { return (uint64_t(c) & mask) == v; }))
          defaultReachable = true;
    }
    unsigned removed = s.getCases().size() - kept.size();
    Region *only = nullptr;
    if (kept.size() == 1 && !defaultReachable)
      only = &s.getCaseRegions()[kept.front()];
    else if (kept.empty())
      only = &s.getDefaultRegion();
    if (only && !hasInnerBreaks(*only) &&
        isa<YieldOp, BreakOp>(only->front().back())) {
      casesRemoved += s.getCases().size() - (only == &s.getDefaultRegion() ? 0 : 1);
      collapse(s, *only, unconditional);
      ++switchesCollapsed;
      return;
    }
    if (removed == 0 && (defaultReachable || isa<UnreachableOp>(s.getDefaultRegion().front().front())))
      return;
    rebuild(s, kept, defaultReachable);
    casesRemoved += removed;
  }

  /// Replaces the switch by the code of one region.
  void collapse(SwitchOp s, Region &region, SmallVectorImpl<CallOp> &unconditional) {
    Block &block = region.front();
    block.back().erase(); // the yield or break that ends the case
    for (Operation &op : block)
      if (auto call = dyn_cast<CallOp>(op))
        unconditional.push_back(call);
    s->getBlock()->getOperations().splice(Block::iterator(s), block.getOperations());
    s.erase();
  }

  /// A new switch with only the kept cases; an unreachable default when the
  /// default cannot run.
  void rebuild(SwitchOp s, ArrayRef<unsigned> kept, bool defaultReachable) {
    OpBuilder b(s);
    SmallVector<int64_t> cases;
    for (unsigned i : kept)
      cases.push_back(s.getCases()[i]);
    auto replacement = b.create<SwitchOp>(s.getLoc(), s.getValue(), cases,
                                          s.getInterface().value_or(""));
    for (auto [n, i] : llvm::enumerate(kept)) {
      Region &to = replacement.getCaseRegions()[n];
      to.getBlocks().clear();
      to.takeBody(s.getCaseRegions()[i]);
    }
    Region &def = replacement.getDefaultRegion();
    def.getBlocks().clear();
    if (defaultReachable) {
      def.takeBody(s.getDefaultRegion());
    } else {
      Block *block = new Block();
      def.push_back(block);
      OpBuilder::atBlockEnd(block).create<UnreachableOp>(s.getLoc(), StringAttr());
    }
    for (auto attr : s->getDiscardableAttrs())
      replacement->setAttr(attr.getName(), attr.getValue());
    s.erase();
  }

  void inlineCall(CallOp call) {
    auto callee = getOperation().lookupSymbol<CallableOp>(call.getCalleeAttr());
    if (!callee || !isInlinable(callee))
      return;
    Block &body = callee.getBody().front();
    IRMapping mapping;
    for (auto [argument, operand] : llvm::zip(body.getArguments(), call.getOperands()))
      mapping.map(argument, operand);
    OpBuilder b(call);
    for (Operation &op : body.without_terminator())
      b.clone(op, mapping);
    auto ret = cast<ReturnOp>(body.back());
    for (auto [result, value] : llvm::zip(call.getResults(), ret.getOperands()))
      result.replaceAllUsesWith(mapping.lookupOrDefault(value));
    call.erase();
    ++callsInlined;
  }
};

} // namespace

//===- LuisaOps.cpp - luisa dialect operations ----------------------------===//

#include "luisa/ir/LuisaOps.h"

#include "FunctionVerifier.h"

#include "mlir/IR/Builders.h"
#include "mlir/IR/Matchers.h"
#include "mlir/IR/OpImplementation.h"
#include "mlir/IR/PatternMatch.h"
#include "mlir/Interfaces/FunctionImplementation.h"
#include "llvm/ADT/DenseSet.h"
#include "llvm/ADT/STLExtras.h"

#include <cmath>

using namespace mlir;
using namespace luisa::ir;

bool luisa::ir::usesBarrier(Operation *function, ModuleOp module,
                            llvm::DenseMap<Operation *, bool> &memo) {
  if (auto it = memo.find(function); it != memo.end())
    return it->second;
  memo[function] = false; // no recursion in valid IR; this also stops it
  bool result = false;
  function->walk([&](Operation *op) {
    if (isa<BarrierOp>(op)) {
      result = true;
      return WalkResult::interrupt();
    }
    if (auto call = dyn_cast<CallOp>(op))
      if (Operation *callee = module.lookupSymbol(call.getCalleeAttr()))
        if (usesBarrier(callee, module, memo)) {
          result = true;
          return WalkResult::interrupt();
        }
    return WalkResult::advance();
  });
  return memo[function] = result;
}

bool luisa::ir::isStructuredTerminator(Operation *op) {
  return isa<YieldOp, BreakOp, ContinueOp, ReturnOp, UnreachableOp>(op);
}

//===----------------------------------------------------------------------===//
// Structured regions
//===----------------------------------------------------------------------===//

/// Appends the implicit `luisa.yield` to a parsed region that does not end in
/// a terminator (the printer omits it).
static void ensureStructuredTerminator(Region &region, Builder &builder,
                                       Location loc) {
  if (region.empty())
    region.push_back(new Block());
  Block &block = region.back();
  if (!block.empty() && block.back().hasTrait<OpTrait::IsTerminator>())
    return;
  // The region may not belong to an op yet (during parsing): build from the
  // context, not from the block.
  OpBuilder blockBuilder(builder.getContext());
  blockBuilder.setInsertionPointToEnd(&block);
  blockBuilder.create<YieldOp>(loc);
}

static ParseResult
parseStructuredRegion(OpAsmParser &parser, Region &region,
                      ArrayRef<OpAsmParser::Argument> arguments = {}) {
  SMLoc loc = parser.getCurrentLocation();
  if (parser.parseRegion(region, arguments, /*enableNameShadowing=*/false))
    return failure();
  ensureStructuredTerminator(region, parser.getBuilder(),
                             parser.getEncodedSourceLoc(loc));
  return success();
}

static bool endsInYield(Region &region) {
  return !region.empty() && !region.front().empty() &&
         isa<YieldOp>(region.front().back());
}

/// True when the region holds nothing but its implicit yield.
static bool isEmptyStructuredRegion(Region &region) {
  return region.empty() ||
         (region.hasOneBlock() && region.front().getOperations().size() == 1 &&
          endsInYield(region));
}

static void printStructuredRegion(OpAsmPrinter &printer, Region &region,
                                  bool printEntryBlockArgs = false) {
  printer.printRegion(region, printEntryBlockArgs,
                      /*printBlockTerminators=*/!endsInYield(region));
}

/// Checks that every block of a structured region ends in one of the
/// structured terminators.
static LogicalResult verifyStructuredRegion(Operation *op, Region &region,
                                            StringRef regionName) {
  for (Block &block : region) {
    if (block.empty() || !block.back().hasTrait<OpTrait::IsTerminator>())
      continue; // Reported by the generic block verifier.
    if (!isStructuredTerminator(&block.back()))
      return block.back().emitOpError()
             << "cannot end the " << regionName << " region of '"
             << op->getName()
             << "'; expected 'luisa.yield', 'luisa.break', 'luisa.continue', "
                "'luisa.return' or 'luisa.unreachable'";
  }
  return success();
}

//===----------------------------------------------------------------------===//
// KernelOp
//===----------------------------------------------------------------------===//

SmallVector<int32_t, 3> KernelOp::getDefaultBlockSize(unsigned dim) {
  switch (dim) {
  case 1:
    return {256, 1, 1};
  case 2:
    return {16, 16, 1};
  default:
    return {8, 8, 8};
  }
}

void KernelOp::build(OpBuilder &builder, OperationState &state, StringRef name,
                     TypeRange argumentTypes, unsigned dimension,
                     ArrayRef<int32_t> blockSize) {
  state.addAttribute(getSymNameAttrName(state.name),
                     builder.getStringAttr(name));
  state.addAttribute(getFunctionTypeAttrName(state.name),
                     TypeAttr::get(builder.getFunctionType(argumentTypes, {})));
  state.addAttribute(getDimensionAttrName(state.name),
                     builder.getI32IntegerAttr(dimension));
  SmallVector<int32_t, 3> block(blockSize);
  if (block.empty())
    block = getDefaultBlockSize(dimension);
  state.addAttribute(getBlockSizeAttrName(state.name),
                     builder.getDenseI32ArrayAttr(block));
  Region *body = state.addRegion();
  Block *entry = new Block();
  body->push_back(entry);
  for (Type type : argumentTypes)
    entry->addArgument(type, state.location);
}

ParseResult KernelOp::parse(OpAsmParser &parser, OperationState &result) {
  Builder &builder = parser.getBuilder();
  StringAttr name;
  if (parser.parseSymbolName(name, getSymNameAttrName(result.name),
                             result.attributes))
    return failure();

  SmallVector<OpAsmParser::Argument> arguments;
  SmallVector<Type> resultTypes;
  SmallVector<DictionaryAttr> resultAttrs;
  bool isVariadic = false;
  if (function_interface_impl::parseFunctionSignature(
          parser, /*allowVariadic=*/false, arguments, isVariadic, resultTypes,
          resultAttrs))
    return failure();
  SmallVector<Type> argumentTypes;
  for (OpAsmParser::Argument &argument : arguments)
    argumentTypes.push_back(argument.type);
  result.addAttribute(
      getFunctionTypeAttrName(result.name),
      TypeAttr::get(builder.getFunctionType(argumentTypes, resultTypes)));
  function_interface_impl::addArgAndResultAttrs(
      builder, result, arguments, resultAttrs, getArgAttrsAttrName(result.name),
      getResAttrsAttrName(result.name));

  int32_t dimension = 0;
  SMLoc dimensionLoc;
  if (parser.parseKeyword("dimension") || parser.parseLParen() ||
      (dimensionLoc = parser.getCurrentLocation(), false) ||
      parser.parseInteger(dimension) || parser.parseRParen())
    return failure();
  if (dimension < 1 || dimension > 3)
    return parser.emitError(dimensionLoc,
                            "kernel dimension must be 1, 2 or 3");
  result.addAttribute(getDimensionAttrName(result.name),
                      builder.getI32IntegerAttr(dimension));

  SmallVector<int32_t, 3> blockSize;
  if (succeeded(parser.parseOptionalKeyword("block_size"))) {
    if (parser.parseCommaSeparatedList(OpAsmParser::Delimiter::Paren, [&] {
          int32_t extent = 0;
          if (parser.parseInteger(extent))
            return failure();
          blockSize.push_back(extent);
          return success();
        }))
      return failure();
  } else {
    blockSize = getDefaultBlockSize(dimension);
  }
  result.addAttribute(getBlockSizeAttrName(result.name),
                      builder.getDenseI32ArrayAttr(blockSize));

  if (parser.parseOptionalAttrDictWithKeyword(result.attributes))
    return failure();
  Region *body = result.addRegion();
  return parser.parseRegion(*body, arguments, /*enableNameShadowing=*/false);
}

void KernelOp::print(OpAsmPrinter &printer) {
  printer << ' ';
  printer.printSymbolName(getSymName());
  function_interface_impl::printFunctionSignature(
      printer, *this, getArgumentTypes(), /*isVariadic=*/false,
      getResultTypes());
  printer << " dimension(" << getDimension() << ") block_size(";
  llvm::interleaveComma(getBlockSize(), printer);
  printer << ")";
  function_interface_impl::printFunctionAttributes(
      printer, *this,
      {getSymNameAttrName(), getFunctionTypeAttrName(), getArgAttrsAttrName(),
       getResAttrsAttrName(), getDimensionAttrName(), getBlockSizeAttrName()});
  printer << ' ';
  printer.printRegion(getBody(), /*printEntryBlockArgs=*/false,
                      /*printBlockTerminators=*/true);
}

LogicalResult KernelOp::verify() {
  ArrayRef<int32_t> blockSize = getBlockSize();
  if (blockSize.size() != 3)
    return emitOpError() << "block_size must have 3 extents, got "
                         << blockSize.size();
  int64_t threads = 1;
  for (auto [axis, extent] : llvm::enumerate(blockSize)) {
    if (extent < 1)
      return emitOpError() << "block_size extent " << axis
                           << " must be positive, got " << extent;
    if (axis >= static_cast<size_t>(getDimension()) && extent != 1)
      return emitOpError() << "block_size extent " << axis << " of a "
                           << getDimension() << "D kernel must be 1, got "
                           << extent;
    threads *= extent;
  }
  if (threads > 1024)
    return emitOpError() << "block of " << threads
                         << " threads exceeds the limit of 1024";
  if (!getResultTypes().empty())
    return emitOpError() << "kernels return nothing, but the signature has "
                         << getResultTypes().size() << " result(s)";
  return verifyFunctionSignature(*this, /*isKernel=*/true);
}

LogicalResult KernelOp::verifyRegions() {
  return verifyFunctionBody(*this, /*isKernel=*/true);
}

//===----------------------------------------------------------------------===//
// CallableOp
//===----------------------------------------------------------------------===//

void CallableOp::build(OpBuilder &builder, OperationState &state,
                       StringRef name, FunctionType type) {
  state.addAttribute(getSymNameAttrName(state.name),
                     builder.getStringAttr(name));
  state.addAttribute(getFunctionTypeAttrName(state.name), TypeAttr::get(type));
  Region *body = state.addRegion();
  Block *entry = new Block();
  body->push_back(entry);
  for (Type input : type.getInputs())
    entry->addArgument(input, state.location);
}

ParseResult CallableOp::parse(OpAsmParser &parser, OperationState &result) {
  auto buildType = [](Builder &builder, ArrayRef<Type> inputs,
                      ArrayRef<Type> results,
                      function_interface_impl::VariadicFlag, std::string &) {
    return builder.getFunctionType(inputs, results);
  };
  return function_interface_impl::parseFunctionOp(
      parser, result, /*allowVariadic=*/false,
      getFunctionTypeAttrName(result.name), buildType,
      getArgAttrsAttrName(result.name), getResAttrsAttrName(result.name));
}

void CallableOp::print(OpAsmPrinter &printer) {
  function_interface_impl::printFunctionOp(
      printer, *this, /*isVariadic=*/false, getFunctionTypeAttrName(),
      getArgAttrsAttrName(), getResAttrsAttrName());
}

LogicalResult CallableOp::verify() {
  if (getResultTypes().size() > 1)
    return emitOpError() << "callables return at most one value, got "
                         << getResultTypes().size();
  return verifyFunctionSignature(*this, /*isKernel=*/false);
}

LogicalResult CallableOp::verifyRegions() {
  return verifyFunctionBody(*this, /*isKernel=*/false);
}

//===----------------------------------------------------------------------===//
// CallOp
//===----------------------------------------------------------------------===//

FunctionType CallOp::getCalleeType() {
  return FunctionType::get(getContext(), getOperandTypes(), getResultTypes());
}

/// Searches the call graph from `start` for `target`; on success `path` holds
/// the callables from `start` to `target`.
static bool reachesThroughCalls(CallableOp start, CallableOp target,
                                SymbolTableCollection &symbolTable,
                                llvm::DenseSet<Operation *> &visited,
                                SmallVectorImpl<CallableOp> &path) {
  if (!visited.insert(start).second)
    return false;
  path.push_back(start);
  if (start == target)
    return true;
  WalkResult result = start.walk([&](CallOp call) {
    auto callee = symbolTable.lookupNearestSymbolFrom<CallableOp>(
        call, call.getCalleeAttr());
    if (callee && reachesThroughCalls(callee, target, symbolTable, visited,
                                      path))
      return WalkResult::interrupt();
    return WalkResult::advance();
  });
  if (result.wasInterrupted())
    return true;
  path.pop_back();
  return false;
}

LogicalResult CallOp::verifySymbolUses(SymbolTableCollection &symbolTable) {
  FlatSymbolRefAttr calleeName = getCalleeAttr();
  Operation *callee = symbolTable.lookupNearestSymbolFrom(*this, calleeName);
  if (!callee)
    return emitOpError() << calleeName
                         << " does not name a callable in this module";
  if (isa<KernelOp>(callee))
    return emitOpError() << "cannot call kernel " << calleeName
                         << "; kernels are dispatched by the runtime, not called";
  auto callable = dyn_cast<CallableOp>(callee);
  if (!callable)
    return emitOpError() << calleeName << " is not a 'luisa.callable'";

  FunctionType type = callable.getFunctionType();
  if (type.getNumInputs() != getNumOperands())
    return emitOpError() << "passes " << getNumOperands() << " argument(s) to "
                         << calleeName << ", which takes "
                         << type.getNumInputs();
  for (auto [index, pair] :
       llvm::enumerate(llvm::zip(getOperandTypes(), type.getInputs())))
    if (std::get<0>(pair) != std::get<1>(pair))
      return emitOpError() << "argument #" << index << " has type "
                           << std::get<0>(pair) << ", but " << calleeName
                           << " expects " << std::get<1>(pair);
  if (type.getResults() != getResultTypes())
    return emitOpError() << "result types do not match " << calleeName
                         << ", which returns " << type.getResults();

  auto caller = (*this)->getParentOfType<CallableOp>();
  if (!caller)
    return success();
  llvm::DenseSet<Operation *> visited;
  SmallVector<CallableOp> path;
  if (!reachesThroughCalls(callable, caller, symbolTable, visited, path))
    return success();
  InFlightDiagnostic diag = emitOpError()
                            << "makes a recursive call cycle @"
                            << caller.getSymName();
  for (CallableOp step : path)
    diag << " -> @" << step.getSymName();
  diag << "; recursion is not supported";
  return diag;
}

//===----------------------------------------------------------------------===//
// Terminators
//===----------------------------------------------------------------------===//

LogicalResult ReturnOp::verify() {
  Operation *function = (*this)->getParentWithTrait<OpTrait::IsIsolatedFromAbove>();
  if (isa_and_nonnull<KernelOp>(function)) {
    if (!getOperands().empty())
      return emitOpError() << "returns a value from a kernel; kernels return "
                              "nothing";
    return success();
  }
  auto callable = dyn_cast_or_null<CallableOp>(function);
  if (!callable)
    return emitOpError() << "must be nested in a 'luisa.kernel' or "
                            "'luisa.callable'";
  ArrayRef<Type> expected = callable.getResultTypes();
  if (TypeRange(getOperands()) == TypeRange(expected))
    return success();
  InFlightDiagnostic diag = emitOpError() << "returns ";
  if (getOperands().empty())
    diag << "nothing";
  else
    diag << getOperandTypes();
  diag << " but @" << callable.getSymName() << " returns ";
  if (expected.empty())
    diag << "nothing";
  else
    diag << expected;
  return diag;
}

/// The innermost op around `op` (within its function) that satisfies `pred`.
template <typename Pred>
static Operation *findEnclosing(Operation *op, Pred pred) {
  for (Operation *parent = op->getParentOp(); parent;
       parent = parent->getParentOp()) {
    if (parent->hasTrait<OpTrait::IsIsolatedFromAbove>())
      return nullptr;
    if (pred(parent))
      return parent;
  }
  return nullptr;
}

Operation *BreakOp::getTarget() {
  return findEnclosing(*this, [](Operation *op) {
    return isa<LoopOp, ForOp, SwitchOp>(op);
  });
}

LogicalResult BreakOp::verify() {
  if (!getTarget())
    return emitOpError()
           << "must be nested in a 'luisa.loop', 'luisa.for' or 'luisa.switch'";
  return success();
}

Operation *ContinueOp::getTarget() {
  return findEnclosing(*this,
                       [](Operation *op) { return isa<LoopOp, ForOp>(op); });
}

LogicalResult ContinueOp::verify() {
  if (!getTarget())
    return emitOpError() << "must be nested in a 'luisa.loop' or 'luisa.for'";
  return success();
}

namespace {
struct EraseAssumeTrue : public OpRewritePattern<AssumeOp> {
  using OpRewritePattern::OpRewritePattern;
  LogicalResult matchAndRewrite(AssumeOp op,
                                PatternRewriter &rewriter) const override {
    if (!matchPattern(op.getCondition(), m_One()))
      return failure();
    rewriter.eraseOp(op);
    return success();
  }
};
} // namespace

void AssumeOp::getCanonicalizationPatterns(RewritePatternSet &patterns,
                                           MLIRContext *context) {
  patterns.add<EraseAssumeTrue>(context);
}

//===----------------------------------------------------------------------===//
// IfOp
//===----------------------------------------------------------------------===//

void IfOp::build(OpBuilder &builder, OperationState &state, Value condition) {
  state.addOperands(condition);
  for (int i = 0; i < 2; ++i) {
    Region *region = state.addRegion();
    ensureStructuredTerminator(*region, builder, state.location);
  }
}

ParseResult IfOp::parse(OpAsmParser &parser, OperationState &result) {
  OpAsmParser::UnresolvedOperand condition;
  if (parser.parseOperand(condition) ||
      parser.resolveOperand(condition, parser.getBuilder().getI1Type(),
                            result.operands))
    return failure();
  Region *thenRegion = result.addRegion();
  Region *elseRegion = result.addRegion();
  if (parseStructuredRegion(parser, *thenRegion))
    return failure();
  if (succeeded(parser.parseOptionalKeyword("else"))) {
    if (parseStructuredRegion(parser, *elseRegion))
      return failure();
  } else {
    ensureStructuredTerminator(*elseRegion, parser.getBuilder(),
                               result.location);
  }
  return parser.parseOptionalAttrDict(result.attributes);
}

void IfOp::print(OpAsmPrinter &printer) {
  printer << ' ' << getCondition() << ' ';
  printStructuredRegion(printer, getThenRegion());
  if (!isEmptyStructuredRegion(getElseRegion())) {
    printer << " else ";
    printStructuredRegion(printer, getElseRegion());
  }
  printer.printOptionalAttrDict((*this)->getAttrs());
}

LogicalResult IfOp::verifyRegions() {
  if (failed(verifyStructuredRegion(*this, getThenRegion(), "then")))
    return failure();
  return verifyStructuredRegion(*this, getElseRegion(), "else");
}

namespace {

/// Replaces an if on a constant condition by the region it always runs.
struct InlineConstantIf : public OpRewritePattern<IfOp> {
  using OpRewritePattern::OpRewritePattern;
  LogicalResult matchAndRewrite(IfOp op,
                                PatternRewriter &rewriter) const override {
    APInt condition;
    if (!matchPattern(op.getCondition(), m_ConstantInt(&condition)))
      return failure();
    Region &taken =
        condition.isOne() ? op.getThenRegion() : op.getElseRegion();
    Block *block = &taken.front();
    Operation *terminator = block->getTerminator();
    if (isa<YieldOp>(terminator)) {
      rewriter.eraseOp(terminator);
      rewriter.inlineBlockBefore(block, op);
      rewriter.eraseOp(op);
      return success();
    }
    // The region leaves through break/continue/return/unreachable: whatever
    // follows the if in its block is dead, and the region's terminator
    // becomes the block's terminator.
    Block *parent = op->getBlock();
    while (&parent->back() != op.getOperation())
      rewriter.eraseOp(&parent->back());
    rewriter.inlineBlockBefore(block, op);
    rewriter.eraseOp(op);
    return success();
  }
};

struct EraseEmptyIf : public OpRewritePattern<IfOp> {
  using OpRewritePattern::OpRewritePattern;
  LogicalResult matchAndRewrite(IfOp op,
                                PatternRewriter &rewriter) const override {
    if (!isEmptyStructuredRegion(op.getThenRegion()) ||
        !isEmptyStructuredRegion(op.getElseRegion()))
      return failure();
    rewriter.eraseOp(op);
    return success();
  }
};

} // namespace

void IfOp::getCanonicalizationPatterns(RewritePatternSet &patterns,
                                       MLIRContext *context) {
  patterns.add<InlineConstantIf, EraseEmptyIf>(context);
}

//===----------------------------------------------------------------------===//
// LoopOp
//===----------------------------------------------------------------------===//

void LoopOp::build(OpBuilder &builder, OperationState &state) {
  ensureStructuredTerminator(*state.addRegion(), builder, state.location);
}

ParseResult LoopOp::parse(OpAsmParser &parser, OperationState &result) {
  if (parseStructuredRegion(parser, *result.addRegion()))
    return failure();
  return parser.parseOptionalAttrDict(result.attributes);
}

void LoopOp::print(OpAsmPrinter &printer) {
  printer << ' ';
  printStructuredRegion(printer, getBody());
  printer.printOptionalAttrDict((*this)->getAttrs());
}

LogicalResult LoopOp::verifyRegions() {
  return verifyStructuredRegion(*this, getBody(), "body");
}

//===----------------------------------------------------------------------===//
// ForOp
//===----------------------------------------------------------------------===//

void ForOp::build(OpBuilder &builder, OperationState &state, Value lowerBound,
                  Value upperBound, Value step, bool isUnsigned) {
  state.addOperands({lowerBound, upperBound, step});
  if (isUnsigned)
    state.addAttribute(getIsUnsignedAttrName(state.name),
                       builder.getUnitAttr());
  Region *body = state.addRegion();
  body->push_back(new Block());
  body->front().addArgument(lowerBound.getType(), state.location);
  ensureStructuredTerminator(*body, builder, state.location);
}

ParseResult ForOp::parse(OpAsmParser &parser, OperationState &result) {
  Builder &builder = parser.getBuilder();
  if (succeeded(parser.parseOptionalKeyword("unsigned")))
    result.addAttribute(getIsUnsignedAttrName(result.name),
                        builder.getUnitAttr());
  OpAsmParser::Argument inductionVar;
  OpAsmParser::UnresolvedOperand lower, upper, step;
  Type type;
  if (parser.parseArgument(inductionVar) || parser.parseEqual() ||
      parser.parseOperand(lower) || parser.parseKeyword("to") ||
      parser.parseOperand(upper) || parser.parseKeyword("step") ||
      parser.parseOperand(step) || parser.parseColonType(type) ||
      parser.resolveOperands({lower, upper, step}, type, result.operands))
    return failure();
  inductionVar.type = type;

  if (succeeded(parser.parseOptionalKeyword("unroll"))) {
    int32_t factor = 0;
    SMLoc factorLoc;
    if (parser.parseLParen())
      return failure();
    factorLoc = parser.getCurrentLocation();
    if (failed(parser.parseOptionalKeyword("full"))) {
      if (parser.parseInteger(factor))
        return failure();
      if (factor < 1)
        return parser.emitError(factorLoc,
                                "unroll factor must be positive or 'full'");
    }
    if (parser.parseRParen())
      return failure();
    result.addAttribute(getUnrollAttrName(result.name),
                        builder.getI32IntegerAttr(factor));
  }
  if (parseStructuredRegion(parser, *result.addRegion(), {inductionVar}))
    return failure();
  return parser.parseOptionalAttrDict(result.attributes);
}

void ForOp::print(OpAsmPrinter &printer) {
  if (getIsUnsigned())
    printer << " unsigned";
  printer << ' ' << getInductionVar() << " = " << getLowerBound() << " to "
          << getUpperBound() << " step " << getStep() << " : "
          << getInductionType();
  if (std::optional<uint32_t> unroll = getUnroll()) {
    printer << " unroll(";
    if (*unroll == 0)
      printer << "full";
    else
      printer << *unroll;
    printer << ")";
  }
  printer << ' ';
  printStructuredRegion(printer, getBody());
  printer.printOptionalAttrDict((*this)->getAttrs(),
                                {getIsUnsignedAttrName(), getUnrollAttrName()});
}

LogicalResult ForOp::verify() {
  Type type = getLowerBound().getType();
  if (getUpperBound().getType() != type || getStep().getType() != type)
    return emitOpError() << "bounds and step must have the same type";
  APInt step;
  if (matchPattern(getStep(), m_ConstantInt(&step)) && step.isZero())
    return emitOpError() << "step must not be zero";
  return success();
}

LogicalResult ForOp::verifyRegions() {
  Block &body = getBody().front();
  if (body.getNumArguments() != 1 ||
      body.getArgument(0).getType() != getInductionType())
    return emitOpError() << "body must take one induction variable of type "
                         << getInductionType();
  return verifyStructuredRegion(*this, getBody(), "body");
}

std::optional<uint64_t> ForOp::getConstantTripCount() {
  APInt lower, upper, step;
  if (!matchPattern(getLowerBound(), m_ConstantInt(&lower)) ||
      !matchPattern(getUpperBound(), m_ConstantInt(&upper)) ||
      !matchPattern(getStep(), m_ConstantInt(&step)) || step.isZero())
    return std::nullopt;
  unsigned width = lower.getBitWidth();
  bool isUnsigned = getIsUnsigned();
  // Work in 2*width+2 bits so that no intermediate overflows.
  unsigned wide = 2 * width + 2;
  auto extend = [&](const APInt &value) {
    return isUnsigned ? value.zext(wide) : value.sext(wide);
  };
  APInt lo = extend(lower), hi = extend(upper), st = extend(step);
  APInt distance(wide, 0);
  bool ascending = isUnsigned || st.isStrictlyPositive();
  if (ascending) {
    if (!lo.slt(hi))
      return 0;
    distance = hi - lo;
  } else {
    if (!lo.sgt(hi))
      return 0;
    distance = lo - hi;
    st = -st;
  }
  APInt count = (distance + st - 1).udiv(st);
  // The value after the last iteration must be representable; otherwise the
  // induction variable wraps (unsigned) or overflows (signed, undefined).
  APInt last = ascending ? lo + count * st : lo - count * st;
  APInt min = isUnsigned ? APInt::getMinValue(width).zext(wide)
                         : APInt::getSignedMinValue(width).sext(wide);
  APInt max = isUnsigned ? APInt::getMaxValue(width).zext(wide)
                         : APInt::getSignedMaxValue(width).sext(wide);
  if (last.slt(min) || last.sgt(max) || count.getActiveBits() > 64)
    return std::nullopt;
  return count.getZExtValue();
}

namespace {
struct EraseZeroTripFor : public OpRewritePattern<ForOp> {
  using OpRewritePattern::OpRewritePattern;
  LogicalResult matchAndRewrite(ForOp op,
                                PatternRewriter &rewriter) const override {
    std::optional<uint64_t> tripCount = op.getConstantTripCount();
    if (!tripCount || *tripCount != 0)
      return failure();
    rewriter.eraseOp(op);
    return success();
  }
};
} // namespace

void ForOp::getCanonicalizationPatterns(RewritePatternSet &patterns,
                                        MLIRContext *context) {
  patterns.add<EraseZeroTripFor>(context);
}

//===----------------------------------------------------------------------===//
// SwitchOp
//===----------------------------------------------------------------------===//

void SwitchOp::build(OpBuilder &builder, OperationState &state, Value value,
                     ArrayRef<int64_t> cases, StringRef interface) {
  state.addOperands(value);
  state.addAttribute(getCasesAttrName(state.name),
                     builder.getDenseI64ArrayAttr(cases));
  if (!interface.empty())
    state.addAttribute(getInterfaceAttrName(state.name),
                       builder.getStringAttr(interface));
  // The default region comes first: ODS allows only the last region to be
  // variadic.
  for (size_t i = 0; i <= cases.size(); ++i)
    ensureStructuredTerminator(*state.addRegion(), builder, state.location);
}

ParseResult SwitchOp::parse(OpAsmParser &parser, OperationState &result) {
  Builder &builder = parser.getBuilder();
  OpAsmParser::UnresolvedOperand value;
  Type type;
  if (parser.parseOperand(value) || parser.parseColonType(type) ||
      parser.resolveOperand(value, type, result.operands))
    return failure();
  if (succeeded(parser.parseOptionalKeyword("interface"))) {
    std::string interface;
    if (parser.parseString(&interface))
      return failure();
    result.addAttribute(getInterfaceAttrName(result.name),
                        builder.getStringAttr(interface));
  }
  SmallVector<int64_t> cases;
  SmallVector<std::unique_ptr<Region>> caseRegions;
  while (succeeded(parser.parseOptionalKeyword("case"))) {
    int64_t caseValue = 0;
    if (parser.parseInteger(caseValue))
      return failure();
    cases.push_back(caseValue);
    auto region = std::make_unique<Region>();
    if (parseStructuredRegion(parser, *region))
      return failure();
    caseRegions.push_back(std::move(region));
  }
  auto defaultRegion = std::make_unique<Region>();
  if (succeeded(parser.parseOptionalKeyword("default"))) {
    if (parseStructuredRegion(parser, *defaultRegion))
      return failure();
  } else {
    ensureStructuredTerminator(*defaultRegion, builder, result.location);
  }
  result.addAttribute(getCasesAttrName(result.name),
                      builder.getDenseI64ArrayAttr(cases));
  result.addRegion(std::move(defaultRegion));
  for (std::unique_ptr<Region> &region : caseRegions)
    result.addRegion(std::move(region));
  return parser.parseOptionalAttrDict(result.attributes);
}

void SwitchOp::print(OpAsmPrinter &printer) {
  printer << ' ' << getValue() << " : " << getValue().getType();
  if (std::optional<StringRef> interface = getInterface()) {
    printer << " interface ";
    printer.printString(*interface);
  }
  for (auto [value, region] : llvm::zip(getCases(), getCaseRegions())) {
    printer.printNewline();
    printer << "case " << value << ' ';
    printStructuredRegion(printer, region);
  }
  if (!isEmptyStructuredRegion(getDefaultRegion())) {
    printer.printNewline();
    printer << "default ";
    printStructuredRegion(printer, getDefaultRegion());
  }
  printer.printOptionalAttrDict((*this)->getAttrs(),
                                {getCasesAttrName(), getInterfaceAttrName()});
}

LogicalResult SwitchOp::verify() {
  ArrayRef<int64_t> cases = getCases();
  if (cases.size() != getCaseRegions().size())
    return emitOpError() << "has " << cases.size() << " case value(s) but "
                         << getCaseRegions().size() << " case region(s)";
  unsigned width = getValue().getType().getIntOrFloatBitWidth();
  llvm::DenseMap<APInt, int64_t> seen;
  for (int64_t value : cases) {
    // A case value is representable if it fits the type as a signed or as an
    // unsigned integer.
    bool fits = width >= 64 ||
                (value >= -(int64_t(1) << (width - 1)) &&
                 value < (int64_t(1) << width));
    if (!fits)
      return emitOpError() << "case value " << value
                           << " does not fit the value type "
                           << getValue().getType();
    APInt bits =
        APInt(64, static_cast<uint64_t>(value), /*isSigned=*/true).trunc(width);
    auto [it, inserted] = seen.try_emplace(bits, value);
    if (!inserted)
      return emitOpError() << "case value " << value
                           << " duplicates case value " << it->second;
  }
  return success();
}

LogicalResult SwitchOp::verifyRegions() {
  for (Region &region : getCaseRegions())
    if (failed(verifyStructuredRegion(*this, region, "case")))
      return failure();
  return verifyStructuredRegion(*this, getDefaultRegion(), "default");
}

//===----------------------------------------------------------------------===//
// Variables and aggregates
//===----------------------------------------------------------------------===//

LogicalResult VarOp::verify() {
  auto type = cast<RefType>(getResult().getType());
  if (type.getAddressSpace() != AddressSpace::Private)
    return emitOpError() << "declares a variable in "
                         << stringifyAddressSpace(type.getAddressSpace())
                         << " memory; use 'luisa.shared' for shared memory";
  if (getInit() && getInit().getType() != type.getPointee())
    return emitOpError() << "initial value of type " << getInit().getType()
                         << " does not match the variable type "
                         << type.getPointee();
  if (getInit() && getUninitialized())
    return emitOpError() << "has an initial value and is marked uninitialized";
  return success();
}

LogicalResult SharedOp::verify() {
  auto type = cast<RefType>(getResult().getType());
  if (type.getAddressSpace() != AddressSpace::Shared)
    return emitOpError() << "must produce a reference in the 'shared' address "
                            "space";
  if (!isa_and_nonnull<KernelOp>((*this)->getParentOp()))
    return emitOpError() << "must appear directly in the body of a "
                            "'luisa.kernel'";
  return success();
}

/// The reference type of member `index` of the referenced aggregate, or an
/// error at `location`.
static LogicalResult inferMemberRef(std::optional<Location> location,
                                    Type baseType, uint64_t index,
                                    bool dynamic,
                                    SmallVectorImpl<Type> &results) {
  auto ref = dyn_cast<RefType>(baseType);
  if (!ref)
    return emitOptionalError(location, "expected a reference, got ", baseType);
  Type pointee = ref.getPointee();
  if (dynamic && isa<StructType>(pointee))
    return emitOptionalError(location, "cannot index struct ", pointee,
                             " by a run-time value; use 'luisa.member'");
  uint64_t count = getMemberCount(pointee);
  if (count == 0)
    return emitOptionalError(location, "cannot address a member of ", pointee);
  if (!dynamic && index >= count)
    return emitOptionalError(location, "member index ", index,
                             " is out of range for ", pointee, " with ", count,
                             " member(s)");
  Type member = getMemberType(pointee, dynamic ? 0 : index);
  results.push_back(
      RefType::get(baseType.getContext(), member, ref.getAddressSpace()));
  return success();
}

LogicalResult MemberOp::inferReturnTypes(MLIRContext *, std::optional<Location> location,
                                         Adaptor adaptor,
                                         SmallVectorImpl<Type> &results) {
  return inferMemberRef(location, adaptor.getBase().getType(),
                        adaptor.getIndex(), /*dynamic=*/false, results);
}

LogicalResult IndexOp::inferReturnTypes(MLIRContext *, std::optional<Location> location,
                                        Adaptor adaptor,
                                        SmallVectorImpl<Type> &results) {
  return inferMemberRef(location, adaptor.getBase().getType(), 0,
                        /*dynamic=*/true, results);
}

/// `luisa.make` prints only the aggregate type; the member types follow from
/// it (a wrong operand count is reported when the operands are resolved).
static ParseResult parseAggregateType(OpAsmParser &parser, Type &resultType,
                                      SmallVectorImpl<Type> &memberTypes) {
  if (parser.parseType(resultType))
    return failure();
  for (uint64_t i = 0, e = getMemberCount(resultType); i < e; ++i)
    memberTypes.push_back(getMemberType(resultType, i));
  return success();
}

static void printAggregateType(OpAsmPrinter &printer, Operation *,
                               Type resultType, TypeRange) {
  printer << resultType;
}

LogicalResult MakeOp::verify() {
  Type type = getResult().getType();
  uint64_t count = getMemberCount(type);
  if (getMembers().size() != count)
    return emitOpError() << "builds " << type << " from "
                         << getMembers().size() << " value(s), but it has "
                         << count << " member(s)";
  for (auto [index, member] : llvm::enumerate(getMembers()))
    if (member.getType() != getMemberType(type, index))
      return emitOpError() << "member #" << index << " has type "
                           << member.getType() << ", expected "
                           << getMemberType(type, index);
  return success();
}

LogicalResult ExtractOp::inferReturnTypes(MLIRContext *, std::optional<Location> location,
                                          Adaptor adaptor,
                                          SmallVectorImpl<Type> &results) {
  Type type = adaptor.getAggregate().getType();
  Type member = getMemberType(type, adaptor.getIndex());
  if (!isa<StructType, ArrayType, MatrixType>(type))
    return emitOptionalError(location, "expected a struct, array or matrix, got ",
                             type);
  if (!member)
    return emitOptionalError(location, "member index ", adaptor.getIndex(),
                             " is out of range for ", type);
  results.push_back(member);
  return success();
}

OpFoldResult ExtractOp::fold(FoldAdaptor) {
  uint64_t index = getIndex();
  if (auto make = getAggregate().getDefiningOp<MakeOp>())
    return make.getMembers()[index];
  // Walk up a chain of inserts: the last insert at `index` wins; inserts at
  // other indices are looked through.
  Value aggregate = getAggregate();
  bool changed = false;
  while (auto insert = aggregate.getDefiningOp<InsertOp>()) {
    if (insert.getIndex() == index)
      return insert.getValue();
    aggregate = insert.getAggregate();
    changed = true;
  }
  if (auto make = aggregate.getDefiningOp<MakeOp>())
    return make.getMembers()[index];
  if (changed) {
    getAggregateMutable().assign(aggregate);
    return getResult();
  }
  return {};
}

LogicalResult InsertOp::verify() {
  Type type = getAggregate().getType();
  Type member = getMemberType(type, getIndex());
  if (!member)
    return emitOpError() << "member index " << getIndex()
                         << " is out of range for " << type;
  if (member != getValue().getType())
    return emitOpError() << "inserts a value of type " << getValue().getType()
                         << " into member #" << getIndex() << " of type "
                         << member;
  return success();
}

//===----------------------------------------------------------------------===//
// Atomics
//===----------------------------------------------------------------------===//

LogicalResult AtomicOp::verify() {
  Type element = getValue().getType();
  if (!element.isF32())
    return success();
  switch (getKind()) {
  case AtomicKind::Exchange:
  case AtomicKind::Add:
  case AtomicKind::Sub:
  case AtomicKind::Min:
  case AtomicKind::Max:
    return success();
  default:
    return emitOpError() << "'" << stringifyAtomicKind(getKind())
                         << "' is not an atomic operation on f32";
  }
}

//===----------------------------------------------------------------------===//
// Constant folding helpers
//===----------------------------------------------------------------------===//

/// The elements of a float constant (scalar or dense vector), or nothing.
static std::optional<SmallVector<APFloat>> getFloatElements(Attribute attr) {
  if (auto scalar = dyn_cast_or_null<FloatAttr>(attr))
    return SmallVector<APFloat>{scalar.getValue()};
  if (auto dense = dyn_cast_or_null<DenseFPElementsAttr>(attr))
    return llvm::to_vector(dense.getValues<APFloat>());
  return std::nullopt;
}

/// A constant of `type` (a float scalar or vector) holding `values`.
static Attribute makeFloatConstant(Type type, ArrayRef<APFloat> values) {
  if (auto vectorType = dyn_cast<VectorType>(type))
    return DenseFPElementsAttr::get(vectorType, values);
  return FloatAttr::get(type, values.front());
}

/// A constant of the bool shape `type` (i1 or vector of i1) holding `values`.
static Attribute makeBoolConstant(Type type, ArrayRef<bool> values) {
  if (auto vectorType = dyn_cast<VectorType>(type))
    return DenseElementsAttr::get(vectorType, values);
  return IntegerAttr::get(type, values.front() ? 1 : 0);
}

/// The sum of products of two float vectors, rounding after each operation
/// in the elements' precision.
static APFloat foldDot(ArrayRef<APFloat> lhs, ArrayRef<APFloat> rhs) {
  APFloat sum = APFloat::getZero(lhs.front().getSemantics());
  for (auto [a, b] : llvm::zip(lhs, rhs)) {
    APFloat product = a;
    product.multiply(b, APFloat::rmNearestTiesToEven);
    sum.add(product, APFloat::rmNearestTiesToEven);
  }
  return sum;
}

OpFoldResult DotOp::fold(FoldAdaptor adaptor) {
  auto lhs = getFloatElements(adaptor.getLhs());
  auto rhs = getFloatElements(adaptor.getRhs());
  if (!lhs || !rhs)
    return {};
  return FloatAttr::get(getType(), foldDot(*lhs, *rhs));
}

OpFoldResult LengthOp::fold(FoldAdaptor adaptor) {
  auto elements = getFloatElements(adaptor.getOperand());
  if (!elements)
    return {};
  APFloat squared = foldDot(*elements, *elements);
  // sqrt in double and one rounding to f32/f16 is correctly rounded: double
  // carries more than twice the narrower significand plus two bits.
  double root = std::sqrt(squared.convertToDouble());
  APFloat result(root);
  bool losesInfo = false;
  result.convert(squared.getSemantics(), APFloat::rmNearestTiesToEven,
                 &losesInfo);
  return FloatAttr::get(getType(), result);
}

static std::optional<SmallVector<APFloat>>
foldClampElements(ArrayRef<APFloat> x, ArrayRef<APFloat> lo,
                  ArrayRef<APFloat> hi) {
  if (x.size() != lo.size() || x.size() != hi.size())
    return std::nullopt;
  SmallVector<APFloat> result;
  for (size_t i = 0; i < x.size(); ++i)
    result.push_back(llvm::minnum(llvm::maxnum(x[i], lo[i]), hi[i]));
  return result;
}

OpFoldResult ClampOp::fold(FoldAdaptor adaptor) {
  auto x = getFloatElements(adaptor.getX());
  auto lo = getFloatElements(adaptor.getLo());
  auto hi = getFloatElements(adaptor.getHi());
  if (!x || !lo || !hi)
    return {};
  auto result = foldClampElements(*x, *lo, *hi);
  if (!result)
    return {};
  return makeFloatConstant(getType(), *result);
}

OpFoldResult SaturateOp::fold(FoldAdaptor adaptor) {
  if (auto inner = getOperand().getDefiningOp<SaturateOp>())
    return inner.getResult();
  auto x = getFloatElements(adaptor.getOperand());
  if (!x)
    return {};
  const llvm::fltSemantics &semantics = x->front().getSemantics();
  SmallVector<APFloat> zero(x->size(), APFloat::getZero(semantics));
  SmallVector<APFloat> one(x->size(), APFloat::getOne(semantics));
  return makeFloatConstant(getType(), *foldClampElements(*x, zero, one));
}

OpFoldResult IsNanOp::fold(FoldAdaptor adaptor) {
  auto x = getFloatElements(adaptor.getOperand());
  if (!x)
    return {};
  SmallVector<bool> result;
  for (const APFloat &value : *x)
    result.push_back(value.isNaN());
  return makeBoolConstant(getType(), result);
}

OpFoldResult IsInfOp::fold(FoldAdaptor adaptor) {
  auto x = getFloatElements(adaptor.getOperand());
  if (!x)
    return {};
  SmallVector<bool> result;
  for (const APFloat &value : *x)
    result.push_back(value.isInfinity());
  return makeBoolConstant(getType(), result);
}

OpFoldResult AnyOp::fold(FoldAdaptor adaptor) {
  auto dense = dyn_cast_or_null<DenseIntElementsAttr>(adaptor.getOperand());
  if (!dense)
    return {};
  bool any = llvm::any_of(dense.getValues<bool>(), [](bool b) { return b; });
  return IntegerAttr::get(getType(), any ? 1 : 0);
}

OpFoldResult AllOp::fold(FoldAdaptor adaptor) {
  auto dense = dyn_cast_or_null<DenseIntElementsAttr>(adaptor.getOperand());
  if (!dense)
    return {};
  bool all = llvm::all_of(dense.getValues<bool>(), [](bool b) { return b; });
  return IntegerAttr::get(getType(), all ? 1 : 0);
}

//===----------------------------------------------------------------------===//
// Matrices
//===----------------------------------------------------------------------===//

LogicalResult MatMulOp::inferReturnTypes(MLIRContext *, std::optional<Location> location,
                                         Adaptor adaptor,
                                         SmallVectorImpl<Type> &results) {
  auto lhs = dyn_cast<MatrixType>(adaptor.getLhs().getType());
  Type rhs = adaptor.getRhs().getType();
  if (!lhs)
    return emitOptionalError(location, "expected a matrix on the left, got ",
                             adaptor.getLhs().getType());
  if (rhs == lhs || rhs == lhs.getColumnType()) {
    results.push_back(rhs);
    return success();
  }
  return emitOptionalError(location, "cannot multiply ", lhs, " by ", rhs,
                           "; expected ", lhs, " or ", lhs.getColumnType());
}

OpFoldResult TransposeOp::fold(FoldAdaptor) {
  if (auto inner = getOperand().getDefiningOp<TransposeOp>())
    return inner.getOperand();
  return {};
}

#define GET_OP_CLASSES
#include "luisa/ir/LuisaOps.cpp.inc"

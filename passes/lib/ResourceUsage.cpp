//===- ResourceUsage.cpp - how functions use their resource arguments ----===//
//
// The luisa-resource-usage pass: annotates every resource argument of every
// kernel and callable with `luisa.usage`, from the memory effects of the ops
// that use it and the usage of the callables it is passed to.
//
//===----------------------------------------------------------------------===//

#include "luisa/passes/Passes.h"

#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/LuisaOps.h"
#include "luisa/ir/LuisaTypes.h"

#include "mlir/Interfaces/SideEffectInterfaces.h"
#include "llvm/ADT/DenseMap.h"

namespace luisa::ir {
#define GEN_PASS_DEF_RESOURCEUSAGE
#include "luisa/passes/Passes.h.inc"
} // namespace luisa::ir

using namespace mlir;
using namespace luisa::ir;

namespace {

bool isResource(Type type) {
  return isa<BufferType, ImageType, VolumeType, BindlessType, AccelType>(type);
}

Usage combine(Usage a, Usage b) {
  return static_cast<Usage>(static_cast<uint32_t>(a) | static_cast<uint32_t>(b));
}

class UsageAnalysis {
public:
  explicit UsageAnalysis(ModuleOp module) : module(module) {}

  /// The usage of every argument of `function` (None for non-resources).
  const SmallVector<Usage> &of(Operation *function) {
    if (auto it = results.find(function); it != results.end())
      return it->second;
    Block &entry = function->getRegion(0).front();
    SmallVector<Usage> usages(entry.getNumArguments(), Usage::None);
    for (BlockArgument argument : entry.getArguments())
      if (isResource(argument.getType()))
        usages[argument.getArgNumber()] = usageOf(argument);
    return results[function] = std::move(usages);
  }

private:
  Usage usageOf(Value resource) {
    Usage usage = Usage::None;
    for (OpOperand &use : resource.getUses()) {
      Operation *user = use.getOwner();
      if (auto call = dyn_cast<CallOp>(user)) {
        // The IR has no recursion, so the callee's analysis terminates.
        if (Operation *callee = module.lookupSymbol(call.getCalleeAttr()))
          usage = combine(usage, of(callee)[use.getOperandNumber()]);
        continue;
      }
      auto effects = dyn_cast<MemoryEffectOpInterface>(user);
      if (!effects) {
        // An op that says nothing about its effects may do anything.
        usage = Usage::ReadWrite;
        continue;
      }
      SmallVector<MemoryEffects::EffectInstance> instances;
      effects.getEffectsOnValue(resource, instances);
      for (const MemoryEffects::EffectInstance &effect : instances) {
        if (isa<MemoryEffects::Read>(effect.getEffect()))
          usage = combine(usage, Usage::Read);
        else if (isa<MemoryEffects::Write>(effect.getEffect()))
          usage = combine(usage, Usage::Write);
      }
    }
    return usage;
  }

  ModuleOp module;
  llvm::DenseMap<Operation *, SmallVector<Usage>> results;
};

struct ResourceUsagePass : luisa::ir::impl::ResourceUsageBase<ResourceUsagePass> {
  void runOnOperation() override { annotateResourceUsage(getOperation()); }
};

} // namespace

void luisa::ir::annotateResourceUsage(ModuleOp module) {
  UsageAnalysis analysis(module);
  MLIRContext *context = module.getContext();
  for (Operation &op : *module.getBody()) {
    auto function = dyn_cast<FunctionOpInterface>(&op);
    if (!function || !isa<KernelOp, CallableOp>(op))
      continue;
    const SmallVector<Usage> &usages = analysis.of(&op);
    for (unsigned i = 0; i < function.getNumArguments(); ++i)
      if (isResource(function.getArgument(i).getType()))
        function.setArgAttr(i, LuisaDialect::getUsageAttrName(),
                            UsageAttr::get(context, usages[i]));
  }
}

std::optional<Usage> luisa::ir::getArgumentUsage(FunctionOpInterface function,
                                                 unsigned index) {
  auto attr = function.getArgAttrOfType<UsageAttr>(index, LuisaDialect::getUsageAttrName());
  if (!attr)
    return std::nullopt;
  return attr.getValue();
}

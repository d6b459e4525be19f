//===- LuisaDialect.cpp - The luisa kernel dialect ------------------------===//

#include "luisa/ir/LuisaDialect.h"

#include "luisa/ir/LuisaAttributes.h"
#include "luisa/ir/LuisaOps.h"
#include "luisa/ir/LuisaTypes.h"

#include "mlir/IR/DialectImplementation.h"
#include "mlir/IR/OpImplementation.h"
#include "llvm/ADT/StringExtras.h"

using namespace mlir;
using namespace luisa::ir;

#include "luisa/ir/LuisaDialect.cpp.inc"

namespace {

/// Names struct types in printed IR (`!Ray = !luisa.struct<"Ray", ...>`) so
/// that kernels over nested structs stay readable.
struct LuisaOpAsmDialectInterface : public OpAsmDialectInterface {
  using OpAsmDialectInterface::OpAsmDialectInterface;

  AliasResult getAlias(Type type, raw_ostream &os) const override {
    auto structType = dyn_cast<StructType>(type);
    if (!structType || structType.getName().empty())
      return AliasResult::NoAlias;
    std::string alias;
    for (char c : structType.getName())
      alias.push_back(llvm::isAlnum(c) || c == '_' ? c : '_');
    if (llvm::isDigit(alias.front()))
      alias.insert(alias.begin(), '_');
    os << alias;
    return AliasResult::OverridableAlias;
  }
};

} // namespace

void LuisaDialect::initialize() {
  registerTypes();
  registerAttributes();
  addOperations<
#define GET_OP_LIST
#include "luisa/ir/LuisaOps.cpp.inc"
      >();
  addInterfaces<LuisaOpAsmDialectInterface>();
}

Operation *LuisaDialect::materializeConstant(OpBuilder &builder,
                                             Attribute value, Type type,
                                             Location loc) {
  auto typed = dyn_cast<TypedAttr>(value);
  if (!typed || !arith::ConstantOp::isBuildableWith(typed, type))
    return nullptr;
  return builder.create<arith::ConstantOp>(loc, type, typed);
}

LogicalResult LuisaDialect::verifyRegionArgAttribute(Operation *op,
                                                     unsigned regionIndex,
                                                     unsigned argIndex,
                                                     NamedAttribute attr) {
  if (attr.getName() != getUsageAttrName())
    return op->emitError() << "unknown luisa argument attribute '"
                           << attr.getName().getValue() << "'";
  if (!isa<UsageAttr>(attr.getValue()))
    return op->emitError() << "'" << getUsageAttrName()
                           << "' must be a #luisa.usage attribute";
  if (!isa<KernelOp, CallableOp>(op) || regionIndex != 0)
    return op->emitError() << "'" << getUsageAttrName()
                           << "' only annotates kernel and callable arguments";
  Type type = op->getRegion(0).getArgument(argIndex).getType();
  if (!isResourceType(type))
    return op->emitError() << "'" << getUsageAttrName() << "' on argument #"
                           << argIndex << " of type " << type
                           << ", which is not a resource";
  return success();
}

void luisa::ir::registerLuisaDialects(DialectRegistry &registry) {
  registry.insert<LuisaDialect, arith::ArithDialect, math::MathDialect,
                  vector::VectorDialect>();
}

//===- LuisaAttributes.cpp - luisa enums and attributes -------------------===//

#include "luisa/ir/LuisaAttributes.h"
#include "luisa/ir/LuisaDialect.h"

#include "mlir/IR/Builders.h"
#include "mlir/IR/DialectImplementation.h"
#include "llvm/ADT/TypeSwitch.h"

using namespace mlir;
using namespace luisa::ir;

#include "luisa/ir/LuisaEnums.cpp.inc"

#define GET_ATTRDEF_CLASSES
#include "luisa/ir/LuisaAttributes.cpp.inc"

void LuisaDialect::registerAttributes() {
  addAttributes<
#define GET_ATTRDEF_LIST
#include "luisa/ir/LuisaAttributes.cpp.inc"
      >();
}

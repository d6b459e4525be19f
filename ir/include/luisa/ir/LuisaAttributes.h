//===- LuisaAttributes.h - luisa attributes ---------------------*- C++ -*-===//

#ifndef LUISA_IR_LUISAATTRIBUTES_H
#define LUISA_IR_LUISAATTRIBUTES_H

#include "mlir/IR/Attributes.h"
#include "mlir/IR/BuiltinAttributes.h"

#include "luisa/ir/LuisaTypes.h"

#define GET_ATTRDEF_CLASSES
#include "luisa/ir/LuisaAttributes.h.inc"

#endif // LUISA_IR_LUISAATTRIBUTES_H

//===- LuisaDialect.h - The luisa kernel dialect ----------------*- C++ -*-===//
//
// Include this header (or LuisaOps.h, which includes it) to use the dialect.
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_IR_LUISADIALECT_H
#define LUISA_IR_LUISADIALECT_H

#include "mlir/Dialect/Arith/IR/Arith.h"
#include "mlir/Dialect/Math/IR/Math.h"
#include "mlir/Dialect/Vector/IR/VectorOps.h"
#include "mlir/IR/Dialect.h"

#include "luisa/ir/LuisaDialect.h.inc"

namespace mlir {
class DialectRegistry;
} // namespace mlir

namespace luisa::ir {

/// Registers the luisa dialect and the upstream dialects its kernels use.
void registerLuisaDialects(mlir::DialectRegistry &registry);

} // namespace luisa::ir

#endif // LUISA_IR_LUISADIALECT_H

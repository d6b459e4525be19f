//===- Passes.h - luisa dialect passes --------------------------*- C++ -*-===//
//
// Declarations of the passes over the luisa dialect (see Passes.td and
// docs/passes.md) and of the pattern sets they are built from.
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_PASSES_PASSES_H
#define LUISA_PASSES_PASSES_H

#include "mlir/Pass/Pass.h"

namespace mlir {
class RewritePatternSet;
} // namespace mlir

namespace luisa::ir {

#define GEN_PASS_DECL
#include "luisa/passes/Passes.h.inc"

/// The rewrites of the luisa-expand-math pass, for code generators that run
/// them inside their own conversion.
void populateExpandMathPatterns(mlir::RewritePatternSet &patterns);

#define GEN_PASS_REGISTRATION
#include "luisa/passes/Passes.h.inc"

} // namespace luisa::ir

#endif // LUISA_PASSES_PASSES_H

//===- Passes.td - luisa dialect passes --------------------*- tablegen -*-===//
//
// The passes that transform the luisa dialect. Each is registered with
// luisa-opt under the name given here and documented in docs/passes.md.
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_PASSES_PASSES_TD
#define LUISA_PASSES_PASSES_TD

include "mlir/Pass/PassBase.td"

def ExpandMath : Pass<"luisa-expand-math"> {
  let summary = "expand vector, geometry and matrix math into arith and vector ops";
  let description = [{
    Rewrites `luisa.dot`, `cross`, `length`, `normalize`, `reflect`,
    `faceforward`, `lerp`, `clamp`, `saturate` and the matrix ops (`matmul`,
    `mat_add`, `mat_sub`, `mat_scale`, `transpose`, `determinant`,
    `inverse`) into `arith` and `vector` ops on columns and components, in
    the evaluation order docs/ir.md defines, without fast-math flags. Every
    code generator runs it first, so all backends compute these built-ins
    with the same sequence of IEEE operations. `isnan`, `isinf`, `any` and
    `all` are left to the code generators, which have native forms of them.
  }];
  let dependentDialects = ["::mlir::arith::ArithDialect",
                           "::mlir::math::MathDialect",
                           "::mlir::vector::VectorDialect"];
}

#endif // LUISA_PASSES_PASSES_TD

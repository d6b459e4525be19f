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

def ResourceUsage : Pass<"luisa-resource-usage", "::mlir::ModuleOp"> {
  let summary = "annotate how every function uses each of its resource arguments";
  let description = [{
    Gives every resource argument (buffer, image, volume, bindless array,
    accel) of every kernel and callable the argument attribute
    `luisa.usage = #luisa.usage<none|read|write|read_write>`: the union of
    the memory effects of the ops that use it (`buffer_read` reads,
    `buffer_write` writes, atomics read and write, `buffer_size` and
    `image_size` touch no memory) and, where it is passed to a callable, of
    the callee's usage of that parameter. Callables are analysed before
    their callers (the IR has no recursion). An existing annotation is
    replaced, so the pass is idempotent. The runtime's command scheduler
    reads the kernels' annotations to build each dispatch's read and write
    sets.
  }];
}

#endif // LUISA_PASSES_PASSES_TD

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

def Unroll : Pass<"luisa-unroll"> {
  let summary = "unroll luisa.for loops fully or by a factor";
  let description = [{
    Unrolls a `luisa.for` with a constant trip count completely when the
    body's ops times the trip count fit in `max-ops`, and any other loop by
    `factor` (a main loop of `factor` copies of the body, then the
    original loop for the remaining iterations). The DSL's hints override
    both: `unroll(full)` unrolls a constant-trip-count loop whatever its
    size, `unroll(N)` by N, `unroll(1)` never. Innermost loops go first.
    Left alone: loops whose body ends in a return or unreachable, and loops
    with a `break` or `continue` of their own (one inside a nested loop or
    switch that targets that construct is fine), which the copies could not
    express; partial unrolling also needs a constant step.
  }];
  let options = [
    Option<"maxOps", "max-ops", "uint64_t", /*default=*/"512",
           "the most ops a full unrolling may create">,
    Option<"factor", "factor", "unsigned", /*default=*/"1",
           "the unroll factor of loops without a hint (1: none)">,
    Option<"report", "report", "bool", /*default=*/"false",
           "emit a remark on the module with what the pass changed">
  ];
  let dependentDialects = ["::mlir::arith::ArithDialect"];
}

def LoopInvariantCodeMotion : Pass<"luisa-licm"> {
  let summary = "hoist loop-invariant, side-effect-free ops out of loops";
  let description = [{
    Moves every op inside a `luisa.for` or `luisa.loop` (nested regions
    included) that has no memory effects, is speculatable and has no
    regions, and whose operands are all defined outside the loop, to just
    before the loop; repeated until nothing moves, inner loops first. Loads,
    stores, resource accesses, calls, barriers and ops that may trap (integer
    division) stay where they are.
  }];
  let options = [
    Option<"report", "report", "bool", /*default=*/"false",
           "emit a remark on the module with what the pass changed">
  ];
}

def NarrowScopes : Pass<"luisa-narrow-scopes"> {
  let summary = "move variables into the innermost region that uses them";
  let description = [{
    Moves each `luisa.var` into the innermost region holding all its uses
    (including those through the references `luisa.member` and
    `luisa.index` derive from it), just before the first op there that uses
    it; code generators then give it the smallest scope, and later passes
    see a smaller live range. Moving into an `if` or `switch` region is
    always safe: the region runs at most once each time the variable's
    region does, and nothing outside it reads the variable. Moving into the
    body of a `luisa.for` or `luisa.loop` makes the initialization run every
    iteration, so it is done only when the first op of the body that
    touches the variable is a `luisa.store` of the whole variable: no value
    is carried across iterations and no zero-initialization is observed.
    Variables are never moved out of a region, and `luisa.shared` never
    moves. Idempotent.
  }];
  let options = [
    Option<"report", "report", "bool", /*default=*/"false",
           "emit a remark on the module with what the pass changed">
  ];
}

def Devirtualize : Pass<"luisa-devirtualize", "::mlir::ModuleOp"> {
  let summary = "prune the cases of luisa.switch its value cannot take";
  let description = [{
    For each `luisa.switch` (innermost first): works out what its value can
    be — a constant, the range left by `arith.andi`/`remui`/`minui`/`shrui`
    with a constant, `arith.extui`, an `arith.select` of two such values —
    and, for a switch with an `interface`, the tag set its kernel is
    specialized to (`luisa.tag_sets = {Material = array<i64: 0, 2>}` on the
    kernel, which the host attaches); removes the cases outside that set;
    makes the default `luisa.unreachable` when the cases cover every
    possible value; and when one case (or only the default) is left,
    replaces the switch by that region's code, provided the region has no
    `break` of the switch other than its last op. Calls that collapsing made
    unconditional are inlined when the callee returns only at its end.
  }];
  let options = [
    Option<"report", "report", "bool", /*default=*/"false",
           "emit a remark on the module with what the pass changed">
  ];
}

def LowerRayQueries : Pass<"luisa-lower-ray-queries", "::mlir::ModuleOp"> {
  let summary = "trace rays with a traversal library instead of !luisa.accel";
  let description = [{
    For backends without ray tracing of their own (OpenCL, Vulkan): every
    `!luisa.accel` parameter of a kernel or callable becomes the parameter
    type of the library's traversal callables (a buffer holding the
    flattened hierarchy), and `luisa.trace_closest`, `luisa.trace_any` and
    `luisa.instance_transform` become calls of the library's
    `@luisa.accel.trace_closest` (returning the hit as a struct of instance,
    primitive, barycentrics and distance), `@luisa.accel.trace_any` and
    `@luisa.accel.instance_transform`, which are copied into the module.
    A module without accels is left alone. The library is a luisa module
    file (text or bytecode); backends pass the one recorded from the DSL
    (tools/luisa-device-libraries/accel_traversal.cpp) through
    `lowerRayQueries`.
  }];
  let options = [
    Option<"library", "library", "std::string", /*default=*/"\"\"",
           "the luisa module file holding the traversal callables">
  ];
}

def LowerBindless : Pass<"luisa-lower-bindless", "::mlir::ModuleOp"> {
  let summary = "read bindless arrays from the heap buffer backends bind";
  let description = [{
    Every `!luisa.bindless` parameter becomes the library callables' heap
    type (`!luisa.buffer<i32>`: the words of runtime/backends/common/
    bindless_heap.h); the buffer of each (heap, slot) a
    `luisa.bindless_buffer_read` or `luisa.bindless_buffer_size` uses is
    looked up once where the slot is defined (constant slots at the
    function's entry): its element count (`@luisa.bindless.buffer_size`)
    and start (`@luisa.bindless.buffer_address`, a heap offset); each read
    then reads, when its index is below the count, the heap's words
    rebuilt into the element type in the memory layout of docs/ir.md (zero
    otherwise); with `addresses=true` the start is a device address
    (`@luisa.bindless.buffer_pointer`) and the words are
    `luisa.address_read`s (for backends that put buffer addresses in the
    slots instead of copies); `luisa.bindless_read`,
    `luisa.bindless_sample` and `luisa.bindless_size` become calls of the
    library's callables, which are copied into the module. A module without bindless arrays is left alone. Backends pass the
    library recorded from the DSL (tools/luisa-device-libraries) through
    `lowerBindless`.
  }];
  let options = [
    Option<"library", "library", "std::string", /*default=*/"\"\"",
           "the luisa module file holding the heap callables">,
    Option<"addresses", "addresses", "bool", /*default=*/"false",
           "read buffers at the device addresses in their slots">
  ];
}

// The passes count what they change in plain counters and, with
// `report=true`, say so in a remark: Debian's LLVM is built without
// statistics (LLVM_ENABLE_STATS is off), so -mlir-pass-statistics prints an
// empty report.

#endif // LUISA_PASSES_PASSES_TD

//===- LuisaOps.td - luisa dialect operations --------------*- tablegen -*-===//
//
// Every op of the kernel IR. Each `description` is the op's reference entry in
// docs/ir.md: syntax by example, semantics, and what the verifier checks.
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_IR_LUISAOPS_TD
#define LUISA_IR_LUISAOPS_TD

include "luisa/ir/LuisaDialect.td"
include "luisa/ir/LuisaAttributes.td"
include "luisa/ir/LuisaTypes.td"
include "mlir/IR/OpAsmInterface.td"
include "mlir/IR/SymbolInterfaces.td"
include "mlir/Interfaces/CallInterfaces.td"
include "mlir/Interfaces/ControlFlowInterfaces.td"
include "mlir/Interfaces/FunctionInterfaces.td"
include "mlir/Interfaces/InferTypeOpInterface.td"
include "mlir/Interfaces/SideEffectInterfaces.td"

//===----------------------------------------------------------------------===//
// Functions and calls
//===----------------------------------------------------------------------===//

def Luisa_KernelOp : Luisa_Op<"kernel", [
    AutomaticAllocationScope, FunctionOpInterface, IsolatedFromAbove,
    HasParent<"::mlir::ModuleOp">
  ]> {
  let summary = "a kernel: the entry point of a dispatch";
  let description = [{
    A kernel is launched over a 1D, 2D or 3D grid of threads grouped into
    blocks of `block_size` threads. Its arguments are resources and values
    passed by value (never references); it returns nothing. The body is a
    single block ending in `luisa.return` or `luisa.unreachable`.

    Syntax: `luisa.kernel @name(args) dimension(D) block_size(X, Y, Z)`,
    then optionally `attributes` and a dictionary, then the body. When
    `block_size` is omitted it defaults to
    (256, 1, 1), (16, 16, 1) or (8, 8, 8) for D = 1, 2, 3.

    Verified: `1 <= D <= 3`; every block extent is positive, extents beyond
    `D` are 1, and the block has at most 1024 threads; arguments are value or
    resource types; every value in the body has a Luisa type, no op but
    `luisa.var`, `luisa.shared`, `luisa.member` and `luisa.index` produces a
    reference, no op produces a resource; only `luisa`, `arith`, `math` and
    the element-wise `vector` ops appear in the body.

    ```mlir
    luisa.kernel @scale(%buf: !luisa.buffer<f32>, %k: f32) dimension(1) block_size(256, 1, 1) {
      %id = luisa.dispatch_id
      %i = vector.extract %id[0] : i32 from vector<3xi32>
      %x = luisa.buffer_read %buf[%i] : !luisa.buffer<f32>
      %y = arith.mulf %x, %k : f32
      luisa.buffer_write %buf[%i], %y : !luisa.buffer<f32>
      luisa.return
    }
    ```
  }];
  let arguments = (ins SymbolNameAttr:$sym_name,
                       TypeAttrOf<FunctionType>:$function_type,
                       OptionalAttr<DictArrayAttr>:$arg_attrs,
                       OptionalAttr<DictArrayAttr>:$res_attrs,
                       ConfinedAttr<I32Attr, [IntMinValue<1>, IntMaxValue<3>]>
                           :$dimension,
                       DenseI32ArrayAttr:$block_size);
  let regions = (region SizedRegion<1>:$body);
  let builders = [
    OpBuilder<(ins "::llvm::StringRef":$name,
                   "::mlir::TypeRange":$argumentTypes,
                   "unsigned":$dimension,
                   CArg<"::llvm::ArrayRef<int32_t>", "{}">:$blockSize)>
  ];
  let extraClassDeclaration = [{
    ::mlir::Region *getCallableRegion() { return &getBody(); }
    ::llvm::ArrayRef<::mlir::Type> getArgumentTypes() {
      return getFunctionType().getInputs();
    }
    ::llvm::ArrayRef<::mlir::Type> getResultTypes() {
      return getFunctionType().getResults();
    }
    bool isDeclaration() { return false; }

    /// The block size used when the text omits it.
    static ::llvm::SmallVector<int32_t, 3> getDefaultBlockSize(unsigned dim);
  }];
  let hasCustomAssemblyFormat = 1;
  let hasVerifier = 1;
  let hasRegionVerifier = 1;
}

def Luisa_CallableOp : Luisa_Op<"callable", [
    AutomaticAllocationScope, FunctionOpInterface, IsolatedFromAbove,
    HasParent<"::mlir::ModuleOp">
  ]> {
  let summary = "a function called from kernels and other callables";
  let description = [{
    A callable takes values, resources and references (by-reference
    parameters) and returns at most one value. Its body is a single block ending
    in `luisa.return` or `luisa.unreachable`; `luisa.return` may also appear
    nested in structured control flow.

    Verified: results are value types and there is at most one; the body obeys
    the same rules as a kernel body; no callable reaches itself through calls
    (checked at each `luisa.call`).

    ```mlir
    luisa.callable @accumulate(%acc: !luisa.ref<f32>, %x: f32) -> f32 {
      %old = luisa.load %acc : !luisa.ref<f32>
      %new = arith.addf %old, %x : f32
      luisa.store %new, %acc : !luisa.ref<f32>
      luisa.return %new : f32
    }
    ```
  }];
  let arguments = (ins SymbolNameAttr:$sym_name,
                       TypeAttrOf<FunctionType>:$function_type,
                       OptionalAttr<DictArrayAttr>:$arg_attrs,
                       OptionalAttr<DictArrayAttr>:$res_attrs);
  let regions = (region SizedRegion<1>:$body);
  let builders = [
    OpBuilder<(ins "::llvm::StringRef":$name, "::mlir::FunctionType":$type)>
  ];
  let extraClassDeclaration = [{
    ::mlir::Region *getCallableRegion() { return &getBody(); }
    ::llvm::ArrayRef<::mlir::Type> getArgumentTypes() {
      return getFunctionType().getInputs();
    }
    ::llvm::ArrayRef<::mlir::Type> getResultTypes() {
      return getFunctionType().getResults();
    }
    bool isDeclaration() { return false; }
  }];
  let hasCustomAssemblyFormat = 1;
  let hasVerifier = 1;
  let hasRegionVerifier = 1;
}

def Luisa_CallOp : Luisa_Op<"call", [
    CallOpInterface, DeclareOpInterfaceMethods<SymbolUserOpInterface>
  ]> {
  let summary = "call a callable";
  let description = [{
    Calls the `luisa.callable` named by `callee`. Reference arguments pass the
    address of the caller's variable: the callee's stores through them are
    visible to the caller after the call.

    Verified: the callee exists and is a `luisa.callable` (kernels cannot be
    called); operand and result types match its signature; the call does not
    close a cycle of calls (recursion is not supported by any backend).

    ```mlir
    %r = luisa.call @accumulate(%acc, %x) : (!luisa.ref<f32>, f32) -> f32
    ```
  }];
  let arguments = (ins FlatSymbolRefAttr:$callee,
                       Variadic<AnyType>:$operands);
  let results = (outs Variadic<AnyType>:$results);
  let extraClassDeclaration = [{
    ::mlir::FunctionType getCalleeType();
    operand_range getArgOperands() { return getOperands(); }
    ::mlir::MutableOperandRange getArgOperandsMutable() {
      return getOperandsMutable();
    }
    ::mlir::CallInterfaceCallable getCallableForCallee() {
      return (*this)->getAttrOfType<::mlir::SymbolRefAttr>("callee");
    }
    void setCalleeFromCallable(::mlir::CallInterfaceCallable callee) {
      (*this)->setAttr("callee", ::llvm::cast<::mlir::SymbolRefAttr>(
                                     callee.get<::mlir::SymbolRefAttr>()));
    }
  }];
  let assemblyFormat = [{
    $callee `(` $operands `)` attr-dict `:` functional-type($operands, $results)
  }];
}

//===----------------------------------------------------------------------===//
// Terminators
//
// return, break and continue deliberately declare no memory effects (they
// are not Pure): they transfer control out of the regions that hold them, so
// an `if` or `loop` containing one is never trivially dead.
//===----------------------------------------------------------------------===//

def Luisa_ReturnOp : Luisa_Op<"return", [Terminator]> {
  let summary = "return from the enclosing kernel or callable";
  let description = [{
    Leaves the enclosing function from any nesting depth, with a value when the
    enclosing callable has a result.

    Verified: inside a kernel it has no operand ("kernels return nothing");
    inside a callable its operand types equal the callable's result types.

    ```mlir
    luisa.return %x : f32
    luisa.return
    ```
  }];
  let arguments = (ins Variadic<AnyType>:$operands);
  let builders = [OpBuilder<(ins), [{ build($_builder, $_state, {}); }]>];
  let assemblyFormat = "attr-dict ($operands^ `:` qualified(type($operands)))?";
  let hasVerifier = 1;
}

def Luisa_YieldOp : Luisa_Op<"yield", [
    Pure, Terminator,
    ParentOneOf<["IfOp", "LoopOp", "ForOp", "SwitchOp"]>
  ]> {
  let summary = "normal end of a structured region";
  let description = [{
    Ends a region of `luisa.if` or `luisa.switch` (control continues after the
    op) or the body of `luisa.loop` / `luisa.for` (control goes to the next
    iteration). The printer omits it and the parser inserts it where a region
    ends without a terminator.
  }];
  let assemblyFormat = "attr-dict";
}

def Luisa_BreakOp : Luisa_Op<"break", [Terminator]> {
  let summary = "leave the innermost loop or switch";
  let description = [{
    As in C: transfers control to the point after the innermost enclosing
    `luisa.loop`, `luisa.for` or `luisa.switch`, from any depth of
    `luisa.if` nesting inside it.

    Verified: such an op encloses it within the same function ("'luisa.break'
    op must be nested in a 'luisa.loop', 'luisa.for' or 'luisa.switch'").

    ```mlir
    luisa.loop {
      luisa.if %done {
        luisa.break
      }
    }
    ```
  }];
  let assemblyFormat = "attr-dict";
  let hasVerifier = 1;
  let extraClassDeclaration = [{
    /// The loop or switch this break leaves.
    ::mlir::Operation *getTarget();
  }];
}

def Luisa_ContinueOp : Luisa_Op<"continue", [Terminator]> {
  let summary = "start the next iteration of the innermost loop";
  let description = [{
    As in C: goes to the next iteration of the innermost enclosing
    `luisa.loop` or `luisa.for` (through any `luisa.switch` in between). For a
    `luisa.for` the step is applied first.

    Verified: a loop encloses it within the same function.

    ```mlir
    luisa.for %i = %c0 to %n step %c1 : i32 {
      luisa.if %skip {
        luisa.continue
      }
    }
    ```
  }];
  let assemblyFormat = "attr-dict";
  let hasVerifier = 1;
  let extraClassDeclaration = [{
    /// The loop this continue restarts.
    ::mlir::Operation *getTarget();
  }];
}

def Luisa_UnreachableOp : Luisa_Op<"unreachable", [Terminator]> {
  let summary = "a point control never reaches";
  let description = [{
    Reaching it is undefined behaviour. It ends a callable whose every path
    returns inside nested control flow, and it is what `unreachable()` in the
    DSL records. An optional message is kept for diagnostics and debug builds.

    ```mlir
    luisa.unreachable "unknown material tag"
    ```
  }];
  let arguments = (ins OptionalAttr<StrAttr>:$message);
  let assemblyFormat = "($message^)? attr-dict";
}

def Luisa_AssumeOp : Luisa_Op<"assume",
    [MemoryEffects<[MemRead, MemWrite]>]> {
  let summary = "promise that a condition holds";
  let description = [{
    Undefined behaviour if `condition` is false when control reaches the op.
    Optimizers may rely on it; `luisa.assume true` folds away. It is modelled
    as having side effects so that it is never moved or erased as dead.

    ```mlir
    luisa.assume %in_range "index in range"
    ```
  }];
  let arguments = (ins I1:$condition, OptionalAttr<StrAttr>:$message);
  let assemblyFormat = "$condition ($message^)? attr-dict";
  let hasCanonicalizer = 1;
}

//===----------------------------------------------------------------------===//
// Structured control flow
//===----------------------------------------------------------------------===//

def Luisa_IfOp : Luisa_Op<"if", [
    RecursiveMemoryEffects, NoRegionArguments
  ]> {
  let summary = "two-way conditional";
  let description = [{
    Runs `thenRegion` when `condition` is true, otherwise `elseRegion`. Each
    region is one block ending in `luisa.yield` (continue after the `if`,
    printed implicitly) or in `luisa.break`, `luisa.continue`,
    `luisa.return` or `luisa.unreachable`. An empty else region is omitted in
    the text.

    Canonicalization: with a constant condition the taken region is inlined;
    an `if` whose regions are both empty is erased.

    ```mlir
    luisa.if %c {
      luisa.store %one, %x : !luisa.ref<f32>
    } else {
      luisa.break
    }
    ```
  }];
  let arguments = (ins I1:$condition);
  let regions = (region SizedRegion<1>:$thenRegion,
                        SizedRegion<1>:$elseRegion);
  let builders = [OpBuilder<(ins "::mlir::Value":$condition)>];
  let hasCustomAssemblyFormat = 1;
  let hasRegionVerifier = 1;
  let hasCanonicalizer = 1;
}

def Luisa_LoopOp : Luisa_Op<"loop", [
    RecursiveMemoryEffects, NoRegionArguments
  ]> {
  let summary = "loop until a break or return";
  let description = [{
    Runs its body repeatedly; the body's implicit `luisa.yield` starts the
    next iteration. `$while (c) { ... }` in the DSL records a `loop` whose body
    starts with `luisa.if` on the negated condition holding a `luisa.break`.

    ```mlir
    luisa.loop {
      %v = luisa.load %i : !luisa.ref<i32>
      %done = arith.cmpi sge, %v, %n : i32
      luisa.if %done {
        luisa.break
      }
      %next = arith.addi %v, %c1 : i32
      luisa.store %next, %i : !luisa.ref<i32>
    }
    ```
  }];
  let regions = (region SizedRegion<1>:$body);
  let builders = [OpBuilder<(ins)>];
  let hasCustomAssemblyFormat = 1;
  let hasRegionVerifier = 1;
}

def Luisa_ForOp : Luisa_Op<"for", [RecursiveMemoryEffects]> {
  let summary = "counted loop";
  let description = [{
    `for (i = lower; step > 0 ? i < upper : i > upper; i += step)` over a
    signless integer type; with `unsigned` the bounds are compared unsigned
    and the step must be positive. The induction variable is the body's block
    argument and cannot be assigned. `luisa.continue` applies the step before
    the next test. Overflow of `i + step` wraps, as in C for unsigned types.
    A step of zero is undefined behaviour (the verifier rejects a constant
    zero step).

    `unroll(N)` records the DSL's hint: `full` unrolls completely, `1` never
    unrolls, `N > 1` unrolls by a factor of N. The loop passes honour it.

    Canonicalization: a loop with constant bounds that never runs is erased.

    ```mlir
    luisa.for %i = %c0 to %n step %c1 : i32 unroll(4) {
      %x = luisa.buffer_read %buf[%i] : !luisa.buffer<f32>
    }
    luisa.for unsigned %j = %n to %m step %c2 : i32 {
    }
    ```
  }];
  let arguments = (ins Luisa_IntegerType:$lowerBound,
                       Luisa_IntegerType:$upperBound,
                       Luisa_IntegerType:$step,
                       UnitAttr:$is_unsigned,
                       OptionalAttr<ConfinedAttr<I32Attr, [IntNonNegative]>>
                           :$unroll);
  let regions = (region SizedRegion<1>:$body);
  let builders = [
    OpBuilder<(ins "::mlir::Value":$lowerBound, "::mlir::Value":$upperBound,
                   "::mlir::Value":$step, CArg<"bool", "false">:$isUnsigned)>
  ];
  let extraClassDeclaration = [{
    ::mlir::Value getInductionVar() { return getBody().getArgument(0); }
    ::mlir::Type getInductionType() { return getLowerBound().getType(); }

    /// The trip count when the bounds and the step are constants.
    std::optional<uint64_t> getConstantTripCount();
  }];
  let hasCustomAssemblyFormat = 1;
  let hasVerifier = 1;
  let hasRegionVerifier = 1;
  let hasCanonicalizer = 1;
}

def Luisa_SwitchOp : Luisa_Op<"switch", [
    RecursiveMemoryEffects, NoRegionArguments
  ]> {
  let summary = "multi-way branch on an integer";
  let description = [{
    Runs the case region whose value equals `value`, or the default region.
    There is no fall-through: a region's implicit `luisa.yield` continues
    after the switch, and `luisa.break` leaves the switch as in C. A switch
    tagged with `interface "Name"` is a polymorphic dispatch recorded by
    `Polymorphic<T>::dispatch`; the devirtualization pass prunes its cases. An
    empty default region is omitted in the text.

    Verified: case values are distinct and representable in the value's type;
    there is one region per case plus the default region.

    ```mlir
    luisa.switch %tag : i32 interface "Material"
    case 0 {
      %a = luisa.call @lambert(%wo) : (vector<3xf32>) -> vector<3xf32>
    }
    case 1 {
      %b = luisa.call @mirror(%wo) : (vector<3xf32>) -> vector<3xf32>
    }
    default {
      luisa.unreachable
    }
    ```
  }];
  let arguments = (ins Luisa_IntegerType:$value,
                       DenseI64ArrayAttr:$cases,
                       OptionalAttr<StrAttr>:$interface);
  let regions = (region SizedRegion<1>:$defaultRegion,
                        VariadicRegion<SizedRegion<1>>:$caseRegions);
  let builders = [
    OpBuilder<(ins "::mlir::Value":$value,
                   "::llvm::ArrayRef<int64_t>":$cases,
                   CArg<"::llvm::StringRef", "{}">:$interface)>
  ];
  let hasCustomAssemblyFormat = 1;
  let hasVerifier = 1;
  let hasRegionVerifier = 1;
}

//===----------------------------------------------------------------------===//
// Variables and aggregates
//===----------------------------------------------------------------------===//

def Luisa_VarOp : Luisa_Op<"var", [
    OptionalTypesMatchWith<"initial value type is the variable type", "result",
                           "init", "::luisa::ir::getPointeeOrSelf($_self)">
  ]> {
  let summary = "declare a local variable";
  let description = [{
    Allocates a per-thread variable of a value type in the enclosing
    function's frame and returns its reference. The variable starts at the
    given value or, without one, at zero (every byte zero). Each execution of
    the op yields a fresh variable re-initialized to that value. With
    `uninitialized` its content is undefined until written (scratch arrays
    such as a traversal stack, where zeroing would be all cost).

    ```mlir
    %x = luisa.var : !luisa.ref<f32>
    %y = luisa.var %init : !luisa.ref<vector<3xf32>>
    %s = luisa.var {uninitialized} : !luisa.ref<!luisa.array<i32, 64>>
    ```

    Verified: the reference points into private memory and, with an initial
    value, the value's type is the pointee type and `uninitialized` is
    absent.
  }];
  let arguments = (ins Optional<Luisa_ValueType>:$init, UnitAttr:$uninitialized);
  let results = (outs Res<Luisa_RefType, "",
                          [MemAlloc<AutomaticAllocationScopeResource>,
                           MemWrite<AutomaticAllocationScopeResource>]>:$result);
  let builders = [
    OpBuilder<(ins "::mlir::Type":$type, CArg<"bool", "false">:$uninitialized), [{
      build($_builder, $_state, RefType::get(type), ::mlir::Value(), uninitialized);
    }]>,
    OpBuilder<(ins "::mlir::Value":$init), [{
      build($_builder, $_state, RefType::get(init.getType()), init, false);
    }]>
  ];
  let assemblyFormat = "($init^)? attr-dict `:` qualified(type($result))";
  let hasVerifier = 1;
}

def Luisa_SharedOp : Luisa_Op<"shared"> {
  let summary = "declare block-shared memory";
  let description = [{
    Declares a variable shared by the threads of one block, returned as a
    reference in the `shared` address space. Its initial content is undefined;
    use `luisa.barrier` between writes and reads by different threads.

    Verified: it appears directly in a kernel body (not nested, not in a
    callable) and its reference is in the `shared` address space.

    ```mlir
    %tile = luisa.shared : !luisa.ref<!luisa.array<f32, 256>, shared>
    ```
  }];
  let results = (outs Res<Luisa_RefType, "",
                          [MemAlloc<AutomaticAllocationScopeResource>]>:$result);
  let assemblyFormat = "attr-dict `:` qualified(type($result))";
  let hasVerifier = 1;
}

def Luisa_LoadOp : Luisa_Op<"load", [
    TypesMatchWith<"result type is the pointee type", "ref", "result",
                   "::luisa::ir::getPointeeOrSelf($_self)">
  ]> {
  let summary = "read a variable";
  let description = [{
    ```mlir
    %v = luisa.load %x : !luisa.ref<f32>
    ```
  }];
  let arguments = (ins Arg<Luisa_RefType, "", [MemRead]>:$ref);
  let results = (outs Luisa_ValueType:$result);
  let assemblyFormat = "$ref attr-dict `:` qualified(type($ref))";
}

def Luisa_StoreOp : Luisa_Op<"store", [
    TypesMatchWith<"value type is the pointee type", "ref", "value",
                   "::luisa::ir::getPointeeOrSelf($_self)">
  ]> {
  let summary = "write a variable";
  let description = [{
    ```mlir
    luisa.store %v, %x : !luisa.ref<f32>
    ```
  }];
  let arguments = (ins Luisa_ValueType:$value,
                       Arg<Luisa_RefType, "", [MemWrite]>:$ref);
  let assemblyFormat = "$value `,` $ref attr-dict `:` qualified(type($ref))";
}

def Luisa_MemberOp : Luisa_Op<"member", [
    Pure, InferTypeOpAdaptor
  ]> {
  let summary = "address a member of a referenced aggregate";
  let description = [{
    Given a reference to a struct, array, matrix or vector, returns a
    reference (in the same address space) to the member, element, column or
    component with the constant index.

    Verified: the index is in range.

    ```mlir
    %dir = luisa.member %ray[2] : !luisa.ref<!Ray>
    %y = luisa.member %v[1] : !luisa.ref<vector<3xf32>>
    ```
  }];
  let arguments = (ins Luisa_RefType:$base,
                       ConfinedAttr<I64Attr, [IntNonNegative]>:$index);
  let results = (outs Luisa_RefType:$result);
  let assemblyFormat = "$base `[` $index `]` attr-dict `:` qualified(type($base))";
}

def Luisa_IndexOp : Luisa_Op<"index", [
    Pure, InferTypeOpAdaptor
  ]> {
  let summary = "address an element of a referenced array by a run-time index";
  let description = [{
    Given a reference to an array, matrix or vector, returns a reference to
    the element, column or component at the unsigned 32-bit `index`. An index
    out of range is undefined behaviour.

    ```mlir
    %e = luisa.index %arr[%i] : !luisa.ref<!luisa.array<f32, 8>>
    ```
  }];
  let arguments = (ins Luisa_RefType:$base, I32:$index);
  let results = (outs Luisa_RefType:$result);
  let assemblyFormat = "$base `[` $index `]` attr-dict `:` qualified(type($base))";
}

def Luisa_MakeOp : Luisa_Op<"make", [Pure]> {
  let summary = "build a struct, array or matrix value";
  let description = [{
    Builds an aggregate from its members in order: struct members, array
    elements or matrix columns. Vectors are built with `vector.from_elements`.

    Verified: the number and types of the operands match the aggregate.

    ```mlir
    %m = luisa.make %c0, %c1 : !luisa.matrix<2xf32>
    %s = luisa.make %x, %n : !luisa.struct<"Sample", (f32, i32)>
    ```
  }];
  let arguments = (ins Variadic<Luisa_ValueType>:$members);
  let results = (outs Luisa_AggregateType:$result);
  let assemblyFormat = [{
    $members attr-dict `:` custom<AggregateType>(type($result), type($members))
  }];
  let hasVerifier = 1;
}

def Luisa_ExtractOp : Luisa_Op<"extract", [
    Pure, InferTypeOpAdaptor
  ]> {
  let summary = "read one member of an aggregate value";
  let description = [{
    Returns the member, element or column `index` of a struct, array or matrix
    value.

    Folds: `extract(make(a0, ..., an), i)` is `ai`, and `extract(insert(v, x,
    i), i)` is `v`.

    ```mlir
    %t = luisa.extract %hit[3] : !Hit
    ```
  }];
  let arguments = (ins Luisa_AggregateType:$aggregate,
                       ConfinedAttr<I64Attr, [IntNonNegative]>:$index);
  let results = (outs Luisa_ValueType:$result);
  let assemblyFormat = "$aggregate `[` $index `]` attr-dict `:` qualified(type($aggregate))";
  let hasFolder = 1;
}

def Luisa_InsertOp : Luisa_Op<"insert", [
    Pure, AllTypesMatch<["aggregate", "result"]>
  ]> {
  let summary = "replace one member of an aggregate value";
  let description = [{
    Returns `aggregate` with member, element or column `index` replaced by
    `value`.

    Verified: the index is in range and `value` has the member's type.

    ```mlir
    %h2 = luisa.insert %t, %hit[3] : f32 into !Hit
    ```
  }];
  let arguments = (ins Luisa_ValueType:$value, Luisa_AggregateType:$aggregate,
                       ConfinedAttr<I64Attr, [IntNonNegative]>:$index);
  let results = (outs Luisa_AggregateType:$result);
  let assemblyFormat = [{
    $value `,` $aggregate `[` $index `]` attr-dict `:` qualified(type($value)) `into`
    qualified(type($aggregate))
  }];
  let hasVerifier = 1;
}

//===----------------------------------------------------------------------===//
// Thread queries and synchronization
//===----------------------------------------------------------------------===//

class Luisa_ThreadQueryOp<string mnemonic, string what>
    : Luisa_Op<mnemonic, [
        Pure, DeclareOpInterfaceMethods<OpAsmOpInterface, ["getAsmResultNames"]>
      ]> {
  let summary = what # " as three unsigned 32-bit integers";
  let description = [{
    Returns }] # what # [{ of the calling thread's dispatch. Unused dimensions
    read as 0 for indices and 1 for sizes. The value is uniform over the
    thread's lifetime.

    ```mlir
    %v = luisa.}] # mnemonic # [{

    ```
  }];
  let results = (outs Luisa_UInt3:$result);
  let assemblyFormat = "attr-dict";
  let extraClassDefinition = [{
    void $cppClass::getAsmResultNames(
        ::llvm::function_ref<void(::mlir::Value, ::llvm::StringRef)> setName) {
      setName(getResult(), "}] # mnemonic # [{");
    }
  }];
}

def Luisa_DispatchIdOp
    : Luisa_ThreadQueryOp<"dispatch_id", "the thread's index in the grid">;
def Luisa_ThreadIdOp
    : Luisa_ThreadQueryOp<"thread_id", "the thread's index in its block">;
def Luisa_BlockIdOp
    : Luisa_ThreadQueryOp<"block_id", "the block's index in the grid">;
def Luisa_DispatchSizeOp
    : Luisa_ThreadQueryOp<"dispatch_size", "the grid's size in threads">;
def Luisa_BlockSizeOp
    : Luisa_ThreadQueryOp<"block_size", "the block's size in threads">;

def Luisa_BarrierOp : Luisa_Op<"barrier", [MemoryEffects<[MemRead, MemWrite]>]> {
  let summary = "synchronize the threads of a block";
  let description = [{
    Every thread of the block waits until all have reached the barrier; writes
    to shared memory and to buffers made before it by any thread of the block
    are visible to the block's threads after it. All threads of a block must
    reach the same barrier (it must be in block-uniform control flow),
    otherwise the behaviour is undefined.

    ```mlir
    luisa.barrier
    ```
  }];
  let assemblyFormat = "attr-dict";
}

//===----------------------------------------------------------------------===//
// Buffers
//===----------------------------------------------------------------------===//

def Luisa_BufferReadOp : Luisa_Op<"buffer_read", [
    TypesMatchWith<"result type is the buffer's element type", "buffer",
                   "result", "::luisa::ir::getBufferElementOrSelf($_self)">
  ]> {
  let summary = "read a buffer element";
  let description = [{
    Reads element `index` (unsigned). An index past the end is undefined
    behaviour.

    ```mlir
    %x = luisa.buffer_read %buf[%i] : !luisa.buffer<f32>
    ```
  }];
  let arguments = (ins Arg<Luisa_BufferType, "", [MemRead]>:$buffer, I32:$index);
  let results = (outs Luisa_ValueType:$result);
  let assemblyFormat = "$buffer `[` $index `]` attr-dict `:` qualified(type($buffer))";
}

def Luisa_BufferWriteOp : Luisa_Op<"buffer_write", [
    TypesMatchWith<"value type is the buffer's element type", "buffer",
                   "value", "::luisa::ir::getBufferElementOrSelf($_self)">
  ]> {
  let summary = "write a buffer element";
  let description = [{
    ```mlir
    luisa.buffer_write %buf[%i], %x : !luisa.buffer<f32>
    ```
  }];
  let arguments = (ins Arg<Luisa_BufferType, "", [MemWrite]>:$buffer,
                       I32:$index, Luisa_ValueType:$value);
  let assemblyFormat = "$buffer `[` $index `]` `,` $value attr-dict `:` qualified(type($buffer))";
}

def Luisa_BufferSizeOp : Luisa_Op<"buffer_size", [Pure]> {
  let summary = "number of elements in a buffer";
  let description = [{
    The element count of the buffer view, as an unsigned 32-bit integer.

    ```mlir
    %n = luisa.buffer_size %buf : !luisa.buffer<f32>
    ```
  }];
  let arguments = (ins Luisa_BufferType:$buffer);
  let results = (outs I32:$result);
  let assemblyFormat = "$buffer attr-dict `:` qualified(type($buffer))";
}

def Luisa_AtomicOp : Luisa_Op<"atomic", [
    TypesMatchWith<"value type is the buffer's element type", "buffer",
                   "value", "::luisa::ir::getBufferElementOrSelf($_self)">,
    TypesMatchWith<"result type is the buffer's element type", "buffer",
                   "result", "::luisa::ir::getBufferElementOrSelf($_self)">
  ]> {
  let summary = "atomic read-modify-write of a buffer element";
  let description = [{
    Atomically replaces element `index` with `old <kind> value` and returns
    `old`. Kinds: `exchange`, `add`, `sub`, `and`, `or`, `xor`, `min`, `max`
    (signed), `umin`, `umax` (unsigned) on `i32` and `i64`; `exchange`, `add`,
    `sub`, `min`, `max` on `f32`. Atomics are relaxed: they order nothing but
    themselves.

    Verified: the buffer holds `i32`, `i64` or `f32` and the kind applies to
    it.

    ```mlir
    %old = luisa.atomic add %counter[%c0], %c1 : !luisa.buffer<i32>
    ```
  }];
  let arguments = (ins Luisa_AtomicKind:$kind,
                       Arg<Luisa_BufferType, "", [MemRead, MemWrite]>:$buffer,
                       I32:$index, Luisa_AtomicElementType:$value);
  let results = (outs Luisa_AtomicElementType:$result);
  let assemblyFormat = [{
    $kind $buffer `[` $index `]` `,` $value attr-dict `:` qualified(type($buffer))
  }];
  let hasVerifier = 1;
}

def Luisa_AtomicCompareExchangeOp : Luisa_Op<"atomic_cas", [
    TypesMatchWith<"expected type is the buffer's element type", "buffer",
                   "expected", "::luisa::ir::getBufferElementOrSelf($_self)">,
    TypesMatchWith<"desired type is the buffer's element type", "buffer",
                   "desired", "::luisa::ir::getBufferElementOrSelf($_self)">,
    TypesMatchWith<"result type is the buffer's element type", "buffer",
                   "result", "::luisa::ir::getBufferElementOrSelf($_self)">
  ]> {
  let summary = "atomic compare-and-swap of a buffer element";
  let description = [{
    Atomically stores `desired` into element `index` if it equals `expected`
    (bitwise, also for `f32`), and returns the old element either way.

    ```mlir
    %old = luisa.atomic_cas %buf[%i], %expected, %desired : !luisa.buffer<i32>
    ```
  }];
  let arguments = (ins Arg<Luisa_BufferType, "", [MemRead, MemWrite]>:$buffer,
                       I32:$index, Luisa_AtomicElementType:$expected,
                       Luisa_AtomicElementType:$desired);
  let results = (outs Luisa_AtomicElementType:$result);
  let assemblyFormat = [{
    $buffer `[` $index `]` `,` $expected `,` $desired attr-dict `:` qualified(type($buffer))
  }];
}

//===----------------------------------------------------------------------===//
// Images and volumes
//===----------------------------------------------------------------------===//

def Luisa_ImageReadOp : Luisa_Op<"image_read", [
    TypesMatchWith<"coordinate type matches the image's dimension", "image",
                   "coord", "::luisa::ir::getImageCoordOrSelf($_self)">,
    TypesMatchWith<"result type is the image's texel type", "image",
                   "result", "::luisa::ir::getImageTexelOrSelf($_self)">
  ]> {
  let summary = "read a texel of an image or volume";
  let description = [{
    Reads the texel at integer coordinates (`vector<2xi32>` for images,
    `vector<3xi32>` for volumes). Float images return `vector<4xf32>` (missing
    channels read as 0, alpha as 1), integer images `vector<4xi32>`.
    Coordinates outside the image are undefined behaviour.

    ```mlir
    %t = luisa.image_read %img[%xy] : !luisa.image<f32>
    ```
  }];
  let arguments = (ins Arg<Luisa_ImageLikeType, "", [MemRead]>:$image,
                       VectorOfLengthAndType<[2, 3], [I32]>:$coord);
  let results = (outs VectorOfLengthAndType<[4], [F32, I32]>:$result);
  let assemblyFormat = "$image `[` $coord `]` attr-dict `:` qualified(type($image))";
}

def Luisa_ImageWriteOp : Luisa_Op<"image_write", [
    TypesMatchWith<"coordinate type matches the image's dimension", "image",
                   "coord", "::luisa::ir::getImageCoordOrSelf($_self)">,
    TypesMatchWith<"value type is the image's texel type", "image",
                   "value", "::luisa::ir::getImageTexelOrSelf($_self)">
  ]> {
  let summary = "write a texel of an image or volume";
  let description = [{
    Writes a texel; channels the storage format lacks are dropped.

    ```mlir
    luisa.image_write %img[%xy], %color : !luisa.image<f32>
    ```
  }];
  let arguments = (ins Arg<Luisa_ImageLikeType, "", [MemWrite]>:$image,
                       VectorOfLengthAndType<[2, 3], [I32]>:$coord,
                       VectorOfLengthAndType<[4], [F32, I32]>:$value);
  let assemblyFormat = "$image `[` $coord `]` `,` $value attr-dict `:` qualified(type($image))";
}

def Luisa_ImageSizeOp : Luisa_Op<"image_size", [
    Pure,
    TypesMatchWith<"result type matches the image's dimension", "image",
                   "result", "::luisa::ir::getImageCoordOrSelf($_self)">
  ]> {
  let summary = "size of an image or volume in texels";
  let description = [{
    ```mlir
    %wh = luisa.image_size %img : !luisa.image<f32>
    ```
  }];
  let arguments = (ins Luisa_ImageLikeType:$image);
  let results = (outs VectorOfLengthAndType<[2, 3], [I32]>:$result);
  let assemblyFormat = "$image attr-dict `:` qualified(type($image))";
}

//===----------------------------------------------------------------------===//
// Bindless arrays
//===----------------------------------------------------------------------===//

def Luisa_BindlessBufferReadOp : Luisa_Op<"bindless_buffer_read"> {
  let summary = "read an element of a buffer in a bindless slot";
  let description = [{
    Reads element `index` of the buffer in slot `slot`, viewing the buffer's
    memory as elements of the result type. An empty slot, a slot holding a
    texture, a slot past the end or an index past the end of the buffer
    reads zero.

    ```mlir
    %v = luisa.bindless_buffer_read %heap[%slot][%i] : vector<4xf32>
    ```
  }];
  let arguments = (ins Arg<Luisa_BindlessType, "", [MemRead]>:$bindless,
                       I32:$slot, I32:$index);
  let results = (outs Luisa_ValueType:$result);
  let assemblyFormat = [{
    $bindless `[` $slot `]` `` `[` $index `]` attr-dict `:`
    qualified(type($result))
  }];
}

def Luisa_BindlessBufferSizeOp : Luisa_Op<"bindless_buffer_size", [Pure]> {
  let summary = "element count of a buffer in a bindless slot";
  let description = [{
    The number of whole elements of `element_type` that fit in the buffer in
    slot `slot` (0 for an empty slot).

    ```mlir
    %n = luisa.bindless_buffer_size %heap[%slot] : vector<4xf32>
    ```
  }];
  let arguments = (ins Luisa_BindlessType:$bindless, I32:$slot,
                       TypeAttrOf<Luisa_ValueType>:$element_type);
  let results = (outs I32:$result);
  let assemblyFormat = "$bindless `[` $slot `]` attr-dict `:` $element_type";
}

def Luisa_BindlessSampleOp : Luisa_Op<"bindless_sample"> {
  let summary = "sample a texture in a bindless slot";
  let description = [{
    Samples the 2D (`vector<2xf32>` coordinates) or 3D (`vector<3xf32>`)
    texture in slot `slot` at normalized coordinates with the slot's sampler
    (filter and address mode). Without `level` the base level is sampled;
    with it, the given mip level, clamped to the texture's levels (the
    nearest under a point filter; fractional levels blend two levels under a
    linear one). A slot without such a texture samples zero.

    ```mlir
    %c = luisa.bindless_sample %heap[%slot], %uv : vector<2xf32>
    %d = luisa.bindless_sample %heap[%slot], %uvw level %lod : vector<3xf32>
    ```
  }];
  let arguments = (ins Arg<Luisa_BindlessType, "", [MemRead]>:$bindless,
                       I32:$slot,
                       VectorOfLengthAndType<[2, 3], [F32]>:$coord,
                       Optional<F32>:$level);
  let results = (outs Luisa_Float4:$result);
  let assemblyFormat = [{
    $bindless `[` $slot `]` `,` $coord (`level` $level^)? attr-dict `:`
    qualified(type($coord))
  }];
}

def Luisa_BindlessReadOp : Luisa_Op<"bindless_read"> {
  let summary = "read a texel of a texture in a bindless slot";
  let description = [{
    Reads the texel at integer coordinates of the 2D or 3D texture in slot
    `slot`, at mip level `level` (0 when omitted), without filtering. A slot
    without such a texture, a level past the last or coordinates outside
    the level read zero.

    ```mlir
    %t = luisa.bindless_read %heap[%slot], %xy : vector<2xi32>
    ```
  }];
  let arguments = (ins Arg<Luisa_BindlessType, "", [MemRead]>:$bindless,
                       I32:$slot,
                       VectorOfLengthAndType<[2, 3], [I32]>:$coord,
                       Optional<I32>:$level);
  let results = (outs Luisa_Float4:$result);
  let assemblyFormat = [{
    $bindless `[` $slot `]` `,` $coord (`level` $level^)? attr-dict `:`
    qualified(type($coord))
  }];
}

def Luisa_BindlessSizeOp : Luisa_Op<"bindless_size", [Pure]> {
  let summary = "size of a texture in a bindless slot";
  let description = [{
    The size in texels of mip level `level` (0 when omitted) of the 2D or 3D
    texture in slot `slot`, chosen by the result type; zero for a slot
    without such a texture or a level past the last.

    ```mlir
    %wh = luisa.bindless_size %heap[%slot] : vector<2xi32>
    ```
  }];
  let arguments = (ins Luisa_BindlessType:$bindless, I32:$slot,
                       Optional<I32>:$level);
  let results = (outs VectorOfLengthAndType<[2, 3], [I32]>:$result);
  let assemblyFormat = [{
    $bindless `[` $slot `]` (`level` $level^)? attr-dict `:` qualified(type($result))
  }];
}

def Luisa_AddressReadOp : Luisa_Op<"address_read", [
    MemoryEffects<[MemRead]>
  ]> {
  let summary = "read a 32-bit word at a device address";
  let description = [{
    Reads the 32-bit word at byte address `address` (a multiple of 4), an
    address the runtime gave the kernel: a Vulkan buffer device address or,
    on the CPU, a host pointer. luisa-lower-bindless makes it for backends
    that put the addresses of buffers in bindless slots instead of copies;
    any other address is undefined behaviour. OpenCL C 1.2 has no buffer
    addresses, and its code generator rejects the op.

    ```mlir
    %w = luisa.address_read %address
    ```
  }];
  let arguments = (ins I64:$address);
  let results = (outs I32:$result);
  let assemblyFormat = "$address attr-dict";
}

//===----------------------------------------------------------------------===//
// Ray queries
//===----------------------------------------------------------------------===//

def Luisa_TraceClosestOp : Luisa_Op<"trace_closest"> {
  let summary = "find the closest hit of a ray";
  let description = [{
    Traces the ray `origin + t * direction`, `t_min <= t <= t_max`, against
    the instances whose visibility mask shares a bit with `mask`. Returns the
    instance and primitive (triangle) index of the closest hit, its
    barycentric coordinates (weights of vertices 1 and 2) and its distance
    `t`. On a miss the instance index is `0xffffffff` and the other results
    are undefined.

    ```mlir
    %inst, %prim, %bary, %t = luisa.trace_closest %accel, %o, %d, %tmin, %tmax, %mask
    ```
  }];
  let arguments = (ins Arg<Luisa_AccelType, "", [MemRead]>:$accel,
                       Luisa_Float3:$origin, Luisa_Float3:$direction,
                       F32:$t_min, F32:$t_max, I32:$mask);
  let results = (outs I32:$instance, I32:$primitive, Luisa_Float2:$barycentrics,
                      F32:$distance);
  let assemblyFormat = [{
    $accel `,` $origin `,` $direction `,` $t_min `,` $t_max `,` $mask attr-dict
  }];
}

def Luisa_TraceAnyOp : Luisa_Op<"trace_any"> {
  let summary = "test whether a ray hits anything";
  let description = [{
    The same query as `luisa.trace_closest`, returning only whether some hit
    exists (shadow rays).

    ```mlir
    %occluded = luisa.trace_any %accel, %o, %d, %tmin, %tmax, %mask
    ```
  }];
  let arguments = (ins Arg<Luisa_AccelType, "", [MemRead]>:$accel,
                       Luisa_Float3:$origin, Luisa_Float3:$direction,
                       F32:$t_min, F32:$t_max, I32:$mask);
  let results = (outs I1:$hit);
  let assemblyFormat = [{
    $accel `,` $origin `,` $direction `,` $t_min `,` $t_max `,` $mask attr-dict
  }];
}

def Luisa_InstanceTransformOp : Luisa_Op<"instance_transform"> {
  let summary = "object-to-world transform of an instance";
  let description = [{
    The affine transform of instance `index` as a 4×4 matrix whose last row is
    (0, 0, 0, 1). An index past the instance count gives the identity.

    ```mlir
    %m = luisa.instance_transform %accel[%inst]
    ```
  }];
  let arguments = (ins Arg<Luisa_AccelType, "", [MemRead]>:$accel, I32:$index);
  let results = (outs Luisa_Float4x4:$result);
  let assemblyFormat = "$accel `[` $index `]` attr-dict";
}

//===----------------------------------------------------------------------===//
// Vector and geometry math
//===----------------------------------------------------------------------===//

def Luisa_DotOp : Luisa_Op<"dot", [
    Pure, SameTypeOperands,
    TypesMatchWith<"result type is the element type", "lhs", "result",
                   "::mlir::getElementTypeOrSelf($_self)">
  ]> {
  let summary = "dot product of float vectors";
  let description = [{
    `sum(lhs[i] * rhs[i])`. Folds when both operands are constants.

    ```mlir
    %d = luisa.dot %a, %b : vector<3xf32>
    ```
  }];
  let arguments = (ins Luisa_FloatVectorType:$lhs, Luisa_FloatVectorType:$rhs);
  let results = (outs AnyFloat:$result);
  let assemblyFormat = "$lhs `,` $rhs attr-dict `:` qualified(type($lhs))";
  let hasFolder = 1;
}

def Luisa_CrossOp : Luisa_Op<"cross", [Pure, SameOperandsAndResultType]> {
  let summary = "cross product of 3-vectors";
  let description = [{
    ```mlir
    %n = luisa.cross %e1, %e2 : vector<3xf32>
    ```
  }];
  let arguments = (ins VectorOfLengthAndType<[3], [F16, F32, F64]>:$lhs,
                       VectorOfLengthAndType<[3], [F16, F32, F64]>:$rhs);
  let results = (outs VectorOfLengthAndType<[3], [F16, F32, F64]>:$result);
  let assemblyFormat = "$lhs `,` $rhs attr-dict `:` qualified(type($result))";
}

def Luisa_LengthOp : Luisa_Op<"length", [
    Pure,
    TypesMatchWith<"result type is the element type", "operand", "result",
                   "::mlir::getElementTypeOrSelf($_self)">
  ]> {
  let summary = "Euclidean length of a float vector";
  let description = [{
    `sqrt(dot(v, v))`. Folds when the operand is a constant.

    ```mlir
    %l = luisa.length %v : vector<3xf32>
    ```
  }];
  let arguments = (ins Luisa_FloatVectorType:$operand);
  let results = (outs AnyFloat:$result);
  let assemblyFormat = "$operand attr-dict `:` qualified(type($operand))";
  let hasFolder = 1;
}

def Luisa_NormalizeOp : Luisa_Op<"normalize",
    [Pure, SameOperandsAndResultType]> {
  let summary = "scale a float vector to unit length";
  let description = [{
    `v / length(v)`; a zero vector gives NaNs.

    ```mlir
    %n = luisa.normalize %v : vector<3xf32>
    ```
  }];
  let arguments = (ins Luisa_FloatVectorType:$operand);
  let results = (outs Luisa_FloatVectorType:$result);
  let assemblyFormat = "$operand attr-dict `:` qualified(type($result))";
}

def Luisa_ReflectOp : Luisa_Op<"reflect", [Pure, SameOperandsAndResultType]> {
  let summary = "reflect a direction about a normal";
  let description = [{
    `incident - 2 * dot(normal, incident) * normal` (GLSL `reflect`);
    `normal` should be normalized.

    ```mlir
    %r = luisa.reflect %i, %n : vector<3xf32>
    ```
  }];
  let arguments = (ins Luisa_FloatVectorType:$incident,
                       Luisa_FloatVectorType:$normal);
  let results = (outs Luisa_FloatVectorType:$result);
  let assemblyFormat = "$incident `,` $normal attr-dict `:` qualified(type($result))";
}

def Luisa_FaceForwardOp : Luisa_Op<"faceforward",
    [Pure, SameOperandsAndResultType]> {
  let summary = "orient a normal against an incident direction";
  let description = [{
    `dot(reference, incident) < 0 ? normal : -normal` (GLSL `faceforward`).

    ```mlir
    %f = luisa.faceforward %n, %i, %ng : vector<3xf32>
    ```
  }];
  let arguments = (ins Luisa_FloatVectorType:$normal,
                       Luisa_FloatVectorType:$incident,
                       Luisa_FloatVectorType:$reference);
  let results = (outs Luisa_FloatVectorType:$result);
  let assemblyFormat = [{
    $normal `,` $incident `,` $reference attr-dict `:` qualified(type($result))
  }];
}

def Luisa_LerpOp : Luisa_Op<"lerp", [Pure, SameOperandsAndResultType]> {
  let summary = "linear interpolation";
  let description = [{
    `a + t * (b - a)`, element-wise.

    ```mlir
    %c = luisa.lerp %a, %b, %t : vector<3xf32>
    ```
  }];
  let arguments = (ins Luisa_FloatLike:$a, Luisa_FloatLike:$b,
                       Luisa_FloatLike:$t);
  let results = (outs Luisa_FloatLike:$result);
  let assemblyFormat = "$a `,` $b `,` $t attr-dict `:` qualified(type($result))";
}

def Luisa_ClampOp : Luisa_Op<"clamp", [Pure, SameOperandsAndResultType]> {
  let summary = "clamp floats to a range";
  let description = [{
    `min(max(x, lo), hi)` element-wise with IEEE `maxNum`/`minNum` semantics
    (a NaN `x` gives `lo`). Folds when all operands are constants.

    ```mlir
    %y = luisa.clamp %x, %lo, %hi : f32
    ```
  }];
  let arguments = (ins Luisa_FloatLike:$x, Luisa_FloatLike:$lo,
                       Luisa_FloatLike:$hi);
  let results = (outs Luisa_FloatLike:$result);
  let assemblyFormat = "$x `,` $lo `,` $hi attr-dict `:` qualified(type($result))";
  let hasFolder = 1;
}

def Luisa_SaturateOp : Luisa_Op<"saturate", [Pure, SameOperandsAndResultType]> {
  let summary = "clamp floats to [0, 1]";
  let description = [{
    `clamp(x, 0, 1)`. Folds when the operand is a constant; saturating twice
    folds to saturating once.

    ```mlir
    %y = luisa.saturate %x : vector<3xf32>
    ```
  }];
  let arguments = (ins Luisa_FloatLike:$operand);
  let results = (outs Luisa_FloatLike:$result);
  let assemblyFormat = "$operand attr-dict `:` qualified(type($result))";
  let hasFolder = 1;
}

class Luisa_FloatClassOp<string mnemonic, string what>
    : Luisa_Op<mnemonic, [
        Pure,
        TypesMatchWith<"result is i1 of the operand's shape", "operand",
                       "result", "::luisa::ir::getBoolLike($_self)">
      ]> {
  let summary = "test floats for " # what;
  let description = [{
    True where the operand is }] # what # [{. Unlike a comparison, this test
    is never folded away under fast-math code generation. Folds on
    constants.

    ```mlir
    %b = luisa.}] # mnemonic # [{ %x : vector<3xf32>
    ```
  }];
  let arguments = (ins Luisa_FloatLike:$operand);
  let results = (outs AnyTypeOf<[I1, Luisa_BoolVectorType]>:$result);
  let assemblyFormat = "$operand attr-dict `:` qualified(type($operand))";
  let hasFolder = 1;
}

def Luisa_IsNanOp : Luisa_FloatClassOp<"isnan", "NaN">;
def Luisa_IsInfOp : Luisa_FloatClassOp<"isinf", "an infinity">;

class Luisa_BoolReduceOp<string mnemonic, string what>
    : Luisa_Op<mnemonic, [Pure]> {
  let summary = "true if " # what # " component of a bool vector is true";
  let description = [{
    Folds when the operand is a constant.

    ```mlir
    %b = luisa.}] # mnemonic # [{ %mask : vector<3xi1>
    ```
  }];
  let arguments = (ins Luisa_BoolVectorType:$operand);
  let results = (outs I1:$result);
  let assemblyFormat = "$operand attr-dict `:` qualified(type($operand))";
  let hasFolder = 1;
}

def Luisa_AnyOp : Luisa_BoolReduceOp<"any", "any">;
def Luisa_AllOp : Luisa_BoolReduceOp<"all", "every">;

//===----------------------------------------------------------------------===//
// Matrices
//===----------------------------------------------------------------------===//

def Luisa_MatMulOp : Luisa_Op<"matmul", [
    Pure, InferTypeOpAdaptor
  ]> {
  let summary = "matrix-matrix or matrix-vector product";
  let description = [{
    `lhs * rhs` in the linear-algebra sense: a matrix times a matrix of the
    same size is a matrix; a matrix times a column vector of matching size is
    a vector.

    ```mlir
    %p = luisa.matmul %m, %v : !luisa.matrix<4xf32>, vector<4xf32>
    ```
  }];
  let arguments = (ins Luisa_MatrixType:$lhs,
                       AnyTypeOf<[Luisa_MatrixType, Luisa_FloatVectorType]>:$rhs);
  let results = (outs AnyTypeOf<[Luisa_MatrixType, Luisa_FloatVectorType]>:$result);
  let assemblyFormat = "$lhs `,` $rhs attr-dict `:` qualified(type($lhs)) `,` qualified(type($rhs))";
}

def Luisa_MatAddOp : Luisa_Op<"mat_add", [Pure, SameOperandsAndResultType]> {
  let summary = "element-wise sum of matrices";
  let description = [{
    ```mlir
    %c = luisa.mat_add %a, %b : !luisa.matrix<3xf32>
    ```
  }];
  let arguments = (ins Luisa_MatrixType:$lhs, Luisa_MatrixType:$rhs);
  let results = (outs Luisa_MatrixType:$result);
  let assemblyFormat = "$lhs `,` $rhs attr-dict `:` qualified(type($result))";
}

def Luisa_MatSubOp : Luisa_Op<"mat_sub", [Pure, SameOperandsAndResultType]> {
  let summary = "element-wise difference of matrices";
  let description = [{
    ```mlir
    %c = luisa.mat_sub %a, %b : !luisa.matrix<3xf32>
    ```
  }];
  let arguments = (ins Luisa_MatrixType:$lhs, Luisa_MatrixType:$rhs);
  let results = (outs Luisa_MatrixType:$result);
  let assemblyFormat = "$lhs `,` $rhs attr-dict `:` qualified(type($result))";
}

def Luisa_MatScaleOp : Luisa_Op<"mat_scale", [
    Pure, AllTypesMatch<["matrix", "result"]>,
    TypesMatchWith<"scale type is the matrix's element type", "matrix",
                   "scale", "::luisa::ir::getMatrixElementOrSelf($_self)">
  ]> {
  let summary = "multiply a matrix by a scalar";
  let description = [{
    ```mlir
    %c = luisa.mat_scale %m, %s : !luisa.matrix<3xf32>
    ```
  }];
  let arguments = (ins Luisa_MatrixType:$matrix, F32:$scale);
  let results = (outs Luisa_MatrixType:$result);
  let assemblyFormat = "$matrix `,` $scale attr-dict `:` qualified(type($result))";
}

def Luisa_TransposeOp : Luisa_Op<"transpose", [Pure, SameOperandsAndResultType]> {
  let summary = "matrix transpose";
  let description = [{
    Folds `transpose(transpose(m))` to `m`.

    ```mlir
    %t = luisa.transpose %m : !luisa.matrix<3xf32>
    ```
  }];
  let arguments = (ins Luisa_MatrixType:$operand);
  let results = (outs Luisa_MatrixType:$result);
  let assemblyFormat = "$operand attr-dict `:` qualified(type($result))";
  let hasFolder = 1;
}

def Luisa_DeterminantOp : Luisa_Op<"determinant", [
    Pure,
    TypesMatchWith<"result type is the matrix's element type", "operand",
                   "result", "::luisa::ir::getMatrixElementOrSelf($_self)">
  ]> {
  let summary = "matrix determinant";
  let description = [{
    ```mlir
    %d = luisa.determinant %m : !luisa.matrix<3xf32>
    ```
  }];
  let arguments = (ins Luisa_MatrixType:$operand);
  let results = (outs F32:$result);
  let assemblyFormat = "$operand attr-dict `:` qualified(type($operand))";
}

def Luisa_InverseOp : Luisa_Op<"inverse", [Pure, SameOperandsAndResultType]> {
  let summary = "matrix inverse";
  let description = [{
    The inverse by the adjugate; a singular matrix gives infinities or NaNs.

    ```mlir
    %i = luisa.inverse %m : !luisa.matrix<4xf32>
    ```
  }];
  let arguments = (ins Luisa_MatrixType:$operand);
  let results = (outs Luisa_MatrixType:$result);
  let assemblyFormat = "$operand attr-dict `:` qualified(type($result))";
}

#endif // LUISA_IR_LUISAOPS_TD

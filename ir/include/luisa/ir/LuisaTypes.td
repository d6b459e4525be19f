//===- LuisaTypes.td - luisa types and type constraints ----*- tablegen -*-===//

#ifndef LUISA_IR_LUISATYPES_TD
#define LUISA_IR_LUISATYPES_TD

include "luisa/ir/LuisaAttributes.td"
include "mlir/IR/AttrTypeBase.td"
include "mlir/IR/BuiltinTypeInterfaces.td"

class Luisa_Type<string name, string typeMnemonic, list<Trait> traits = []>
    : TypeDef<Luisa_Dialect, name, traits> {
  let mnemonic = typeMnemonic;
}

//===----------------------------------------------------------------------===//
// Aggregates
//===----------------------------------------------------------------------===//

def Luisa_MatrixType : Luisa_Type<"Matrix", "matrix"> {
  let summary = "square column-major matrix";
  let description = [{
    An N×N matrix of `f32`, N ∈ {2, 3, 4}, stored as N column vectors of type
    `vector<N x f32>` (so a 3×3 matrix occupies 48 bytes).

    ```mlir
    !luisa.matrix<4xf32>
    ```
  }];
  let parameters = (ins "unsigned":$dimension, "::mlir::Type":$elementType);
  let hasCustomAssemblyFormat = 1;
  let genVerifyDecl = 1;
  let extraClassDeclaration = [{
    /// The type of one column: vector<dimension x elementType>.
    ::mlir::VectorType getColumnType() const;
  }];
}

def Luisa_ArrayType : Luisa_Type<"Array", "array"> {
  let summary = "fixed-size array";
  let description = [{
    `N` elements of a value type, laid out contiguously with the element's
    size as stride; 1 <= N < 2^32 and the array occupies at most 4 GiB.

    ```mlir
    !luisa.array<vector<3xf32>, 8>
    ```
  }];
  let parameters = (ins "::mlir::Type":$elementType, "uint64_t":$size);
  let assemblyFormat = "`<` $elementType `,` $size `>`";
  let genVerifyDecl = 1;
}

def Luisa_StructType : Luisa_Type<"Struct", "struct"> {
  let summary = "named structure with C layout";
  let description = [{
    A named aggregate of value-typed members laid out with C rules using the
    members' alignments. An explicit alignment (a power of two no smaller than
    the natural one) may be given; the size is rounded up to the alignment.
    Printed IR names each struct with a type alias.

    ```mlir
    !luisa.struct<"Ray", (vector<3xf32>, f32, vector<3xf32>, f32)>
    !luisa.struct<"Hit", (i32, i32, vector<2xf32>), align 16>
    ```
  }];
  let parameters = (ins StringRefParameter<"struct name">:$name,
                        ArrayRefParameter<"::mlir::Type", "member types">:$members,
                        "unsigned":$explicitAlignment);
  let hasCustomAssemblyFormat = 1;
  let genVerifyDecl = 1;
  let builders = [
    TypeBuilder<(ins "::llvm::StringRef":$name,
                     "::llvm::ArrayRef<::mlir::Type>":$members), [{
      return $_get($_ctxt, name, members, 0);
    }]>
  ];
  let skipDefaultBuilders = 0;
}

//===----------------------------------------------------------------------===//
// Resources
//===----------------------------------------------------------------------===//

def Luisa_BufferType : Luisa_Type<"Buffer", "buffer"> {
  let summary = "linear device memory of one value type";
  let description = [{
    A view of device memory holding elements of a value type (scalar, vector,
    matrix, array or struct; `i1` occupies one byte). Elements are indexed by
    an unsigned 32-bit index.

    ```mlir
    !luisa.buffer<!luisa.struct<"Ray", (vector<3xf32>, f32, vector<3xf32>, f32)>>
    ```
  }];
  let parameters = (ins "::mlir::Type":$elementType);
  let assemblyFormat = "`<` $elementType `>`";
  let genVerifyDecl = 1;
}

def Luisa_ImageType : Luisa_Type<"Image", "image"> {
  let summary = "2D storage image";
  let description = [{
    A 2D image read and written by integer texel coordinates
    (`vector<2xi32>`). The parameter is the kernel's view of a texel: `f32`
    texels read as `vector<4xf32>` (normalized or float storage), `i32` and
    `u32` texels as `vector<4xi32>`. The storage format is a runtime property.

    ```mlir
    !luisa.image<f32>
    ```
  }];
  let parameters = (ins "PixelKind":$pixelKind);
  let hasCustomAssemblyFormat = 1;
}

def Luisa_VolumeType : Luisa_Type<"Volume", "volume"> {
  let summary = "3D storage image";
  let description = [{
    The 3D counterpart of `!luisa.image`, addressed by `vector<3xi32>`.

    ```mlir
    !luisa.volume<f32>
    ```
  }];
  let parameters = (ins "PixelKind":$pixelKind);
  let hasCustomAssemblyFormat = 1;
}

def Luisa_BindlessType : Luisa_Type<"Bindless", "bindless"> {
  let summary = "bindless array of buffers and textures";
  let description = [{
    A table of slots, each referencing a buffer and/or a sampled 2D and 3D
    texture, indexed at run time by the `luisa.bindless_*` ops.

    ```mlir
    !luisa.bindless
    ```
  }];
}

def Luisa_AccelType : Luisa_Type<"Accel", "accel"> {
  let summary = "ray-tracing acceleration structure";
  let description = [{
    A top-level acceleration structure over mesh instances, queried by
    `luisa.trace_closest` and `luisa.trace_any`.

    ```mlir
    !luisa.accel
    ```
  }];
}

//===----------------------------------------------------------------------===//
// References
//===----------------------------------------------------------------------===//

def Luisa_RefType : Luisa_Type<"Ref", "ref"> {
  let summary = "the address of a variable or of a part of one";
  let description = [{
    The result of `luisa.var`, `luisa.shared`, `luisa.member` and
    `luisa.index`, and the type of by-reference callable arguments. A
    reference points into private (per-thread) memory or, with the `shared`
    address space, into memory shared by a thread block. References cannot be
    stored, returned, passed to kernels or produced by any other op.

    ```mlir
    !luisa.ref<vector<3xf32>>
    !luisa.ref<!luisa.array<f32, 256>, shared>
    ```
  }];
  let parameters = (ins "::mlir::Type":$pointee,
                        "AddressSpace":$addressSpace);
  let hasCustomAssemblyFormat = 1;
  let genVerifyDecl = 1;
  let builders = [
    TypeBuilderWithInferredContext<(ins "::mlir::Type":$pointee), [{
      return $_get(pointee.getContext(), pointee, AddressSpace::Private);
    }]>
  ];
  let skipDefaultBuilders = 0;
}

//===----------------------------------------------------------------------===//
// Type constraints used by the ops
//===----------------------------------------------------------------------===//

def Luisa_ScalarType : AnyTypeOf<[I1, I8, I16, I32, I64, F16, F32, F64],
                                 "scalar">;
def Luisa_IntegerType : AnyTypeOf<[I8, I16, I32, I64], "8-, 16-, 32- or 64-bit integer">;
def Luisa_VectorType
    : VectorOfLengthAndType<[2, 3, 4], [I1, I8, I16, I32, I64, F16, F32, F64]>;
def Luisa_FloatVectorType : VectorOfLengthAndType<[2, 3, 4], [F16, F32, F64]>;
def Luisa_BoolVectorType : VectorOfLengthAndType<[2, 3, 4], [I1]>;
def Luisa_FloatLike : AnyTypeOf<[F16, F32, F64, Luisa_FloatVectorType],
                                "float scalar or vector">;

def Luisa_ValueType : Type<CPred<"::luisa::ir::isValueType($_self)">,
                           "Luisa value type">;
def Luisa_AggregateType
    : Type<CPred<"::llvm::isa<::luisa::ir::StructType, ::luisa::ir::ArrayType,"
                 "::luisa::ir::MatrixType>($_self)">,
           "struct, array or matrix">;
def Luisa_ImageLikeType : AnyTypeOf<[Luisa_ImageType, Luisa_VolumeType],
                                    "image or volume">;
def Luisa_AtomicElementType : AnyTypeOf<[I32, I64, F32],
                                        "i32, i64 or f32">;

class Luisa_FixedVector<int length, Type element, string elementBuilder>
    : Type<And<[VectorOfLengthAndType<[length], [element]>.predicate]>,
           "vector<" # length # "x" # element.summary # ">",
           "::mlir::VectorType">,
      BuildableType<"::mlir::VectorType::get({" # length # "}, $_builder."
                    # elementBuilder # ")">;

def Luisa_Float2 : Luisa_FixedVector<2, F32, "getF32Type()">;
def Luisa_Float3 : Luisa_FixedVector<3, F32, "getF32Type()">;
def Luisa_Float4 : Luisa_FixedVector<4, F32, "getF32Type()">;
def Luisa_UInt2 : Luisa_FixedVector<2, I32, "getI32Type()">;
def Luisa_UInt3 : Luisa_FixedVector<3, I32, "getI32Type()">;

def Luisa_Float4x4 : Type<CPred<"::luisa::ir::isMatrixOf($_self, 4)">,
                          "!luisa.matrix<4xf32>", "::luisa::ir::MatrixType">,
                     BuildableType<"::luisa::ir::MatrixType::get("
                                   "$_builder.getContext(), 4, "
                                   "$_builder.getF32Type())">;

#endif // LUISA_IR_LUISATYPES_TD

//===- LuisaTypes.h - luisa types and type predicates -----------*- C++ -*-===//

#ifndef LUISA_IR_LUISATYPES_H
#define LUISA_IR_LUISATYPES_H

#include "mlir/IR/BuiltinAttributes.h"
#include "mlir/IR/BuiltinTypes.h"
#include "mlir/IR/Types.h"

#include "luisa/ir/LuisaEnums.h.inc"

#define GET_TYPEDEF_CLASSES
#include "luisa/ir/LuisaTypes.h.inc"

namespace luisa::ir {

/// `i1`, `i8`, `i16`, `i32`, `i64`, `f16`, `f32` or `f64`.
bool isScalarType(mlir::Type type);
/// `vector<N x S>` with N in {2, 3, 4} and S a scalar type.
bool isVectorType(mlir::Type type);
/// A type a value of the kernel language can have: scalars, vectors,
/// matrices, arrays and structs.
bool isValueType(mlir::Type type);
/// Buffers, images, volumes, bindless arrays and acceleration structures.
bool isResourceType(mlir::Type type);
/// Any type of the kernel language: value, resource or reference types.
bool isLuisaType(mlir::Type type);
/// True for `!luisa.matrix<N x f32>`.
bool isMatrixOf(mlir::Type type, unsigned dimension);

/// Safe accessors for ODS type inference: they return `type` itself when it
/// is not of the expected kind, so that the verifier (not an assertion)
/// reports the mismatch.
mlir::Type getPointeeOrSelf(mlir::Type type);
mlir::Type getBufferElementOrSelf(mlir::Type type);
mlir::Type getMatrixElementOrSelf(mlir::Type type);
mlir::Type getImageCoordOrSelf(mlir::Type type);
mlir::Type getImageTexelOrSelf(mlir::Type type);
/// `i1` for a scalar, `vector<N x i1>` for a vector of N elements.
mlir::Type getBoolLike(mlir::Type type);

/// The type of member `index` of a struct, array, matrix or vector, or a null
/// type when `index` is out of range or `type` is not an aggregate.
mlir::Type getMemberType(mlir::Type type, uint64_t index);
/// The number of members of a struct, array, matrix or vector; 0 otherwise.
uint64_t getMemberCount(mlir::Type type);

} // namespace luisa::ir

#endif // LUISA_IR_LUISATYPES_H

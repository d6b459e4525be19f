//===- LibraryLinking.h - lowering through a library of callables -*- C++
//-*-===//
//
// What luisa-lower-ray-queries and luisa-lower-bindless share: a resource
// type of the dialect is replaced by the storage the library's callables
// take, the library joins the module, and the pass reads the library from
// a file when run from luisa-opt.
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_PASSES_LIBRARYLINKING_H
#define LUISA_PASSES_LIBRARYLINKING_H

#include "luisa/ir/LuisaOps.h"

#include "mlir/IR/Builders.h"
#include "mlir/IR/BuiltinOps.h"
#include "llvm/ADT/StringMap.h"

#include <string>

namespace luisa::ir::linking {

/// Whether an op of `isUse` or a parameter of type `isResource` appears in
/// `module`: a module without either is left alone.
bool usesResource(mlir::ModuleOp module,
                  llvm::function_ref<bool(mlir::Operation *)> isUse,
                  llvm::function_ref<bool(mlir::Type)> isResource);

/// The callables `names` of `library` (of `what`, for the message), or
/// failure with `error` naming the first one missing.
mlir::LogicalResult findCallables(mlir::ModuleOp library,
                                  llvm::ArrayRef<llvm::StringRef> names,
                                  llvm::StringRef what,
                                  llvm::StringMap<CallableOp> &callables,
                                  std::string &error);

/// Copies every symbol of `library` the module lacks into it, then gives
/// every function parameter of a type `isResource` accepts the type
/// `storage`. Ops that take such a parameter must have been rewritten
/// first if their accessors cast to the resource type.
void linkLibrary(mlir::ModuleOp module, mlir::ModuleOp library,
                 llvm::function_ref<bool(mlir::Type)> isResource,
                 mlir::Type storage);

/// A call of `callee` with `operands`, at `b`'s insertion point.
CallOp callLibrary(mlir::OpBuilder &b, mlir::Location loc, CallableOp callee,
                   mlir::ValueRange operands);

/// The body of a pass run with `library=<file>`: reads and parses the file
/// and calls `lower`; a missing option or file, a parse failure or a
/// lowering failure is an error located at the module, prefixed by `pass`.
mlir::LogicalResult lowerWithLibraryFile(
    mlir::ModuleOp module, llvm::StringRef pass, llvm::StringRef path,
    llvm::StringRef needs,
    llvm::function_ref<mlir::LogicalResult(mlir::ModuleOp, mlir::ModuleOp,
                                           std::string &)>
        lower);

} // namespace luisa::ir::linking

#endif // LUISA_PASSES_LIBRARYLINKING_H

//===- FunctionVerifier.h - rules for kernel and callable bodies -*- C++ -*-===//

#ifndef LUISA_IR_LIB_FUNCTIONVERIFIER_H
#define LUISA_IR_LIB_FUNCTIONVERIFIER_H

#include "mlir/Interfaces/FunctionInterfaces.h"

namespace luisa::ir {

/// Checks the argument and result types of a kernel or callable.
mlir::LogicalResult verifyFunctionSignature(mlir::FunctionOpInterface function,
                                            bool isKernel);

/// Checks the rules every op in a kernel or callable body obeys: only kernel
/// language types, references only from the addressing ops, resources only
/// as function arguments, and only the ops the code generators implement.
mlir::LogicalResult verifyFunctionBody(mlir::FunctionOpInterface function,
                                       bool isKernel);

} // namespace luisa::ir

#endif // LUISA_IR_LIB_FUNCTIONVERIFIER_H

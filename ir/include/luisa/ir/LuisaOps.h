//===- LuisaOps.h - luisa dialect operations --------------------*- C++ -*-===//

#ifndef LUISA_IR_LUISAOPS_H
#define LUISA_IR_LUISAOPS_H

#include "mlir/Bytecode/BytecodeOpInterface.h"
#include "mlir/IR/BuiltinOps.h"
#include "mlir/IR/OpDefinition.h"
#include "mlir/IR/SymbolTable.h"
#include "mlir/Interfaces/CallInterfaces.h"
#include "mlir/Interfaces/ControlFlowInterfaces.h"
#include "mlir/Interfaces/FunctionInterfaces.h"
#include "mlir/Interfaces/InferTypeOpInterface.h"
#include "mlir/Interfaces/SideEffectInterfaces.h"

#include "luisa/ir/LuisaAttributes.h"
#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/LuisaTypes.h"

#include "mlir/IR/BuiltinOps.h"
#include "llvm/ADT/DenseMap.h"

#define GET_OP_CLASSES
#include "luisa/ir/LuisaOps.h.inc"

namespace luisa::ir {

/// True for the ops that end a block of structured control flow or a
/// function body: yield, break, continue, return and unreachable.
bool isStructuredTerminator(mlir::Operation *op);

/// Whether the kernel or callable `function` reaches a luisa.barrier,
/// directly or through the callables it calls (looked up in `module`);
/// `memo` caches the answers across queries.
bool usesBarrier(mlir::Operation *function, mlir::ModuleOp module,
                 llvm::DenseMap<mlir::Operation *, bool> &memo);

} // namespace luisa::ir

#endif // LUISA_IR_LUISAOPS_H

//===- Layout.h - memory layout of luisa value types ------------*- C++ -*-===//
//
// The one definition of how values are laid out in buffers, shared by the
// host runtime, the DSL's struct reflection and every code generator. The
// rules are documented in docs/ir.md ("Memory layout").
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_IR_LAYOUT_H
#define LUISA_IR_LAYOUT_H

#include "mlir/IR/Types.h"
#include "llvm/ADT/SmallVector.h"

#include <cstdint>
#include <optional>

namespace luisa::ir {

struct TypeLayout {
  uint64_t size = 0;
  uint64_t alignment = 1;
};

/// The size and alignment of a value type in memory, or std::nullopt for a
/// type that has no memory layout (references and resources).
std::optional<TypeLayout> getTypeLayout(mlir::Type type);

/// Byte offsets of the members of a struct type, in declaration order.
llvm::SmallVector<uint64_t> getStructMemberOffsets(mlir::Type structType);

} // namespace luisa::ir

#endif // LUISA_IR_LAYOUT_H

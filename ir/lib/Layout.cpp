//===- Layout.cpp - memory layout of luisa value types --------------------===//

#include "luisa/ir/Layout.h"

#include "luisa/ir/LuisaTypes.h"

#include "llvm/ADT/TypeSwitch.h"
#include "llvm/Support/MathExtras.h"

using namespace mlir;
using namespace luisa::ir;

std::optional<TypeLayout> luisa::ir::getTypeLayout(Type type) {
  if (isScalarType(type)) {
    // i1 occupies a byte in memory.
    uint64_t size = std::max<uint64_t>(1, type.getIntOrFloatBitWidth() / 8);
    return TypeLayout{size, size};
  }
  if (isVectorType(type)) {
    auto vectorType = cast<VectorType>(type);
    uint64_t scalar = getTypeLayout(vectorType.getElementType())->size;
    // vector<3xT> is padded to four elements, as in OpenCL C.
    uint64_t lanes = vectorType.getNumElements() == 2 ? 2 : 4;
    return TypeLayout{lanes * scalar, lanes * scalar};
  }
  return llvm::TypeSwitch<Type, std::optional<TypeLayout>>(type)
      .Case([](MatrixType matrix) -> std::optional<TypeLayout> {
        TypeLayout column = *getTypeLayout(matrix.getColumnType());
        return TypeLayout{column.size * matrix.getDimension(),
                          column.alignment};
      })
      .Case([](ArrayType array) -> std::optional<TypeLayout> {
        TypeLayout element = *getTypeLayout(array.getElementType());
        return TypeLayout{element.size * array.getSize(), element.alignment};
      })
      .Case([](StructType structType) -> std::optional<TypeLayout> {
        uint64_t offset = 0;
        uint64_t alignment = std::max<uint64_t>(1, structType.getExplicitAlignment());
        for (Type member : structType.getMembers()) {
          TypeLayout layout = *getTypeLayout(member);
          offset = llvm::alignTo(offset, layout.alignment) + layout.size;
          alignment = std::max(alignment, layout.alignment);
        }
        return TypeLayout{llvm::alignTo(offset, alignment), alignment};
      })
      .Default([](Type) { return std::nullopt; });
}

SmallVector<uint64_t> luisa::ir::getStructMemberOffsets(Type type) {
  SmallVector<uint64_t> offsets;
  auto structType = dyn_cast<StructType>(type);
  if (!structType)
    return offsets;
  uint64_t offset = 0;
  for (Type member : structType.getMembers()) {
    TypeLayout layout = *getTypeLayout(member);
    offset = llvm::alignTo(offset, layout.alignment);
    offsets.push_back(offset);
    offset += layout.size;
  }
  return offsets;
}

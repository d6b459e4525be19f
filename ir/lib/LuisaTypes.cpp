//===- LuisaTypes.cpp - luisa types ---------------------------------------===//

#include "luisa/ir/LuisaTypes.h"

#include "luisa/ir/Layout.h"
#include "luisa/ir/LuisaDialect.h"

#include "mlir/IR/Builders.h"
#include "mlir/IR/DialectImplementation.h"
#include "llvm/ADT/TypeSwitch.h"
#include "llvm/Support/MathExtras.h"

using namespace mlir;
using namespace luisa::ir;

#define GET_TYPEDEF_CLASSES
#include "luisa/ir/LuisaTypes.cpp.inc"

void LuisaDialect::registerTypes() {
  addTypes<
#define GET_TYPEDEF_LIST
#include "luisa/ir/LuisaTypes.cpp.inc"
      >();
}

//===----------------------------------------------------------------------===//
// Type predicates
//===----------------------------------------------------------------------===//

bool luisa::ir::isScalarType(Type type) {
  if (auto intType = dyn_cast<IntegerType>(type))
    return intType.isSignless() &&
           llvm::is_contained({1u, 8u, 16u, 32u, 64u}, intType.getWidth());
  return type.isF16() || type.isF32() || type.isF64();
}

bool luisa::ir::isVectorType(Type type) {
  auto vectorType = dyn_cast<VectorType>(type);
  return vectorType && vectorType.getRank() == 1 &&
         !vectorType.isScalable() && vectorType.getNumElements() >= 2 &&
         vectorType.getNumElements() <= 4 &&
         isScalarType(vectorType.getElementType());
}

bool luisa::ir::isValueType(Type type) {
  return isScalarType(type) || isVectorType(type) ||
         isa<MatrixType, ArrayType, StructType>(type);
}

bool luisa::ir::isResourceType(Type type) {
  return isa<BufferType, ImageType, VolumeType, BindlessType, AccelType>(type);
}

bool luisa::ir::isLuisaType(Type type) {
  return isValueType(type) || isResourceType(type) || isa<RefType>(type);
}

bool luisa::ir::isMatrixOf(Type type, unsigned dimension) {
  auto matrix = dyn_cast<MatrixType>(type);
  return matrix && matrix.getDimension() == dimension;
}

Type luisa::ir::getPointeeOrSelf(Type type) {
  if (auto ref = dyn_cast<RefType>(type))
    return ref.getPointee();
  return type;
}

Type luisa::ir::getBufferElementOrSelf(Type type) {
  if (auto buffer = dyn_cast<BufferType>(type))
    return buffer.getElementType();
  return type;
}

Type luisa::ir::getMatrixElementOrSelf(Type type) {
  if (auto matrix = dyn_cast<MatrixType>(type))
    return matrix.getElementType();
  return type;
}

Type luisa::ir::getImageCoordOrSelf(Type type) {
  Builder builder(type.getContext());
  if (isa<ImageType>(type))
    return VectorType::get({2}, builder.getI32Type());
  if (isa<VolumeType>(type))
    return VectorType::get({3}, builder.getI32Type());
  return type;
}

Type luisa::ir::getImageTexelOrSelf(Type type) {
  Builder builder(type.getContext());
  std::optional<PixelKind> kind;
  if (auto image = dyn_cast<ImageType>(type))
    kind = image.getPixelKind();
  else if (auto volume = dyn_cast<VolumeType>(type))
    kind = volume.getPixelKind();
  if (!kind)
    return type;
  Type scalar = *kind == PixelKind::Float ? Type(builder.getF32Type())
                                          : Type(builder.getI32Type());
  return VectorType::get({4}, scalar);
}

Type luisa::ir::getBoolLike(Type type) {
  Builder builder(type.getContext());
  if (auto vectorType = dyn_cast<VectorType>(type))
    return vectorType.clone(builder.getI1Type());
  return builder.getI1Type();
}

Type luisa::ir::getMemberType(Type type, uint64_t index) {
  if (index >= getMemberCount(type))
    return {};
  return llvm::TypeSwitch<Type, Type>(type)
      .Case([&](StructType s) { return s.getMembers()[index]; })
      .Case([](ArrayType a) { return a.getElementType(); })
      .Case([](MatrixType m) -> Type { return m.getColumnType(); })
      .Case([](VectorType v) { return v.getElementType(); })
      .Default([](Type) { return Type(); });
}

uint64_t luisa::ir::getMemberCount(Type type) {
  return llvm::TypeSwitch<Type, uint64_t>(type)
      .Case([](StructType s) { return s.getMembers().size(); })
      .Case([](ArrayType a) { return a.getSize(); })
      .Case([](MatrixType m) { return m.getDimension(); })
      .Case([](VectorType v) -> uint64_t {
        return isVectorType(v) ? v.getNumElements() : 0;
      })
      .Default([](Type) { return 0; });
}

//===----------------------------------------------------------------------===//
// MatrixType
//===----------------------------------------------------------------------===//

VectorType MatrixType::getColumnType() const {
  return VectorType::get({getDimension()}, getElementType());
}

LogicalResult MatrixType::verify(function_ref<InFlightDiagnostic()> emitError,
                                 unsigned dimension, Type elementType) {
  if (dimension < 2 || dimension > 4)
    return emitError() << "matrix dimension must be 2, 3 or 4, got "
                       << dimension;
  if (!elementType.isF32())
    return emitError() << "matrix elements must be f32, got " << elementType;
  return success();
}

Type MatrixType::parse(AsmParser &parser) {
  SMLoc loc = parser.getCurrentLocation();
  SmallVector<int64_t, 1> shape;
  Type elementType;
  if (parser.parseLess() ||
      parser.parseDimensionList(shape, /*allowDynamic=*/false,
                                /*withTrailingX=*/true) ||
      parser.parseType(elementType) || parser.parseGreater())
    return {};
  if (shape.size() != 1) {
    parser.emitError(loc, "expected one dimension, as in !luisa.matrix<3xf32>");
    return {};
  }
  if (shape[0] > 4) {
    parser.emitError(loc) << "matrix dimension must be 2, 3 or 4, got "
                          << shape[0];
    return {};
  }
  return parser.getChecked<MatrixType>(loc, parser.getContext(),
                                       static_cast<unsigned>(shape[0]),
                                       elementType);
}

void MatrixType::print(AsmPrinter &printer) const {
  printer << "<" << getDimension() << "x" << getElementType() << ">";
}

//===----------------------------------------------------------------------===//
// ArrayType
//===----------------------------------------------------------------------===//

LogicalResult ArrayType::verify(function_ref<InFlightDiagnostic()> emitError,
                                Type elementType, uint64_t size) {
  if (!isValueType(elementType))
    return emitError() << "array elements must have a value type, got "
                       << elementType;
  if (size == 0 || size > std::numeric_limits<uint32_t>::max())
    return emitError() << "array size must be in [1, 2^32), got " << size;
  // Keeps every layout computation far from 64-bit overflow.
  uint64_t elementSize = getTypeLayout(elementType)->size;
  if (elementSize * size > std::numeric_limits<uint32_t>::max())
    return emitError() << "array of " << size << " elements of " << elementType
                       << " exceeds 4 GiB";
  return success();
}

//===----------------------------------------------------------------------===//
// StructType
//===----------------------------------------------------------------------===//

LogicalResult StructType::verify(function_ref<InFlightDiagnostic()> emitError,
                                 StringRef name, ArrayRef<Type> members,
                                 unsigned explicitAlignment) {
  if (name.empty())
    return emitError() << "struct name must not be empty";
  if (members.empty())
    return emitError() << "struct \"" << name
                       << "\" must have at least one member";
  uint64_t naturalAlignment = 1;
  for (auto [index, member] : llvm::enumerate(members)) {
    if (!isValueType(member))
      return emitError() << "member #" << index << " of struct \"" << name
                         << "\" must have a value type, got " << member;
    naturalAlignment =
        std::max(naturalAlignment, getTypeLayout(member)->alignment);
  }
  if (explicitAlignment != 0) {
    if (!llvm::isPowerOf2_32(explicitAlignment))
      return emitError() << "alignment of struct \"" << name
                         << "\" must be a power of two, got "
                         << explicitAlignment;
    if (explicitAlignment < naturalAlignment)
      return emitError() << "alignment " << explicitAlignment
                         << " of struct \"" << name
                         << "\" is below its natural alignment "
                         << naturalAlignment;
  }
  return success();
}

Type StructType::parse(AsmParser &parser) {
  SMLoc loc = parser.getCurrentLocation();
  std::string name;
  SmallVector<Type> members;
  if (parser.parseLess() || parser.parseString(&name) || parser.parseComma() ||
      parser.parseCommaSeparatedList(AsmParser::Delimiter::Paren, [&] {
        Type member;
        if (parser.parseType(member))
          return failure();
        members.push_back(member);
        return success();
      }))
    return {};
  uint64_t alignment = 0;
  if (succeeded(parser.parseOptionalComma())) {
    SMLoc alignLoc = parser.getCurrentLocation();
    if (parser.parseKeyword("align") || parser.parseInteger(alignment))
      return {};
    if (alignment == 0 || alignment > (1u << 16)) {
      parser.emitError(alignLoc, "struct alignment must be in [1, 65536]");
      return {};
    }
  }
  if (parser.parseGreater())
    return {};
  return parser.getChecked<StructType>(loc, parser.getContext(), name, members,
                                       static_cast<unsigned>(alignment));
}

void StructType::print(AsmPrinter &printer) const {
  printer << "<";
  printer.printString(getName());
  printer << ", (";
  llvm::interleaveComma(getMembers(), printer);
  printer << ")";
  if (getExplicitAlignment() != 0)
    printer << ", align " << getExplicitAlignment();
  printer << ">";
}

//===----------------------------------------------------------------------===//
// BufferType
//===----------------------------------------------------------------------===//

LogicalResult BufferType::verify(function_ref<InFlightDiagnostic()> emitError,
                                 Type elementType) {
  if (!isValueType(elementType))
    return emitError() << "buffer elements must have a value type, got "
                       << elementType;
  return success();
}

//===----------------------------------------------------------------------===//
// ImageType and VolumeType
//===----------------------------------------------------------------------===//

/// Parses `f32`, `i32` or `u32`. `i32` lexes as a type, the others as keywords.
static FailureOr<PixelKind> parsePixelKind(AsmParser &parser) {
  SMLoc loc = parser.getCurrentLocation();
  StringRef keyword;
  if (succeeded(parser.parseOptionalKeyword(&keyword))) {
    if (std::optional<PixelKind> kind = symbolizePixelKind(keyword))
      return *kind;
  } else {
    Type type;
    OptionalParseResult parsed = parser.parseOptionalType(type);
    if (parsed.has_value() && succeeded(*parsed) && type.isSignlessInteger(32))
      return PixelKind::Int;
  }
  parser.emitError(loc, "expected texel kind 'f32', 'i32' or 'u32'");
  return failure();
}

Type ImageType::parse(AsmParser &parser) {
  FailureOr<PixelKind> kind;
  if (parser.parseLess() || failed(kind = parsePixelKind(parser)) ||
      parser.parseGreater())
    return {};
  return ImageType::get(parser.getContext(), *kind);
}

void ImageType::print(AsmPrinter &printer) const {
  printer << "<" << stringifyPixelKind(getPixelKind()) << ">";
}

Type VolumeType::parse(AsmParser &parser) {
  FailureOr<PixelKind> kind;
  if (parser.parseLess() || failed(kind = parsePixelKind(parser)) ||
      parser.parseGreater())
    return {};
  return VolumeType::get(parser.getContext(), *kind);
}

void VolumeType::print(AsmPrinter &printer) const {
  printer << "<" << stringifyPixelKind(getPixelKind()) << ">";
}

//===----------------------------------------------------------------------===//
// RefType
//===----------------------------------------------------------------------===//

LogicalResult RefType::verify(function_ref<InFlightDiagnostic()> emitError,
                              Type pointee, AddressSpace addressSpace) {
  if (!isValueType(pointee))
    return emitError() << "references must point to a value type, got "
                       << pointee;
  return success();
}

Type RefType::parse(AsmParser &parser) {
  SMLoc loc = parser.getCurrentLocation();
  Type pointee;
  if (parser.parseLess() || parser.parseType(pointee))
    return {};
  AddressSpace addressSpace = AddressSpace::Private;
  if (succeeded(parser.parseOptionalComma())) {
    SMLoc spaceLoc = parser.getCurrentLocation();
    StringRef keyword;
    if (parser.parseKeyword(&keyword))
      return {};
    std::optional<AddressSpace> parsed = symbolizeAddressSpace(keyword);
    if (!parsed) {
      parser.emitError(spaceLoc, "expected address space 'private' or 'shared'");
      return {};
    }
    addressSpace = *parsed;
  }
  if (parser.parseGreater())
    return {};
  return parser.getChecked<RefType>(loc, parser.getContext(), pointee,
                                    addressSpace);
}

void RefType::print(AsmPrinter &printer) const {
  printer << "<" << getPointee();
  if (getAddressSpace() != AddressSpace::Private)
    printer << ", " << stringifyAddressSpace(getAddressSpace());
  printer << ">";
}

//===- SpirvCodegen.cpp - luisa dialect to SPIR-V for Vulkan --------------===//
//
// Emits SPIR-V with glslang's spv::Builder, which builds structured control
// flow the way GLSL needs it (selection and loop merges, break, continue and
// return from nested constructs) - the luisa dialect's control flow is the
// same C-like structured flow. MLIR's spirv dialect was the alternative; its
// region-based selection and loop ops do not model early exits from nested
// constructs, so lowering to it would first need a pass that rewrites them
// (docs/codegen.md, "SPIR-V").
//
// Values have two representations, as in the OpenCL generator:
//
//   register  what SSA values and variables (Function, Workgroup) hold: bool
//             for i1, unsigned integers for every integer type (signed ops
//             interpret them), OpTypeMatrix for matrices, undecorated
//             arrays and structs
//   storage   what buffers and the argument buffer hold, with explicit
//             layout (docs/ir.md): uint8 for i1, matrices as arrays of
//             column vectors, Offset and ArrayStride decorations
//
// Loads and stores of buffers convert between the two.
//
// Callables are specialized per kernel and per binding of their resource
// arguments: resources are global variables in SPIR-V's logical addressing,
// so a callable's buffer parameter becomes the kernel's variable it is bound
// to, with the view's offset and size passed as values.
//
//===----------------------------------------------------------------------===//

#include "luisa/codegen/spirv/SpirvCodegen.h"

#include "luisa/codegen/opencl/ABI.h"

#include "luisa/ir/Layout.h"
#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/LuisaOps.h"
#include "luisa/ir/ModuleIO.h"
#include "luisa/passes/Passes.h"

#include "mlir/Dialect/Arith/IR/Arith.h"
#include "mlir/Dialect/Math/IR/Math.h"
#include "mlir/Dialect/Vector/IR/VectorOps.h"
#include "mlir/IR/BuiltinAttributes.h"
#include "mlir/IR/BuiltinTypes.h"
#include "mlir/IR/Diagnostics.h"
#include "mlir/IR/Matchers.h"
#include "mlir/Pass/PassManager.h"
#include "mlir/Tools/mlir-translate/Translation.h"
#include "llvm/ADT/DenseMap.h"
#include "llvm/ADT/SetVector.h"
#include "llvm/ADT/TypeSwitch.h"
#include "llvm/Support/CommandLine.h"
#include "llvm/Support/raw_ostream.h"

#include <glslang/SPIRV/GLSL.std.450.h>
#include <glslang/SPIRV/SpvBuilder.h>
#include <spirv-tools/libspirv.hpp>
#include <spirv-tools/optimizer.hpp>

#include <limits>
#include <cstdlib>
#include <functional>
#include <new>
#include <map>
#include <set>

using namespace mlir;
using namespace luisa::ir;

namespace luisa::spirv {

namespace {

/// A resource argument as the body of a kernel or a callable sees it.
struct Resource {
  /// The storage buffer or image variable.
  spv::Id variable = 0;
  /// Buffers with float atomics: the same binding viewed as uints.
  spv::Id uintAlias = 0;
  /// Buffers: the view's first element and element count (uint).
  spv::Id offset = 0;
  spv::Id size = 0;
  /// Images and volumes: uvec4 (width, height, depth, storage).
  spv::Id desc = 0;
  /// Float images: the same image through a uint view (unorm storage).
  spv::Id rawVariable = 0;
  /// The kernel argument it is bound to (bounds-check records name it).
  unsigned argument = 0;
  unsigned binding = 0;
};

/// A reference: a pointer and its storage class.
struct Ref {
  spv::Id pointer = 0;
  spv::StorageClass storage = spv::StorageClassFunction;
  /// Whether the pointer is an OpVariable (may be passed to a function).
  bool isVariable = false;
};

/// What the emission of one function (a kernel or a specialized callable)
/// keeps.
struct FunctionState {
  llvm::DenseMap<Value, spv::Id> values;
  llvm::DenseMap<Value, Ref> refs;
  llvm::DenseMap<Value, Resource> resources;
  /// The innermost breakable constructs: true for a loop, false a switch.
  llvm::SmallVector<bool> breakables;
  spv::Id returnType = 0;
  /// The kernel's entry point (its returns flush the bounds-check state).
  bool isKernel = false;
};

/// What one kernel's entry point and its callees share.
struct KernelState {
  KernelOp kernel;
  llvm::SetVector<spv::Id> interface;
  spv::Id dispatchSizeVar = 0;
  /// With bounds checks: the error record (a runtime array of uint).
  spv::Id errorsVar = 0;
  /// With bounds checks: this invocation's errors so far, in Private
  /// variables: whether there was one, how many, and the first one's
  /// argument, kind, site, coordinate and extent. Accesses update them
  /// without branching; the kernel's exits write them to the record.
  spv::Id errorFlag = 0;
  std::array<spv::Id, 10> errorFields{};

  std::array<uint32_t, 3> blockSize{1, 1, 1};
};

class Emitter {
public:
  Emitter(ModuleOp module, const CodegenOptions &options)
      : module(module), options(options), builderStorage(makeBuilder(&logger)),
        builder(*builderStorage) {}

  LogicalResult run(std::vector<uint32_t> &binary, SmallVectorImpl<KernelInfo> *kernels);

private:
  // ---- Types ---------------------------------------------------------------
  spv::Id regType(Type type);
  spv::Id storageType(Type type);
  spv::Id scalarType(Type type, bool storage);
  bool needsConversion(Type type);
  spv::Id toStorage(Type type, spv::Id value);
  spv::Id fromStorage(Type type, spv::Id value);
  /// Rebuilds an aggregate member by member into its storage form
  /// (`storing`) or back into its register form.
  spv::Id convertAggregate(Type type, spv::Id value, bool storing);
  unsigned lanes(Type type) {
    auto v = dyn_cast<VectorType>(type);
    return v ? v.getNumElements() : 1;
  }
  Type elementOf(Type type) { return getElementTypeOrSelf(type); }
  bool isBool(Type type) { return elementOf(type).isInteger(1); }
  bool isFloat(Type type) { return isa<FloatType>(elementOf(type)); }
  unsigned bits(Type type) { return elementOf(type).getIntOrFloatBitWidth(); }
  void noteScalar(Type scalar, bool storage);

  // ---- Constants -----------------------------------------------------------
  spv::Id uintConstant(uint32_t v) { return builder.makeUintConstant(v); }
  /// The length of a storage array: a signed constant, so that
  /// spv::Builder::makeArrayType, which reuses any array of the same
  /// element and length id when asked for one without a stride, never
  /// hands a register array a decorated storage array or the reverse.
  spv::Id storageLength(uint32_t n) { return builder.makeIntConstant(int(n)); }
  spv::Id scalarConstant(Type type, Attribute attr);
  spv::Id splat(Type vectorType, spv::Id scalar);
  spv::Id constantLike(Type type, double floatValue, uint64_t intValue);

  // ---- Functions -----------------------------------------------------------
  LogicalResult emitKernel(KernelOp kernel, KernelInfo &info);
  FailureOr<spv::Function *> specialize(CallableOp callable, CallOp call);
  LogicalResult emitBody(Block &block);
  LogicalResult emitRegion(Region &region) { return emitBody(region.front()); }
  LogicalResult emitOp(Operation &op);
  LogicalResult emitArith(Operation &op);
  LogicalResult emitMath(Operation &op);
  LogicalResult emitVector(Operation &op);
  LogicalResult emitLuisa(Operation &op);
  LogicalResult emitControlFlow(Operation &op);
  LogicalResult emitAtomic(AtomicOp op);
  void emitCompareExchange(AtomicCompareExchangeOp op);
  void emitImageRead(ImageReadOp op);
  void emitImageWrite(ImageWriteOp op);
  /// fmod of two f32 values, exact (the helper function luisaFmod).
  spv::Id exactFmod(Type type, spv::Id x, spv::Id y);
  spv::Function *fmodFunction();
  /// fma of f32 values with one rounding (GLSL.std.450 Fma need not fuse):
  /// the exact product in f64, the sum rounded to odd, then to f32.
  spv::Id exactFma(Type type, spv::Id a, spv::Id b, spv::Id c);

  // ---- Precise f32 math (the device library, "Precise math" below) ------
  /// Applies the f32 -> f32 helper `function` lane by lane.
  spv::Id perLane(Type type, spv::Function *function, std::vector<spv::Id> args);
  /// The helper function `name`, built by `body` once per module.
  spv::Function *mathHelper(const std::string &name, unsigned arity,
                            const std::function<spv::Id(std::vector<spv::Id>)> &body,
                            bool doubleParams = false, bool doubleResult = false);
  spv::Function *preciseFunction(StringRef name);
  spv::Id expD(spv::Id x);
  spv::Id logD(spv::Id x);
  spv::Id atanD(spv::Id x);
  spv::Id atan2D(spv::Id y, spv::Id x);
  spv::Function *trigFunction(int which);
  /// Ends the current block after a terminator (break, continue, return,
  /// unreachable): what follows in the region is dead.
  bool terminated() { return builder.getBuildPoint()->isTerminated(); }

  /// OpAccessChain (spv::Builder's own createAccessChain works on its
  /// internal access-chain state, not on its arguments).
  spv::Id accessChain(spv::StorageClass storage, spv::Id base,
                      const std::vector<spv::Id> &indices) {
    spv::Id type = builder.getDerefTypeId(base);
    for (spv::Id index : indices)
      type = builder.isStructType(type)
                 ? builder.getContainedTypeId(type, int(builder.getConstantScalar(index)))
                 : builder.getContainedTypeId(type);
    std::vector<spv::Id> operands{base};
    operands.insert(operands.end(), indices.begin(), indices.end());
    return builder.createOp(spv::OpAccessChain, builder.makePointer(storage, type), operands);
  }
  /// Float arithmetic rounds once per op, as on the other backends: without
  /// fast math it is NoContraction (no fusing into FMA, no reassociation).
  spv::Id precise(spv::Id id) {
    if (!options.fastMath) {
      spv::Op code = builder.getOpCode(id);
      if (code == spv::OpFAdd || code == spv::OpFSub || code == spv::OpFMul ||
          code == spv::OpFDiv || code == spv::OpFRem || code == spv::OpFNegate ||
          code == spv::OpFMod)
        builder.addDecoration(id, spv::DecorationNoContraction);
    }
    return id;
  }
  bool preciseMath() const { return !options.fastMath && options.preciseMath; }
  spv::Id value(Value v) { return state().values.lookup(v); }
  void define(Value result, spv::Id id) { state().values[result] = id; }
  FunctionState &state() { return *states.back(); }
  spv::Id glsl(int instruction, Type resultType, std::vector<spv::Id> args) {
    return builder.createBuiltinCall(regType(resultType), glslImport, instruction, args);
  }
  spv::Id builtinVar(spv::BuiltIn builtin, const char *name);
  /// With bounds checks: whether `index` is within `buffer`'s view, having
  /// recorded the access when it is not; null without bounds checks.
  spv::Id checkIndex(Operation *op, Value buffer, Value index);
  /// The same for a texel coordinate of an image or volume.
  spv::Id checkTexel(Operation *op, Value image, Value coord);
  /// Notes an access out of range when `inRange` is false, without
  /// branching: counted, and kept if it is this invocation's first.
  void noteError(Operation *op, spv::Id inRange, unsigned argument, uint32_t kind,
                 std::array<spv::Id, 3> coordinate, std::array<spv::Id, 3> extent);
  /// At a kernel exit: the invocation's errors into the record.
  void flushErrors();
  unsigned siteOf(Operation *op);
  /// Emits `access` (which defines its result) only when `inRange` is true
  /// or null; otherwise the result is `type`'s zero. Returns the result.
  spv::Id guarded(spv::Id inRange, spv::Id type, const std::function<spv::Id()> &access);
  /// The buffer element pointer for `buffer[index]`.
  spv::Id bufferElement(Value buffer, Value index, bool asUint = false);
  spv::Id loadUvec3(spv::Id var) {
    return builder.createLoad(var, spv::NoPrecision);
  }

  ModuleOp module;
  const CodegenOptions &options;
  spv::SpvBuildLogger logger;
  /// glslang 12's Builder leaves flags uninitialized (emitOpLines,
  /// emitNonSemanticShaderDebugInfo: garbage there emitted debug
  /// instructions and read missing parameter names), so it is constructed
  /// in zeroed memory.
  static spv::Builder *makeBuilder(spv::SpvBuildLogger *logger) {
    void *memory = std::calloc(1, sizeof(spv::Builder));
    if (!memory)
      throw std::bad_alloc();
    return new (memory) spv::Builder(spv::Spv_1_5, 0, logger);
  }
  struct BuilderDeleter {
    void operator()(spv::Builder *b) const {
      b->~Builder();
      std::free(b);
    }
  };
  std::unique_ptr<spv::Builder, BuilderDeleter> builderStorage;
  spv::Builder &builder;
  spv::Id glslImport = 0;
  llvm::DenseMap<Type, spv::Id> regTypes, storageTypes;
  llvm::SmallVector<std::unique_ptr<FunctionState>> states;
  KernelState *kernel = nullptr;
  std::map<std::string, spv::Function *> specializations;
  std::map<spv::BuiltIn, spv::Id> builtins;
  std::set<std::string> capabilities;
  spv::Function *fmodHelper = nullptr;
  std::map<std::string, spv::Function *> mathHelpers;
  std::vector<std::string> sites;
  std::map<std::string, unsigned> siteIds;
  std::string firstError;
};

// ---------------------------------------------------------------------------
// Types
// ---------------------------------------------------------------------------

void Emitter::noteScalar(Type scalar, bool storage) {
  if (scalar.isInteger(1)) {
    if (storage) {
      builder.addCapability(spv::CapabilityInt8);
      builder.addCapability(spv::CapabilityStorageBuffer8BitAccess);
      capabilities.insert("Int8");
    }
    return;
  }
  unsigned width = scalar.getIntOrFloatBitWidth();
  bool isFloat = isa<FloatType>(scalar);
  if (width == 8) {
    builder.addCapability(spv::CapabilityInt8);
    builder.addCapability(spv::CapabilityStorageBuffer8BitAccess);
    capabilities.insert("Int8");
  } else if (width == 16) {
    builder.addCapability(isFloat ? spv::CapabilityFloat16 : spv::CapabilityInt16);
    builder.addCapability(spv::CapabilityStorageBuffer16BitAccess);
    capabilities.insert(isFloat ? "Float16" : "Int16");
  } else if (width == 64) {
    builder.addCapability(isFloat ? spv::CapabilityFloat64 : spv::CapabilityInt64);
    capabilities.insert(isFloat ? "Float64" : "Int64");
  }
}

spv::Id Emitter::scalarType(Type type, bool storage) {
  noteScalar(type, storage);
  if (type.isInteger(1))
    return storage ? builder.makeUintType(8) : builder.makeBoolType();
  if (isa<FloatType>(type))
    return builder.makeFloatType(type.getIntOrFloatBitWidth());
  return builder.makeUintType(type.getIntOrFloatBitWidth());
}

spv::Id Emitter::regType(Type type) {
  if (auto it = regTypes.find(type); it != regTypes.end())
    return it->second;
  spv::Id id = 0;
  if (auto vector = dyn_cast<VectorType>(type)) {
    id = builder.makeVectorType(scalarType(vector.getElementType(), false),
                                vector.getNumElements());
  } else if (auto matrix = dyn_cast<MatrixType>(type)) {
    unsigned n = matrix.getDimension();
    id = builder.makeMatrixType(builder.makeFloatType(32), n, n);
  } else if (auto array = dyn_cast<ArrayType>(type)) {
    id = builder.makeArrayType(regType(array.getElementType()),
                               uintConstant(uint32_t(array.getSize())), 0);
  } else if (auto structure = dyn_cast<StructType>(type)) {
    std::vector<spv::Id> members;
    for (Type member : structure.getMembers())
      members.push_back(regType(member));
    id = builder.makeStructType(members, structure.getName().str().c_str());
  } else {
    id = scalarType(type, false);
  }
  regTypes[type] = id;
  return id;
}

spv::Id Emitter::storageType(Type type) {
  if (auto it = storageTypes.find(type); it != storageTypes.end())
    return it->second;
  spv::Id id = 0;
  if (auto vector = dyn_cast<VectorType>(type)) {
    id = builder.makeVectorType(scalarType(vector.getElementType(), true),
                                vector.getNumElements());
  } else if (auto matrix = dyn_cast<MatrixType>(type)) {
    VectorType column = matrix.getColumnType();
    int stride = int(getTypeLayout(column)->size);
    id = builder.makeArrayType(storageType(column), storageLength(matrix.getDimension()), stride);
    builder.addDecoration(id, spv::DecorationArrayStride, stride);
  } else if (auto array = dyn_cast<ArrayType>(type)) {
    Type element = array.getElementType();
    int stride = int(getTypeLayout(element)->size);
    id = builder.makeArrayType(storageType(element), storageLength(uint32_t(array.getSize())),
                               stride);
    builder.addDecoration(id, spv::DecorationArrayStride, stride);
  } else if (auto structure = dyn_cast<StructType>(type)) {
    std::vector<spv::Id> members;
    for (Type member : structure.getMembers())
      members.push_back(storageType(member));
    id = builder.makeStructType(members, (structure.getName() + "_storage").str().c_str());
    for (auto [i, offset] : llvm::enumerate(getStructMemberOffsets(type)))
      builder.addMemberDecoration(id, unsigned(i), spv::DecorationOffset, int(offset));
  } else {
    id = scalarType(type, true);
  }
  storageTypes[type] = id;
  return id;
}

bool Emitter::needsConversion(Type type) {
  // Aggregates are distinct types in the two representations (storage
  // arrays have their own length ids, see storageLength) and convert member
  // by member.
  return isa<MatrixType, ArrayType, StructType>(type) || isBool(type);
}

spv::Id Emitter::toStorage(Type type, spv::Id v) {
  if (!needsConversion(type))
    return v;
  if (isBool(type) && !isa<ArrayType, StructType>(type)) {
    Type u8 = IntegerType::get(type.getContext(), 8);
    spv::Id one = builder.makeUint8Constant(1), zero = builder.makeUint8Constant(0);
    if (auto vector = dyn_cast<VectorType>(type)) {
      auto u8v = VectorType::get(vector.getShape(), u8);
      one = splat(u8v, one);
      zero = splat(u8v, zero);
    }
    return builder.createTriOp(spv::OpSelect, storageType(type), v, one, zero);
  }
  return convertAggregate(type, v, /*storing=*/true);
}

spv::Id Emitter::fromStorage(Type type, spv::Id v) {
  if (!needsConversion(type))
    return v;
  if (isBool(type) && !isa<ArrayType, StructType>(type)) {
    Type u8 = IntegerType::get(type.getContext(), 8);
    spv::Id zero = builder.makeUint8Constant(0);
    if (auto vector = dyn_cast<VectorType>(type))
      zero = splat(VectorType::get(vector.getShape(), u8), zero);
    return builder.createBinOp(spv::OpINotEqual, regType(type), v, zero);
  }
  return convertAggregate(type, v, /*storing=*/false);
}

spv::Id Emitter::convertAggregate(Type type, spv::Id v, bool storing) {
  // Members as they are in `v`, and converted to the other form.
  auto memberType = [&](Type t) { return storing ? regType(t) : storageType(t); };
  auto convert = [&](Type t, spv::Id member) {
    return storing ? toStorage(t, member) : fromStorage(t, member);
  };
  std::vector<spv::Id> parts;
  if (auto matrix = dyn_cast<MatrixType>(type)) {
    // Float columns have one form.
    for (unsigned c = 0; c < matrix.getDimension(); ++c)
      parts.push_back(
          builder.createCompositeExtract(v, memberType(matrix.getColumnType()), c));
  } else if (auto array = dyn_cast<ArrayType>(type)) {
    Type element = array.getElementType();
    for (uint64_t i = 0; i < array.getSize(); ++i)
      parts.push_back(convert(
          element, builder.createCompositeExtract(v, memberType(element), unsigned(i))));
  } else {
    auto structure = cast<StructType>(type);
    for (auto [i, member] : llvm::enumerate(structure.getMembers()))
      parts.push_back(convert(
          member, builder.createCompositeExtract(v, memberType(member), unsigned(i))));
  }
  return builder.createCompositeConstruct(storing ? storageType(type) : regType(type), parts);
}

// ---------------------------------------------------------------------------
// Constants
// ---------------------------------------------------------------------------

spv::Id Emitter::splat(Type vectorType, spv::Id scalar) {
  std::vector<spv::Id> parts(lanes(vectorType), scalar);
  bool constant = builder.isConstant(scalar);
  if (constant)
    return builder.makeCompositeConstant(regType(vectorType), parts);
  return builder.createCompositeConstruct(regType(vectorType), parts);
}

spv::Id Emitter::scalarConstant(Type type, Attribute attr) {
  if (type.isInteger(1))
    return builder.makeBoolConstant(cast<IntegerAttr>(attr).getValue().getBoolValue());
  if (auto f = dyn_cast<FloatAttr>(attr)) {
    unsigned width = type.getIntOrFloatBitWidth();
    noteScalar(type, false);
    if (width == 64)
      return builder.makeDoubleConstant(f.getValueAsDouble());
    if (width == 16)
      return builder.makeFloat16Constant(float(f.getValueAsDouble()));
    return builder.makeFloatConstant(f.getValue().convertToFloat());
  }
  uint64_t v = cast<IntegerAttr>(attr).getValue().getZExtValue();
  noteScalar(type, false);
  switch (type.getIntOrFloatBitWidth()) {
  case 8:
    return builder.makeUint8Constant(unsigned(v & 0xff));
  case 16:
    return builder.makeUint16Constant(unsigned(v & 0xffff));
  case 64:
    return builder.makeUint64Constant(v);
  default:
    return builder.makeUintConstant(uint32_t(v));
  }
}

spv::Id Emitter::constantLike(Type type, double floatValue, uint64_t intValue) {
  Type element = elementOf(type);
  Attribute attr;
  if (isa<FloatType>(element))
    attr = FloatAttr::get(element, floatValue);
  else
    attr = IntegerAttr::get(element, APInt(element.getIntOrFloatBitWidth(), intValue));
  spv::Id scalar = scalarConstant(element, attr);
  return isa<VectorType>(type) ? splat(type, scalar) : scalar;
}

// ---------------------------------------------------------------------------
// Functions
// ---------------------------------------------------------------------------

spv::Id Emitter::builtinVar(spv::BuiltIn builtin, const char *name) {
  auto it = builtins.find(builtin);
  spv::Id var = 0;
  if (it == builtins.end()) {
    spv::Id type = builder.makeVectorType(builder.makeUintType(32), 3);
    var = builder.createVariable(spv::NoPrecision, spv::StorageClassInput, type, name);
    builder.addDecoration(var, spv::DecorationBuiltIn, int(builtin));
    builtins[builtin] = var;
  } else {
    var = it->second;
  }
  kernel->interface.insert(var);
  return var;
}

LogicalResult Emitter::emitKernel(KernelOp op, KernelInfo &info) {
  KernelState kernelState;
  kernelState.kernel = op;
  kernel = &kernelState;
  info.name = op.getSymName().str();
  info.dimension = op.getDimension();
  for (auto [i, extent] : llvm::enumerate(op.getBlockSize()))
    if (i < 3)
      info.blockSize[i] = uint32_t(extent);
  kernelState.blockSize = info.blockSize;
  llvm::DenseMap<Operation *, bool> memo;
  info.usesBarrier = usesBarrier(op, module, memo);

  spv::Id uint = builder.makeUintType(32);
  spv::Id uvec2 = builder.makeVectorType(uint, 2), uvec4 = builder.makeVectorType(uint, 4);

  // The argument buffer: one member per argument, at its offset.
  Block &entry = op.getBody().front();
  std::vector<spv::Id> members;
  uint64_t offset = 0;
  for (BlockArgument argument : entry.getArguments()) {
    Type type = argument.getType();
    ArgumentInfo &arg = info.arguments.emplace_back();
    uint64_t size = 0, alignment = 1;
    if (auto buffer = dyn_cast<BufferType>(type)) {
      arg.kind = ArgumentInfo::Kind::Buffer;
      arg.elementStride = getTypeLayout(buffer.getElementType())->size;
      members.push_back(uvec2);
      size = alignment = 8;
    } else if (auto image = dyn_cast<ImageType>(type)) {
      arg.kind = ArgumentInfo::Kind::Image;
      arg.pixelKind = unsigned(image.getPixelKind());
      members.push_back(uvec4);
      size = alignment = 16;
    } else if (auto volume = dyn_cast<VolumeType>(type)) {
      arg.kind = ArgumentInfo::Kind::Volume;
      arg.pixelKind = unsigned(volume.getPixelKind());
      members.push_back(uvec4);
      size = alignment = 16;
    } else if (isa<BindlessType, AccelType>(type)) {
      return op.emitError() << "SPIR-V code generation takes no " << type
                            << " arguments: lower them first (luisa-lower-bindless, "
                               "luisa-lower-ray-queries)";
    } else {
      TypeLayout layout = *getTypeLayout(type);
      arg.size = size = layout.size;
      arg.alignment = alignment = layout.alignment;
      members.push_back(storageType(type));
    }
    offset = (offset + alignment - 1) / alignment * alignment;
    arg.offset = uint32_t(offset);
    offset += size;
  }
  info.argumentBufferSize = uint32_t(std::max<uint64_t>(16, (offset + 15) / 16 * 16));
  if (members.empty())
    members.push_back(uvec4);
  std::string prefix = info.name;
  spv::Id argumentsType = builder.makeStructType(members, (prefix + "_arguments").c_str());
  builder.addDecoration(argumentsType, spv::DecorationBlock);
  for (size_t i = 0; i < info.arguments.size(); ++i) {
    builder.addMemberDecoration(argumentsType, unsigned(i), spv::DecorationOffset,
                                int(info.arguments[i].offset));
    builder.addMemberName(argumentsType, unsigned(i), ("a" + std::to_string(i)).c_str());
  }
  if (info.arguments.empty())
    builder.addMemberDecoration(argumentsType, 0, spv::DecorationOffset, 0);
  spv::Id argumentsVar = builder.createVariable(spv::NoPrecision, spv::StorageClassStorageBuffer,
                                                argumentsType, (prefix + "_args").c_str());
  builder.addDecoration(argumentsVar, spv::DecorationDescriptorSet, 0);
  builder.addDecoration(argumentsVar, spv::DecorationBinding, 0);
  builder.addDecoration(argumentsVar, spv::DecorationNonWritable);
  kernelState.interface.insert(argumentsVar);

  // The dispatch size.
  spv::Id pushType = builder.makeStructType({uvec4}, (prefix + "_push").c_str());
  builder.addDecoration(pushType, spv::DecorationBlock);
  builder.addMemberDecoration(pushType, 0, spv::DecorationOffset, 0);
  builder.addMemberName(pushType, 0, "dispatch_size");
  kernelState.dispatchSizeVar = builder.createVariable(
      spv::NoPrecision, spv::StorageClassPushConstant, pushType, (prefix + "_dispatch").c_str());
  kernelState.interface.insert(kernelState.dispatchSizeVar);

  // Resource variables, one binding each.
  std::vector<Resource> resources(entry.getNumArguments());
  unsigned binding = 1;
  for (auto [i, argument] : llvm::enumerate(entry.getArguments())) {
    Type type = argument.getType();
    if (auto buffer = dyn_cast<BufferType>(type)) {
      Type element = buffer.getElementType();
      auto makeVariable = [&](spv::Id elementType, const char *suffix) {
        spv::Id array = builder.makeRuntimeArray(elementType);
        builder.addDecoration(array, spv::DecorationArrayStride,
                              int(getTypeLayout(element)->size));
        spv::Id block = builder.makeStructType({array}, (prefix + "_buffer" +
                                                         std::to_string(i) + suffix).c_str());
        builder.addDecoration(block, spv::DecorationBlock);
        builder.addMemberDecoration(block, 0, spv::DecorationOffset, 0);
        spv::Id var = builder.createVariable(
            spv::NoPrecision, spv::StorageClassStorageBuffer, block,
            (prefix + "_a" + std::to_string(i) + suffix).c_str());
        builder.addDecoration(var, spv::DecorationDescriptorSet, 0);
        builder.addDecoration(var, spv::DecorationBinding, int(binding));
        kernelState.interface.insert(var);
        return var;
      };
      resources[i].variable = makeVariable(storageType(element), "");
      bool floatAtomics = false;
      for (Operation *user : argument.getUsers())
        if (auto atomic = dyn_cast<AtomicOp>(user))
          floatAtomics |= atomic.getType().isF32();
        else if (auto cas = dyn_cast<AtomicCompareExchangeOp>(user))
          floatAtomics |= cas.getType().isF32();
        else if (isa<CallOp>(user))
          floatAtomics |= element.isF32();
      if (floatAtomics)
        resources[i].uintAlias = makeVariable(builder.makeUintType(32), "_bits");
      resources[i].binding = binding;
      resources[i].argument = unsigned(i);
      info.arguments[i].binding = binding++;
    } else if (isa<ImageType, VolumeType>(type)) {
      bool volume = isa<VolumeType>(type);
      PixelKind kind = volume ? cast<VolumeType>(type).getPixelKind()
                              : cast<ImageType>(type).getPixelKind();
      spv::Id sampled = kind == PixelKind::Float ? builder.makeFloatType(32)
                        : kind == PixelKind::Int ? builder.makeIntType(32)
                                                 : builder.makeUintType(32);
      spv::Id imageType = builder.makeImageType(sampled, volume ? spv::Dim3D : spv::Dim2D,
                                                false, false, false, 2,
                                                spv::ImageFormatUnknown);
      builder.addCapability(spv::CapabilityStorageImageWriteWithoutFormat);
      spv::Id var = builder.createVariable(spv::NoPrecision, spv::StorageClassUniformConstant,
                                           imageType,
                                           (prefix + "_a" + std::to_string(i)).c_str());
      builder.addDecoration(var, spv::DecorationDescriptorSet, 0);
      builder.addDecoration(var, spv::DecorationBinding, int(binding));
      kernelState.interface.insert(var);
      resources[i].variable = var;
      resources[i].binding = binding;
      resources[i].argument = unsigned(i);
      info.arguments[i].binding = binding++;
      // Reads: a sampled image of the texels' raw integers (OpImageFetch
      // needs no format, unlike OpImageRead of a storage image).
      spv::Id rawType = builder.makeImageType(builder.makeUintType(32),
                                              volume ? spv::Dim3D : spv::Dim2D, false, false,
                                              false, 1, spv::ImageFormatUnknown);
      spv::Id raw = builder.createVariable(spv::NoPrecision, spv::StorageClassUniformConstant,
                                           rawType,
                                           (prefix + "_a" + std::to_string(i) + "_raw").c_str());
      builder.addDecoration(raw, spv::DecorationDescriptorSet, 0);
      builder.addDecoration(raw, spv::DecorationBinding, int(binding));
      kernelState.interface.insert(raw);
      resources[i].rawVariable = raw;
      info.arguments[i].rawBinding = binding++;
    }
  }

  // The error record of bounds checks.
  bool hasResources = llvm::any_of(entry.getArguments(), [](BlockArgument a) {
    return isa<BufferType, ImageType, VolumeType>(a.getType());
  });
  if (options.boundsChecks && hasResources) {
    spv::Id array = builder.makeRuntimeArray(builder.makeUintType(32));
    builder.addDecoration(array, spv::DecorationArrayStride, 4);
    spv::Id block = builder.makeStructType({array}, (prefix + "_errors_block").c_str());
    builder.addDecoration(block, spv::DecorationBlock);
    builder.addMemberDecoration(block, 0, spv::DecorationOffset, 0);
    kernelState.errorsVar = builder.createVariable(
        spv::NoPrecision, spv::StorageClassStorageBuffer, block, (prefix + "_errors").c_str());
    builder.addDecoration(kernelState.errorsVar, spv::DecorationDescriptorSet, 0);
    builder.addDecoration(kernelState.errorsVar, spv::DecorationBinding, int(binding));
    kernelState.interface.insert(kernelState.errorsVar);
    info.errorsBinding = binding++;
    spv::Id uint = builder.makeUintType(32);
    kernelState.errorFlag = builder.createVariable(spv::NoPrecision, spv::StorageClassPrivate,
                                                   builder.makeBoolType(), "error_flag",
                                                   builder.makeBoolConstant(false));
    kernelState.interface.insert(kernelState.errorFlag);
    static const char *fieldNames[] = {"error_count", "error_argument", "error_kind",
                                       "error_site",  "error_x",        "error_y",
                                       "error_z",     "error_width",    "error_height",
                                       "error_depth"};
    for (unsigned f = 0; f < 10; ++f) {
      kernelState.errorFields[f] = builder.createVariable(
          spv::NoPrecision, spv::StorageClassPrivate, uint, fieldNames[f], uintConstant(0));
      kernelState.interface.insert(kernelState.errorFields[f]);
    }
  }

  // The entry point.
  spv::Block *entryBlock = nullptr;
  spv::Function *function = builder.makeFunctionEntry(
      spv::NoPrecision, builder.makeVoidType(), info.name.c_str(), {}, {}, {}, &entryBlock);
  states.push_back(std::make_unique<FunctionState>());
  FunctionState &fs = state();
  fs.isKernel = true;
  for (auto [i, argument] : llvm::enumerate(entry.getArguments())) {
    Type type = argument.getType();
    auto member = [&](spv::Id memberType) {
      spv::Id pointer = accessChain(spv::StorageClassStorageBuffer, argumentsVar,
                                                  {uintConstant(uint32_t(i))});
      (void)memberType;
      return builder.createLoad(pointer, spv::NoPrecision);
    };
    if (isa<BufferType>(type)) {
      spv::Id view = member(uvec2);
      resources[i].offset = builder.createCompositeExtract(view, uint, 0);
      resources[i].size = builder.createCompositeExtract(view, uint, 1);
      fs.resources[argument] = resources[i];
    } else if (isa<ImageType, VolumeType>(type)) {
      resources[i].desc = member(uvec4);
      fs.resources[argument] = resources[i];
    } else {
      fs.values[argument] = fromStorage(type, member(storageType(type)));
    }
  }
  if (!info.usesBarrier) {
    // Threads beyond the dispatch size do nothing.
    spv::Id id = loadUvec3(builtinVar(spv::BuiltInGlobalInvocationId, "luisa_dispatch_id"));
    spv::Id size = builder.createLoad(
        accessChain(spv::StorageClassPushConstant, kernelState.dispatchSizeVar,
                                  {uintConstant(0)}),
        spv::NoPrecision);
    size = builder.createRvalueSwizzle(spv::NoPrecision, builder.makeVectorType(uint, 3), size,
                                       {0, 1, 2});
    spv::Id outside = builder.createBinOp(spv::OpUGreaterThanEqual,
                                          builder.makeVectorType(builder.makeBoolType(), 3),
                                          id, size);
    spv::Id any = builder.createUnaryOp(spv::OpAny, builder.makeBoolType(), outside);
    spv::Builder::If guard(any, spv::SelectionControlMaskNone, builder);
    builder.makeReturn(false);
    guard.makeEndIf();
  }
  if (failed(emitBody(entry)))
    return failure();
  if (!terminated()) {
    flushErrors();
    builder.makeReturn(true);
  }
  builder.leaveFunction();
  states.pop_back();

  spv::Instruction *entryPoint =
      builder.addEntryPoint(spv::ExecutionModelGLCompute, function, info.name.c_str());
  for (spv::Id var : kernelState.interface)
    entryPoint->addIdOperand(var);
  builder.addExecutionMode(function, spv::ExecutionModeLocalSize, int(info.blockSize[0]),
                           int(info.blockSize[1]), int(info.blockSize[2]));
  for (SharedOp shared : llvm::make_filter_range(
           llvm::map_range(entry.getOps<SharedOp>(), [](SharedOp s) { return s; }),
           [](SharedOp) { return true; }))
    info.sharedMemoryBytes +=
        getTypeLayout(cast<RefType>(shared.getType()).getPointee())->size;
  kernel = nullptr;
  return success();
}

FailureOr<spv::Function *> Emitter::specialize(CallableOp callable, CallOp call) {
  // The key: kernel, callable, and the variables its resources are bound to.
  std::string key = kernel->kernel.getSymName().str() + "/" + callable.getSymName().str();
  for (Value operand : call.getOperands())
    if (isa<BufferType, ImageType, VolumeType>(operand.getType())) {
      const Resource &r = state().resources[operand];
      key += ":" + std::to_string(r.variable);
    }
  if (auto it = specializations.find(key); it != specializations.end())
    return it->second;

  Block &entry = callable.getBody().front();
  std::vector<spv::Id> parameters;
  spv::Id uint = builder.makeUintType(32);
  for (BlockArgument argument : entry.getArguments()) {
    Type type = argument.getType();
    if (isa<BufferType>(type)) {
      parameters.push_back(uint);
      parameters.push_back(uint);
    } else if (isa<ImageType, VolumeType>(type)) {
      parameters.push_back(builder.makeVectorType(uint, 4));
    } else if (auto ref = dyn_cast<RefType>(type)) {
      parameters.push_back(
          builder.makePointer(spv::StorageClassFunction, regType(ref.getPointee())));
    } else if (isa<BindlessType, AccelType>(type)) {
      return callable.emitError() << "SPIR-V code generation takes no " << type
                                  << " arguments: lower them first (luisa-lower-bindless, "
                                     "luisa-lower-ray-queries)";
    } else {
      parameters.push_back(regType(type));
    }
  }
  auto results = callable.getResultTypes();
  spv::Id returnType = results.empty() ? builder.makeVoidType() : regType(results.front());
  spv::Block *saved = builder.getBuildPoint();
  spv::Block *entryBlock = nullptr;
  std::vector<std::vector<spv::Decoration>> precisions(parameters.size());
  std::string name = callable.getSymName().str();
  // Parameter names, for the disassembly.
  std::vector<std::string> parameterNames;
  for (size_t i = 0; i < parameters.size(); ++i)
    parameterNames.push_back("p" + std::to_string(i));
  std::vector<const char *> names;
  for (const std::string &n : parameterNames)
    names.push_back(n.c_str());
  spv::Function *function = builder.makeFunctionEntry(
      spv::NoPrecision, returnType, name.c_str(), parameters, names, precisions, &entryBlock);
  specializations[key] = function;

  auto fs = std::make_unique<FunctionState>();
  fs->returnType = results.empty() ? 0 : returnType;
  unsigned p = 0;
  for (auto [i, argument] : llvm::enumerate(entry.getArguments())) {
    Type type = argument.getType();
    if (isa<BufferType>(type)) {
      Resource r = state().resources[call.getOperand(i)];
      r.offset = function->getParamId(p++);
      r.size = function->getParamId(p++);
      fs->resources[argument] = r;
    } else if (isa<ImageType, VolumeType>(type)) {
      Resource r = state().resources[call.getOperand(i)];
      r.desc = function->getParamId(p++);
      fs->resources[argument] = r;
    } else if (isa<RefType>(type)) {
      fs->refs[argument] = {function->getParamId(p++), spv::StorageClassFunction, true};
    } else {
      fs->values[argument] = function->getParamId(p++);
    }
  }
  states.push_back(std::move(fs));
  LogicalResult result = emitBody(entry);
  if (succeeded(result) && !terminated()) {
    if (results.empty())
      builder.makeReturn(true);
    else
      builder.makeStatementTerminator(spv::OpUnreachable, "end");
  }
  builder.leaveFunction();
  states.pop_back();
  builder.setBuildPoint(saved);
  if (failed(result))
    return failure();
  return function;
}

LogicalResult Emitter::emitBody(Block &block) {
  for (Operation &op : block) {
    if (terminated())
      break; // the rest of the region is dead after an exit
    if (failed(emitOp(op)))
      return failure();
  }
  return success();
}

LogicalResult Emitter::emitOp(Operation &op) {
  Dialect *dialect = op.getDialect();
  if (isa_and_nonnull<arith::ArithDialect>(dialect))
    return emitArith(op);
  if (isa_and_nonnull<math::MathDialect>(dialect))
    return emitMath(op);
  if (isa_and_nonnull<vector::VectorDialect>(dialect))
    return emitVector(op);
  if (isa_and_nonnull<LuisaDialect>(dialect))
    return emitLuisa(op);
  return op.emitError() << "SPIR-V code generation does not support '" << op.getName() << "'";
}

// ---------------------------------------------------------------------------
// arith
// ---------------------------------------------------------------------------

LogicalResult Emitter::emitArith(Operation &op) {
  auto operand = [&](unsigned i) { return value(op.getOperand(i)); };
  auto result = [&]() { return op.getResult(0); };
  auto resultType = [&]() { return regType(op.getResult(0).getType()); };
  auto binary = [&](spv::Op code) {
    define(result(), precise(builder.createBinOp(code, resultType(), operand(0), operand(1))));
    return success();
  };
  auto extended = [&](int instruction) {
    define(result(), glsl(instruction, result().getType(), {operand(0), operand(1)}));
    return success();
  };
  auto boolType = [&](Type like) {
    spv::Id b = builder.makeBoolType();
    return isa<VectorType>(like) ? builder.makeVectorType(b, int(lanes(like))) : b;
  };
  auto minimumMaximum = [&](bool isMin) {
    // NaN if either is NaN; -0 < +0; otherwise the smaller (larger).
    Type t = result().getType();
    spv::Id a = operand(0), b = operand(1), bt = boolType(t), rt = resultType();
    Type bitsType = IntegerType::get(t.getContext(), bits(t));
    if (auto v = dyn_cast<VectorType>(t))
      bitsType = VectorType::get(v.getShape(), bitsType);
    spv::Id ut = regType(bitsType);
    spv::Id lt = builder.createBinOp(isMin ? spv::OpFOrdLessThan : spv::OpFOrdGreaterThan,
                                     bt, a, b);
    spv::Id gt = builder.createBinOp(isMin ? spv::OpFOrdGreaterThan : spv::OpFOrdLessThan,
                                     bt, a, b);
    spv::Id eq = builder.createBinOp(spv::OpFOrdEqual, bt, a, b);
    spv::Id ab = builder.createUnaryOp(spv::OpBitcast, ut, a);
    spv::Id bb = builder.createUnaryOp(spv::OpBitcast, ut, b);
    spv::Id tie = builder.createUnaryOp(
        spv::OpBitcast, rt,
        builder.createBinOp(isMin ? spv::OpBitwiseOr : spv::OpBitwiseAnd, ut, ab, bb));
    spv::Id nan = builder.createBinOp(spv::OpFAdd, rt, a, b);
    spv::Id r = builder.createTriOp(spv::OpSelect, rt, eq, tie, nan);
    r = builder.createTriOp(spv::OpSelect, rt, gt, b, r);
    r = builder.createTriOp(spv::OpSelect, rt, lt, a, r);
    define(result(), r);
    return success();
  };
  auto zeroOne = [&](Type t, bool minusOne) {
    return std::make_pair(constantLike(t, 0, 0), constantLike(t, minusOne ? -1 : 1,
                                                                 minusOne ? ~uint64_t{0} : 1));
  };

  return llvm::TypeSwitch<Operation *, LogicalResult>(&op)
      .Case([&](arith::ConstantOp c) -> LogicalResult {
        Type t = c.getType();
        if (auto dense = dyn_cast<DenseElementsAttr>(c.getValue())) {
          std::vector<spv::Id> parts;
          for (Attribute element : dense.getValues<Attribute>())
            parts.push_back(scalarConstant(elementOf(t), element));
          define(c.getResult(), builder.makeCompositeConstant(regType(t), parts));
          return success();
        }
        define(c.getResult(), scalarConstant(t, c.getValue()));
        return success();
      })
      .Case([&](arith::AddIOp) { return binary(spv::OpIAdd); })
      .Case([&](arith::SubIOp) { return binary(spv::OpISub); })
      .Case([&](arith::MulIOp) { return binary(spv::OpIMul); })
      .Case([&](arith::DivUIOp) { return binary(spv::OpUDiv); })
      .Case([&](arith::RemUIOp) { return binary(spv::OpUMod); })
      .Case([&](arith::DivSIOp) { return binary(spv::OpSDiv); })
      .Case([&](arith::RemSIOp) { return binary(spv::OpSRem); })
      .Case([&](arith::AndIOp a) {
        return binary(isBool(a.getType()) ? spv::OpLogicalAnd : spv::OpBitwiseAnd);
      })
      .Case([&](arith::OrIOp o) {
        return binary(isBool(o.getType()) ? spv::OpLogicalOr : spv::OpBitwiseOr);
      })
      .Case([&](arith::XOrIOp x) {
        return binary(isBool(x.getType()) ? spv::OpLogicalNotEqual : spv::OpBitwiseXor);
      })
      .Case([&](arith::ShLIOp) { return binary(spv::OpShiftLeftLogical); })
      .Case([&](arith::ShRUIOp) { return binary(spv::OpShiftRightLogical); })
      .Case([&](arith::ShRSIOp) { return binary(spv::OpShiftRightArithmetic); })
      .Case([&](arith::MinSIOp) { return extended(GLSLstd450SMin); })
      .Case([&](arith::MaxSIOp) { return extended(GLSLstd450SMax); })
      .Case([&](arith::MinUIOp) { return extended(GLSLstd450UMin); })
      .Case([&](arith::MaxUIOp) { return extended(GLSLstd450UMax); })
      .Case([&](arith::AddFOp) { return binary(spv::OpFAdd); })
      .Case([&](arith::SubFOp) { return binary(spv::OpFSub); })
      .Case([&](arith::MulFOp) { return binary(spv::OpFMul); })
      .Case([&](arith::DivFOp) { return binary(spv::OpFDiv); })
      .Case([&](arith::RemFOp r) -> LogicalResult {
        if (!elementOf(r.getType()).isF32() || !preciseMath())
          return binary(spv::OpFRem);
        define(r.getResult(), exactFmod(r.getType(), operand(0), operand(1)));
        return success();
      })
      .Case([&](arith::MinNumFOp) { return extended(GLSLstd450NMin); })
      .Case([&](arith::MaxNumFOp) { return extended(GLSLstd450NMax); })
      .Case([&](arith::MinimumFOp) { return minimumMaximum(true); })
      .Case([&](arith::MaximumFOp) { return minimumMaximum(false); })
      .Case([&](arith::NegFOp) {
        define(result(), precise(builder.createUnaryOp(spv::OpFNegate, resultType(), operand(0))));
        return success();
      })
      .Case([&](arith::CmpIOp c) {
        using P = arith::CmpIPredicate;
        spv::Op code = spv::OpIEqual;
        switch (c.getPredicate()) {
        case P::eq: code = isBool(c.getLhs().getType()) ? spv::OpLogicalEqual : spv::OpIEqual; break;
        case P::ne: code = isBool(c.getLhs().getType()) ? spv::OpLogicalNotEqual : spv::OpINotEqual; break;
        case P::slt: code = spv::OpSLessThan; break;
        case P::sle: code = spv::OpSLessThanEqual; break;
        case P::sgt: code = spv::OpSGreaterThan; break;
        case P::sge: code = spv::OpSGreaterThanEqual; break;
        case P::ult: code = spv::OpULessThan; break;
        case P::ule: code = spv::OpULessThanEqual; break;
        case P::ugt: code = spv::OpUGreaterThan; break;
        case P::uge: code = spv::OpUGreaterThanEqual; break;
        }
        return binary(code);
      })
      .Case([&](arith::CmpFOp c) -> LogicalResult {
        using P = arith::CmpFPredicate;
        Type t = c.getLhs().getType();
        spv::Id bt = boolType(t);
        auto isnan = [&](spv::Id v) { return builder.createUnaryOp(spv::OpIsNan, bt, v); };
        switch (c.getPredicate()) {
        case P::OEQ: return binary(spv::OpFOrdEqual);
        case P::ONE: return binary(spv::OpFOrdNotEqual);
        case P::OLT: return binary(spv::OpFOrdLessThan);
        case P::OLE: return binary(spv::OpFOrdLessThanEqual);
        case P::OGT: return binary(spv::OpFOrdGreaterThan);
        case P::OGE: return binary(spv::OpFOrdGreaterThanEqual);
        case P::UEQ: return binary(spv::OpFUnordEqual);
        case P::UNE: return binary(spv::OpFUnordNotEqual);
        case P::ULT: return binary(spv::OpFUnordLessThan);
        case P::ULE: return binary(spv::OpFUnordLessThanEqual);
        case P::UGT: return binary(spv::OpFUnordGreaterThan);
        case P::UGE: return binary(spv::OpFUnordGreaterThanEqual);
        case P::UNO:
          define(c.getResult(), builder.createBinOp(spv::OpLogicalOr, bt, isnan(operand(0)),
                                                    isnan(operand(1))));
          return success();
        case P::ORD: {
          spv::Id either = builder.createBinOp(spv::OpLogicalOr, bt, isnan(operand(0)),
                                               isnan(operand(1)));
          define(c.getResult(), builder.createUnaryOp(spv::OpLogicalNot, bt, either));
          return success();
        }
        case P::AlwaysTrue:
        case P::AlwaysFalse: {
          spv::Id b = builder.makeBoolConstant(c.getPredicate() == P::AlwaysTrue);
          define(c.getResult(), isa<VectorType>(t) ? splat(c.getType(), b) : b);
          return success();
        }
        }
        return failure();
      })
      .Case([&](arith::SelectOp s) {
        define(s.getResult(), builder.createTriOp(spv::OpSelect, resultType(), operand(0),
                                                  operand(1), operand(2)));
        return success();
      })
      .Case([&](arith::ExtUIOp e) {
        Type from = e.getIn().getType(), to = e.getType();
        if (isBool(from)) {
          auto [zero, one] = zeroOne(to, false);
          define(e.getResult(), builder.createTriOp(spv::OpSelect, resultType(), operand(0), one, zero));
        } else {
          define(e.getResult(), builder.createUnaryOp(spv::OpUConvert, resultType(), operand(0)));
        }
        return success();
      })
      .Case([&](arith::ExtSIOp e) {
        Type from = e.getIn().getType(), to = e.getType();
        if (isBool(from)) {
          auto [zero, minusOne] = zeroOne(to, true);
          define(e.getResult(), builder.createTriOp(spv::OpSelect, resultType(), operand(0),
                                                    minusOne, zero));
        } else {
          define(e.getResult(), builder.createUnaryOp(spv::OpSConvert, resultType(), operand(0)));
        }
        return success();
      })
      .Case([&](arith::TruncIOp t) {
        Type from = t.getIn().getType(), to = t.getType();
        if (isBool(to)) {
          auto [zero, one] = zeroOne(from, false);
          spv::Id low = builder.createBinOp(spv::OpBitwiseAnd, regType(from), operand(0), one);
          define(t.getResult(), builder.createBinOp(spv::OpINotEqual, resultType(), low, zero));
        } else {
          define(t.getResult(), builder.createUnaryOp(spv::OpUConvert, resultType(), operand(0)));
        }
        return success();
      })
      .Case([&](arith::UIToFPOp c) {
        Type from = c.getIn().getType();
        spv::Id v = operand(0);
        if (isBool(from)) {
          auto [zero, one] = zeroOne(c.getType(), false);
          define(c.getResult(), builder.createTriOp(spv::OpSelect, resultType(), v, one, zero));
          return success();
        }
        define(c.getResult(), builder.createUnaryOp(spv::OpConvertUToF, resultType(), v));
        return success();
      })
      .Case([&](arith::SIToFPOp c) {
        Type from = c.getIn().getType();
        if (isBool(from)) {
          auto [zero, minusOne] = zeroOne(c.getType(), true);
          define(c.getResult(), builder.createTriOp(spv::OpSelect, resultType(), operand(0),
                                                    minusOne, zero));
          return success();
        }
        define(c.getResult(), builder.createUnaryOp(spv::OpConvertSToF, resultType(), operand(0)));
        return success();
      })
      .Case([&](arith::FPToUIOp) {
        define(result(), builder.createUnaryOp(spv::OpConvertFToU, resultType(), operand(0)));
        return success();
      })
      .Case([&](arith::FPToSIOp) {
        define(result(), builder.createUnaryOp(spv::OpConvertFToS, resultType(), operand(0)));
        return success();
      })
      .Case([&](arith::ExtFOp) {
        define(result(), builder.createUnaryOp(spv::OpFConvert, resultType(), operand(0)));
        return success();
      })
      .Case([&](arith::TruncFOp) {
        define(result(), builder.createUnaryOp(spv::OpFConvert, resultType(), operand(0)));
        return success();
      })
      .Case([&](arith::BitcastOp) {
        define(result(), builder.createUnaryOp(spv::OpBitcast, resultType(), operand(0)));
        return success();
      })
      .Default([&](Operation *o) {
        return o->emitError() << "SPIR-V code generation does not support '" << o->getName()
                              << "'";
      });
}


// ---------------------------------------------------------------------------
// Exact fmod
// ---------------------------------------------------------------------------

spv::Id Emitter::exactFmod(Type type, spv::Id x, spv::Id y) {
  spv::Function *function = fmodFunction();
  auto vector = dyn_cast<VectorType>(type);
  if (!vector)
    return builder.createFunctionCall(function, {x, y});
  spv::Id f32 = builder.makeFloatType(32);
  std::vector<spv::Id> lanesOut;
  for (unsigned i = 0; i < unsigned(vector.getNumElements()); ++i)
    lanesOut.push_back(builder.createFunctionCall(
        function, {builder.createCompositeExtract(x, f32, i),
                   builder.createCompositeExtract(y, f32, i)}));
  return builder.createCompositeConstruct(regType(type), lanesOut);
}

/// float luisa_fmod(float x, float y): the remainder x - n*y for the n that
/// truncates x/y, exactly, as C's fmodf (OpFRem is computed as
/// x - y*trunc(x/y) by some drivers, which is neither exact nor right for
/// infinite y). The significands are integers (denormals included), so
/// |x| mod |y| is mx * 2^(ex-ey) mod my, reduced 32 bits of the exponent
/// difference at a time in 64-bit integers; the result r * 2^(ey-150) is
/// exact, and takes x's sign.
spv::Function *Emitter::fmodFunction() {
  if (fmodHelper)
    return fmodHelper;
  builder.addCapability(spv::CapabilityInt64);
  capabilities.insert("Int64");
  spv::Block *saved = builder.getBuildPoint();
  spv::Id f32 = builder.makeFloatType(32), u32 = builder.makeUintType(32),
          u64 = builder.makeUintType(64), i32 = builder.makeIntType(32),
          bt = builder.makeBoolType();
  spv::Block *entry = nullptr;
  std::vector<std::vector<spv::Decoration>> precisions(2);
  fmodHelper = builder.makeFunctionEntry(spv::NoPrecision, f32, "luisa_fmod", {f32, f32},
                                         {"x", "y"}, precisions, &entry);
  spv::Id x = fmodHelper->getParamId(0), y = fmodHelper->getParamId(1);
  auto c = [&](uint32_t v) { return builder.makeUintConstant(v); };
  auto bin = [&](spv::Op op, spv::Id t, spv::Id a, spv::Id b) {
    return builder.createBinOp(op, t, a, b);
  };
  spv::Id bx = builder.createUnaryOp(spv::OpBitcast, u32, x);
  spv::Id by = builder.createUnaryOp(spv::OpBitcast, u32, y);
  spv::Id ax = bin(spv::OpBitwiseAnd, u32, bx, c(0x7fffffffu));
  spv::Id ay = bin(spv::OpBitwiseAnd, u32, by, c(0x7fffffffu));
  spv::Id sign = bin(spv::OpBitwiseAnd, u32, bx, c(0x80000000u));
  // NaN for a NaN operand, an infinite x or a zero y; x itself when |x| <
  // |y| (y infinite included).
  spv::Id nanCase = bin(spv::OpLogicalOr, bt,
                        bin(spv::OpUGreaterThanEqual, bt, ax, c(0x7f800000u)),
                        bin(spv::OpLogicalOr, bt, bin(spv::OpUGreaterThan, bt, ay, c(0x7f800000u)),
                            bin(spv::OpIEqual, bt, ay, c(0))));
  spv::Id small = bin(spv::OpULessThan, bt, ax, ay);
  spv::Id resultVar = builder.createVariable(spv::NoPrecision, spv::StorageClassFunction, f32, "r");
  {
    spv::Builder::If special(bin(spv::OpLogicalOr, bt, nanCase, small),
                             spv::SelectionControlMaskNone, builder);
    spv::Id nan = builder.makeFloatConstant(std::numeric_limits<float>::quiet_NaN());
    builder.createStore(builder.createTriOp(spv::OpSelect, f32, nanCase, nan, x), resultVar);
    special.makeBeginElse();
    auto split = [&](spv::Id a, spv::Id &mantissa, spv::Id &exponent) {
      spv::Id e = bin(spv::OpShiftRightLogical, u32, a, c(23));
      spv::Id m = bin(spv::OpBitwiseAnd, u32, a, c(0x7fffffu));
      spv::Id normal = bin(spv::OpINotEqual, bt, e, c(0));
      mantissa = builder.createTriOp(spv::OpSelect, u32, normal,
                                     bin(spv::OpBitwiseOr, u32, m, c(0x800000u)), m);
      exponent = builder.createTriOp(spv::OpSelect, u32, normal, e, c(1));
    };
    spv::Id mx, ex, my, ey;
    split(ax, mx, ex);
    split(ay, my, ey);
    spv::Id my64 = builder.createUnaryOp(spv::OpUConvert, u64, my);
    spv::Id r = builder.createVariable(spv::NoPrecision, spv::StorageClassFunction, u64, "rem");
    spv::Id d = builder.createVariable(spv::NoPrecision, spv::StorageClassFunction, u32, "shift");
    builder.createStore(bin(spv::OpUMod, u64, builder.createUnaryOp(spv::OpUConvert, u64, mx), my64), r);
    builder.createStore(bin(spv::OpISub, u32, ex, ey), d);
    spv::Builder::LoopBlocks &loop = builder.makeNewLoop();
    builder.createBranch(&loop.head);
    builder.setBuildPoint(&loop.head);
    builder.createLoopMerge(&loop.merge, &loop.continue_target, spv::LoopControlMaskNone, {});
    spv::Block &test = builder.makeNewBlock();
    builder.createBranch(&test);
    builder.setBuildPoint(&test);
    spv::Id left = builder.createLoad(d, spv::NoPrecision);
    builder.createConditionalBranch(bin(spv::OpUGreaterThan, bt, left, c(0)), &loop.body, &loop.merge);
    builder.setBuildPoint(&loop.body);
    spv::Id step = builder.createBuiltinCall(u32, glslImport, GLSLstd450UMin, {left, c(32)});
    spv::Id shifted = bin(spv::OpShiftLeftLogical, u64, builder.createLoad(r, spv::NoPrecision),
                          builder.createUnaryOp(spv::OpUConvert, u64, step));
    builder.createStore(bin(spv::OpUMod, u64, shifted, my64), r);
    builder.createStore(bin(spv::OpISub, u32, left, step), d);
    builder.createBranch(&loop.continue_target);
    builder.setBuildPoint(&loop.continue_target);
    builder.createBranch(&loop.head);
    builder.closeLoop();
    builder.setBuildPoint(&loop.merge);
    spv::Id rem = builder.createUnaryOp(spv::OpUConvert, u32, builder.createLoad(r, spv::NoPrecision));
    spv::Id magnitude = builder.createBuiltinCall(
        f32, glslImport, GLSLstd450Ldexp,
        {builder.createUnaryOp(spv::OpConvertUToF, f32, rem),
         builder.createUnaryOp(spv::OpBitcast, i32, bin(spv::OpISub, u32, ey, c(150)))});
    spv::Id bits = bin(spv::OpBitwiseOr, u32, builder.createUnaryOp(spv::OpBitcast, u32, magnitude), sign);
    builder.createStore(builder.createUnaryOp(spv::OpBitcast, f32, bits), resultVar);
    special.makeEndIf();
  }
  builder.makeReturn(false, builder.createLoad(resultVar, spv::NoPrecision));
  builder.leaveFunction();
  builder.setBuildPoint(saved);
  return fmodHelper;
}

spv::Id Emitter::exactFma(Type type, spv::Id a, spv::Id b, spv::Id c) {
  builder.addCapability(spv::CapabilityFloat64);
  builder.addCapability(spv::CapabilityInt64);
  capabilities.insert("Float64");
  capabilities.insert("Int64");
  int n = int(lanes(type));
  auto shaped = [&](spv::Id scalar) { return n == 1 ? scalar : builder.makeVectorType(scalar, n); };
  auto constant = [&](spv::Id scalarConstant) {
    return n == 1 ? scalarConstant
                  : builder.makeCompositeConstant(shaped(builder.getTypeId(scalarConstant)),
                                                  std::vector<spv::Id>(n, scalarConstant));
  };
  spv::Id f64 = shaped(builder.makeFloatType(64)), u64 = shaped(builder.makeUintType(64)),
          bt = shaped(builder.makeBoolType());
  auto exact = [&](spv::Op op, spv::Id x, spv::Id y) {
    spv::Id r = builder.createBinOp(op, f64, x, y);
    builder.addDecoration(r, spv::DecorationNoContraction);
    return r;
  };
  spv::Id ad = builder.createUnaryOp(spv::OpFConvert, f64, a);
  spv::Id bd = builder.createUnaryOp(spv::OpFConvert, f64, b);
  spv::Id cd = builder.createUnaryOp(spv::OpFConvert, f64, c);
  spv::Id p = exact(spv::OpFMul, ad, bd); // exact: 24 x 24 bits
  spv::Id sum = exact(spv::OpFAdd, p, cd);
  // TwoSum: the rounding error of sum.
  spv::Id bv = exact(spv::OpFSub, sum, p);
  spv::Id err = exact(spv::OpFAdd, exact(spv::OpFSub, p, exact(spv::OpFSub, sum, bv)),
                      exact(spv::OpFSub, cd, bv));
  // Round to odd: an inexact, even sum moves one unit towards the exact
  // value, so that the conversion to f32 rounds once.
  spv::Id bits = builder.createUnaryOp(spv::OpBitcast, u64, sum);
  spv::Id zero64 = constant(builder.makeUint64Constant(0)), one64 = constant(builder.makeUint64Constant(1));
  spv::Id even = builder.createBinOp(spv::OpIEqual, bt,
                                     builder.createBinOp(spv::OpBitwiseAnd, u64, bits, one64), zero64);
  spv::Id fzero = constant(builder.makeDoubleConstant(0.0));
  spv::Id inexact = builder.createBinOp(spv::OpFOrdNotEqual, bt, err, fzero);
  spv::Id outward = builder.createBinOp(
      spv::OpLogicalEqual, bt, builder.createBinOp(spv::OpFOrdGreaterThan, bt, err, fzero),
      builder.createBinOp(spv::OpFOrdGreaterThan, bt, sum, fzero));
  spv::Id nudged = builder.createTriOp(spv::OpSelect, u64, outward,
                                       builder.createBinOp(spv::OpIAdd, u64, bits, one64),
                                       builder.createBinOp(spv::OpISub, u64, bits, one64));
  spv::Id fix = builder.createBinOp(spv::OpLogicalAnd, bt, inexact, even);
  spv::Id odd = builder.createUnaryOp(spv::OpBitcast, f64,
                                      builder.createTriOp(spv::OpSelect, u64, fix, nudged, bits));
  return builder.createUnaryOp(spv::OpFConvert, regType(type), odd);
}

// ---------------------------------------------------------------------------
// math
// ---------------------------------------------------------------------------

LogicalResult Emitter::emitMath(Operation &op) {
  Type t = op.getResult(0).getType();
  spv::Id rt = regType(t);
  auto args = [&]() {
    std::vector<spv::Id> a;
    for (Value v : op.getOperands())
      a.push_back(value(v));
    return a;
  };
  auto call = [&](int instruction) {
    define(op.getResult(0), glsl(instruction, t, args()));
    return success();
  };
  auto x = [&]() { return value(op.getOperand(0)); };
  auto one = [&]() { return constantLike(t, 1.0, 1); };
  /// Integer bit queries are 32-bit in Vulkan: other widths go through
  /// 32-bit halves or extensions.
  auto bitQuery = [&](auto emit32) -> LogicalResult {
    unsigned width = bits(t);
    if (isa<VectorType>(t) && width != 32)
      return op.emitError("SPIR-V code generation supports bit counts of vectors of 32-bit integers only");
    if (width == 32) {
      define(op.getResult(0), emit32(x(), regType(t)));
      return success();
    }
    Type u32 = IntegerType::get(t.getContext(), 32);
    spv::Id ut = regType(u32);
    if (width < 32) {
      spv::Id wide = builder.createUnaryOp(spv::OpUConvert, ut, x());
      define(op.getResult(0), builder.createUnaryOp(spv::OpUConvert, rt, emit32(wide, ut, width)));
      return success();
    }
    // 64-bit: from the two halves.
    spv::Id low = builder.createUnaryOp(spv::OpUConvert, ut, x());
    spv::Id high = builder.createUnaryOp(
        spv::OpUConvert, ut,
        builder.createBinOp(spv::OpShiftRightLogical, rt, x(), builder.makeUint64Constant(32)));
    define(op.getResult(0), emit32(low, ut, 64, high));
    return success();
  };
  spv::Id u32 = builder.makeUintType(32);
  auto c32 = [&](uint32_t v) { return builder.makeUintConstant(v); };
  // Without fast math, the f32 transcendental functions come from the
  // precise library (see "Precise math").
  if (preciseMath() && elementOf(t).isF32()) {
    StringRef precise = llvm::TypeSwitch<Operation *, StringRef>(&op)
                            .Case([](math::SinOp) { return "sin"; })
                            .Case([](math::CosOp) { return "cos"; })
                            .Case([](math::TanOp) { return "tan"; })
                            .Case([](math::AsinOp) { return "asin"; })
                            .Case([](math::AcosOp) { return "acos"; })
                            .Case([](math::AtanOp) { return "atan"; })
                            .Case([](math::Atan2Op) { return "atan2"; })
                            .Case([](math::SinhOp) { return "sinh"; })
                            .Case([](math::CoshOp) { return "cosh"; })
                            .Case([](math::TanhOp) { return "tanh"; })
                            .Case([](math::AsinhOp) { return "asinh"; })
                            .Case([](math::AcoshOp) { return "acosh"; })
                            .Case([](math::AtanhOp) { return "atanh"; })
                            .Case([](math::ExpOp) { return "exp"; })
                            .Case([](math::Exp2Op) { return "exp2"; })
                            .Case([](math::ExpM1Op) { return "expm1"; })
                            .Case([](math::LogOp) { return "log"; })
                            .Case([](math::Log2Op) { return "log2"; })
                            .Case([](math::Log10Op) { return "log10"; })
                            .Case([](math::Log1pOp) { return "log1p"; })
                            .Case([](math::PowFOp) { return "pow"; })
                            .Case([](math::CbrtOp) { return "cbrt"; })
                            .Default([](Operation *) { return StringRef(); });
    if (!precise.empty()) {
      define(op.getResult(0), perLane(t, preciseFunction(precise), args()));
      return success();
    }
  }
  return llvm::TypeSwitch<Operation *, LogicalResult>(&op)
      .Case([&](math::SinOp) { return call(GLSLstd450Sin); })
      .Case([&](math::CosOp) { return call(GLSLstd450Cos); })
      .Case([&](math::TanOp) { return call(GLSLstd450Tan); })
      .Case([&](math::AsinOp) { return call(GLSLstd450Asin); })
      .Case([&](math::AcosOp) { return call(GLSLstd450Acos); })
      .Case([&](math::AtanOp) { return call(GLSLstd450Atan); })
      .Case([&](math::Atan2Op) { return call(GLSLstd450Atan2); })
      .Case([&](math::SinhOp) { return call(GLSLstd450Sinh); })
      .Case([&](math::CoshOp) { return call(GLSLstd450Cosh); })
      .Case([&](math::TanhOp) { return call(GLSLstd450Tanh); })
      .Case([&](math::AsinhOp) { return call(GLSLstd450Asinh); })
      .Case([&](math::AcoshOp) { return call(GLSLstd450Acosh); })
      .Case([&](math::AtanhOp) { return call(GLSLstd450Atanh); })
      .Case([&](math::ExpOp) { return call(GLSLstd450Exp); })
      .Case([&](math::Exp2Op) { return call(GLSLstd450Exp2); })
      .Case([&](math::LogOp) { return call(GLSLstd450Log); })
      .Case([&](math::Log2Op) { return call(GLSLstd450Log2); })
      .Case([&](math::PowFOp) { return call(GLSLstd450Pow); })
      .Case([&](math::SqrtOp) { return call(GLSLstd450Sqrt); })
      .Case([&](math::RsqrtOp) { return call(GLSLstd450InverseSqrt); })
      .Case([&](math::FloorOp) { return call(GLSLstd450Floor); })
      .Case([&](math::CeilOp) { return call(GLSLstd450Ceil); })
      .Case([&](math::RoundEvenOp) { return call(GLSLstd450RoundEven); })
      .Case([&](math::TruncOp) { return call(GLSLstd450Trunc); })
      .Case([&](math::FmaOp f) {
        if (!elementOf(t).isF32() || !preciseMath())
          return call(GLSLstd450Fma);
        define(f.getResult(), exactFma(t, value(f.getA()), value(f.getB()), value(f.getC())));
        return success();
      })
      .Case([&](math::AbsFOp) { return call(GLSLstd450FAbs); })
      .Case([&](math::AbsIOp) { return call(GLSLstd450SAbs); })
      .Case([&](math::ExpM1Op) {
        define(op.getResult(0),
               builder.createBinOp(spv::OpFSub, rt, glsl(GLSLstd450Exp, t, {x()}), one()));
        return success();
      })
      .Case([&](math::Log1pOp) {
        define(op.getResult(0),
               glsl(GLSLstd450Log, t, {builder.createBinOp(spv::OpFAdd, rt, x(), one())}));
        return success();
      })
      .Case([&](math::Log10Op) {
        define(op.getResult(0),
               builder.createBinOp(spv::OpFMul, rt, glsl(GLSLstd450Log2, t, {x()}),
                                   constantLike(t, 0.30102999566398119521, 0)));
        return success();
      })
      .Case([&](math::CbrtOp) {
        spv::Id magnitude = glsl(GLSLstd450Pow, t, {glsl(GLSLstd450FAbs, t, {x()}),
                                                    constantLike(t, 1.0 / 3.0, 0)});
        define(op.getResult(0), builder.createBinOp(spv::OpFMul, rt, glsl(GLSLstd450FSign, t, {x()}),
                                                    magnitude));
        return success();
      })
      .Case([&](math::RoundOp) {
        // Half away from zero, exactly: trunc, then one more when the
        // remainder is at least one half.
        spv::Id truncated = glsl(GLSLstd450Trunc, t, {x()});
        spv::Id remainder = glsl(GLSLstd450FAbs, t,
                                 {builder.createBinOp(spv::OpFSub, rt, x(), truncated)});
        spv::Id bt = isa<VectorType>(t) ? builder.makeVectorType(builder.makeBoolType(), int(lanes(t)))
                                        : builder.makeBoolType();
        spv::Id up = builder.createBinOp(spv::OpFOrdGreaterThanEqual, bt, remainder,
                                         constantLike(t, 0.5, 0));
        spv::Id away = builder.createBinOp(spv::OpFAdd, rt, truncated, glsl(GLSLstd450FSign, t, {x()}));
        define(op.getResult(0), builder.createTriOp(spv::OpSelect, rt, up, away, truncated));
        return success();
      })
      .Case([&](math::CopySignOp) {
        Type bitsType = IntegerType::get(t.getContext(), bits(t));
        if (auto v = dyn_cast<VectorType>(t))
          bitsType = VectorType::get(v.getShape(), bitsType);
        spv::Id ut = regType(bitsType);
        uint64_t sign = uint64_t{1} << (bits(t) - 1);
        spv::Id a = builder.createUnaryOp(spv::OpBitcast, ut, value(op.getOperand(0)));
        spv::Id b = builder.createUnaryOp(spv::OpBitcast, ut, value(op.getOperand(1)));
        spv::Id mask = constantLike(bitsType, 0, sign), rest = constantLike(bitsType, 0, ~sign);
        spv::Id r = builder.createBinOp(spv::OpBitwiseOr, ut,
                                        builder.createBinOp(spv::OpBitwiseAnd, ut, a, rest),
                                        builder.createBinOp(spv::OpBitwiseAnd, ut, b, mask));
        define(op.getResult(0), builder.createUnaryOp(spv::OpBitcast, rt, r));
        return success();
      })
      .Case([&](math::CtPopOp) {
        return bitQuery([&](spv::Id v, spv::Id type, unsigned width = 32, spv::Id high = 0) {
          (void)width;
          spv::Id count = builder.createUnaryOp(spv::OpBitCount, type, v);
          if (high)
            count = builder.createBinOp(spv::OpIAdd, u32, count,
                                        builder.createUnaryOp(spv::OpBitCount, u32, high));
          return count;
        });
      })
      .Case([&](math::CountLeadingZerosOp) {
        return bitQuery([&](spv::Id v, spv::Id type, unsigned width = 32, spv::Id high = 0) {
          auto clz32 = [&](spv::Id w, spv::Id wt) {
            // 31 - FindUMsb, and 32 for zero (FindUMsb gives -1).
            spv::Id msb = builder.createBuiltinCall(wt, glslImport, GLSLstd450FindUMsb, {w});
            spv::Id thirtyOne = wt == u32 ? c32(31) : splat(op.getResult(0).getType(), c32(31));
            return builder.createBinOp(spv::OpISub, wt, thirtyOne, msb);
          };
          if (high) {
            spv::Id h = clz32(high, u32), l = clz32(v, u32);
            spv::Id highZero = builder.createBinOp(spv::OpIEqual, builder.makeBoolType(), high, c32(0));
            return builder.createTriOp(spv::OpSelect, u32, highZero,
                                       builder.createBinOp(spv::OpIAdd, u32, l, c32(32)), h);
          }
          spv::Id count = clz32(v, type);
          if (width < 32)
            count = builder.createBinOp(spv::OpISub, u32, count, c32(32 - width));
          return count;
        });
      })
      .Case([&](math::CountTrailingZerosOp) {
        return bitQuery([&](spv::Id v, spv::Id type, unsigned width = 32, spv::Id high = 0) {
          auto ctz32 = [&](spv::Id w, spv::Id wt, uint32_t zeroValue) {
            // FindILsb gives -1 for zero.
            spv::Id lsb = builder.createBuiltinCall(wt, glslImport, GLSLstd450FindILsb, {w});
            spv::Id bt = wt == u32 ? builder.makeBoolType()
                                   : builder.makeVectorType(builder.makeBoolType(), int(lanes(op.getResult(0).getType())));
            spv::Id zero = wt == u32 ? c32(0) : splat(op.getResult(0).getType(), c32(0));
            spv::Id z = wt == u32 ? c32(zeroValue) : splat(op.getResult(0).getType(), c32(zeroValue));
            return builder.createTriOp(spv::OpSelect, wt,
                                       builder.createBinOp(spv::OpIEqual, bt, w, zero), z, lsb);
          };
          if (high) {
            spv::Id l = ctz32(v, u32, 32), h = ctz32(high, u32, 32);
            spv::Id lowZero = builder.createBinOp(spv::OpIEqual, builder.makeBoolType(), v, c32(0));
            return builder.createTriOp(spv::OpSelect, u32, lowZero,
                                       builder.createBinOp(spv::OpIAdd, u32, h, c32(32)), l);
          }
          return ctz32(v, type, width);
        });
      })
      .Default([&](Operation *o) {
        return o->emitError() << "SPIR-V code generation does not support '" << o->getName()
                              << "'";
      });
}

// ---------------------------------------------------------------------------
// Precise math
// ---------------------------------------------------------------------------
//
// GLSL.std.450's transcendental functions are only as accurate as the
// Vulkan environment requires (absolute error 2^-11 for sin in [-pi, pi],
// none outside), far from the ULP bounds of docs/dsl.md. Without fast math
// the f32 built-ins are computed here instead, in f64 (the products,
// polynomials and range reductions have 29 bits to spare, so each result
// is within about one ulp of f32): sin, cos and tan reduce with a three-part
// pi/2 (Cody-Waite) below 2^20 and with the bits of 2/pi (Payne-Hanek, in
// 64-bit integers) above; exp, log and atan are polynomials on reduced
// arguments; the others are built from them with the C library's special
// values. They need the device's Float64 and Int64.

namespace {

/// f64 arithmetic in one place: every op rounds once (NoContraction).
struct DoubleOps {
  spv::Builder &b;
  spv::Id glsl;
  spv::Id f64, f32, u64, u32, i32, bt;
  DoubleOps(spv::Builder &builder, spv::Id glslImport)
      : b(builder), glsl(glslImport), f64(builder.makeFloatType(64)),
        f32(builder.makeFloatType(32)), u64(builder.makeUintType(64)),
        u32(builder.makeUintType(32)), i32(builder.makeIntType(32)),
        bt(builder.makeBoolType()) {}
  spv::Id c(double v) { return b.makeDoubleConstant(v); }
  spv::Id nc(spv::Id id) {
    b.addDecoration(id, spv::DecorationNoContraction);
    return id;
  }
  spv::Id add(spv::Id x, spv::Id y) { return nc(b.createBinOp(spv::OpFAdd, f64, x, y)); }
  spv::Id sub(spv::Id x, spv::Id y) { return nc(b.createBinOp(spv::OpFSub, f64, x, y)); }
  spv::Id mul(spv::Id x, spv::Id y) { return nc(b.createBinOp(spv::OpFMul, f64, x, y)); }
  spv::Id div(spv::Id x, spv::Id y) { return nc(b.createBinOp(spv::OpFDiv, f64, x, y)); }
  spv::Id neg(spv::Id x) { return nc(b.createUnaryOp(spv::OpFNegate, f64, x)); }
  spv::Id sel(spv::Id condition, spv::Id x, spv::Id y) {
    return b.createTriOp(spv::OpSelect, b.getTypeId(x), condition, x, y);
  }
  spv::Id lt(spv::Id x, spv::Id y) { return b.createBinOp(spv::OpFOrdLessThan, bt, x, y); }
  spv::Id gt(spv::Id x, spv::Id y) { return b.createBinOp(spv::OpFOrdGreaterThan, bt, x, y); }
  spv::Id ge(spv::Id x, spv::Id y) {
    return b.createBinOp(spv::OpFOrdGreaterThanEqual, bt, x, y);
  }
  spv::Id eq(spv::Id x, spv::Id y) { return b.createBinOp(spv::OpFOrdEqual, bt, x, y); }
  spv::Id lor(spv::Id x, spv::Id y) { return b.createBinOp(spv::OpLogicalOr, bt, x, y); }
  spv::Id land(spv::Id x, spv::Id y) { return b.createBinOp(spv::OpLogicalAnd, bt, x, y); }
  spv::Id isnan(spv::Id x) { return b.createUnaryOp(spv::OpIsNan, bt, x); }
  spv::Id isinf(spv::Id x) { return b.createUnaryOp(spv::OpIsInf, bt, x); }
  spv::Id ext(int instruction, std::vector<spv::Id> args) {
    return b.createBuiltinCall(f64, glsl, instruction, args);
  }
  spv::Id abs(spv::Id x) { return ext(GLSLstd450FAbs, {x}); }
  spv::Id sqrt(spv::Id x) { return ext(GLSLstd450Sqrt, {x}); }
  spv::Id roundEven(spv::Id x) { return ext(GLSLstd450RoundEven, {x}); }
  spv::Id floor(spv::Id x) { return ext(GLSLstd450Floor, {x}); }
  spv::Id ldexp(spv::Id x, spv::Id n) { return ext(GLSLstd450Ldexp, {x, n}); }
  spv::Id toD(spv::Id x) { return b.createUnaryOp(spv::OpFConvert, f64, x); }
  spv::Id toF(spv::Id x) { return b.createUnaryOp(spv::OpFConvert, f32, x); }
  spv::Id bits(spv::Id x) { return b.createUnaryOp(spv::OpBitcast, u64, x); }
  spv::Id fromBits(spv::Id x) { return b.createUnaryOp(spv::OpBitcast, f64, x); }
  spv::Id u64c(uint64_t v) { return b.makeUint64Constant(v); }
  spv::Id signbit(spv::Id x) {
    return b.createBinOp(spv::OpINotEqual, bt,
                         b.createBinOp(spv::OpShiftRightLogical, u64, bits(x), u64c(63)),
                         u64c(0));
  }
  /// |magnitude| with the sign of `sign`.
  spv::Id copysign(spv::Id magnitude, spv::Id sign) {
    spv::Id m = b.createBinOp(spv::OpBitwiseAnd, u64, bits(magnitude), u64c(~(uint64_t{1} << 63)));
    spv::Id s = b.createBinOp(spv::OpBitwiseAnd, u64, bits(sign), u64c(uint64_t{1} << 63));
    return fromBits(b.createBinOp(spv::OpBitwiseOr, u64, m, s));
  }
  /// c[0] + x * (c[1] + x * (...)).
  spv::Id poly(spv::Id x, const std::vector<double> &coefficients) {
    spv::Id r = c(coefficients.back());
    for (size_t i = coefficients.size() - 1; i-- > 0;)
      r = add(c(coefficients[i]), mul(x, r));
    return r;
  }
  spv::Id nan() { return c(std::numeric_limits<double>::quiet_NaN()); }
  spv::Id inf() { return c(std::numeric_limits<double>::infinity()); }
};

/// 1/n! for n = 0, 1, ...
std::vector<double> inverseFactorials(unsigned count, unsigned first = 0, unsigned step = 1,
                                      bool alternate = false) {
  std::vector<double> result;
  for (unsigned k = 0; k < count; ++k) {
    unsigned n = first + k * step;
    double f = 1;
    for (unsigned i = 2; i <= n; ++i)
      f *= i;
    result.push_back((alternate && k % 2 ? -1.0 : 1.0) / f);
  }
  return result;
}

} // namespace

spv::Function *Emitter::mathHelper(const std::string &name, unsigned arity,
                                   const std::function<spv::Id(std::vector<spv::Id>)> &body,
                                   bool doubleParams, bool doubleResult) {
  if (auto it = mathHelpers.find(name); it != mathHelpers.end())
    return it->second;
  builder.addCapability(spv::CapabilityFloat64);
  builder.addCapability(spv::CapabilityInt64);
  capabilities.insert("Float64");
  capabilities.insert("Int64");
  spv::Block *saved = builder.getBuildPoint();
  spv::Id param = builder.makeFloatType(doubleParams ? 64 : 32);
  spv::Id result = builder.makeFloatType(doubleResult ? 64 : 32);
  std::vector<spv::Id> params(arity, param);
  std::vector<std::vector<spv::Decoration>> precisions(arity);
  spv::Block *entry = nullptr;
  spv::Function *function = builder.makeFunctionEntry(spv::NoPrecision, result, name.c_str(),
                                                      params, {}, precisions, &entry);
  mathHelpers[name] = function;
  std::vector<spv::Id> args;
  for (unsigned i = 0; i < arity; ++i)
    args.push_back(function->getParamId(int(i)));
  builder.makeReturn(false, body(args));
  builder.leaveFunction();
  builder.setBuildPoint(saved);
  return function;
}

spv::Id Emitter::perLane(Type type, spv::Function *function, std::vector<spv::Id> args) {
  auto vector = dyn_cast<VectorType>(type);
  if (!vector)
    return builder.createFunctionCall(function, args);
  spv::Id f32 = builder.makeFloatType(32);
  std::vector<spv::Id> results;
  for (unsigned i = 0; i < unsigned(vector.getNumElements()); ++i) {
    std::vector<spv::Id> lane;
    for (spv::Id a : args)
      lane.push_back(builder.createCompositeExtract(a, f32, i));
    results.push_back(builder.createFunctionCall(function, lane));
  }
  return builder.createCompositeConstruct(regType(type), results);
}

spv::Id Emitter::expD(spv::Id x) {
  spv::Function *f = mathHelper("luisa_exp_f64", 1, [&](std::vector<spv::Id> a) {
    DoubleOps d(builder, glslImport);
    // Beyond +-1200 the result is 0 or inf in f64 already.
    spv::Id xc = d.sel(d.gt(a[0], d.c(1200)), d.c(1200),
                       d.sel(d.lt(a[0], d.c(-1200)), d.c(-1200), a[0]));
    spv::Id k = d.roundEven(d.mul(xc, d.c(1.44269504088896338700e+00)));
    // ln2 in two parts, the first with 21 trailing zero bits: k * hi is exact.
    spv::Id r = d.sub(d.sub(xc, d.mul(k, d.c(6.93147180369123816490e-01))),
                      d.mul(k, d.c(1.90821492927058770002e-10)));
    spv::Id p = d.poly(r, inverseFactorials(14)); // |r| <= 0.35: r^14/14! < 2^-60
    spv::Id ki = builder.createUnaryOp(spv::OpConvertFToS, d.i32, k);
    // Two steps, so that 2^k never leaves f64's range on its own.
    spv::Id half = builder.createBinOp(spv::OpSDiv, d.i32, ki, builder.makeIntConstant(2));
    spv::Id rest = builder.createBinOp(spv::OpISub, d.i32, ki, half);
    spv::Id result = d.ldexp(d.ldexp(p, half), rest);
    return d.sel(d.isnan(a[0]), a[0], result);
  }, true, true);
  return builder.createFunctionCall(f, {x});
}

namespace {

/// log(x) as e * ln2 + log(m), m in [sqrt(1/2), sqrt(2)): the pair (e, log m).
std::pair<spv::Id, spv::Id> logParts(DoubleOps &d, spv::Id x) {
  spv::Builder &b = d.b;
  spv::Id bits = d.bits(x);
  spv::Id rawExponent = b.createUnaryOp(
      spv::OpUConvert, d.u32,
      b.createBinOp(spv::OpBitwiseAnd, d.u64,
                    b.createBinOp(spv::OpShiftRightLogical, d.u64, bits, d.u64c(52)),
                    d.u64c(0x7ff)));
  spv::Id e = d.sub(b.createUnaryOp(spv::OpConvertUToF, d.f64, rawExponent), d.c(1023));
  spv::Id m = d.fromBits(b.createBinOp(
      spv::OpBitwiseOr, d.u64,
      b.createBinOp(spv::OpBitwiseAnd, d.u64, bits, d.u64c(0x000fffffffffffffull)),
      d.u64c(0x3ff0000000000000ull)));
  spv::Id big = d.gt(m, d.c(1.41421356237309504880));
  m = d.sel(big, d.mul(m, d.c(0.5)), m);
  e = d.sel(big, d.add(e, d.c(1)), e);
  // log m = 2 atanh(s), s = (m - 1) / (m + 1), |s| <= 0.1716.
  spv::Id s = d.div(d.sub(m, d.c(1)), d.add(m, d.c(1)));
  spv::Id z = d.mul(s, s);
  std::vector<double> series;
  for (int k = 0; k < 11; ++k)
    series.push_back(1.0 / (2 * k + 1));
  spv::Id logm = d.mul(d.mul(d.c(2), s), d.poly(z, series));
  return {e, logm};
}

/// The C library's special values of log: -inf at 0, NaN below, inf at inf.
spv::Id logSpecials(DoubleOps &d, spv::Id x, spv::Id value) {
  value = d.sel(d.eq(x, d.inf()), d.inf(), value);
  value = d.sel(d.eq(x, d.c(0)), d.neg(d.inf()), value);
  value = d.sel(d.lt(x, d.c(0)), d.nan(), value);
  return d.sel(d.isnan(x), x, value);
}

} // namespace

spv::Id Emitter::logD(spv::Id x) {
  spv::Function *f = mathHelper("luisa_log_f64", 1, [&](std::vector<spv::Id> a) {
    DoubleOps d(builder, glslImport);
    auto [e, logm] = logParts(d, a[0]);
    return logSpecials(d, a[0], d.add(d.mul(e, d.c(6.93147180559945309417e-01)), logm));
  }, true, true);
  return builder.createFunctionCall(f, {x});
}

spv::Id Emitter::atanD(spv::Id x) {
  spv::Function *f = mathHelper("luisa_atan_f64", 1, [&](std::vector<spv::Id> a) {
    DoubleOps d(builder, glslImport);
    spv::Id ax = d.abs(a[0]);
    spv::Id invert = d.gt(ax, d.c(1));
    spv::Id t = d.sel(invert, d.div(d.c(1), ax), ax);
    // atan t = pi/6 + atan((t sqrt3 - 1) / (t + sqrt3)) above tan(pi/12).
    spv::Id reduce = d.gt(t, d.c(0.26794919243112270));
    const double sqrt3 = 1.73205080756887729353;
    spv::Id u = d.sel(reduce, d.div(d.sub(d.mul(t, d.c(sqrt3)), d.c(1)), d.add(t, d.c(sqrt3))), t);
    std::vector<double> series;
    for (int k = 0; k < 15; ++k)
      series.push_back((k % 2 ? -1.0 : 1.0) / (2 * k + 1));
    spv::Id r = d.mul(u, d.poly(d.mul(u, u), series));
    r = d.sel(reduce, d.add(r, d.c(5.23598775598298873077e-01)), r);
    r = d.sel(invert, d.sub(d.c(1.57079632679489661923), r), r);
    return d.copysign(r, a[0]);
  }, true, true);
  return builder.createFunctionCall(f, {x});
}

spv::Id Emitter::atan2D(spv::Id y, spv::Id x) {
  spv::Function *f = mathHelper("luisa_atan2_f64", 2, [&](std::vector<spv::Id> a) {
    DoubleOps d(builder, glslImport);
    spv::Id yv = a[0], xv = a[1];
    spv::Id ay = d.abs(yv), ax = d.abs(xv);
    spv::Id theta = atanD(d.div(ay, ax));
    spv::Id bothZero = d.land(d.eq(ay, d.c(0)), d.eq(ax, d.c(0)));
    spv::Id bothInf = d.land(d.isinf(ay), d.isinf(ax));
    theta = d.sel(bothZero, d.c(0), d.sel(bothInf, d.c(0.78539816339744830962), theta));
    theta = d.sel(d.signbit(xv), d.sub(d.c(3.14159265358979323846), theta), theta);
    return d.copysign(theta, yv);
  }, true, true);
  return builder.createFunctionCall(f, {y, x});
}

spv::Function *Emitter::trigFunction(int which) {
  static const char *names[] = {"luisa_sin", "luisa_cos", "luisa_tan"};
  spv::Function *f = mathHelper(names[which], 1, [&](std::vector<spv::Id> a) {
    DoubleOps d(builder, glslImport);
    spv::Builder &b = builder;
    auto u32c = [&](uint32_t v) { return b.makeUintConstant(v); };
    spv::Id xf = a[0];
    spv::Id xd = d.toD(xf);
    // Below 2^20: x - n pi/2 with pi/2 in three parts (33, 33 and 53 bits):
    // n * each of the first two is exact.
    spv::Id n = d.roundEven(d.mul(xd, d.c(6.36619772367581382433e-01)));
    spv::Id rMedium = d.sub(d.sub(d.sub(xd, d.mul(n, d.c(1.57079632673412561417e+00))),
                                  d.mul(n, d.c(6.07710050630396597660e-11))),
                            d.mul(n, d.c(2.02226624879595063154e-21)));
    spv::Id qMedium = b.createBinOp(
        spv::OpBitwiseAnd, d.u32,
        b.createUnaryOp(spv::OpBitcast, d.u32, b.createUnaryOp(spv::OpConvertFToS, d.i32, n)),
        u32c(3));
    // From 2^20 up: the 96 bits of 2/pi that matter for x's exponent times
    // its 24-bit significand, in 32-bit limbs (Payne-Hanek).
    spv::Id big = d.ge(d.abs(xd), d.c(1048576.0));
    spv::Id xb = b.createTriOp(spv::OpSelect, d.f32, big, xf, b.makeFloatConstant(1048576.0f));
    spv::Id bits = b.createUnaryOp(spv::OpBitcast, d.u32, xb);
    spv::Id exponent = b.createBinOp(spv::OpBitwiseAnd, d.u32,
                                     b.createBinOp(spv::OpShiftRightLogical, d.u32, bits, u32c(23)),
                                     u32c(0xff));
    // The window starts at bit e - 24 of 2/pi; the table starts 31 bits
    // before its binary point.
    spv::Id offset = b.createBinOp(spv::OpISub, d.u32, exponent, u32c(120));
    spv::Id word = b.createBinOp(spv::OpShiftRightLogical, d.u32, offset, u32c(5));
    spv::Id shift = b.createBinOp(spv::OpBitwiseAnd, d.u32, offset, u32c(31));
    static const uint32_t twoOverPi[] = {0x00000000u, 0xa2f9836eu, 0x4e441529u, 0xfc2757d1u,
                                         0xf534ddc0u, 0xdb629599u, 0x3c439041u, 0xfe5163abu,
                                         0xdebbc561u, 0xb7246e3au};
    std::vector<spv::Id> tableValues;
    for (uint32_t w : twoOverPi)
      tableValues.push_back(u32c(w));
    spv::Id tableType = b.makeArrayType(d.u32, u32c(10), 0);
    spv::Id table = b.createVariable(spv::NoPrecision, spv::StorageClassFunction, tableType,
                                     "two_over_pi",
                                     b.makeCompositeConstant(tableType, tableValues));
    auto at = [&](uint32_t k) {
      spv::Id index = b.createBinOp(spv::OpIAdd, d.u32, word, u32c(k));
      spv::Id pointer = accessChain(spv::StorageClassFunction, table, {index});
      return b.createUnaryOp(spv::OpUConvert, d.u64, b.createLoad(pointer, spv::NoPrecision));
    };
    spv::Id down = b.createUnaryOp(spv::OpUConvert, d.u64,
                                   b.createBinOp(spv::OpISub, d.u32, u32c(32), shift));
    spv::Id mask32 = d.u64c(0xffffffffu);
    std::array<spv::Id, 3> window;
    for (uint32_t k = 0; k < 3; ++k) {
      spv::Id pair = b.createBinOp(spv::OpBitwiseOr, d.u64,
                                   b.createBinOp(spv::OpShiftLeftLogical, d.u64, at(k), d.u64c(32)),
                                   at(k + 1));
      window[k] = b.createBinOp(spv::OpBitwiseAnd, d.u64,
                                b.createBinOp(spv::OpShiftRightLogical, d.u64, pair, down), mask32);
    }
    spv::Id significand = b.createUnaryOp(
        spv::OpUConvert, d.u64,
        b.createBinOp(spv::OpBitwiseOr, d.u32, b.createBinOp(spv::OpBitwiseAnd, d.u32, bits, u32c(0x7fffff)),
                      u32c(0x800000)));
    auto mul64 = [&](spv::Id p, spv::Id q) { return b.createBinOp(spv::OpIMul, d.u64, p, q); };
    auto shr = [&](spv::Id p, uint64_t s) {
      return b.createBinOp(spv::OpShiftRightLogical, d.u64, p, d.u64c(s));
    };
    auto band = [&](spv::Id p, uint64_t m) { return b.createBinOp(spv::OpBitwiseAnd, d.u64, p, d.u64c(m)); };
    spv::Id t0 = mul64(significand, window[2]);
    spv::Id t1 = b.createBinOp(spv::OpIAdd, d.u64, mul64(significand, window[1]), shr(t0, 32));
    spv::Id t2 = b.createBinOp(spv::OpIAdd, d.u64, mul64(significand, window[0]), shr(t1, 32));
    spv::Id qBig = b.createUnaryOp(spv::OpUConvert, d.u32, band(shr(t2, 30), 3));
    auto toDouble = [&](spv::Id v) { return b.createUnaryOp(spv::OpConvertUToF, d.f64, v); };
    spv::Id fraction = d.add(d.add(d.mul(toDouble(band(t2, 0x3fffffff)), d.c(0x1p-30)),
                                   d.mul(toDouble(band(t1, 0xffffffff)), d.c(0x1p-62))),
                             d.mul(toDouble(band(t0, 0xffffffff)), d.c(0x1p-94)));
    spv::Id upper = d.ge(fraction, d.c(0.5));
    fraction = d.sel(upper, d.sub(fraction, d.c(1)), fraction);
    qBig = b.createTriOp(spv::OpSelect, d.u32, upper, b.createBinOp(spv::OpIAdd, d.u32, qBig, u32c(1)), qBig);
    spv::Id rBig = d.mul(fraction, d.c(1.57079632679489661923));
    // A negative x: -(q + f).
    spv::Id negative = d.lt(xd, d.c(0));
    rBig = d.sel(negative, d.neg(rBig), rBig);
    qBig = b.createTriOp(spv::OpSelect, d.u32, negative, b.createBinOp(spv::OpISub, d.u32, u32c(4), qBig), qBig);
    spv::Id r = d.sel(big, rBig, rMedium);
    spv::Id q = b.createBinOp(spv::OpBitwiseAnd, d.u32,
                              b.createTriOp(spv::OpSelect, d.u32, big, qBig, qMedium), u32c(3));
    // |r| <= pi/4: Taylor series to r^17 and r^18.
    spv::Id z = d.mul(r, r);
    spv::Id sine = d.mul(r, d.poly(z, inverseFactorials(9, 1, 2, true)));
    spv::Id cosine = d.poly(z, inverseFactorials(10, 0, 2, true));
    auto quadrant = [&](uint32_t k) { return b.createBinOp(spv::OpIEqual, d.bt, q, u32c(k)); };
    spv::Id result;
    if (which == 0)
      result = d.sel(quadrant(0), sine, d.sel(quadrant(1), cosine,
                                               d.sel(quadrant(2), d.neg(sine), d.neg(cosine))));
    else if (which == 1)
      result = d.sel(quadrant(0), cosine, d.sel(quadrant(1), d.neg(sine),
                                                 d.sel(quadrant(2), d.neg(cosine), sine)));
    else
      result = d.sel(b.createBinOp(spv::OpIEqual, d.bt, b.createBinOp(spv::OpBitwiseAnd, d.u32, q, u32c(1)), u32c(0)),
                     d.div(sine, cosine), d.neg(d.div(cosine, sine)));
    spv::Id out = d.toF(result);
    // Tiny x: sin x and tan x round to x (keeping -0); inf and NaN: NaN.
    if (which != 1)
      out = b.createTriOp(spv::OpSelect, d.f32, d.lt(d.abs(xd), d.c(0x1p-13)), xf, out);
    spv::Id invalid = d.lor(d.isnan(xd), d.isinf(xd));
    return b.createTriOp(spv::OpSelect, d.f32, invalid,
                         b.makeFloatConstant(std::numeric_limits<float>::quiet_NaN()), out);
  });
  return f;
}

spv::Function *Emitter::preciseFunction(StringRef name) {
  if (name == "sin" || name == "cos" || name == "tan") {
    return trigFunction(name == "sin" ? 0 : name == "cos" ? 1 : 2);
  }
  std::string key = ("luisa_" + name).str();
  unsigned arity = name == "pow" || name == "atan2" ? 2 : 1;
  return mathHelper(key, arity, [&, name](std::vector<spv::Id> a) -> spv::Id {
    DoubleOps d(builder, glslImport);
    spv::Builder &b = builder;
    spv::Id x = d.toD(a[0]);
    spv::Id one = d.c(1);
    auto tiny = [&](spv::Id v) { return d.lt(d.abs(v), d.c(0x1p-10)); };
    auto cube = [&](spv::Id v) { return d.mul(d.mul(v, v), v); };
    spv::Id r = 0;
    if (name == "asin" || name == "acos") {
      spv::Id root = d.sqrt(d.mul(d.sub(one, x), d.add(one, x)));
      r = name == "asin" ? atan2D(x, root) : atan2D(root, x);
      r = d.sel(d.gt(d.abs(x), one), d.nan(), r);
    } else if (name == "atan") {
      r = atanD(x);
    } else if (name == "atan2") {
      r = atan2D(x, d.toD(a[1]));
    } else if (name == "sinh" || name == "cosh") {
      spv::Id e = expD(d.abs(x));
      spv::Id inverse = d.div(one, e);
      if (name == "sinh") {
        r = d.copysign(d.mul(d.sub(e, inverse), d.c(0.5)), x);
        r = d.sel(tiny(x), d.add(x, d.div(cube(x), d.c(6))), r);
      } else {
        r = d.mul(d.add(e, inverse), d.c(0.5));
      }
    } else if (name == "tanh") {
      spv::Id e = expD(d.mul(d.abs(x), d.c(2)));
      r = d.div(d.sub(e, one), d.add(e, one));
      r = d.sel(d.gt(d.abs(x), d.c(22)), one, r);
      r = d.copysign(r, x);
      r = d.sel(tiny(x), d.sub(x, d.div(cube(x), d.c(3))), r);
    } else if (name == "asinh") {
      spv::Id ax = d.abs(x);
      r = d.copysign(logD(d.add(ax, d.sqrt(d.add(d.mul(ax, ax), one)))), x);
      r = d.sel(tiny(x), d.sub(x, d.div(cube(x), d.c(6))), r);
      r = d.sel(d.isinf(x), x, r);
    } else if (name == "acosh") {
      r = logD(d.add(x, d.sqrt(d.sub(d.mul(x, x), one))));
      r = d.sel(d.eq(x, d.inf()), x, r);
      r = d.sel(d.lt(x, one), d.nan(), r);
    } else if (name == "atanh") {
      r = d.mul(logD(d.div(d.add(one, x), d.sub(one, x))), d.c(0.5));
      r = d.sel(tiny(x), d.add(x, d.div(cube(x), d.c(3))), r);
      r = d.sel(d.gt(d.abs(x), one), d.nan(), r);
    } else if (name == "exp") {
      r = expD(x);
    } else if (name == "exp2") {
      r = expD(d.mul(x, d.c(6.93147180559945309417e-01)));
    } else if (name == "expm1") {
      r = d.sub(expD(x), one);
      r = d.sel(tiny(x), d.mul(x, d.poly(x, {1.0, 1.0 / 2, 1.0 / 6, 1.0 / 24, 1.0 / 120})), r);
    } else if (name == "log") {
      r = logD(x);
    } else if (name == "log2" || name == "log10") {
      auto [e, logm] = logParts(d, x);
      r = name == "log2"
              ? d.add(e, d.mul(logm, d.c(1.44269504088896340736)))
              : d.add(d.mul(e, d.c(3.01029995663981195214e-01)),
                      d.mul(logm, d.c(4.34294481903251827651e-01)));
      r = logSpecials(d, x, r);
    } else if (name == "log1p") {
      r = logD(d.add(one, x));
      r = d.sel(tiny(x), d.mul(x, d.poly(x, {1.0, -1.0 / 2, 1.0 / 3, -1.0 / 4, 1.0 / 5})), r);
    } else if (name == "cbrt") {
      r = d.copysign(expD(d.div(logD(d.abs(x)), d.c(3))), x);
      r = d.sel(d.lor(d.eq(x, d.c(0)), d.isinf(x)), x, r);
    } else if (name == "pow") {
      spv::Id y = d.toD(a[1]);
      spv::Id magnitude = expD(d.mul(y, logD(d.abs(x))));
      // y's parity, for a negative base; infinities count as even.
      spv::Id integer = d.eq(d.floor(y), y);
      spv::Id halfY = d.mul(y, d.c(0.5));
      spv::Id odd = d.land(d.land(integer, d.lt(d.abs(y), d.c(0x1p53))),
                           b.createUnaryOp(spv::OpLogicalNot, d.bt, d.eq(d.floor(halfY), halfY)));
      r = d.sel(d.land(d.signbit(x), odd), d.neg(magnitude), magnitude);
      spv::Id finiteY = b.createUnaryOp(spv::OpLogicalNot, d.bt, d.lor(d.isinf(y), d.isnan(y)));
      spv::Id finiteNegative = d.land(d.lt(x, d.c(0)),
                                      b.createUnaryOp(spv::OpLogicalNot, d.bt, d.isinf(x)));
      r = d.sel(d.land(d.land(finiteNegative, finiteY),
                       b.createUnaryOp(spv::OpLogicalNot, d.bt, integer)),
                d.nan(), r);
      // pow(+-1, +-inf) = 1, pow(1, y) = 1, pow(x, +-0) = 1, even for NaN.
      r = d.sel(d.land(d.eq(d.abs(x), one), d.isinf(y)), one, r);
      r = d.sel(d.lor(d.eq(x, one), d.eq(y, d.c(0))), one, r);
    }
    return d.toF(r);
  });
}

// ---------------------------------------------------------------------------
// vector
// ---------------------------------------------------------------------------

LogicalResult Emitter::emitVector(Operation &op) {
  return llvm::TypeSwitch<Operation *, LogicalResult>(&op)
      .Case([&](vector::BroadcastOp b) -> LogicalResult {
        if (isa<VectorType>(b.getSourceType()))
          return op.emitError("SPIR-V code generation supports vector.broadcast of scalars only");
        define(b.getResult(), splat(b.getType(), value(b.getSource())));
        return success();
      })
      .Case([&](vector::SplatOp s) {
        define(s.getResult(), splat(s.getType(), value(s.getInput())));
        return success();
      })
      .Case([&](vector::FromElementsOp f) {
        std::vector<spv::Id> parts;
        for (Value v : f.getElements())
          parts.push_back(value(v));
        define(f.getResult(), builder.createCompositeConstruct(regType(f.getType()), parts));
        return success();
      })
      .Case([&](vector::ExtractOp e) -> LogicalResult {
        if (e.getNumIndices() != 1)
          return op.emitError("SPIR-V code generation supports 1-D vector.extract only");
        OpFoldResult position = e.getMixedPosition()[0];
        spv::Id rt = regType(e.getType());
        if (auto attr = dyn_cast<Attribute>(position))
          define(e.getResult(), builder.createCompositeExtract(
                                    value(e.getVector()), rt,
                                    unsigned(cast<IntegerAttr>(attr).getInt())));
        else
          define(e.getResult(), builder.createVectorExtractDynamic(value(e.getVector()), rt,
                                                                   value(cast<Value>(position))));
        return success();
      })
      .Case([&](vector::ExtractElementOp e) {
        define(e.getResult(), builder.createVectorExtractDynamic(
                                  value(e.getVector()), regType(e.getType()),
                                  value(e.getPosition())));
        return success();
      })
      .Case([&](vector::InsertOp i) -> LogicalResult {
        if (i.getNumIndices() != 1)
          return op.emitError("SPIR-V code generation supports 1-D vector.insert only");
        OpFoldResult position = i.getMixedPosition()[0];
        spv::Id rt = regType(i.getType());
        if (auto attr = dyn_cast<Attribute>(position))
          define(i.getResult(), builder.createCompositeInsert(
                                    value(i.getSource()), value(i.getDest()), rt,
                                    unsigned(cast<IntegerAttr>(attr).getInt())));
        else
          define(i.getResult(), builder.createVectorInsertDynamic(
                                    value(i.getDest()), rt, value(i.getSource()),
                                    value(cast<Value>(position))));
        return success();
      })
      .Case([&](vector::InsertElementOp i) {
        define(i.getResult(), builder.createVectorInsertDynamic(
                                  value(i.getDest()), regType(i.getType()),
                                  value(i.getSource()), value(i.getPosition())));
        return success();
      })
      .Case([&](vector::ShuffleOp s) {
        std::vector<spv::IdImmediate> operands{{true, value(s.getV1())},
                                               {true, value(s.getV2())}};
        for (Attribute m : s.getMask())
          operands.push_back({false, unsigned(cast<IntegerAttr>(m).getInt())});
        define(s.getResult(),
               builder.createOp(spv::OpVectorShuffle, regType(s.getResultVectorType()), operands));
        return success();
      })
      .Case([&](vector::FMAOp f) {
        if (elementOf(f.getType()).isF32() && preciseMath())
          define(f.getResult(), exactFma(f.getType(), value(f.getLhs()), value(f.getRhs()),
                                         value(f.getAcc())));
        else
          define(f.getResult(), glsl(GLSLstd450Fma, f.getType(),
                                     {value(f.getLhs()), value(f.getRhs()), value(f.getAcc())}));
        return success();
      })
      .Case([&](vector::ReductionOp r) -> LogicalResult {
        if (r.getAcc())
          return op.emitError("SPIR-V code generation does not support vector.reduction with an accumulator");
        Type source = r.getSourceVectorType();
        Type element = elementOf(source);
        spv::Id et = regType(element);
        spv::Id v = value(r.getVector());
        auto at = [&](unsigned i) { return builder.createCompositeExtract(v, et, i); };
        using K = vector::CombiningKind;
        spv::Id e = at(0);
        for (unsigned i = 1; i < lanes(source); ++i) {
          spv::Id x = at(i);
          auto bin = [&](spv::Op code) { return builder.createBinOp(code, et, e, x); };
          auto ext = [&](int instruction) {
            return builder.createBuiltinCall(et, glslImport, instruction, {e, x});
          };
          switch (r.getKind()) {
          case K::ADD: e = bin(isFloat(element) ? spv::OpFAdd : spv::OpIAdd); break;
          case K::MUL: e = bin(isFloat(element) ? spv::OpFMul : spv::OpIMul); break;
          case K::MINUI: e = ext(GLSLstd450UMin); break;
          case K::MAXUI: e = ext(GLSLstd450UMax); break;
          case K::MINSI: e = ext(GLSLstd450SMin); break;
          case K::MAXSI: e = ext(GLSLstd450SMax); break;
          case K::MINNUMF: e = ext(GLSLstd450NMin); break;
          case K::MAXNUMF: e = ext(GLSLstd450NMax); break;
          case K::AND: e = bin(isBool(element) ? spv::OpLogicalAnd : spv::OpBitwiseAnd); break;
          case K::OR: e = bin(isBool(element) ? spv::OpLogicalOr : spv::OpBitwiseOr); break;
          case K::XOR: e = bin(isBool(element) ? spv::OpLogicalNotEqual : spv::OpBitwiseXor); break;
          default:
            return op.emitError("SPIR-V code generation does not support this reduction kind");
          }
        }
        define(r.getResult(), e);
        return success();
      })
      .Default([&](Operation *o) {
        return o->emitError() << "SPIR-V code generation does not support '" << o->getName()
                              << "'";
      });
}

// ---------------------------------------------------------------------------
// Bounds checks
// ---------------------------------------------------------------------------

unsigned Emitter::siteOf(Operation *op) {
  std::string text = "<unknown>";
  op->getLoc()->walk([&](Location inner) {
    if (auto file = dyn_cast<FileLineColLoc>(inner)) {
      text = (file.getFilename().getValue() + ":" + Twine(file.getLine()) + ":" +
              Twine(file.getColumn()))
                 .str();
      return WalkResult::interrupt();
    }
    return WalkResult::advance();
  });
  auto [it, inserted] = siteIds.try_emplace(text, unsigned(sites.size()));
  if (inserted)
    sites.push_back(text);
  return it->second;
}

void Emitter::noteError(Operation *op, spv::Id inRange, unsigned argument, uint32_t kind,
                        std::array<spv::Id, 3> coordinate, std::array<spv::Id, 3> extent) {
  spv::Id uint = builder.makeUintType(32), bt = builder.makeBoolType();
  spv::Id bad = builder.createUnaryOp(spv::OpLogicalNot, bt, inRange);
  spv::Id flag = builder.createLoad(kernel->errorFlag, spv::NoPrecision);
  spv::Id first = builder.createBinOp(spv::OpLogicalAnd, bt, bad,
                                      builder.createUnaryOp(spv::OpLogicalNot, bt, flag));
  const std::array<spv::Id, 9> fresh{uintConstant(argument), uintConstant(kind),
                                     uintConstant(siteOf(op)), coordinate[0], coordinate[1],
                                     coordinate[2], extent[0], extent[1], extent[2]};
  for (unsigned f = 0; f < 9; ++f) {
    spv::Id var = kernel->errorFields[f + 1];
    builder.createStore(builder.createTriOp(spv::OpSelect, uint, first, fresh[f],
                                            builder.createLoad(var, spv::NoPrecision)),
                        var);
  }
  spv::Id count = kernel->errorFields[0];
  builder.createStore(builder.createBinOp(spv::OpIAdd, uint,
                                          builder.createLoad(count, spv::NoPrecision),
                                          builder.createTriOp(spv::OpSelect, uint, bad,
                                                              uintConstant(1), uintConstant(0))),
                      count);
  builder.createStore(builder.createBinOp(spv::OpLogicalOr, bt, flag, bad), kernel->errorFlag);
}

void Emitter::flushErrors() {
  if (!kernel || !kernel->errorsVar)
    return;
  namespace abi = luisa::opencl;
  spv::Id uint = builder.makeUintType(32), bt = builder.makeBoolType();
  spv::Id scope = uintConstant(spv::ScopeDevice);
  spv::Id relaxed = uintConstant(spv::MemorySemanticsMaskNone);
  auto slot = [&](uint32_t index) {
    return accessChain(spv::StorageClassStorageBuffer, kernel->errorsVar,
                       {uintConstant(0), uintConstant(index)});
  };
  auto field = [&](unsigned f) { return builder.createLoad(kernel->errorFields[f], spv::NoPrecision); };
  spv::Builder::If any(builder.createLoad(kernel->errorFlag, spv::NoPrecision),
                       spv::SelectionControlMaskNone, builder);
  // The count is 64 bits in two words: a carry when the low one wraps.
  spv::Id count = field(0);
  spv::Id before = builder.createOp(spv::OpAtomicIAdd, uint,
                                    {slot(abi::kErrorCount), scope, relaxed, count});
  {
    spv::Id wrapped = builder.createBinOp(spv::OpULessThan, bt,
                                          builder.createBinOp(spv::OpIAdd, uint, before, count),
                                          before);
    spv::Builder::If carry(wrapped, spv::SelectionControlMaskNone, builder);
    builder.createOp(spv::OpAtomicIAdd, uint,
                     {slot(abi::kErrorCountHigh), scope, relaxed, uintConstant(1)});
    carry.makeEndIf();
  }
  // The first invocation to claim the record describes its first error.
  spv::Id claimed = builder.createOp(
      spv::OpAtomicCompareExchange, uint,
      {slot(abi::kErrorClaimed), scope, relaxed, relaxed, uintConstant(1), uintConstant(0)});
  spv::Builder::If first(builder.createBinOp(spv::OpIEqual, bt, claimed, uintConstant(0)),
                         spv::SelectionControlMaskNone, builder);
  const uint32_t slots[] = {abi::kErrorArgument, abi::kErrorKind, abi::kErrorSite,
                            abi::kErrorIndex,    abi::kErrorY,    abi::kErrorZ,
                            abi::kErrorSize,     abi::kErrorHeight, abi::kErrorDepth};
  for (unsigned f = 0; f < 9; ++f)
    builder.createStore(field(f + 1), slot(slots[f]));
  first.makeEndIf();
  any.makeEndIf();
}

spv::Id Emitter::checkIndex(Operation *op, Value buffer, Value index) {
  if (!kernel->errorsVar)
    return 0;
  const Resource &r = state().resources[buffer];
  spv::Id bt = builder.makeBoolType();
  spv::Id inRange = builder.createBinOp(spv::OpULessThan, bt, value(index), r.size);
  noteError(op, inRange, r.argument, luisa::opencl::kErrorKindBuffer,
            {value(index), uintConstant(0), uintConstant(0)},
            {r.size, uintConstant(0), uintConstant(0)});
  return inRange;
}

spv::Id Emitter::checkTexel(Operation *op, Value image, Value coord) {
  if (!kernel->errorsVar)
    return 0;
  const Resource &r = state().resources[image];
  spv::Id uint = builder.makeUintType(32), bt = builder.makeBoolType();
  bool volume = isa<VolumeType>(image.getType());
  std::array<spv::Id, 3> c, e;
  for (unsigned d = 0; d < 3; ++d) {
    e[d] = builder.createCompositeExtract(r.desc, uint, d);
    c[d] = d < (volume ? 3u : 2u) ? builder.createCompositeExtract(value(coord), uint, d)
                                  : uintConstant(0);
  }
  spv::Id inRange = builder.makeBoolConstant(true);
  for (unsigned d = 0; d < (volume ? 3u : 2u); ++d)
    inRange = builder.createBinOp(spv::OpLogicalAnd, bt, inRange,
                                  builder.createBinOp(spv::OpULessThan, bt, c[d], e[d]));
  noteError(op, inRange, r.argument, luisa::opencl::kErrorKindTexel, c, e);
  return inRange;
}

spv::Id Emitter::guarded(spv::Id inRange, spv::Id type, const std::function<spv::Id()> &access) {
  if (!inRange)
    return access();
  // Zero unless the access ran: through a variable, as the access may be
  // several blocks (a compare-exchange loop).
  spv::Id result = type ? builder.createVariable(spv::NoPrecision, spv::StorageClassFunction, type,
                                                 "checked", builder.makeNullConstant(type))
                        : 0;
  spv::Builder::If inside(inRange, spv::SelectionControlMaskNone, builder);
  spv::Id v = access();
  if (type)
    builder.createStore(v, result);
  inside.makeEndIf();
  return type ? builder.createLoad(result, spv::NoPrecision) : 0;
}

// ---------------------------------------------------------------------------
// luisa
// ---------------------------------------------------------------------------

spv::Id Emitter::bufferElement(Value buffer, Value index, bool asUint) {
  const Resource &r = state().resources[buffer];
  spv::Id uint = builder.makeUintType(32);
  spv::Id i = value(index);
  spv::Id element = builder.createBinOp(spv::OpIAdd, uint, r.offset, i);
  return accessChain(spv::StorageClassStorageBuffer,
                                   asUint ? r.uintAlias : r.variable,
                                   {uintConstant(0), element});
}

LogicalResult Emitter::emitAtomic(AtomicOp a) {
  Type t = a.getType();
  spv::Id rt = regType(t);
  spv::Id scope = uintConstant(spv::ScopeDevice);
  spv::Id semantics = uintConstant(spv::MemorySemanticsMaskNone);
  using K = AtomicKind;
  K kind = a.getKind();
  if (t.isInteger(64)) {
    builder.addCapability(spv::CapabilityInt64Atomics);
    capabilities.insert("Int64Atomics");
  }
  if (!t.isF32()) {
    spv::Op code = spv::OpAtomicIAdd;
    switch (kind) {
    case K::Exchange: code = spv::OpAtomicExchange; break;
    case K::Add: code = spv::OpAtomicIAdd; break;
    case K::Sub: code = spv::OpAtomicISub; break;
    case K::And: code = spv::OpAtomicAnd; break;
    case K::Or: code = spv::OpAtomicOr; break;
    case K::Xor: code = spv::OpAtomicXor; break;
    case K::Min: code = spv::OpAtomicSMin; break;
    case K::Max: code = spv::OpAtomicSMax; break;
    case K::UMin: code = spv::OpAtomicUMin; break;
    case K::UMax: code = spv::OpAtomicUMax; break;
    }
    spv::Id pointer = bufferElement(a.getBuffer(), a.getIndex());
    define(a.getResult(), builder.createOp(code, rt, {pointer, scope, semantics, value(a.getValue())}));
    return success();
  }
  // Floats: a compare-exchange loop on the bits.
  spv::Id uint = builder.makeUintType(32);
  spv::Id pointer = bufferElement(a.getBuffer(), a.getIndex(), /*asUint=*/true);
  if (kind == K::Exchange) {
    spv::Id bitsValue = builder.createUnaryOp(spv::OpBitcast, uint, value(a.getValue()));
    spv::Id old = builder.createOp(spv::OpAtomicExchange, uint, {pointer, scope, semantics, bitsValue});
    define(a.getResult(), builder.createUnaryOp(spv::OpBitcast, rt, old));
    return success();
  }
  spv::Id resultVar = builder.createVariable(spv::NoPrecision, spv::StorageClassFunction, rt, "old");
  spv::Builder::LoopBlocks &blocks = builder.makeNewLoop();
  builder.createBranch(&blocks.head);
  builder.setBuildPoint(&blocks.head);
  builder.createLoopMerge(&blocks.merge, &blocks.continue_target, spv::LoopControlMaskNone, {});
  builder.createBranch(&blocks.body);
  builder.setBuildPoint(&blocks.body);
  spv::Id expectedBits = builder.createOp(spv::OpAtomicLoad, uint, {pointer, scope, semantics});
  spv::Id expected = builder.createUnaryOp(spv::OpBitcast, rt, expectedBits);
  spv::Id operand = value(a.getValue());
  spv::Id desired = 0;
  switch (kind) {
  case K::Add: desired = builder.createBinOp(spv::OpFAdd, rt, expected, operand); break;
  case K::Sub: desired = builder.createBinOp(spv::OpFSub, rt, expected, operand); break;
  case K::Min: desired = builder.createBuiltinCall(rt, glslImport, GLSLstd450NMin, {expected, operand}); break;
  case K::Max: desired = builder.createBuiltinCall(rt, glslImport, GLSLstd450NMax, {expected, operand}); break;
  default:
    return a.emitError("this atomic operation does not apply to floats");
  }
  spv::Id desiredBits = builder.createUnaryOp(spv::OpBitcast, uint, desired);
  spv::Id found = builder.createOp(spv::OpAtomicCompareExchange, uint,
                                   {pointer, scope, semantics, semantics, desiredBits, expectedBits});
  builder.createStore(expected, resultVar);
  spv::Id done = builder.createBinOp(spv::OpIEqual, builder.makeBoolType(), found, expectedBits);
  builder.createConditionalBranch(done, &blocks.merge, &blocks.continue_target);
  builder.setBuildPoint(&blocks.continue_target);
  builder.createBranch(&blocks.head);
  builder.closeLoop();
  builder.setBuildPoint(&blocks.merge);
  define(a.getResult(), builder.createLoad(resultVar, spv::NoPrecision));
  return success();
}

PixelKind pixelKindOf(Type imageType) {
  if (auto volume = dyn_cast<VolumeType>(imageType))
    return volume.getPixelKind();
  return cast<ImageType>(imageType).getPixelKind();
}

void Emitter::emitCompareExchange(AtomicCompareExchangeOp a) {
  Type t = a.getType();
  spv::Id uint = builder.makeUintType(32);
  spv::Id scope = uintConstant(spv::ScopeDevice);
  spv::Id semantics = uintConstant(spv::MemorySemanticsMaskNone);
  if (t.isF32()) {
    spv::Id pointer = bufferElement(a.getBuffer(), a.getIndex(), true);
    spv::Id expected = builder.createUnaryOp(spv::OpBitcast, uint, value(a.getExpected()));
    spv::Id desired = builder.createUnaryOp(spv::OpBitcast, uint, value(a.getDesired()));
    spv::Id old = builder.createOp(spv::OpAtomicCompareExchange, uint,
                                   {pointer, scope, semantics, semantics, desired, expected});
    define(a.getResult(), builder.createUnaryOp(spv::OpBitcast, regType(t), old));
    return;
  }
  if (t.isInteger(64)) {
    builder.addCapability(spv::CapabilityInt64Atomics);
    capabilities.insert("Int64Atomics");
  }
  spv::Id pointer = bufferElement(a.getBuffer(), a.getIndex());
  define(a.getResult(), builder.createOp(spv::OpAtomicCompareExchange, regType(t),
                                         {pointer, scope, semantics, semantics,
                                          value(a.getDesired()), value(a.getExpected())}));
  return;
}

void Emitter::emitImageRead(ImageReadOp r) {
  // The raw integers through the sampled uint view, converted as the
  // storage (PixelStorage code in desc.w) says: unorm BYTE/SHORT
  // divided by 255 or 65535 (one rounding), HALF unpacked, FLOAT
  // reinterpreted, signed channels sign-extended; the channels the
  // storage lacks read (0, 0, 0, 1).
  const Resource &res = state().resources[r.getImage()];
  PixelKind kind = pixelKindOf(r.getImage().getType());
  spv::Id uint = builder.makeUintType(32), f32 = builder.makeFloatType(32);
  spv::Id uvec4 = builder.makeVectorType(uint, 4);
  spv::Id bt = builder.makeBoolType();
  spv::Id storage = builder.createCompositeExtract(res.desc, uint, 3);
  spv::Id group = builder.createBinOp(spv::OpUMod, uint, storage, uintConstant(3));
  spv::Id channels = builder.createTriOp(
      spv::OpSelect, uint, builder.createBinOp(spv::OpIEqual, bt, group, uintConstant(2)),
      uintConstant(4), builder.createBinOp(spv::OpIAdd, uint, group, uintConstant(1)));
  spv::Id rawImage = builder.createLoad(res.rawVariable, spv::NoPrecision);
  Type coordType = r.getCoord().getType();
  spv::Id coord = builder.createUnaryOp(
      spv::OpBitcast, builder.makeVectorType(builder.makeIntType(32), int(lanes(coordType))),
      value(r.getCoord()));
  spv::Id rawTexel = builder.createOp(
      spv::OpImageFetch, uvec4,
      std::vector<spv::IdImmediate>{{true, rawImage},
                                    {true, coord},
                                    {false, unsigned(spv::ImageOperandsLodMask)},
                                    {true, builder.makeIntConstant(0)}});
  std::vector<spv::Id> lanesOut;
  for (unsigned c = 0; c < 4; ++c) {
    spv::Id v = builder.createCompositeExtract(rawTexel, uint, c);
    spv::Id present = builder.createBinOp(spv::OpULessThan, bt, uintConstant(c), channels);
    if (kind == PixelKind::Float) {
      spv::Id isByte = builder.createBinOp(spv::OpULessThan, bt, storage, uintConstant(3));
      spv::Id isUnorm = builder.createBinOp(spv::OpULessThan, bt, storage, uintConstant(6));
      spv::Id isHalf = builder.createBinOp(spv::OpULessThan, bt, storage, uintConstant(12));
      spv::Id scale = builder.createTriOp(spv::OpSelect, f32, isByte,
                                          builder.makeFloatConstant(255.0f),
                                          builder.makeFloatConstant(65535.0f));
      spv::Id unorm = precise(builder.createBinOp(
          spv::OpFDiv, f32, builder.createUnaryOp(spv::OpConvertUToF, f32, v), scale));
      spv::Id half = builder.createCompositeExtract(
          builder.createBuiltinCall(builder.makeVectorType(f32, 2), glslImport,
                                    GLSLstd450UnpackHalf2x16, {v}),
          f32, 0);
      spv::Id single = builder.createUnaryOp(spv::OpBitcast, f32, v);
      spv::Id converted = builder.createTriOp(
          spv::OpSelect, f32, isUnorm, unorm,
          builder.createTriOp(spv::OpSelect, f32, isHalf, half, single));
      spv::Id missing = builder.makeFloatConstant(c == 3 ? 1.0f : 0.0f);
      lanesOut.push_back(builder.createTriOp(spv::OpSelect, f32, present, converted, missing));
    } else {
      if (kind == PixelKind::Int) {
        // Sign-extend BYTE (codes 0-2) and SHORT (3-5) channels.
        spv::Id shift = builder.createTriOp(
            spv::OpSelect, uint,
            builder.createBinOp(spv::OpULessThan, bt, storage, uintConstant(3)),
            uintConstant(24),
            builder.createTriOp(
                spv::OpSelect, uint,
                builder.createBinOp(spv::OpULessThan, bt, storage, uintConstant(6)),
                uintConstant(16), uintConstant(0)));
        v = builder.createBinOp(spv::OpShiftRightArithmetic, uint,
                                builder.createBinOp(spv::OpShiftLeftLogical, uint, v, shift),
                                shift);
      }
      lanesOut.push_back(builder.createTriOp(spv::OpSelect, uint, present, v,
                                             uintConstant(c == 3 ? 1 : 0)));
    }
  }
  define(r.getResult(), builder.createCompositeConstruct(regType(r.getType()), lanesOut));
  return;
}

void Emitter::emitImageWrite(ImageWriteOp w) {
  const Resource &res = state().resources[w.getImage()];
  spv::Id image = builder.createLoad(res.variable, spv::NoPrecision);
  spv::Id texel = value(w.getValue());
  PixelKind kind = pixelKindOf(w.getImage().getType());
  if (kind != PixelKind::Float) {
    // Integer channels narrower than 32 bits keep the low bits
    // (Luisa truncates; _SINT/_UINT formats would saturate): shift
    // them to the top and back, by 24 for BYTE, 16 for SHORT storage
    // (PixelStorage codes 0-2 and 3-5, in desc.w).
    spv::Id uint = builder.makeUintType(32), uvec4 = builder.makeVectorType(uint, 4);
    spv::Id bt = builder.makeBoolType();
    spv::Id storage = builder.createCompositeExtract(res.desc, uint, 3);
    spv::Id isByte = builder.createBinOp(spv::OpULessThan, bt, storage, uintConstant(3));
    spv::Id isShort = builder.createBinOp(spv::OpULessThan, bt, storage, uintConstant(6));
    spv::Id shift = builder.createTriOp(
        spv::OpSelect, uint, isByte, uintConstant(24),
        builder.createTriOp(spv::OpSelect, uint, isShort, uintConstant(16), uintConstant(0)));
    spv::Id shifts = builder.createCompositeConstruct(uvec4, {shift, shift, shift, shift});
    texel = builder.createBinOp(spv::OpShiftLeftLogical, uvec4, texel, shifts);
    texel = builder.createBinOp(kind == PixelKind::Int ? spv::OpShiftRightArithmetic
                                                       : spv::OpShiftRightLogical,
                                uvec4, texel, shifts);
  }
  if (kind == PixelKind::Float) {
    // HALF storage (codes 9-11): round to half precision here, to
    // nearest even (drivers' conversions may truncate); the device's
    // conversion of the rounded value is then exact.
    spv::Id uint = builder.makeUintType(32);
    spv::Id uvec4 = builder.makeVectorType(uint, 4), vec4 = regType(w.getValue().getType());
    spv::Id bt = builder.makeBoolType(), bvec4 = builder.makeVectorType(bt, 4);
    auto splat4 = [&](spv::Id scalar, spv::Id type) {
      return builder.makeCompositeConstant(type, {scalar, scalar, scalar, scalar});
    };
    spv::Id storage = builder.createCompositeExtract(res.desc, uint, 3);
    spv::Id isHalf = builder.createBinOp(
        spv::OpLogicalAnd, bt,
        builder.createBinOp(spv::OpUGreaterThanEqual, bt, storage, uintConstant(9)),
        builder.createBinOp(spv::OpULessThanEqual, bt, storage, uintConstant(11)));
    spv::Id magnitude = builder.createBuiltinCall(vec4, glslImport, GLSLstd450FAbs, {texel});
    spv::Id exponent = builder.createBinOp(
        spv::OpShiftRightLogical, uvec4, builder.createUnaryOp(spv::OpBitcast, uvec4, magnitude),
        splat4(uintConstant(23), uvec4));
    // The quantum: 2^(max(e, -14) - 10) in half terms, as f32 bits.
    spv::Id quantumExponent = builder.createBinOp(
        spv::OpISub, uvec4,
        builder.createBuiltinCall(uvec4, glslImport, GLSLstd450UMax,
                                  {exponent, splat4(uintConstant(113), uvec4)}),
        splat4(uintConstant(10), uvec4));
    spv::Id quantum = builder.createUnaryOp(
        spv::OpBitcast, vec4,
        builder.createBinOp(spv::OpShiftLeftLogical, uvec4, quantumExponent,
                            splat4(uintConstant(23), uvec4)));
    spv::Id inverse = builder.createUnaryOp(
        spv::OpBitcast, vec4,
        builder.createBinOp(spv::OpShiftLeftLogical, uvec4,
                            builder.createBinOp(spv::OpISub, uvec4, splat4(uintConstant(254), uvec4),
                                                quantumExponent),
                            splat4(uintConstant(23), uvec4)));
    spv::Id rounded = precise(builder.createBinOp(
        spv::OpFMul, vec4,
        builder.createBuiltinCall(vec4, glslImport, GLSLstd450RoundEven,
                                  {precise(builder.createBinOp(spv::OpFMul, vec4, texel, inverse))}),
        quantum));
    spv::Id tooLarge = builder.createBinOp(
        spv::OpFOrdGreaterThan, bvec4,
        builder.createBuiltinCall(vec4, glslImport, GLSLstd450FAbs, {rounded}),
        splat4(builder.makeFloatConstant(65504.0f), vec4));
    spv::Id infinity = builder.createBuiltinCall(
        vec4, glslImport, GLSLstd450FSign, {rounded});
    infinity = precise(builder.createBinOp(
        spv::OpFMul, vec4, infinity,
        splat4(builder.makeFloatConstant(std::numeric_limits<float>::infinity()), vec4)));
    rounded = builder.createTriOp(spv::OpSelect, vec4, tooLarge, infinity, rounded);
    texel = builder.createTriOp(spv::OpSelect, vec4, isHalf, rounded, texel);
  }
  if (kind == PixelKind::Int)
    texel = builder.createUnaryOp(spv::OpBitcast,
                                  builder.makeVectorType(builder.makeIntType(32), 4), texel);
  builder.createNoResultOp(spv::OpImageWrite, {image, value(w.getCoord()), texel});
  return;
}

LogicalResult Emitter::emitLuisa(Operation &op) {
  spv::Id uint = builder.makeUintType(32);
  spv::Id uvec3 = builder.makeVectorType(uint, 3);
  auto ref = [&](Value v) { return state().refs.lookup(v); };
  return llvm::TypeSwitch<Operation *, LogicalResult>(&op)
      .Case([&](VarOp v) {
        Type pointee = cast<RefType>(v.getType()).getPointee();
        // Function variables live at the function's entry; the value is
        // stored where the op is, so that every execution (each iteration of
        // a loop around it) starts afresh.
        spv::Id var = builder.createVariable(spv::NoPrecision, spv::StorageClassFunction,
                                             regType(pointee), nullptr);
        if (!v.getUninitialized())
          builder.createStore(v.getInit() ? value(v.getInit())
                                          : builder.makeNullConstant(regType(pointee)),
                              var);
        state().refs[v.getResult()] = {var, spv::StorageClassFunction, true};
        return success();
      })
      .Case([&](SharedOp s) {
        Type pointee = cast<RefType>(s.getType()).getPointee();
        spv::Id var = builder.createVariable(spv::NoPrecision, spv::StorageClassWorkgroup,
                                             regType(pointee), "shared");
        kernel->interface.insert(var);
        state().refs[s.getResult()] = {var, spv::StorageClassWorkgroup, false};
        return success();
      })
      .Case([&](LoadOp l) {
        define(l.getResult(), builder.createLoad(ref(l.getRef()).pointer, spv::NoPrecision));
        return success();
      })
      .Case([&](StoreOp s) {
        builder.createStore(value(s.getValue()), ref(s.getRef()).pointer);
        return success();
      })
      .Case([&](MemberOp m) {
        Ref base = ref(m.getBase());
        spv::Id pointer = accessChain(base.storage, base.pointer,
                                                    {uintConstant(unsigned(m.getIndex()))});
        state().refs[m.getResult()] = {pointer, base.storage, false};
        return success();
      })
      .Case([&](IndexOp i) {
        Ref base = ref(i.getBase());
        spv::Id pointer = accessChain(base.storage, base.pointer, {value(i.getIndex())});
        state().refs[i.getResult()] = {pointer, base.storage, false};
        return success();
      })
      .Case([&](MakeOp m) {
        std::vector<spv::Id> parts;
        for (Value member : m.getMembers())
          parts.push_back(value(member));
        define(m.getResult(), builder.createCompositeConstruct(regType(m.getType()), parts));
        return success();
      })
      .Case([&](ExtractOp e) {
        define(e.getResult(), builder.createCompositeExtract(
                                  value(e.getAggregate()), regType(e.getType()),
                                  unsigned(e.getIndex())));
        return success();
      })
      .Case([&](InsertOp i) {
        define(i.getResult(), builder.createCompositeInsert(
                                  value(i.getValue()), value(i.getAggregate()),
                                  regType(i.getType()), unsigned(i.getIndex())));
        return success();
      })
      .Case([&](DispatchIdOp d) {
        define(d.getResult(), loadUvec3(builtinVar(spv::BuiltInGlobalInvocationId, "luisa_dispatch_id")));
        return success();
      })
      .Case([&](ThreadIdOp d) {
        define(d.getResult(), loadUvec3(builtinVar(spv::BuiltInLocalInvocationId, "luisa_thread_id")));
        return success();
      })
      .Case([&](BlockIdOp d) {
        define(d.getResult(), loadUvec3(builtinVar(spv::BuiltInWorkgroupId, "luisa_block_id")));
        return success();
      })
      .Case([&](BlockSizeOp d) {
        auto b = kernel->blockSize;
        define(d.getResult(), builder.makeCompositeConstant(
                                  uvec3, {uintConstant(b[0]), uintConstant(b[1]), uintConstant(b[2])}));
        return success();
      })
      .Case([&](DispatchSizeOp d) {
        spv::Id size = builder.createLoad(
            accessChain(spv::StorageClassPushConstant, kernel->dispatchSizeVar,
                                      {uintConstant(0)}),
            spv::NoPrecision);
        define(d.getResult(), builder.createRvalueSwizzle(spv::NoPrecision, uvec3, size, {0, 1, 2}));
        return success();
      })
      .Case([&](BarrierOp) {
        builder.createControlBarrier(spv::ScopeWorkgroup, spv::ScopeWorkgroup,
                                     spv::MemorySemanticsMask(spv::MemorySemanticsAcquireReleaseMask |
                                                              spv::MemorySemanticsWorkgroupMemoryMask |
                                                              spv::MemorySemanticsUniformMemoryMask));
        return success();
      })
      .Case([&](AddressReadOp r) {
        // A word through a PhysicalStorageBuffer pointer (buffer device
        // addresses; run() chose the PhysicalStorageBuffer64 model).
        spv::Id uint = builder.makeUintType(32);
        spv::Id pointerType = builder.makePointer(spv::StorageClassPhysicalStorageBuffer, uint);
        spv::Id pointer = builder.createUnaryOp(spv::OpConvertUToPtr, pointerType,
                                                value(r.getAddress()));
        define(r.getResult(),
               builder.createLoad(pointer, spv::NoPrecision, spv::MemoryAccessAlignedMask,
                                  spv::ScopeMax, 4));
        return success();
      })
      .Case([&](BufferReadOp r) {
        spv::Id inRange = checkIndex(&op, r.getBuffer(), r.getIndex());
        if (!inRange) {
          spv::Id loaded = builder.createLoad(bufferElement(r.getBuffer(), r.getIndex()),
                                              spv::NoPrecision);
          define(r.getResult(), fromStorage(r.getType(), loaded));
          return success();
        }
        // Branch-free: the element at index 0 when out of range (the view
        // has one unless it is empty, then the buffer's first bytes), then
        // zero; only the record is behind a branch.
        spv::Id uint = builder.makeUintType(32);
        spv::Id safe = builder.createTriOp(spv::OpSelect, uint, inRange, value(r.getIndex()),
                                           uintConstant(0));
        const Resource &res = state().resources[r.getBuffer()];
        spv::Id pointer = accessChain(spv::StorageClassStorageBuffer, res.variable,
                                      {uintConstant(0),
                                       builder.createBinOp(spv::OpIAdd, uint, res.offset, safe)});
        spv::Id loaded = fromStorage(r.getType(), builder.createLoad(pointer, spv::NoPrecision));
        spv::Id type = regType(r.getType());
        define(r.getResult(),
               builder.createTriOp(spv::OpSelect, type, inRange, loaded, builder.makeNullConstant(type)));
        return success();
      })
      .Case([&](BufferWriteOp w) {
        spv::Id inRange = checkIndex(&op, w.getBuffer(), w.getIndex());
        guarded(inRange, 0, [&] {
          builder.createStore(toStorage(w.getValue().getType(), value(w.getValue())),
                              bufferElement(w.getBuffer(), w.getIndex()));
          return spv::Id(0);
        });
        return success();
      })
      .Case([&](BufferSizeOp s) {
        define(s.getResult(), state().resources[s.getBuffer()].size);
        return success();
      })
      .Case([&](AtomicOp a) -> LogicalResult {
        spv::Id inRange = checkIndex(&op, a.getBuffer(), a.getIndex());
        if (!inRange)
          return emitAtomic(a);
        LogicalResult result = success();
        define(a.getResult(), guarded(inRange, regType(a.getType()), [&] {
                 result = emitAtomic(a);
                 return value(a.getResult());
               }));
        return result;
      })
      .Case([&](AtomicCompareExchangeOp a) {
        spv::Id inRange = checkIndex(&op, a.getBuffer(), a.getIndex());
        spv::Id checkedResult = guarded(inRange, regType(a.getType()), [&] {
          emitCompareExchange(a);
          return value(a.getResult());
        });
        define(a.getResult(), checkedResult);
        return success();
      })
      .Case([&](ImageReadOp r) {
        spv::Id inRange = checkTexel(&op, r.getImage(), r.getCoord());
        define(r.getResult(), guarded(inRange, regType(r.getType()), [&] {
                 emitImageRead(r);
                 return value(r.getResult());
               }));
        return success();
      })
      .Case([&](ImageWriteOp w) {
        spv::Id inRange = checkTexel(&op, w.getImage(), w.getCoord());
        guarded(inRange, 0, [&] {
          emitImageWrite(w);
          return spv::Id(0);
        });
        return success();
      })
      .Case([&](ImageSizeOp s) {
        const Resource &res = state().resources[s.getImage()];
        bool volume = isa<VolumeType>(s.getImage().getType());
        std::vector<unsigned> channels = volume ? std::vector<unsigned>{0, 1, 2}
                                                : std::vector<unsigned>{0, 1};
        define(s.getResult(), builder.createRvalueSwizzle(spv::NoPrecision, regType(s.getType()),
                                                          res.desc, channels));
        return success();
      })
      .Case([&](IsNanOp i) {
        define(i.getResult(), builder.createUnaryOp(spv::OpIsNan, regType(i.getType()),
                                                    value(i.getOperand())));
        return success();
      })
      .Case([&](IsInfOp i) {
        define(i.getResult(), builder.createUnaryOp(spv::OpIsInf, regType(i.getType()),
                                                    value(i.getOperand())));
        return success();
      })
      .Case([&](AnyOp a) {
        define(a.getResult(), builder.createUnaryOp(spv::OpAny, builder.makeBoolType(),
                                                    value(a.getOperand())));
        return success();
      })
      .Case([&](AllOp a) {
        define(a.getResult(), builder.createUnaryOp(spv::OpAll, builder.makeBoolType(),
                                                    value(a.getOperand())));
        return success();
      })
      .Case([&](CallOp c) -> LogicalResult {
        auto callee = module.lookupSymbol<CallableOp>(c.getCalleeAttr());
        FailureOr<spv::Function *> function = specialize(callee, c);
        if (failed(function))
          return failure();
        std::vector<spv::Id> args;
        // By-reference arguments that are not whole local variables go
        // through a temporary (logical addressing passes only variables).
        llvm::SmallVector<std::pair<spv::Id, spv::Id>> copyBack;
        for (Value v : c.getOperands()) {
          Type t = v.getType();
          if (isa<BufferType>(t)) {
            const Resource &r = state().resources[v];
            args.push_back(r.offset);
            args.push_back(r.size);
          } else if (isa<ImageType, VolumeType>(t)) {
            args.push_back(state().resources[v].desc);
          } else if (auto refType = dyn_cast<RefType>(t)) {
            Ref r = ref(v);
            if (r.isVariable && r.storage == spv::StorageClassFunction) {
              args.push_back(r.pointer);
            } else {
              spv::Id temporary = builder.createVariable(
                  spv::NoPrecision, spv::StorageClassFunction, regType(refType.getPointee()), "arg");
              builder.createStore(builder.createLoad(r.pointer, spv::NoPrecision), temporary);
              args.push_back(temporary);
              copyBack.push_back({temporary, r.pointer});
            }
          } else {
            args.push_back(value(v));
          }
        }
        spv::Id result = builder.createFunctionCall(*function, args);
        for (auto [temporary, target] : copyBack)
          builder.createStore(builder.createLoad(temporary, spv::NoPrecision), target);
        if (c.getNumResults() != 0)
          define(c.getResult(0), result);
        return success();
      })
      .Case([&](AssumeOp) { return success(); })
      .Case([&](YieldOp) { return success(); })
      .Default([&](Operation *o) { return emitControlFlow(*o); });
}

LogicalResult Emitter::emitControlFlow(Operation &op) {
  return llvm::TypeSwitch<Operation *, LogicalResult>(&op)
      .Case([&](ReturnOp r) {
        if (state().isKernel)
          flushErrors();
        if (r.getNumOperands() == 0)
          builder.makeReturn(false);
        else
          builder.makeReturn(false, value(r.getOperand(0)));
        return success();
      })
      .Case([&](UnreachableOp) {
        builder.makeStatementTerminator(spv::OpUnreachable, "post-unreachable");
        return success();
      })
      .Case([&](BreakOp) {
        if (state().breakables.back())
          builder.createLoopExit();
        else
          builder.addSwitchBreak();
        return success();
      })
      .Case([&](ContinueOp) {
        builder.createLoopContinue();
        return success();
      })
      .Case([&](IfOp i) -> LogicalResult {
        spv::Builder::If ifBuilder(value(i.getCondition()), spv::SelectionControlMaskNone, builder);
        if (failed(emitRegion(i.getThenRegion())))
          return failure();
        if (!i.getElseRegion().empty()) {
          ifBuilder.makeBeginElse();
          if (failed(emitRegion(i.getElseRegion())))
            return failure();
        }
        ifBuilder.makeEndIf();
        return success();
      })
      .Case([&](LoopOp l) -> LogicalResult {
        spv::Builder::LoopBlocks &blocks = builder.makeNewLoop();
        builder.createBranch(&blocks.head);
        builder.setBuildPoint(&blocks.head);
        builder.createLoopMerge(&blocks.merge, &blocks.continue_target,
                                spv::LoopControlMaskNone, {});
        builder.createBranch(&blocks.body);
        builder.setBuildPoint(&blocks.body);
        state().breakables.push_back(true);
        LogicalResult result = emitRegion(l.getBody());
        state().breakables.pop_back();
        if (failed(result))
          return failure();
        if (!terminated())
          builder.createBranch(&blocks.continue_target);
        builder.setBuildPoint(&blocks.continue_target);
        builder.createBranch(&blocks.head);
        builder.closeLoop();
        builder.setBuildPoint(&blocks.merge);
        return success();
      })
      .Case([&](ForOp f) -> LogicalResult {
        Type t = f.getLowerBound().getType();
        spv::Id rt = regType(t);
        spv::Id bt = builder.makeBoolType();
        spv::Id counter = builder.createVariable(spv::NoPrecision, spv::StorageClassFunction, rt, "i");
        builder.createStore(value(f.getLowerBound()), counter);
        spv::Id ub = value(f.getUpperBound()), step = value(f.getStep());
        bool isUnsigned = f.getIsUnsigned();
        spv::Builder::LoopBlocks &blocks = builder.makeNewLoop();
        builder.createBranch(&blocks.head);
        builder.setBuildPoint(&blocks.head);
        builder.createLoopMerge(&blocks.merge, &blocks.continue_target,
                                spv::LoopControlMaskNone, {});
        // The merge instruction must end the header: the test has a block
        // of its own.
        spv::Block &test = builder.makeNewBlock();
        builder.createBranch(&test);
        builder.setBuildPoint(&test);
        spv::Id i = builder.createLoad(counter, spv::NoPrecision);
        auto less = [&](spv::Id a, spv::Id b) {
          return builder.createBinOp(isUnsigned ? spv::OpULessThan : spv::OpSLessThan, bt, a, b);
        };
        spv::Id condition;
        APInt constantStep;
        if (matchPattern(f.getStep(), m_ConstantInt(&constantStep))) {
          condition = constantStep.isNegative() ? less(ub, i) : less(i, ub);
        } else {
          spv::Id positive = builder.createBinOp(spv::OpSGreaterThan, bt, step,
                                                 constantLike(t, 0, 0));
          condition = builder.createTriOp(spv::OpSelect, bt, positive, less(i, ub), less(ub, i));
        }
        builder.createConditionalBranch(condition, &blocks.body, &blocks.merge);
        builder.setBuildPoint(&blocks.body);
        define(f.getInductionVar(), i);
        state().breakables.push_back(true);
        LogicalResult result = emitRegion(f.getBody());
        state().breakables.pop_back();
        if (failed(result))
          return failure();
        if (!terminated())
          builder.createBranch(&blocks.continue_target);
        builder.setBuildPoint(&blocks.continue_target);
        builder.createStore(builder.createBinOp(spv::OpIAdd, rt,
                                                builder.createLoad(counter, spv::NoPrecision), step),
                            counter);
        builder.createBranch(&blocks.head);
        builder.closeLoop();
        builder.setBuildPoint(&blocks.merge);
        return success();
      })
      .Case([&](SwitchOp s) -> LogicalResult {
        Type t = s.getValue().getType();
        unsigned width = bits(t);
        if (width > 32)
          return op.emitError("SPIR-V code generation supports switches on integers of at most 32 bits");
        // Narrow selectors are widened; their case values wrap the same way.
        spv::Id selector = value(s.getValue());
        uint64_t mask = width == 32 ? 0xffffffffu : (uint64_t{1} << width) - 1;
        if (width < 32)
          selector = builder.createUnaryOp(spv::OpUConvert, builder.makeUintType(32), selector);
        std::vector<int> caseValues, valueToSegment;
        int segments = int(s.getCases().size()) + 1;
        for (auto [i, v] : llvm::enumerate(s.getCases())) {
          caseValues.push_back(int(uint32_t(uint64_t(v) & mask)));
          valueToSegment.push_back(int(i));
        }
        std::vector<spv::Block *> segmentBlocks;
        builder.makeSwitch(selector, spv::SelectionControlMaskNone, segments,
                           caseValues, valueToSegment, segments - 1, segmentBlocks);
        state().breakables.push_back(false);
        auto emitSegment = [&](Region &region, int segment) -> LogicalResult {
          builder.nextSwitchSegment(segmentBlocks, segment);
          if (failed(emitRegion(region)))
            return failure();
          // No fall-through: a region that ends normally leaves the switch.
          if (!terminated())
            builder.addSwitchBreak();
          return success();
        };
        for (auto [i, region] : llvm::enumerate(s.getCaseRegions()))
          if (failed(emitSegment(region, int(i))))
            return failure();
        if (failed(emitSegment(s.getDefaultRegion(), segments - 1)))
          return failure();
        state().breakables.pop_back();
        builder.endSwitch(segmentBlocks);
        return success();
      })
      .Default([&](Operation *o) {
        return o->emitError() << "SPIR-V code generation does not support '" << o->getName()
                              << "' yet";
      });
}

// ---------------------------------------------------------------------------
// Module
// ---------------------------------------------------------------------------

LogicalResult Emitter::run(std::vector<uint32_t> &binary, SmallVectorImpl<KernelInfo> *kernels) {
  bool addresses = module.walk([](AddressReadOp) { return WalkResult::interrupt(); })
                       .wasInterrupted();
  builder.setMemoryModel(addresses ? spv::AddressingModelPhysicalStorageBuffer64
                                   : spv::AddressingModelLogical,
                         spv::MemoryModelGLSL450);
  builder.addCapability(spv::CapabilityShader);
  if (addresses) {
    builder.addCapability(spv::CapabilityPhysicalStorageBufferAddresses);
    capabilities.insert("PhysicalStorageBufferAddresses");
  }
  glslImport = builder.import("GLSL.std.450");
  llvm::SmallVector<KernelInfo> infos;
  for (auto kernelOp : module.getOps<KernelOp>())
    if (failed(emitKernel(kernelOp, infos.emplace_back())))
      return failure();
  if (infos.empty())
    return module.emitError("SPIR-V code generation needs at least one luisa.kernel");
  builder.postProcess();
  binary.clear();
  builder.dump(binary);
  if (kernels)
    for (KernelInfo &info : infos) {
      info.capabilities.assign(capabilities.begin(), capabilities.end());
      if (info.errorsBinding)
        info.sites = sites;
      kernels->push_back(std::move(info));
    }
  return success();
}

spv_target_env kTargetEnv = SPV_ENV_VULKAN_1_2;

spvtools::ValidatorOptions validatorOptions() {
  spvtools::ValidatorOptions o;
  o.SetScalarBlockLayout(true);
  return o;
}

} // namespace

bool validate(const std::vector<uint32_t> &binary, std::string &message) {
  spvtools::SpirvTools tools(kTargetEnv);
  message.clear();
  tools.SetMessageConsumer([&](spv_message_level_t, const char *, const spv_position_t &position,
                               const char *text) {
    if (!message.empty())
      message += "\n";
    message += "word " + std::to_string(position.index) + ": " + text;
  });
  return tools.Validate(binary.data(), binary.size(), validatorOptions());
}

std::string disassemble(const std::vector<uint32_t> &binary) {
  spvtools::SpirvTools tools(kTargetEnv);
  std::string text, error;
  tools.SetMessageConsumer([&](spv_message_level_t, const char *, const spv_position_t &,
                               const char *message) { error += message; });
  if (!tools.Disassemble(binary, &text, SPV_BINARY_TO_TEXT_OPTION_FRIENDLY_NAMES |
                                            SPV_BINARY_TO_TEXT_OPTION_INDENT))
    return "; disassembly failed: " + error + "\n";
  return text;
}

FailureOr<std::vector<uint32_t>> translateToSpirv(ModuleOp module, const CodegenOptions &options,
                                                  SmallVectorImpl<KernelInfo> *kernels) {
  PassManager pm(module.getContext());
  pm.addPass(createExpandMath());
  if (failed(pm.run(module)))
    return failure();
  Emitter emitter(module, options);
  std::vector<uint32_t> binary;
  if (failed(emitter.run(binary, kernels)))
    return failure();
  std::string message;
  if (!validate(binary, message))
    return module.emitError() << "internal error: the SPIR-V code generator produced a module "
                                 "that spirv-val rejects:\n"
                              << message << "\n"
                              << disassemble(binary);
  if (options.optimize) {
    spvtools::Optimizer optimizer(kTargetEnv);
    optimizer.RegisterPerformancePasses();
    std::vector<uint32_t> optimized;
    spvtools::OptimizerOptions optimizerOptions;
    optimizerOptions.set_validator_options(validatorOptions());
    if (!optimizer.Run(binary.data(), binary.size(), &optimized, optimizerOptions))
      return module.emitError("internal error: spirv-opt failed on the generated module");
    binary = std::move(optimized);
  }
  return binary;
}

void registerToSpirvTranslation() {
  static llvm::cl::opt<bool> text("luisa-spirv-text",
                                  llvm::cl::desc("SPIR-V: write the disassembly, not the binary"),
                                  llvm::cl::init(false));
  static llvm::cl::opt<bool> fastMath(
      "luisa-spirv-fast-math",
      llvm::cl::desc("SPIR-V: the driver's GLSL.std.450 math, float ops may contract"),
      llvm::cl::init(false));
  static llvm::cl::opt<bool> boundsChecks(
      "luisa-spirv-bounds-checks",
      llvm::cl::desc("SPIR-V: check buffer indices and texel coordinates, recording errors"),
      llvm::cl::init(false));
  static llvm::cl::opt<bool> optimize("luisa-spirv-optimize",
                                      llvm::cl::desc("SPIR-V: run spirv-opt's performance passes"),
                                      llvm::cl::init(false));
  mlir::TranslateFromMLIRRegistration registration(
      "luisa-to-spirv", "translate the luisa dialect to SPIR-V for Vulkan compute",
      [](Operation *op, raw_ostream &output) -> LogicalResult {
        auto module = dyn_cast<ModuleOp>(op);
        if (!module)
          return op->emitError("expected a module");
        CodegenOptions options;
        options.optimize = optimize;
        options.fastMath = fastMath;
        options.boundsChecks = boundsChecks;
        FailureOr<std::vector<uint32_t>> binary = translateToSpirv(module, options);
        if (failed(binary))
          return failure();
        if (text)
          output << disassemble(*binary);
        else
          output.write(reinterpret_cast<const char *>(binary->data()),
                       binary->size() * sizeof(uint32_t));
        return success();
      },
      [](DialectRegistry &registry) { registerLuisaDialects(registry); });
}

} // namespace luisa::spirv

//===- ConvertLuisaToLLVM.cpp - luisa dialect to the LLVM dialect ---------===//
//
// The convert-luisa-to-llvm pass. It runs in three steps:
//
//  1. Functions. Every luisa.kernel and luisa.callable becomes a func.func
//     with a trailing `!llvm.ptr` argument, the thread context of ABI.h. The
//     ops that need the context or the function's entry block (variables,
//     shared memory, thread queries, barriers, calls, images, returns) are
//     lowered here, directly to the LLVM dialect where their operands allow,
//     with unrealized casts standing in for not yet converted values.
//  2. Control flow. The structured ops (if, loop, for, switch) are flattened
//     into a CFG of `cf` branches; break and continue become branches to the
//     exit and latch blocks of the enclosing construct.
//  3. Values. A dialect conversion with an LLVMTypeConverter that knows the
//     luisa types lowers the remaining luisa ops together with the upstream
//     arith, math, vector, cf and func conversions.
//
// Memory layout (docs/ir.md) is exact: structs become packed LLVM structs
// with explicit padding, bools occupy a byte in memory (`i8`, `vector<N x
// i8>`) and are `i1` in registers.
//
//===----------------------------------------------------------------------===//

#include "luisa/codegen/cpu/ABI.h"
#include "luisa/codegen/cpu/CpuCodegen.h"

#include "luisa/ir/Layout.h"
#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/LuisaOps.h"
#include "luisa/ir/LuisaTypes.h"

#include "mlir/Conversion/ArithToLLVM/ArithToLLVM.h"
#include "mlir/Conversion/ControlFlowToLLVM/ControlFlowToLLVM.h"
#include "mlir/Conversion/FuncToLLVM/ConvertFuncToLLVM.h"
#include "mlir/Conversion/LLVMCommon/ConversionTarget.h"
#include "mlir/Conversion/LLVMCommon/Pattern.h"
#include "mlir/Conversion/LLVMCommon/TypeConverter.h"
#include "mlir/Conversion/MathToLLVM/MathToLLVM.h"
#include "mlir/Conversion/MathToLibm/MathToLibm.h"
#include "mlir/Conversion/VectorToLLVM/ConvertVectorToLLVM.h"
#include "mlir/Dialect/Arith/IR/Arith.h"
#include "mlir/Dialect/ControlFlow/IR/ControlFlowOps.h"
#include "mlir/Dialect/Func/IR/FuncOps.h"
#include "mlir/Dialect/LLVMIR/LLVMDialect.h"
#include "mlir/Dialect/Math/IR/Math.h"
#include "mlir/Dialect/Vector/IR/VectorOps.h"
#include "mlir/IR/Matchers.h"
#include "mlir/IR/PatternMatch.h"
#include "mlir/Pass/Pass.h"
#include "mlir/Transforms/DialectConversion.h"

using namespace mlir;
using namespace luisa::ir;
namespace abi = luisa::cpu::abi;

namespace {

//===----------------------------------------------------------------------===//
// Types
//===----------------------------------------------------------------------===//

bool isBoolLike(Type type) { return getElementTypeOrSelf(type).isInteger(1); }

/// Converts luisa types to LLVM types. Value types map to their register form
/// (aggregates in their memory form), references and resources to `!llvm.ptr`.
class LuisaTypeConverter : public LLVMTypeConverter {
public:
  explicit LuisaTypeConverter(MLIRContext *context)
      : LLVMTypeConverter(context) {
    auto pointer = [context](Type) -> Type {
      return LLVM::LLVMPointerType::get(context);
    };
    addConversion([pointer](RefType t) { return pointer(t); });
    addConversion([pointer](BufferType t) { return pointer(t); });
    addConversion([pointer](ImageType t) { return pointer(t); });
    addConversion([pointer](VolumeType t) { return pointer(t); });
    addConversion([pointer](BindlessType t) { return pointer(t); });
    addConversion([pointer](AccelType t) { return pointer(t); });
    addConversion([](MatrixType t) -> Type {
      return LLVM::LLVMArrayType::get(t.getColumnType(), t.getDimension());
    });
    addConversion([this](ArrayType t) -> std::optional<Type> {
      Type element = memoryType(t.getElementType());
      if (!element)
        return std::nullopt;
      return LLVM::LLVMArrayType::get(element, t.getSize());
    });
    addConversion(
        [this](StructType t) -> std::optional<Type> { return convertStruct(t); });
  }

  /// The type a value of `type` has in memory: bools widen to bytes.
  Type memoryType(Type type) const {
    MLIRContext *context = type.getContext();
    if (type.isInteger(1))
      return IntegerType::get(context, 8);
    if (auto vector = dyn_cast<VectorType>(type); vector && isBoolLike(vector))
      return VectorType::get(vector.getShape(), IntegerType::get(context, 8));
    return convertType(type);
  }

  /// The LLVM struct field that holds member `member` of `type`.
  unsigned fieldIndex(StructType type, unsigned member) const {
    auto it = fieldIndices.find(type);
    assert(it != fieldIndices.end() && "struct type was not converted");
    return it->second[member];
  }

  /// The LLVM aggregate index of member `member` of a struct, array or matrix.
  int64_t aggregateIndex(Type aggregate, unsigned member) const {
    if (auto s = dyn_cast<StructType>(aggregate)) {
      (void)convertType(s);
      return fieldIndex(s, member);
    }
    return member;
  }

  /// A register value to its memory form.
  Value toMemory(OpBuilder &b, Location loc, Value value, Type type) const {
    if (!isBoolLike(type))
      return value;
    return b.create<LLVM::ZExtOp>(loc, memoryType(type), value);
  }

  /// A value loaded from memory to its register form.
  Value fromMemory(OpBuilder &b, Location loc, Value value, Type type) const {
    if (!isBoolLike(type))
      return value;
    Value zero = b.create<LLVM::ZeroOp>(loc, value.getType());
    return b.create<LLVM::ICmpOp>(loc, LLVM::ICmpPredicate::ne, value, zero);
  }

private:
  std::optional<Type> convertStruct(StructType type) {
    SmallVector<Type> fields;
    SmallVector<unsigned> indices;
    SmallVector<uint64_t> offsets = getStructMemberOffsets(type);
    std::optional<TypeLayout> layout = getTypeLayout(type);
    if (!layout)
      return std::nullopt;
    Type byte = IntegerType::get(type.getContext(), 8);
    uint64_t end = 0;
    for (auto [member, offset] : llvm::zip(type.getMembers(), offsets)) {
      if (offset > end)
        fields.push_back(LLVM::LLVMArrayType::get(byte, offset - end));
      indices.push_back(fields.size());
      Type field = memoryType(member);
      if (!field)
        return std::nullopt;
      fields.push_back(field);
      end = offset + getTypeLayout(member)->size;
    }
    if (layout->size > end)
      fields.push_back(LLVM::LLVMArrayType::get(byte, layout->size - end));
    auto result = LLVM::LLVMStructType::getNewIdentified(
        type.getContext(), ("struct." + type.getName()).str(), fields,
        /*isPacked=*/true);
    fieldIndices[type] = std::move(indices);
    return result;
  }

  mutable llvm::DenseMap<StructType, SmallVector<unsigned>> fieldIndices;
};

uint64_t alignmentOf(Type type) {
  std::optional<TypeLayout> layout = getTypeLayout(type);
  return layout ? layout->alignment : 1;
}

uint64_t sizeOf(Type type) {
  std::optional<TypeLayout> layout = getTypeLayout(type);
  return layout ? layout->size : 0;
}

Type pointerType(MLIRContext *context) {
  return LLVM::LLVMPointerType::get(context);
}

/// `base + offset` bytes.
Value byteOffset(OpBuilder &b, Location loc, Value base, int64_t offset) {
  if (offset == 0)
    return base;
  return b.create<LLVM::GEPOp>(loc, pointerType(b.getContext()), b.getI8Type(),
                               base, ArrayRef<LLVM::GEPArg>{int32_t(offset)},
                               /*inbounds=*/true);
}

Value castTo(OpBuilder &b, Location loc, Value value, Type type) {
  return b.create<UnrealizedConversionCastOp>(loc, type, value).getResult(0);
}

//===----------------------------------------------------------------------===//
// Step 1: functions and the ops that need them
//===----------------------------------------------------------------------===//

std::string threadFunctionName(StringRef kernel) {
  return ("luisa.kernel." + kernel).str();
}
std::string callableFunctionName(StringRef callable) {
  return ("luisa.callable." + callable).str();
}

/// Declares (once) an external function of the backend runtime.
LLVM::LLVMFuncOp declareRuntimeFunction(ModuleOp module, StringRef name,
                                        LLVM::LLVMFunctionType type) {
  if (auto existing = module.lookupSymbol<LLVM::LLVMFuncOp>(name))
    return existing;
  OpBuilder b(module.getBodyRegion());
  b.setInsertionPointToStart(module.getBody());
  return b.create<LLVM::LLVMFuncOp>(module.getLoc(), name, type);
}

/// "file:line:col" of the innermost file location in `loc`.
std::string siteOf(Location loc) {
  std::string site = "<unknown>";
  loc->walk([&](Location inner) {
    if (auto file = dyn_cast<FileLineColLoc>(inner)) {
      site = (file.getFilename().getValue() + ":" + Twine(file.getLine()) +
              ":" + Twine(file.getColumn()))
                 .str();
      return WalkResult::interrupt();
    }
    return WalkResult::advance();
  });
  return site;
}

class FunctionLowering {
public:
  FunctionLowering(ModuleOp module, const LuisaTypeConverter &types,
                   bool boundsChecks)
      : module(module), types(types), context(module.getContext()),
        boundsChecks(boundsChecks) {}

  LogicalResult run() {
    SmallVector<Operation *> functions;
    for (Operation &op : module.getOps())
      if (isa<KernelOp, CallableOp>(op))
        functions.push_back(&op);
    for (Operation *op : functions)
      if (failed(convertFunction(op)))
        return failure();
    return success();
  }

private:
  LogicalResult convertFunction(Operation *op) {
    auto function = cast<FunctionOpInterface>(op);
    bool isKernel = isa<KernelOp>(op);
    SmallVector<Type> inputs(function.getArgumentTypes());
    inputs.push_back(pointerType(context));
    auto type = FunctionType::get(context, inputs, function.getResultTypes());
    std::string name = isKernel ? threadFunctionName(function.getName())
                                : callableFunctionName(function.getName());
    OpBuilder b(op);
    auto func = b.create<func::FuncOp>(op->getLoc(), name, type);
    func.setPrivate();
    func.getBody().takeBody(function.getFunctionBody());
    Block &entry = func.getBody().front();
    contextArg = entry.addArgument(pointerType(context), op->getLoc());
    entryBlock = &entry;
    sharedOffset = 0;
    op->erase();

    SmallVector<Operation *> bufferAccesses;
    WalkResult result = func.walk([&](Operation *inner) -> WalkResult {
      if (isa<BufferReadOp, BufferWriteOp, AtomicOp, AtomicCompareExchangeOp>(
              inner))
        bufferAccesses.push_back(inner);
      return lowerOp(inner);
    });
    if (result.wasInterrupted())
      return failure();
    if (boundsChecks)
      for (Operation *access : bufferAccesses)
        insertBoundsCheck(access);
    return success();
  }

  /// The address of a constant string naming the source location of `loc`.
  Value siteString(OpBuilder &b, Location loc) {
    std::string site = siteOf(loc);
    std::string name = ("luisa.site." + Twine(siteCounter++)).str();
    return LLVM::createGlobalString(loc, b, name, StringRef(site.c_str(),
                                                            site.size() + 1),
                                    LLVM::Linkage::Internal);
  }

  /// Guards a buffer access: in range it runs as before, out of range the
  /// backend is told (naming the kernel, argument and source location) and
  /// the access is skipped, a read giving zero.
  void insertBoundsCheck(Operation *op) {
    Location loc = op->getLoc();
    Value buffer = op->getOperand(0), index = op->getOperand(1);
    OpBuilder b(op);
    Value size = b.create<BufferSizeOp>(loc, buffer);
    Value inRange =
        b.create<arith::CmpIOp>(loc, arith::CmpIPredicate::ult, index, size);
    Value slot;
    Type resultType;
    if (op->getNumResults() == 1) {
      resultType = op->getResult(0).getType();
      slot = allocate(loc, types.memoryType(resultType), alignmentOf(resultType));
    }
    auto guard = b.create<IfOp>(loc, inRange);
    Operation *thenYield = guard.getThenRegion().front().getTerminator();
    op->moveBefore(thenYield);
    if (slot) {
      b.setInsertionPointAfter(guard);
      Value ref = castTo(b, loc, slot, RefType::get(resultType));
      Value result = b.create<LoadOp>(loc, ref);
      op->getResult(0).replaceAllUsesWith(result);
      OpBuilder inside(thenYield);
      inside.create<StoreOp>(loc, op->getResult(0),
                             castTo(inside, loc, slot, RefType::get(resultType)));
    }
    OpBuilder outside(guard.getElseRegion().front().getTerminator());
    Type ptr = pointerType(context);
    auto type = LLVM::LLVMFunctionType::get(LLVM::LLVMVoidType::get(context),
                                            {ptr, ptr, outside.getI32Type(), ptr});
    LLVM::LLVMFuncOp report =
        declareRuntimeFunction(module, abi::kBoundsErrorFunction, type);
    outside.create<LLVM::CallOp>(
        loc, report,
        ValueRange{contextArg, castTo(outside, loc, buffer, ptr), index,
                   siteString(outside, loc)});
    if (slot) {
      Value zero =
          outside.create<LLVM::ZeroOp>(loc, types.memoryType(resultType));
      outside.create<LLVM::StoreOp>(loc, zero, slot, alignmentOf(resultType));
    }
  }

  /// Inserts at the top of the entry block, where allocas belong.
  OpBuilder entryBuilder() {
    OpBuilder b(context);
    b.setInsertionPointToStart(entryBlock);
    return b;
  }

  Value contextField(OpBuilder &b, Location loc, size_t offset, Type type,
                     unsigned alignment) {
    Value address = byteOffset(b, loc, contextArg, offset);
    return b.create<LLVM::LoadOp>(loc, type, address, alignment);
  }

  Value allocate(Location loc, Type memoryType, uint64_t alignment) {
    OpBuilder b = entryBuilder();
    Value one = b.create<LLVM::ConstantOp>(loc, b.getI32Type(),
                                           b.getI32IntegerAttr(1));
    return b.create<LLVM::AllocaOp>(loc, pointerType(context), memoryType, one,
                                    alignment);
  }

  WalkResult lowerOp(Operation *op) {
    Location loc = op->getLoc();
    OpBuilder b(op);
    Type i32 = b.getI32Type();
    auto uint3 = VectorType::get({3}, i32);

    if (auto var = dyn_cast<VarOp>(op)) {
      Type pointee = cast<RefType>(var.getType()).getPointee();
      Type memory = types.memoryType(pointee);
      Value address = allocate(loc, memory, alignmentOf(pointee));
      Value ref = castTo(b, loc, address, var.getType());
      if (Value init = var.getInit()) {
        b.create<StoreOp>(loc, init, ref);
      } else if (var.getUninitialized()) {
        // Undefined until written: nothing to store.
      } else if (isa<LLVM::LLVMStructType, LLVM::LLVMArrayType>(memory)) {
        Value zero = b.create<LLVM::ConstantOp>(loc, b.getI8Type(),
                                                b.getI8IntegerAttr(0));
        Value size = b.create<LLVM::ConstantOp>(
            loc, b.getI64Type(), b.getI64IntegerAttr(sizeOf(pointee)));
        b.create<LLVM::MemsetOp>(loc, address, zero, size, /*isVolatile=*/false);
      } else {
        Value zero = b.create<LLVM::ZeroOp>(loc, memory);
        b.create<LLVM::StoreOp>(loc, zero, address, alignmentOf(pointee));
      }
      var.replaceAllUsesWith(ref);
      var.erase();
      return WalkResult::advance();
    }
    if (auto shared = dyn_cast<SharedOp>(op)) {
      Type pointee = cast<RefType>(shared.getType()).getPointee();
      uint64_t alignment = alignmentOf(pointee);
      sharedOffset = llvm::alignTo(sharedOffset, alignment);
      Value base = contextField(b, loc, abi::kSharedOffset, pointerType(context),
                                alignof(void *));
      Value address = byteOffset(b, loc, base, sharedOffset);
      sharedOffset += sizeOf(pointee);
      shared.replaceAllUsesWith(castTo(b, loc, address, shared.getType()));
      shared.erase();
      return WalkResult::advance();
    }
    auto replaceWithField = [&](size_t offset) {
      op->getResult(0).replaceAllUsesWith(
          contextField(b, loc, offset, uint3, 16));
      op->erase();
      return WalkResult::advance();
    };
    if (isa<DispatchIdOp>(op))
      return replaceWithField(abi::kDispatchIdOffset);
    if (isa<ThreadIdOp>(op))
      return replaceWithField(abi::kThreadIdOffset);
    if (isa<BlockIdOp>(op))
      return replaceWithField(abi::kBlockIdOffset);
    if (isa<DispatchSizeOp>(op))
      return replaceWithField(abi::kDispatchSizeOffset);
    if (isa<BlockSizeOp>(op))
      return replaceWithField(abi::kBlockSizeOffset);
    if (isa<BarrierOp>(op)) {
      auto type = LLVM::LLVMFunctionType::get(LLVM::LLVMVoidType::get(context),
                                              {pointerType(context)});
      LLVM::LLVMFuncOp callee =
          declareRuntimeFunction(module, abi::kBarrierFunction, type);
      b.create<LLVM::CallOp>(loc, callee, ValueRange{contextArg});
      op->erase();
      return WalkResult::advance();
    }
    if (auto call = dyn_cast<CallOp>(op)) {
      SmallVector<Value> operands(call.getOperands());
      operands.push_back(contextArg);
      auto newCall = b.create<func::CallOp>(
          loc, callableFunctionName(call.getCallee()), call.getResultTypes(),
          operands);
      call.replaceAllUsesWith(newCall.getResults());
      call.erase();
      return WalkResult::advance();
    }
    if (auto ret = dyn_cast<ReturnOp>(op)) {
      b.create<func::ReturnOp>(loc, ret.getOperands());
      ret.erase();
      return WalkResult::advance();
    }
    if (isa<UnreachableOp>(op)) {
      b.create<LLVM::UnreachableOp>(loc);
      op->erase();
      return WalkResult::advance();
    }
    if (auto assume = dyn_cast<AssumeOp>(op)) {
      b.create<LLVM::AssumeOp>(loc, assume.getCondition());
      assume.erase();
      return WalkResult::advance();
    }
    if (auto read = dyn_cast<ImageReadOp>(op))
      return lowerImageAccess(b, loc, op, read.getImage(), read.getCoord(),
                              Value());
    if (auto write = dyn_cast<ImageWriteOp>(op))
      return lowerImageAccess(b, loc, op, write.getImage(), write.getCoord(),
                              write.getValue());
    if (auto size = dyn_cast<ImageSizeOp>(op)) {
      Value descriptor = castTo(b, loc, size.getImage(), pointerType(context));
      Value address = byteOffset(b, loc, descriptor, abi::kImageSizeOffset);
      Value extent = b.create<LLVM::LoadOp>(loc, size.getType(), address, 4);
      size.replaceAllUsesWith(extent);
      size.erase();
      return WalkResult::advance();
    }
    if (auto read = dyn_cast<AddressReadOp>(op)) {
      // Addresses are host pointers on the CPU.
      Value pointer = b.create<LLVM::IntToPtrOp>(loc, pointerType(context),
                                                 read.getAddress());
      read.replaceAllUsesWith(
          b.create<LLVM::LoadOp>(loc, b.getI32Type(), pointer, 4).getResult());
      read.erase();
      return WalkResult::advance();
    }
    if (isa<TraceClosestOp, TraceAnyOp>(op))
      return lowerTrace(b, loc, op);
    if (auto transform = dyn_cast<InstanceTransformOp>(op)) {
      Type ptr = pointerType(context);
      Value descriptor = castTo(b, loc, transform.getAccel(), ptr);
      Type matrix = types.convertType(transform.getType());
      Value slot = allocate(loc, matrix, 16);
      auto type = LLVM::LLVMFunctionType::get(LLVM::LLVMVoidType::get(context),
                                              {ptr, ptr, i32, ptr, ptr});
      LLVM::LLVMFuncOp callee =
          declareRuntimeFunction(module, abi::kInstanceTransformFunction, type);
      b.create<LLVM::CallOp>(loc, callee,
                             ValueRange{contextArg, descriptor, transform.getIndex(),
                                        slot, siteString(b, loc)});
      Value value = b.create<LLVM::LoadOp>(loc, matrix, slot, 16);
      transform.replaceAllUsesWith(castTo(b, loc, value, transform.getType()));
      transform.erase();
      return WalkResult::advance();
    }
    if (isa<BindlessBufferReadOp, BindlessBufferSizeOp, BindlessSampleOp,
            BindlessReadOp, BindlessSizeOp>(op)) {
      op->emitOpError("reaches the CPU code generator unlowered: run luisa-lower-bindless "
                      "first (the backend does)");
      return WalkResult::interrupt();
    }
    return WalkResult::advance();
  }

  /// trace_closest / trace_any: calls into the backend (Embree) with the ray
  /// as scalars; the closest hit comes back in a stack slot.
  WalkResult lowerTrace(OpBuilder &b, Location loc, Operation *op) {
    Type i32 = b.getI32Type(), f32 = b.getF32Type(), ptr = pointerType(context);
    Value descriptor = castTo(b, loc, op->getOperand(0), ptr);
    SmallVector<Value, 10> args{descriptor};
    for (unsigned operand : {1u, 2u})
      for (int64_t i = 0; i < 3; ++i)
        args.push_back(b.create<LLVM::ExtractElementOp>(
            loc, op->getOperand(operand),
            b.create<LLVM::ConstantOp>(loc, i32, b.getI32IntegerAttr(i))));
    args.append({op->getOperand(3), op->getOperand(4), op->getOperand(5)});
    SmallVector<Type, 11> params{ptr, f32, f32, f32, f32, f32, f32, f32, f32, i32};
    if (auto any = dyn_cast<TraceAnyOp>(op)) {
      auto type = LLVM::LLVMFunctionType::get(i32, params);
      LLVM::LLVMFuncOp callee = declareRuntimeFunction(module, abi::kTraceAnyFunction, type);
      Value hit = b.create<LLVM::CallOp>(loc, callee, args).getResult();
      any.replaceAllUsesWith(b.create<LLVM::TruncOp>(loc, b.getI1Type(), hit).getResult());
      any.erase();
      return WalkResult::advance();
    }
    auto closest = cast<TraceClosestOp>(op);
    Value slot = allocate(loc, LLVM::LLVMArrayType::get(i32, 5), 4);
    args.push_back(slot);
    params.push_back(ptr);
    auto type = LLVM::LLVMFunctionType::get(LLVM::LLVMVoidType::get(context), params);
    LLVM::LLVMFuncOp callee = declareRuntimeFunction(module, abi::kTraceClosestFunction, type);
    b.create<LLVM::CallOp>(loc, callee, args);
    auto field = [&](size_t offset, Type type) {
      return b.create<LLVM::LoadOp>(loc, type, byteOffset(b, loc, slot, offset), 4).getResult();
    };
    closest.getInstance().replaceAllUsesWith(field(abi::kTraceHitInstanceOffset, i32));
    closest.getPrimitive().replaceAllUsesWith(field(abi::kTraceHitPrimitiveOffset, i32));
    closest.getBarycentrics().replaceAllUsesWith(
        field(abi::kTraceHitUOffset, VectorType::get({2}, f32)));
    closest.getDistance().replaceAllUsesWith(field(abi::kTraceHitTOffset, f32));
    closest.erase();
    return WalkResult::advance();
  }

  /// image_read / image_write: a call into the backend with the texel in a
  /// stack slot (a 16-byte vector return would not match the C ABI).
  WalkResult lowerImageAccess(OpBuilder &b, Location loc, Operation *op,
                              Value image, Value coord, Value texel) {
    bool isFloat = isa<FloatType>(getElementTypeOrSelf(
        texel ? texel.getType() : op->getResult(0).getType()));
    auto texelType = texel ? cast<VectorType>(texel.getType())
                           : cast<VectorType>(op->getResult(0).getType());
    Type i32 = b.getI32Type();
    Value descriptor = castTo(b, loc, image, pointerType(context));
    SmallVector<Value, 3> xyz;
    auto coordType = cast<VectorType>(coord.getType());
    for (int64_t i = 0; i < 3; ++i) {
      if (i < coordType.getNumElements())
        xyz.push_back(b.create<LLVM::ExtractElementOp>(
            loc, coord,
            b.create<LLVM::ConstantOp>(loc, i32, b.getI32IntegerAttr(i))));
      else
        xyz.push_back(
            b.create<LLVM::ConstantOp>(loc, i32, b.getI32IntegerAttr(0)));
    }
    Value slot = allocate(loc, texelType, 16);
    if (texel)
      b.create<LLVM::StoreOp>(loc, texel, slot, 16);

    // Fast path, inline: 4-channel 32-bit storage (FLOAT4 for float images,
    // INT4 for integer ones) and coordinates in range. Everything else
    // (conversions, errors) goes through the backend.
    Type i16 = b.getI16Type(), i64 = b.getI64Type();
    Value storage = b.create<LLVM::LoadOp>(
        loc, i16, byteOffset(b, loc, descriptor, abi::kImageStorageOffset), 2);
    auto fast = uint16_t(isFloat ? luisa::cpu::PixelStorage::FLOAT4
                                 : luisa::cpu::PixelStorage::INT4);
    Value isFast = b.create<LLVM::ICmpOp>(
        loc, LLVM::ICmpPredicate::eq, storage,
        b.create<LLVM::ConstantOp>(loc, i16, b.getI16IntegerAttr(fast)));
    SmallVector<Value, 3> extent;
    Value condition = isFast;
    for (int64_t i = 0; i < 3; ++i) {
      extent.push_back(b.create<LLVM::LoadOp>(
          loc, i32,
          byteOffset(b, loc, descriptor, abi::kImageSizeOffset + 4 * i), 4));
      Value inside = b.create<LLVM::ICmpOp>(loc, LLVM::ICmpPredicate::ult,
                                            xyz[i], extent[i]);
      condition = b.create<LLVM::AndOp>(loc, condition, inside);
    }
    auto guard = b.create<IfOp>(loc, condition);
    {
      OpBuilder inside(guard.getThenRegion().front().getTerminator());
      auto wide = [&](Value v) { return inside.create<LLVM::ZExtOp>(loc, i64, v); };
      Value row = inside.create<LLVM::AddOp>(
          loc, inside.create<LLVM::MulOp>(loc, wide(xyz[2]), wide(extent[1])),
          wide(xyz[1]));
      Value index = inside.create<LLVM::AddOp>(
          loc, inside.create<LLVM::MulOp>(loc, row, wide(extent[0])),
          wide(xyz[0]));
      Value data = inside.create<LLVM::LoadOp>(
          loc, pointerType(context),
          byteOffset(inside, loc, descriptor, abi::kImageDataOffset),
          alignof(void *));
      Value address = inside.create<LLVM::GEPOp>(
          loc, pointerType(context), texelType, data,
          ArrayRef<LLVM::GEPArg>{index}, /*inbounds=*/true);
      if (texel) {
        inside.create<LLVM::StoreOp>(loc, texel, address, 16);
      } else {
        Value value = inside.create<LLVM::LoadOp>(loc, texelType, address, 16);
        inside.create<LLVM::StoreOp>(loc, value, slot, 16);
      }
    }
    OpBuilder outside(guard.getElseRegion().front().getTerminator());
    const char *name = texel ? (isFloat ? abi::kImageWriteFloatFunction
                                        : abi::kImageWriteIntFunction)
                             : (isFloat ? abi::kImageReadFloatFunction
                                        : abi::kImageReadIntFunction);
    Type ptr = pointerType(context);
    auto type = LLVM::LLVMFunctionType::get(
        LLVM::LLVMVoidType::get(context), {ptr, ptr, i32, i32, i32, ptr, ptr});
    LLVM::LLVMFuncOp callee = declareRuntimeFunction(module, name, type);
    outside.create<LLVM::CallOp>(loc, callee,
                                 ValueRange{contextArg, descriptor, xyz[0], xyz[1],
                                            xyz[2], slot, siteString(outside, loc)});
    if (!texel) {
      b.setInsertionPointAfter(guard);
      op->getResult(0).replaceAllUsesWith(
          b.create<LLVM::LoadOp>(loc, texelType, slot, 16));
    }
    op->erase();
    return WalkResult::advance();
  }

  ModuleOp module;
  const LuisaTypeConverter &types;
  MLIRContext *context;
  bool boundsChecks;
  Value contextArg;
  Block *entryBlock = nullptr;
  uint64_t sharedOffset = 0;
  unsigned siteCounter = 0;
};

//===----------------------------------------------------------------------===//
// Step 2: structured control flow to a CFG
//===----------------------------------------------------------------------===//

class ControlFlowFlattening {
public:
  explicit ControlFlowFlattening(MLIRContext *context) : rewriter(context) {}

  void run(func::FuncOp func) {
    flatten(&func.getBody().front(), Targets{});
  }

private:
  struct Targets {
    Block *breakTarget = nullptr;
    Block *continueTarget = nullptr;
  };

  /// Replaces the structured terminator of `block`: yield goes to
  /// `normalExit`, break and continue to the enclosing targets.
  void retarget(Block *block, Block *normalExit, Targets targets) {
    Operation *terminator = block->getTerminator();
    Block *dest = nullptr;
    if (isa<YieldOp>(terminator))
      dest = normalExit;
    else if (isa<BreakOp>(terminator))
      dest = targets.breakTarget;
    else if (isa<ContinueOp>(terminator))
      dest = targets.continueTarget;
    else
      return;
    assert(dest && "the verifier guarantees an enclosing target");
    rewriter.setInsertionPoint(terminator);
    rewriter.create<cf::BranchOp>(terminator->getLoc(), dest);
    rewriter.eraseOp(terminator);
  }

  /// Moves the single block of `region` before `before`; null when empty.
  Block *inlineRegion(Region &region, Block *before) {
    if (region.empty())
      return nullptr;
    Block *block = &region.front();
    rewriter.inlineRegionBefore(region, before);
    return block;
  }

  void flatten(Block *block, Targets targets) {
    while (block) {
      Operation *structured = nullptr;
      for (Operation &op : *block)
        if (isa<IfOp, LoopOp, ForOp, SwitchOp>(op)) {
          structured = &op;
          break;
        }
      if (!structured)
        return;
      Block *next = rewriter.splitBlock(block, std::next(structured->getIterator()));
      Location loc = structured->getLoc();
      SmallVector<std::pair<Block *, Targets>> nested;

      if (auto op = dyn_cast<IfOp>(structured)) {
        Block *thenBlock = inlineRegion(op.getThenRegion(), next);
        Block *elseBlock = inlineRegion(op.getElseRegion(), next);
        rewriter.setInsertionPointToEnd(block);
        rewriter.create<cf::CondBranchOp>(loc, op.getCondition(),
                                          thenBlock ? thenBlock : next,
                                          elseBlock ? elseBlock : next);
        for (Block *region : {thenBlock, elseBlock})
          if (region) {
            retarget(region, next, targets);
            nested.push_back({region, targets});
          }
      } else if (auto op = dyn_cast<LoopOp>(structured)) {
        Block *body = inlineRegion(op.getBody(), next);
        rewriter.setInsertionPointToEnd(block);
        rewriter.create<cf::BranchOp>(loc, body);
        Targets inner{next, body};
        retarget(body, body, inner);
        nested.push_back({body, inner});
      } else if (auto op = dyn_cast<ForOp>(structured)) {
        lowerFor(op, block, next, targets, nested);
      } else if (auto op = dyn_cast<SwitchOp>(structured)) {
        auto flagType = cast<IntegerType>(op.getValue().getType());
        Block *defaultBlock = inlineRegion(op.getDefaultRegion(), next);
        SmallVector<Block *> caseBlocks;
        SmallVector<APInt> caseValues;
        for (auto [value, region] :
             llvm::zip(op.getCases(), op.getCaseRegions())) {
          caseBlocks.push_back(inlineRegion(region, next));
          caseValues.push_back(APInt(flagType.getWidth(), value, true));
        }
        Targets inner{next, targets.continueTarget};
        rewriter.setInsertionPointToEnd(block);
        SmallVector<ValueRange> noOperands(caseBlocks.size(), ValueRange{});
        SmallVector<Block *> caseDests;
        for (Block *c : caseBlocks)
          caseDests.push_back(c ? c : next);
        rewriter.create<cf::SwitchOp>(loc, op.getValue(),
                                      defaultBlock ? defaultBlock : next,
                                      ValueRange{}, caseValues, caseDests,
                                      noOperands);
        for (Block *region : caseBlocks)
          if (region) {
            retarget(region, next, inner);
            nested.push_back({region, inner});
          }
        if (defaultBlock) {
          retarget(defaultBlock, next, inner);
          nested.push_back({defaultBlock, inner});
        }
      }
      rewriter.eraseOp(structured);
      for (auto [region, inner] : nested)
        flatten(region, inner);
      block = next;
    }
  }

  /// for (i = lb; step > 0 ? i < ub : i > ub; i += step): a header testing
  /// the bound, the body, and a latch applying the step.
  void lowerFor(ForOp op, Block *block, Block *next, Targets targets,
                SmallVectorImpl<std::pair<Block *, Targets>> &nested) {
    Location loc = op.getLoc();
    Type type = op.getInductionType();
    std::optional<unsigned> unroll = op.getUnroll();
    Block *body = inlineRegion(op.getBody(), next);
    Block *header = rewriter.createBlock(body, TypeRange{type}, {loc});
    Block *latch = rewriter.createBlock(next);
    Value iv = header->getArgument(0);
    rewriter.replaceAllUsesWith(body->getArgument(0), iv);
    body->eraseArgument(0);

    rewriter.setInsertionPointToEnd(block);
    rewriter.create<cf::BranchOp>(loc, header, ValueRange{op.getLowerBound()});

    rewriter.setInsertionPointToEnd(header);
    Value upper = op.getUpperBound();
    auto less = op.getIsUnsigned() ? arith::CmpIPredicate::ult
                                   : arith::CmpIPredicate::slt;
    auto greater = op.getIsUnsigned() ? arith::CmpIPredicate::ugt
                                      : arith::CmpIPredicate::sgt;
    Value inRange;
    APInt constantStep;
    if (matchPattern(op.getStep(), m_ConstantInt(&constantStep))) {
      bool ascending = op.getIsUnsigned() || constantStep.isStrictlyPositive();
      inRange = rewriter.create<arith::CmpIOp>(loc, ascending ? less : greater,
                                               iv, upper);
    } else if (op.getIsUnsigned()) {
      inRange = rewriter.create<arith::CmpIOp>(loc, less, iv, upper);
    } else {
      Value zero = rewriter.create<arith::ConstantOp>(
          loc, rewriter.getIntegerAttr(type, 0));
      Value ascending = rewriter.create<arith::CmpIOp>(
          loc, arith::CmpIPredicate::sgt, op.getStep(), zero);
      Value below = rewriter.create<arith::CmpIOp>(loc, less, iv, upper);
      Value above = rewriter.create<arith::CmpIOp>(loc, greater, iv, upper);
      inRange = rewriter.create<arith::SelectOp>(loc, ascending, below, above);
    }
    rewriter.create<cf::CondBranchOp>(loc, inRange, body, next);

    rewriter.setInsertionPointToEnd(latch);
    Value stepped = rewriter.create<arith::AddIOp>(loc, iv, op.getStep());
    auto backEdge = rewriter.create<LLVM::BrOp>(loc, ValueRange{stepped}, header);
    if (unroll) {
      MLIRContext *context = rewriter.getContext();
      LLVM::LoopUnrollAttr unrollAttr;
      if (*unroll == 0)
        unrollAttr = LLVM::LoopUnrollAttr::get(context, {}, {}, {},
                                               BoolAttr::get(context, true), {},
                                               {}, {});
      else if (*unroll == 1)
        unrollAttr = LLVM::LoopUnrollAttr::get(
            context, BoolAttr::get(context, true), {}, {}, {}, {}, {}, {});
      else
        unrollAttr = LLVM::LoopUnrollAttr::get(
            context, {}, rewriter.getI32IntegerAttr(*unroll), {}, {}, {}, {},
            {});
      backEdge.setLoopAnnotationAttr(LLVM::LoopAnnotationAttr::get(
          context, {}, {}, {}, unrollAttr, {}, {}, {}, {}, {}, {}, {}, {}, {},
          {}, {}));
    }

    Targets inner{next, latch};
    retarget(body, latch, inner);
    nested.push_back({body, inner});
  }

  IRRewriter rewriter;
};

//===----------------------------------------------------------------------===//
// Step 3: value ops
//===----------------------------------------------------------------------===//

template <typename Op>
class LuisaPattern : public ConvertOpToLLVMPattern<Op> {
public:
  LuisaPattern(const LuisaTypeConverter &converter)
      : ConvertOpToLLVMPattern<Op>(converter), types(converter) {}

protected:
  const LuisaTypeConverter &types;
};

struct LoadLowering : LuisaPattern<LoadOp> {
  using LuisaPattern::LuisaPattern;
  LogicalResult matchAndRewrite(LoadOp op, OpAdaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    Type type = op.getType();
    Value value = r.create<LLVM::LoadOp>(op.getLoc(), types.memoryType(type),
                                         adaptor.getRef(), alignmentOf(type));
    r.replaceOp(op, types.fromMemory(r, op.getLoc(), value, type));
    return success();
  }
};

struct StoreLowering : LuisaPattern<StoreOp> {
  using LuisaPattern::LuisaPattern;
  LogicalResult matchAndRewrite(StoreOp op, OpAdaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    Type type = op.getValue().getType();
    Value value = types.toMemory(r, op.getLoc(), adaptor.getValue(), type);
    r.replaceOpWithNewOp<LLVM::StoreOp>(op, value, adaptor.getRef(),
                                        alignmentOf(type));
    return success();
  }
};

/// The address of member `index` (constant or dynamic) of the aggregate or
/// vector of type `type` at `base`.
Value memberAddress(ConversionPatternRewriter &r, Location loc,
                    const LuisaTypeConverter &types, Value base, Type type,
                    LLVM::GEPArg index) {
  Type ptr = pointerType(r.getContext());
  if (auto vector = dyn_cast<VectorType>(type))
    return r.create<LLVM::GEPOp>(loc, ptr,
                                 types.memoryType(vector.getElementType()),
                                 base, ArrayRef<LLVM::GEPArg>{index}, true);
  return r.create<LLVM::GEPOp>(loc, ptr, types.memoryType(type), base,
                               ArrayRef<LLVM::GEPArg>{0, index}, true);
}

struct MemberLowering : LuisaPattern<MemberOp> {
  using LuisaPattern::LuisaPattern;
  LogicalResult matchAndRewrite(MemberOp op, OpAdaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    Type base = cast<RefType>(op.getBase().getType()).getPointee();
    int64_t index = isa<VectorType>(base)
                        ? int64_t(op.getIndex())
                        : types.aggregateIndex(base, op.getIndex());
    r.replaceOp(op, memberAddress(r, op.getLoc(), types, adaptor.getBase(),
                                  base, int32_t(index)));
    return success();
  }
};

struct IndexLowering : LuisaPattern<IndexOp> {
  using LuisaPattern::LuisaPattern;
  LogicalResult matchAndRewrite(IndexOp op, OpAdaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    Type base = cast<RefType>(op.getBase().getType()).getPointee();
    // Indices are unsigned: widen before the GEP, which would sign-extend.
    Value index =
        r.create<LLVM::ZExtOp>(op.getLoc(), r.getI64Type(), adaptor.getIndex());
    r.replaceOp(op, memberAddress(r, op.getLoc(), types, adaptor.getBase(),
                                  base, index));
    return success();
  }
};

struct MakeLowering : LuisaPattern<MakeOp> {
  using LuisaPattern::LuisaPattern;
  LogicalResult matchAndRewrite(MakeOp op, OpAdaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    Type type = op.getType();
    Value result = r.create<LLVM::UndefOp>(op.getLoc(), types.memoryType(type));
    for (auto [i, member] : llvm::enumerate(adaptor.getMembers())) {
      Value value = types.toMemory(r, op.getLoc(), member,
                                   op.getMembers()[i].getType());
      result = r.create<LLVM::InsertValueOp>(
          op.getLoc(), result, value,
          ArrayRef<int64_t>{types.aggregateIndex(type, i)});
    }
    r.replaceOp(op, result);
    return success();
  }
};

struct ExtractLowering : LuisaPattern<ExtractOp> {
  using LuisaPattern::LuisaPattern;
  LogicalResult matchAndRewrite(ExtractOp op, OpAdaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    Type aggregate = op.getAggregate().getType();
    Value value = r.create<LLVM::ExtractValueOp>(
        op.getLoc(), adaptor.getAggregate(),
        ArrayRef<int64_t>{types.aggregateIndex(aggregate, op.getIndex())});
    r.replaceOp(op, types.fromMemory(r, op.getLoc(), value, op.getType()));
    return success();
  }
};

struct InsertLowering : LuisaPattern<InsertOp> {
  using LuisaPattern::LuisaPattern;
  LogicalResult matchAndRewrite(InsertOp op, OpAdaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    Type aggregate = op.getAggregate().getType();
    Value value = types.toMemory(r, op.getLoc(), adaptor.getValue(),
                                 op.getValue().getType());
    r.replaceOpWithNewOp<LLVM::InsertValueOp>(
        op, adaptor.getAggregate(), value,
        ArrayRef<int64_t>{types.aggregateIndex(aggregate, op.getIndex())});
    return success();
  }
};

/// The address of element `index` of the buffer whose descriptor is at
/// `descriptor`.
Value bufferElement(ConversionPatternRewriter &r, Location loc,
                    const LuisaTypeConverter &types, Value descriptor,
                    Type element, Value index) {
  Type ptr = pointerType(r.getContext());
  Value data = r.create<LLVM::LoadOp>(
      loc, ptr, byteOffset(r, loc, descriptor, abi::kBufferDataOffset),
      alignof(void *));
  Value wide = r.create<LLVM::ZExtOp>(loc, r.getI64Type(), index);
  return r.create<LLVM::GEPOp>(loc, ptr, types.memoryType(element), data,
                               ArrayRef<LLVM::GEPArg>{wide}, true);
}

struct BufferReadLowering : LuisaPattern<BufferReadOp> {
  using LuisaPattern::LuisaPattern;
  LogicalResult matchAndRewrite(BufferReadOp op, OpAdaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    Type type = op.getType();
    Value address = bufferElement(r, op.getLoc(), types, adaptor.getBuffer(),
                                  type, adaptor.getIndex());
    Value value = r.create<LLVM::LoadOp>(op.getLoc(), types.memoryType(type),
                                         address, alignmentOf(type));
    r.replaceOp(op, types.fromMemory(r, op.getLoc(), value, type));
    return success();
  }
};

struct BufferWriteLowering : LuisaPattern<BufferWriteOp> {
  using LuisaPattern::LuisaPattern;
  LogicalResult matchAndRewrite(BufferWriteOp op, OpAdaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    Type type = op.getValue().getType();
    Value address = bufferElement(r, op.getLoc(), types, adaptor.getBuffer(),
                                  type, adaptor.getIndex());
    Value value = types.toMemory(r, op.getLoc(), adaptor.getValue(), type);
    r.replaceOpWithNewOp<LLVM::StoreOp>(op, value, address, alignmentOf(type));
    return success();
  }
};

struct BufferSizeLowering : LuisaPattern<BufferSizeOp> {
  using LuisaPattern::LuisaPattern;
  LogicalResult matchAndRewrite(BufferSizeOp op, OpAdaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    Location loc = op.getLoc();
    Value size = r.create<LLVM::LoadOp>(
        loc, r.getI64Type(),
        byteOffset(r, loc, adaptor.getBuffer(), abi::kBufferSizeOffset), 8);
    r.replaceOpWithNewOp<LLVM::TruncOp>(op, r.getI32Type(), size);
    return success();
  }
};

struct AtomicLowering : LuisaPattern<AtomicOp> {
  using LuisaPattern::LuisaPattern;
  LogicalResult matchAndRewrite(AtomicOp op, OpAdaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    Type type = op.getType();
    bool isFloat = isa<FloatType>(type);
    LLVM::AtomicBinOp kind;
    switch (op.getKind()) {
    case AtomicKind::Exchange:
      kind = LLVM::AtomicBinOp::xchg;
      break;
    case AtomicKind::Add:
      kind = isFloat ? LLVM::AtomicBinOp::fadd : LLVM::AtomicBinOp::add;
      break;
    case AtomicKind::Sub:
      kind = isFloat ? LLVM::AtomicBinOp::fsub : LLVM::AtomicBinOp::sub;
      break;
    case AtomicKind::And:
      kind = LLVM::AtomicBinOp::_and;
      break;
    case AtomicKind::Or:
      kind = LLVM::AtomicBinOp::_or;
      break;
    case AtomicKind::Xor:
      kind = LLVM::AtomicBinOp::_xor;
      break;
    case AtomicKind::Min:
      kind = isFloat ? LLVM::AtomicBinOp::fmin : LLVM::AtomicBinOp::min;
      break;
    case AtomicKind::Max:
      kind = isFloat ? LLVM::AtomicBinOp::fmax : LLVM::AtomicBinOp::max;
      break;
    case AtomicKind::UMin:
      kind = LLVM::AtomicBinOp::umin;
      break;
    case AtomicKind::UMax:
      kind = LLVM::AtomicBinOp::umax;
      break;
    }
    Value address = bufferElement(r, op.getLoc(), types, adaptor.getBuffer(),
                                  type, adaptor.getIndex());
    r.replaceOpWithNewOp<LLVM::AtomicRMWOp>(op, kind, address,
                                            adaptor.getValue(),
                                            LLVM::AtomicOrdering::monotonic);
    return success();
  }
};

struct AtomicCompareExchangeLowering : LuisaPattern<AtomicCompareExchangeOp> {
  using LuisaPattern::LuisaPattern;
  LogicalResult matchAndRewrite(AtomicCompareExchangeOp op, OpAdaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    Location loc = op.getLoc();
    Type type = op.getType();
    Value address = bufferElement(r, loc, types, adaptor.getBuffer(), type,
                                  adaptor.getIndex());
    Value expected = adaptor.getExpected(), desired = adaptor.getDesired();
    // cmpxchg works on integers: compare floats by their bits, as the GPU
    // backends do.
    Type bits = r.getIntegerType(type.getIntOrFloatBitWidth());
    if (isa<FloatType>(type)) {
      expected = r.create<LLVM::BitcastOp>(loc, bits, expected);
      desired = r.create<LLVM::BitcastOp>(loc, bits, desired);
    }
    auto exchange = r.create<LLVM::AtomicCmpXchgOp>(
        loc, address, expected, desired, LLVM::AtomicOrdering::monotonic,
        LLVM::AtomicOrdering::monotonic);
    Value old = r.create<LLVM::ExtractValueOp>(loc, exchange.getResult(),
                                               ArrayRef<int64_t>{0});
    if (isa<FloatType>(type))
      old = r.create<LLVM::BitcastOp>(loc, type, old);
    r.replaceOp(op, old);
    return success();
  }
};

/// isnan / isinf as llvm.is.fpclass, which fast-math flags cannot fold away.
template <typename Op, uint32_t Classes>
struct FloatClassLowering : LuisaPattern<Op> {
  using LuisaPattern<Op>::LuisaPattern;
  LogicalResult matchAndRewrite(Op op, typename Op::Adaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    r.replaceOpWithNewOp<LLVM::IsFPClass>(op, op.getType(),
                                          adaptor.getOperand(), Classes);
    return success();
  }
};
// llvm.is.fpclass test bits: signaling NaN 1, quiet NaN 2, -inf 4, +inf 512.
using IsNanLowering = FloatClassLowering<IsNanOp, 1 | 2>;
using IsInfLowering = FloatClassLowering<IsInfOp, 4 | 512>;

template <typename Op, typename Reduction>
struct BoolReduceLowering : LuisaPattern<Op> {
  using LuisaPattern<Op>::LuisaPattern;
  LogicalResult matchAndRewrite(Op op, typename Op::Adaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    r.replaceOpWithNewOp<Reduction>(op, op.getType(), adaptor.getOperand());
    return success();
  }
};

/// vector.broadcast of a scalar (the only form kernels use): an insertelement
/// and a zero-mask shufflevector, the usual LLVM splat.
struct BroadcastLowering : ConvertOpToLLVMPattern<vector::BroadcastOp> {
  using ConvertOpToLLVMPattern::ConvertOpToLLVMPattern;
  LogicalResult matchAndRewrite(vector::BroadcastOp op, OpAdaptor adaptor,
                                ConversionPatternRewriter &r) const override {
    auto type = dyn_cast<VectorType>(op.getType());
    if (!type || type.getRank() != 1 ||
        isa<VectorType>(op.getSource().getType()))
      return r.notifyMatchFailure(op, "only scalar to 1-D broadcasts");
    Location loc = op.getLoc();
    Value undef = r.create<LLVM::UndefOp>(loc, type);
    Value zero = r.create<LLVM::ConstantOp>(loc, r.getI32Type(),
                                            r.getI32IntegerAttr(0));
    Value single =
        r.create<LLVM::InsertElementOp>(loc, undef, adaptor.getSource(), zero);
    SmallVector<int32_t> mask(type.getNumElements(), 0);
    r.replaceOpWithNewOp<LLVM::ShuffleVectorOp>(op, single, undef, mask);
    return success();
  }
};

/// Math ops without an LLVM intrinsic become libm calls. f16 versions are
/// computed in f32, since libm has no half-precision functions.
bool needsLibm(Operation *op) {
  return isa<math::TanOp, math::AsinOp, math::AcosOp, math::AtanOp,
             math::Atan2Op, math::SinhOp, math::CoshOp, math::TanhOp,
             math::AsinhOp, math::AcoshOp, math::AtanhOp, math::CbrtOp,
             math::ErfOp>(op);
}

void promoteHalfMath(ModuleOp module) {
  SmallVector<Operation *> halfOps;
  module.walk([&](Operation *op) {
    if (op->getDialect() && isa<math::MathDialect>(op->getDialect()) &&
        op->getNumResults() == 1 &&
        getElementTypeOrSelf(op->getResult(0).getType()).isF16() &&
        !isa<math::AbsFOp, math::CopySignOp, math::FloorOp, math::CeilOp,
             math::TruncOp, math::RoundOp, math::RoundEvenOp>(op))
      halfOps.push_back(op);
  });
  for (Operation *op : halfOps) {
    OpBuilder b(op);
    auto widen = [&](Type t) -> Type {
      if (auto v = dyn_cast<VectorType>(t))
        return VectorType::get(v.getShape(), b.getF32Type());
      return b.getF32Type();
    };
    OperationState state(op->getLoc(), op->getName());
    for (Value operand : op->getOperands())
      state.operands.push_back(b.create<arith::ExtFOp>(
          op->getLoc(), widen(operand.getType()), operand));
    state.types.push_back(widen(op->getResult(0).getType()));
    state.attributes = op->getAttrDictionary();
    Operation *wide = b.create(state);
    Value narrow = b.create<arith::TruncFOp>(
        op->getLoc(), op->getResult(0).getType(), wide->getResult(0));
    op->getResult(0).replaceAllUsesWith(narrow);
    op->erase();
  }
}

void setFastMath(ModuleOp module) {
  module.walk([](arith::ArithFastMathInterface op) {
    op->setAttr(op.getFastMathAttrName(),
                arith::FastMathFlagsAttr::get(op->getContext(),
                                              arith::FastMathFlags::fast));
  });
}

/// Folds the casts that steps 1 and 3 leave behind: cast(cast(x : A to B) :
/// B to A) is x. A cast that survives is a conversion the patterns missed.
LogicalResult reconcileCasts(ModuleOp module) {
  SmallVector<UnrealizedConversionCastOp> casts;
  module.walk([&](UnrealizedConversionCastOp op) { casts.push_back(op); });
  for (UnrealizedConversionCastOp op : casts) {
    if (op.getNumOperands() != 1 || op.getNumResults() != 1)
      continue;
    Value source = op.getOperand(0);
    while (auto inner = source.getDefiningOp<UnrealizedConversionCastOp>()) {
      if (inner.getNumOperands() != 1)
        break;
      source = inner.getOperand(0);
    }
    if (source.getType() == op.getResult(0).getType())
      op.getResult(0).replaceAllUsesWith(source);
  }
  bool erased = true;
  while (erased) {
    erased = false;
    for (UnrealizedConversionCastOp &op : casts)
      if (op && op->use_empty()) {
        op->erase();
        op = nullptr;
        erased = true;
      }
  }
  for (UnrealizedConversionCastOp op : casts)
    if (op)
      return op.emitError("the CPU code generator could not convert a value "
                          "of type ")
             << op.getOperand(0).getType();
  return success();
}

struct ConvertLuisaToLLVMPass
    : PassWrapper<ConvertLuisaToLLVMPass, OperationPass<ModuleOp>> {
  MLIR_DEFINE_EXPLICIT_INTERNAL_INLINE_TYPE_ID(ConvertLuisaToLLVMPass)

  ConvertLuisaToLLVMPass() = default;
  ConvertLuisaToLLVMPass(const ConvertLuisaToLLVMPass &other)
      : PassWrapper(other) {}
  ConvertLuisaToLLVMPass(bool fast, bool checks) {
    fastMath = fast;
    boundsChecks = checks;
  }

  StringRef getArgument() const override { return "convert-luisa-to-llvm"; }
  StringRef getDescription() const override {
    return "lower the luisa dialect to the LLVM dialect for the CPU backend "
           "(run luisa-expand-math first)";
  }
  void getDependentDialects(DialectRegistry &registry) const override {
    registry.insert<LLVM::LLVMDialect, cf::ControlFlowDialect,
                    func::FuncDialect>();
  }

  void runOnOperation() override {
    ModuleOp module = getOperation();
    MLIRContext *context = &getContext();
    LuisaTypeConverter types(context);

    if (fastMath)
      setFastMath(module);
    promoteHalfMath(module);
    {
      ConversionTarget target(*context);
      target.markUnknownOpDynamicallyLegal(
          [](Operation *op) { return !needsLibm(op); });
      RewritePatternSet patterns(context);
      populateMathToLibmConversionPatterns(patterns);
      if (failed(applyPartialConversion(module, target, std::move(patterns))))
        return signalPassFailure();
    }

    if (failed(FunctionLowering(module, types, boundsChecks).run()))
      return signalPassFailure();
    ControlFlowFlattening flattening(context);
    for (auto func : module.getOps<func::FuncOp>())
      if (!func.isDeclaration())
        flattening.run(func);

    LLVMConversionTarget target(*context);
    target.addLegalOp<ModuleOp>();
    target.addLegalOp<UnrealizedConversionCastOp>();
    RewritePatternSet patterns(context);
    arith::populateArithToLLVMConversionPatterns(types, patterns);
    populateMathToLLVMConversionPatterns(types, patterns);
    populateVectorToLLVMConversionPatterns(types, patterns);
    cf::populateControlFlowToLLVMConversionPatterns(types, patterns);
    populateFuncToLLVMConversionPatterns(types, patterns);
    patterns.add<LoadLowering, StoreLowering, MemberLowering, IndexLowering,
                 MakeLowering, ExtractLowering, InsertLowering,
                 BufferReadLowering, BufferWriteLowering, BufferSizeLowering,
                 AtomicLowering, AtomicCompareExchangeLowering, IsNanLowering,
                 IsInfLowering, BoolReduceLowering<AnyOp, LLVM::vector_reduce_or>,
                 BoolReduceLowering<AllOp, LLVM::vector_reduce_and>>(types);
    patterns.add<BroadcastLowering>(types);
    if (failed(applyFullConversion(module, target, std::move(patterns))))
      return signalPassFailure();

    if (failed(reconcileCasts(module)))
      return signalPassFailure();

    // Kernel thread functions and callables are internal to the module; the
    // entry points added by translateToLLVMIR are its interface.
    for (auto func : module.getOps<LLVM::LLVMFuncOp>())
      if (!func.isExternal() && (func.getName().starts_with("luisa.kernel.") ||
                                 func.getName().starts_with("luisa.callable.")))
        func.setLinkage(LLVM::Linkage::Internal);
  }

  Option<bool> fastMath{*this, "fast-math",
                        llvm::cl::desc("attach fast-math flags to float ops"),
                        llvm::cl::init(false)};
  Option<bool> boundsChecks{
      *this, "bounds-checks",
      llvm::cl::desc("check buffer indices and report out-of-range accesses"),
      llvm::cl::init(false)};
};

} // namespace

std::unique_ptr<Pass> luisa::cpu::createConvertLuisaToLLVMPass(bool fastMath,
                                                              bool boundsChecks) {
  return std::make_unique<ConvertLuisaToLLVMPass>(fastMath, boundsChecks);
}

void luisa::cpu::registerConvertLuisaToLLVMPass() {
  PassRegistration<ConvertLuisaToLLVMPass>();
}

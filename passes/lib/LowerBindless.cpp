//===- LowerBindless.cpp - bindless arrays through a heap and a library ---===//
//
// luisa-lower-bindless: replaces !luisa.bindless by the heap buffer of
// 32-bit words that backends bind in its place (runtime/backends/common/
// bindless_heap.h), buffer reads by word reads rebuilt into the element type
// (from the heap at the byte offset the library's buffer_address gives or,
// with addresses, at the device address its buffer_pointer gives), and
// texture reads, samples and sizes by calls of the library. See
// docs/passes.md.
//
//===----------------------------------------------------------------------===//

#include "luisa/passes/Passes.h"

#include "LibraryLinking.h"

#include "luisa/ir/Layout.h"
#include "luisa/ir/LuisaOps.h"

#include "mlir/Dialect/Arith/IR/Arith.h"
#include "mlir/Dialect/Vector/IR/VectorOps.h"
#include "mlir/IR/Builders.h"

namespace luisa::ir {
#define GEN_PASS_DEF_LOWERBINDLESS
#include "luisa/passes/Passes.h.inc"
} // namespace luisa::ir

using namespace mlir;
using namespace luisa::ir;

namespace {

constexpr llvm::StringRef kCallables[] = {
    "luisa.bindless.buffer_address", "luisa.bindless.buffer_pointer",
    "luisa.bindless.buffer_size",    "luisa.bindless.read2d",
    "luisa.bindless.read3d",         "luisa.bindless.sample2d",
    "luisa.bindless.sample3d",       "luisa.bindless.size2d",
    "luisa.bindless.size3d"};

bool isBindlessOp(Operation *op) {
  return isa<BindlessBufferReadOp, BindlessBufferSizeOp, BindlessSampleOp,
             BindlessReadOp, BindlessSizeOp>(op);
}
bool isBindless(Type type) { return isa<BindlessType>(type); }

/// Builds values of any value type from 32-bit words in the memory layout
/// of docs/ir.md: the heap's words at an i32 byte offset or, without a heap,
/// the words at an i64 device address.
class WordReader {
public:
  WordReader(OpBuilder &b, Location loc, Value heap)
      : b{b}, loc{loc}, heap{heap} {}

  Value read(Type type, Value offset) {
    if (auto vector = dyn_cast<VectorType>(type)) {
      uint64_t stride = getTypeLayout(vector.getElementType())->size;
      SmallVector<Value> lanes;
      for (int64_t i = 0; i < vector.getNumElements(); ++i)
        lanes.push_back(read(vector.getElementType(), add(offset, i * stride)));
      return b.create<vector::FromElementsOp>(loc, vector, lanes);
    }
    if (auto matrix = dyn_cast<MatrixType>(type)) {
      uint64_t stride = getTypeLayout(matrix.getColumnType())->size;
      SmallVector<Value> columns;
      for (unsigned c = 0; c < matrix.getDimension(); ++c)
        columns.push_back(
            read(matrix.getColumnType(), add(offset, c * stride)));
      return b.create<MakeOp>(loc, type, columns);
    }
    if (auto array = dyn_cast<ArrayType>(type)) {
      uint64_t stride = getTypeLayout(array.getElementType())->size;
      SmallVector<Value> elements;
      for (uint64_t i = 0; i < array.getSize(); ++i)
        elements.push_back(
            read(array.getElementType(), add(offset, i * stride)));
      return b.create<MakeOp>(loc, type, elements);
    }
    if (auto structType = dyn_cast<StructType>(type)) {
      SmallVector<Value> members;
      for (auto [member, at] :
           llvm::zip(structType.getMembers(), getStructMemberOffsets(type)))
        members.push_back(read(member, add(offset, at)));
      return b.create<MakeOp>(loc, type, members);
    }
    return scalar(type, offset);
  }

private:
  Value constant(int64_t v, Type type = {}) {
    type = type ? type : b.getI32Type();
    return b.create<arith::ConstantOp>(loc, b.getIntegerAttr(type, v));
  }
  Value add(Value offset, uint64_t bytes) {
    return bytes == 0 ? offset
                      : b.create<arith::AddIOp>(
                            loc, offset,
                            constant(int64_t(bytes), offset.getType()));
  }
  /// The word holding the byte at `offset`.
  Value word(Value offset) {
    if (!heap) {
      Value aligned = b.create<arith::AndIOp>(
          loc, offset, constant(~int64_t(3), offset.getType()));
      return b.create<AddressReadOp>(loc, b.getI32Type(), aligned);
    }
    Value index = b.create<arith::ShRUIOp>(loc, offset, constant(2));
    return b.create<BufferReadOp>(loc, b.getI32Type(), heap, index);
  }
  Value scalar(Type type, Value offset) {
    unsigned bits = type.getIntOrFloatBitWidth();
    if (bits == 64) {
      auto wide = [&](Value v) {
        return b.create<arith::ExtUIOp>(loc, b.getI64Type(), v);
      };
      Value lo = wide(word(offset)), hi = wide(word(add(offset, 4)));
      Value shifted = b.create<arith::ShLIOp>(
          loc, hi, b.create<arith::ConstantOp>(loc, b.getI64IntegerAttr(32)));
      Value bits64 = b.create<arith::OrIOp>(loc, shifted, lo);
      return type.isInteger(64)
                 ? bits64
                 : b.create<arith::BitcastOp>(loc, type, bits64).getResult();
    }
    Value w = word(offset);
    if (bits == 32)
      return type.isInteger(32)
                 ? w
                 : b.create<arith::BitcastOp>(loc, type, w).getResult();
    // Narrow scalars (bools are bytes) sit at their byte within the word.
    Value byte = b.create<arith::AndIOp>(loc, offset,
                                         constant(3, offset.getType()));
    if (!byte.getType().isInteger(32))
      byte = b.create<arith::TruncIOp>(loc, b.getI32Type(), byte);
    Value shift = b.create<arith::MulIOp>(loc, byte, constant(8));
    Value moved = b.create<arith::ShRUIOp>(loc, w, shift);
    if (type.isInteger(1)) {
      Value byte = b.create<arith::AndIOp>(loc, moved, constant(0xff));
      return b.create<arith::CmpIOp>(loc, arith::CmpIPredicate::ne, byte,
                                     constant(0));
    }
    Type integer = b.getIntegerType(bits);
    Value narrow = b.create<arith::TruncIOp>(loc, integer, moved);
    return type.isInteger(bits)
               ? narrow
               : b.create<arith::BitcastOp>(loc, type, narrow).getResult();
  }

  OpBuilder &b;
  Location loc;
  Value heap;
};

} // namespace

LogicalResult luisa::ir::lowerBindless(ModuleOp module, ModuleOp library,
                                       std::string &error, bool addresses) {
  if (!linking::usesResource(module, isBindlessOp, isBindless))
    return success();
  llvm::StringMap<CallableOp> callables;
  if (failed(linking::findCallables(library, kCallables, "bindless", callables,
                                    error)))
    return failure();
  Type heapType =
      callables["luisa.bindless.buffer_address"].getFunctionType().getInput(0);

  SmallVector<Operation *> ops;
  module.walk([&](Operation *op) {
    if (isBindlessOp(op))
      ops.push_back(op);
  });
  // A slot's buffer is looked up once, where the slot value is defined
  // (the lookup reads only the heap's table, so it is safe wherever it
  // runs), not at every element read: its start (a heap offset or a device
  // address) per (heap, slot), its element count per stride too. The heap
  // is a function parameter, defined wherever the slot is; were it not,
  // the lookup stays at the read.
  llvm::DenseMap<std::pair<Value, Value>, Value> starts;
  llvm::DenseMap<std::tuple<Value, Value, uint64_t>, Value> counts;
  // A constant slot (the DSL makes one per use, often inside the loop) is
  // one constant at the function's entry.
  llvm::DenseMap<std::pair<Operation *, Attribute>, Value> entryConstants;
  auto canonical = [&](Value slot) -> Value {
    auto constant = slot.getDefiningOp<arith::ConstantOp>();
    if (!constant)
      return slot;
    auto function = constant->getParentOfType<FunctionOpInterface>();
    Value &value = entryConstants[{function, constant.getValue()}];
    if (!value) {
      OpBuilder b = OpBuilder::atBlockBegin(&function.getFunctionBody().front());
      value = b.clone(*constant)->getResult(0);
    }
    return value;
  };
  auto atDefinition = [](Value v) {
    OpBuilder b{v.getContext()};
    if (Operation *def = v.getDefiningOp())
      b.setInsertionPointAfter(def);
    else
      b.setInsertionPointToStart(v.getParentBlock());
    return b;
  };
  auto hoistable = [](Value heap) {
    auto parameter = dyn_cast<BlockArgument>(heap);
    return parameter && parameter.getOwner()->isEntryBlock();
  };
  auto startAt = [&](OpBuilder &b, Value heap, Value slot, Location loc) {
    return linking::callLibrary(
               b, loc,
               callables[addresses ? "luisa.bindless.buffer_pointer"
                                   : "luisa.bindless.buffer_address"],
               {heap, slot})
        .getResult(0);
  };
  auto countAt = [&](OpBuilder &b, Value heap, Value slot, uint64_t stride,
                     Location loc) {
    Value bytes =
        b.create<arith::ConstantOp>(loc, b.getI32IntegerAttr(int32_t(stride)));
    return linking::callLibrary(b, loc, callables["luisa.bindless.buffer_size"],
                                {heap, slot, bytes})
        .getResult(0);
  };
  auto start = [&](OpBuilder &here, Value heap, Value slot, Location loc) {
    if (!hoistable(heap))
      return startAt(here, heap, slot, loc);
    slot = canonical(slot);
    Value &value = starts[{heap, slot}];
    if (!value) {
      OpBuilder b = atDefinition(slot);
      value = startAt(b, heap, slot, loc);
    }
    return value;
  };
  auto count = [&](OpBuilder &here, Value heap, Value slot, uint64_t stride,
                   Location loc) {
    if (!hoistable(heap))
      return countAt(here, heap, slot, stride, loc);
    slot = canonical(slot);
    Value &value = counts[{heap, slot, stride}];
    if (!value) {
      OpBuilder b = atDefinition(slot);
      value = countAt(b, heap, slot, stride, loc);
    }
    return value;
  };
  for (Operation *op : ops) {
    OpBuilder b{op};
    Location loc = op->getLoc();
    auto i32 = [&](int64_t v) {
      return b.create<arith::ConstantOp>(loc, b.getI32IntegerAttr(int32_t(v)))
          .getResult();
    };
    auto call = [&](llvm::StringRef name, ValueRange args) {
      return linking::callLibrary(b, loc, callables[name], args).getResult(0);
    };
    Value result;
    if (auto read = dyn_cast<BindlessBufferReadOp>(op)) {
      // Zero unless the index is below the slot's element count (0 for
      // a slot without a buffer): the variable starts at zero, the read
      // runs only inside the buffer.
      Type type = read.getType();
      uint64_t stride = getTypeLayout(type)->size;
      Value heap = read.getBindless(), slot = read.getSlot();
      Value base = start(b, heap, slot, loc);
      Value elements = count(b, heap, slot, stride, loc);
      Value var = b.create<VarOp>(loc, type);
      Value valid = b.create<arith::CmpIOp>(loc, arith::CmpIPredicate::ult,
                                            read.getIndex(), elements);
      auto guard = b.create<IfOp>(loc, valid);
      {
        OpBuilder inside(guard.getThenRegion().front().getTerminator());
        // Below 2^32: the element lies inside a buffer of 32-bit size.
        Value offset = inside.create<arith::MulIOp>(
            loc, read.getIndex(),
            inside.create<arith::ConstantOp>(
                loc, inside.getI32IntegerAttr(int32_t(stride))));
        if (addresses)
          offset = inside.create<arith::ExtUIOp>(loc, inside.getI64Type(),
                                                 offset);
        Value address = inside.create<arith::AddIOp>(loc, base, offset);
        WordReader reader{inside, loc, addresses ? Value() : heap};
        inside.create<StoreOp>(loc, reader.read(type, address), var);
      }
      result = b.create<LoadOp>(loc, var);
    } else if (auto size = dyn_cast<BindlessBufferSizeOp>(op)) {
      result = count(b, size.getBindless(), size.getSlot(),
                     getTypeLayout(size.getElementType())->size, loc);
    } else if (auto sample = dyn_cast<BindlessSampleOp>(op)) {
      bool volume =
          cast<VectorType>(sample.getCoord().getType()).getNumElements() == 3;
      Value level =
          sample.getLevel()
              ? sample.getLevel()
              : b.create<arith::ConstantOp>(loc, b.getF32FloatAttr(0.f))
                    .getResult();
      result = call(
          volume ? "luisa.bindless.sample3d" : "luisa.bindless.sample2d",
          {sample.getBindless(), sample.getSlot(), sample.getCoord(), level});
    } else if (auto texel = dyn_cast<BindlessReadOp>(op)) {
      bool volume =
          cast<VectorType>(texel.getCoord().getType()).getNumElements() == 3;
      Value level = texel.getLevel() ? texel.getLevel() : i32(0);
      result =
          call(volume ? "luisa.bindless.read3d" : "luisa.bindless.read2d",
               {texel.getBindless(), texel.getSlot(), texel.getCoord(), level});
    } else {
      auto extent = cast<BindlessSizeOp>(op);
      bool volume = cast<VectorType>(extent.getType()).getNumElements() == 3;
      Value level = extent.getLevel() ? extent.getLevel() : i32(0);
      result = call(volume ? "luisa.bindless.size3d" : "luisa.bindless.size2d",
                    {extent.getBindless(), extent.getSlot(), level});
    }
    op->getResult(0).replaceAllUsesWith(result);
    op->erase();
  }
  // Linked last: the typed accessors above still see !luisa.bindless.
  linking::linkLibrary(module, library, isBindless, heapType);
  return success();
}

namespace {

struct LowerBindlessPass
    : luisa::ir::impl::LowerBindlessBase<LowerBindlessPass> {
  using LowerBindlessBase::LowerBindlessBase;

  void runOnOperation() override {
    ModuleOp module = getOperation();
    if (linking::usesResource(module, isBindlessOp, isBindless) &&
        failed(linking::lowerWithLibraryFile(
            module, "luisa-lower-bindless", library,
            "the module uses bindless arrays; pass library=<file> with the "
            "heap callables",
            [&](ModuleOp m, ModuleOp l, std::string &error) {
              return lowerBindless(m, l, error, addresses);
            })))
      signalPassFailure();
  }
};

} // namespace

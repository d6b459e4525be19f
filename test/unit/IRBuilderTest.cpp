//===- IRBuilderTest.cpp - building and verifying luisa IR from C++ -------===//
//
// The builders the DSL uses, exercised directly: IR built through them must
// verify, print as documented, and violations must be diagnosed at the op.
//
//===----------------------------------------------------------------------===//

#include "luisa/ir/LuisaOps.h"

#include "mlir/Dialect/LLVMIR/LLVMDialect.h"
#include "mlir/IR/Builders.h"
#include "mlir/IR/BuiltinOps.h"
#include "mlir/IR/Diagnostics.h"
#include "mlir/IR/MLIRContext.h"
#include "mlir/IR/Verifier.h"
#include "mlir/Parser/Parser.h"

#include <gtest/gtest.h>

using namespace mlir;
using namespace luisa::ir;

namespace {

class IRBuilderTest : public ::testing::Test {
protected:
  IRBuilderTest() {
    DialectRegistry registry;
    registerLuisaDialects(registry);
    context.appendDialectRegistry(registry);
    context.loadAllAvailableDialects();
  }

  /// Verifies `op`, returning the diagnostics it produced (empty on success).
  std::string verifyAndCollect(Operation *op) {
    std::string messages;
    ScopedDiagnosticHandler handler(&context, [&](Diagnostic &diag) {
      messages += diag.str() + "\n";
      return success();
    });
    (void)verify(op);
    return messages;
  }

  static std::string print(Operation *op) {
    std::string text;
    llvm::raw_string_ostream os(text);
    op->print(os);
    return text;
  }

  MLIRContext context;
};

TEST_F(IRBuilderTest, BuildsAVerifiedKernelWithStructuredControlFlow) {
  OpBuilder builder(&context);
  Location loc = FileLineColLoc::get(&context, "kernel.cpp", 12, 5);
  OwningOpRef<ModuleOp> module = ModuleOp::create(loc);
  builder.setInsertionPointToEnd(module->getBody());

  Type f32 = builder.getF32Type(), i32 = builder.getI32Type();
  auto kernel = builder.create<KernelOp>(
      loc, "fill", TypeRange{BufferType::get(&context, f32), i32}, 1);
  EXPECT_EQ(kernel.getBlockSize(), (ArrayRef<int32_t>{256, 1, 1}));

  Block &body = kernel.getBody().front();
  builder.setInsertionPointToEnd(&body);
  Value buffer = body.getArgument(0), count = body.getArgument(1);
  Value zero = builder.create<arith::ConstantIntOp>(loc, 0, 32);
  Value one = builder.create<arith::ConstantIntOp>(loc, 1, 32);
  Value acc = builder.create<VarOp>(loc, f32);

  auto loop = builder.create<ForOp>(loc, zero, count, one);
  builder.setInsertionPoint(loop.getBody().front().getTerminator());
  Value element = builder.create<BufferReadOp>(loc, f32, buffer,
                                               loop.getInductionVar());
  Value isNan = builder.create<IsNanOp>(loc, builder.getI1Type(), element);
  auto branch = builder.create<IfOp>(loc, isNan);
  {
    OpBuilder::InsertionGuard guard(builder);
    Block &thenBlock = branch.getThenRegion().front();
    thenBlock.getTerminator()->erase();
    builder.setInsertionPointToEnd(&thenBlock);
    builder.create<ContinueOp>(loc);
  }
  Value old = builder.create<LoadOp>(loc, f32, acc);
  Value sum = builder.create<arith::AddFOp>(loc, old, element);
  builder.create<StoreOp>(loc, sum, acc);

  builder.setInsertionPointToEnd(&body);
  Value total = builder.create<LoadOp>(loc, f32, acc);
  builder.create<BufferWriteOp>(loc, buffer, zero, total);
  builder.create<ReturnOp>(loc);

  EXPECT_EQ(verifyAndCollect(*module), "");
  std::string text = print(*module);
  EXPECT_NE(text.find("luisa.kernel @fill(%arg0: !luisa.buffer<f32>, %arg1: i32) "
                      "dimension(1) block_size(256, 1, 1)"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("luisa.continue"), std::string::npos) << text;
  // The implicit yields are not printed.
  EXPECT_EQ(text.find("luisa.yield"), std::string::npos) << text;
  EXPECT_EQ(loop.getConstantTripCount(), std::nullopt);
}

TEST_F(IRBuilderTest, BreakOutsideALoopIsDiagnosedAtTheBreak) {
  OpBuilder builder(&context);
  Location loc = FileLineColLoc::get(&context, "kernel.cpp", 30, 9);
  OwningOpRef<ModuleOp> module = ModuleOp::create(loc);
  builder.setInsertionPointToEnd(module->getBody());
  auto kernel = builder.create<KernelOp>(loc, "k", TypeRange{}, 1);
  builder.setInsertionPointToEnd(&kernel.getBody().front());
  Value cond = builder.create<arith::ConstantIntOp>(loc, 1, 1);
  auto branch = builder.create<IfOp>(loc, cond);
  Block &thenBlock = branch.getThenRegion().front();
  thenBlock.getTerminator()->erase();
  builder.setInsertionPointToEnd(&thenBlock);
  Location breakLoc = FileLineColLoc::get(&context, "kernel.cpp", 31, 13);
  builder.create<BreakOp>(breakLoc);
  builder.setInsertionPointToEnd(&kernel.getBody().front());
  builder.create<ReturnOp>(loc);

  std::string messages = verifyAndCollect(*module);
  EXPECT_NE(messages.find("'luisa.break' op must be nested in a 'luisa.loop', "
                          "'luisa.for' or 'luisa.switch'"),
            std::string::npos)
      << messages;
}

// Only IR built in C++ can end a region with a terminator of another dialect
// (the parser appends luisa.yield); llvm.unreachable has no parent constraint
// of its own, so it reaches the structured-region and function-body rules.
TEST_F(IRBuilderTest, ForeignTerminatorsAreRejected) {
  context.loadDialect<LLVM::LLVMDialect>();
  OpBuilder builder(&context);
  Location loc = builder.getUnknownLoc();
  OwningOpRef<ModuleOp> module = ModuleOp::create(loc);
  builder.setInsertionPointToEnd(module->getBody());
  auto kernel = builder.create<KernelOp>(loc, "k", TypeRange{}, 1);
  builder.setInsertionPointToEnd(&kernel.getBody().front());
  Value cond = builder.create<arith::ConstantIntOp>(loc, 1, 1);
  auto branch = builder.create<IfOp>(loc, cond);
  Block &thenBlock = branch.getThenRegion().front();
  thenBlock.getTerminator()->erase();
  builder.setInsertionPointToEnd(&thenBlock);
  builder.create<LLVM::UnreachableOp>(loc);
  builder.setInsertionPointToEnd(&kernel.getBody().front());
  builder.create<ReturnOp>(loc);

  std::string messages = verifyAndCollect(*module);
  EXPECT_NE(messages.find("'llvm.unreachable' op cannot end the then region of "
                          "'luisa.if'; expected 'luisa.yield', 'luisa.break', "
                          "'luisa.continue', 'luisa.return' or 'luisa.unreachable'"),
            std::string::npos)
      << messages;

  // The same terminator ending the kernel body.
  branch.erase();
  kernel.getBody().front().getTerminator()->erase();
  builder.setInsertionPointToEnd(&kernel.getBody().front());
  builder.create<LLVM::UnreachableOp>(loc);
  messages = verifyAndCollect(*module);
  EXPECT_NE(messages.find("'llvm.unreachable' op cannot end the body of "
                          "'luisa.kernel'; expected 'luisa.return' or "
                          "'luisa.unreachable'"),
            std::string::npos)
      << messages;
}

TEST_F(IRBuilderTest, ConstantTripCounts) {
  const char *source = R"mlir(
    luisa.kernel @k() dimension(1) {
      %c0 = arith.constant 0 : i32
      %c3 = arith.constant 3 : i32
      %c10 = arith.constant 10 : i32
      %cm2 = arith.constant -2 : i32
      %max = arith.constant 2147483647 : i32
      %big = arith.constant 2147483600 : i32
      luisa.for %i = %c0 to %c10 step %c3 : i32 {
      }
      luisa.for %i = %c10 to %c0 step %cm2 : i32 {
      }
      luisa.for %i = %c10 to %c0 step %c3 : i32 {
      }
      luisa.for unsigned %i = %c0 to %cm2 step %max : i32 {
      }
      luisa.for %i = %big to %max step %c10 : i32 {
      }
      luisa.for %i = %big to %max step %max : i32 {
      }
      luisa.return
    }
  )mlir";
  OwningOpRef<ModuleOp> module = parseSourceString<ModuleOp>(source, &context);
  ASSERT_TRUE(module);
  SmallVector<std::optional<uint64_t>> counts;
  module->walk([&](ForOp loop) { counts.push_back(loop.getConstantTripCount()); });
  ASSERT_EQ(counts.size(), 6u);
  EXPECT_EQ(counts[0], 4u);  // 0, 3, 6, 9
  EXPECT_EQ(counts[1], 5u);  // 10, 8, 6, 4, 2
  EXPECT_EQ(counts[2], 0u);
  // Unsigned: 0, 2^31 - 1, 2^32 - 2 is not < 2^32 - 2, so two iterations.
  EXPECT_EQ(counts[3], 2u);
  // 2147483600 + 5 * 10 > INT32_MAX: the last increment overflows.
  EXPECT_EQ(counts[4], std::nullopt);
  EXPECT_EQ(counts[5], std::nullopt);
}

TEST_F(IRBuilderTest, ConstantTripCountsAtTheEdgesOfNarrowTypes) {
  const char *source = R"mlir(
    luisa.kernel @k() dimension(1) {
      %s120 = arith.constant 120 : i8
      %s127 = arith.constant 127 : i8
      %smin = arith.constant -128 : i8
      %s1 = arith.constant 1 : i8
      %s3 = arith.constant 3 : i8
      %u250 = arith.constant -6 : i8
      %u255 = arith.constant -1 : i8
      luisa.for %i = %s120 to %s127 step %s3 : i8 {
      }
      luisa.for %i = %smin to %s127 step %s1 : i8 {
      }
      luisa.for unsigned %i = %u250 to %u255 step %s3 : i8 {
      }
      luisa.for unsigned %i = %u250 to %u255 step %s1 : i8 {
      }
      luisa.for %i = %s127 to %smin step %u255 : i8 {
      }
      luisa.return
    }
  )mlir";
  OwningOpRef<ModuleOp> module = parseSourceString<ModuleOp>(source, &context);
  ASSERT_TRUE(module);
  SmallVector<std::optional<uint64_t>> counts;
  module->walk([&](ForOp loop) { counts.push_back(loop.getConstantTripCount()); });
  ASSERT_EQ(counts.size(), 5u);
  // 120, 123, 126, then 129 overflows i8 (undefined): not a constant count.
  EXPECT_EQ(counts[0], std::nullopt);
  // -128 .. 126: 255 iterations, ending at 127 exactly.
  EXPECT_EQ(counts[1], 255u);
  // Unsigned 250, 253, then 256 wraps to 0 < 255: not a constant count.
  EXPECT_EQ(counts[2], std::nullopt);
  // Unsigned 250 .. 254.
  EXPECT_EQ(counts[3], 5u);
  // Signed step -1 from 127 down to -127: 255 iterations.
  EXPECT_EQ(counts[4], 255u);
}

TEST_F(IRBuilderTest, RecursionThroughCallablesIsRejected) {
  const char *source = R"mlir(
    luisa.callable @ping(%x: f32) -> f32 {
      %y = luisa.call @pong(%x) : (f32) -> f32
      luisa.return %y : f32
    }
    luisa.callable @pong(%x: f32) -> f32 {
      %y = luisa.call @ping(%x) : (f32) -> f32
      luisa.return %y : f32
    }
  )mlir";
  std::string messages;
  ScopedDiagnosticHandler handler(&context, [&](Diagnostic &diag) {
    messages += diag.str() + "\n";
    return success();
  });
  OwningOpRef<ModuleOp> module = parseSourceString<ModuleOp>(source, &context);
  EXPECT_FALSE(module);
  // Either call may be verified first; each closes the same cycle.
  bool fromPing = messages.find("makes a recursive call cycle @ping -> @pong -> "
                                "@ping; recursion is not supported") != std::string::npos;
  bool fromPong = messages.find("makes a recursive call cycle @pong -> @ping -> "
                                "@pong; recursion is not supported") != std::string::npos;
  EXPECT_TRUE(fromPing || fromPong) << messages;
}

TEST_F(IRBuilderTest, StructTypesArePrintedThroughAliases) {
  OpBuilder builder(&context);
  Type f32 = builder.getF32Type();
  Type float3 = VectorType::get({3}, f32);
  auto ray = StructType::get(&context, "Ray", {float3, f32, float3, f32});
  OwningOpRef<ModuleOp> module = ModuleOp::create(builder.getUnknownLoc());
  builder.setInsertionPointToEnd(module->getBody());
  auto kernel = builder.create<KernelOp>(builder.getUnknownLoc(), "k",
                                         TypeRange{BufferType::get(&context, ray)}, 1);
  builder.setInsertionPointToEnd(&kernel.getBody().front());
  builder.create<ReturnOp>(builder.getUnknownLoc());
  std::string text = print(*module);
  EXPECT_NE(text.find("!Ray = !luisa.struct<\"Ray\", (vector<3xf32>, f32, vector<3xf32>, f32)>"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("!luisa.buffer<!Ray>"), std::string::npos) << text;
}

} // namespace

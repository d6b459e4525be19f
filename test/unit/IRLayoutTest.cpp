//===- IRLayoutTest.cpp - memory layout of luisa value types --------------===//
//
// The layout rules of docs/ir.md ("Memory layout"), checked type by type and
// against the host compiler's layout of the equivalent C structs.
//
//===----------------------------------------------------------------------===//

#include "luisa/ir/Layout.h"
#include "luisa/ir/LuisaTypes.h"
#include "luisa/ir/LuisaDialect.h"

#include "mlir/IR/Builders.h"
#include "mlir/IR/MLIRContext.h"

#include <gtest/gtest.h>

#include <cstdint>

using namespace mlir;
using namespace luisa::ir;

namespace {

class IRLayoutTest : public ::testing::Test {
protected:
  IRLayoutTest() : builder(&context) { context.loadDialect<LuisaDialect>(); }

  VectorType vec(unsigned n, Type element) { return VectorType::get({n}, element); }

  void expectLayout(Type type, uint64_t size, uint64_t alignment) {
    std::optional<TypeLayout> layout = getTypeLayout(type);
    ASSERT_TRUE(layout.has_value());
    std::string name;
    llvm::raw_string_ostream os(name);
    os << type;
    EXPECT_EQ(layout->size, size) << "size of " << name;
    EXPECT_EQ(layout->alignment, alignment) << "alignment of " << name;
  }

  MLIRContext context;
  Builder builder;
};

TEST_F(IRLayoutTest, Scalars) {
  expectLayout(builder.getI1Type(), 1, 1);
  expectLayout(builder.getI8Type(), 1, 1);
  expectLayout(builder.getI16Type(), 2, 2);
  expectLayout(builder.getI32Type(), 4, 4);
  expectLayout(builder.getI64Type(), 8, 8);
  expectLayout(builder.getF16Type(), 2, 2);
  expectLayout(builder.getF32Type(), 4, 4);
  expectLayout(builder.getF64Type(), 8, 8);
}

TEST_F(IRLayoutTest, VectorsPadThreeToFour) {
  expectLayout(vec(2, builder.getF32Type()), 8, 8);
  expectLayout(vec(3, builder.getF32Type()), 16, 16);
  expectLayout(vec(4, builder.getF32Type()), 16, 16);
  expectLayout(vec(3, builder.getI8Type()), 4, 4);
  expectLayout(vec(3, builder.getI1Type()), 4, 4);
  expectLayout(vec(2, builder.getF64Type()), 16, 16);
  expectLayout(vec(3, builder.getF64Type()), 32, 32);
  expectLayout(vec(2, builder.getF16Type()), 4, 4);
}

TEST_F(IRLayoutTest, MatricesAreColumnArrays) {
  Type f32 = builder.getF32Type();
  expectLayout(MatrixType::get(&context, 2, f32), 16, 8);
  expectLayout(MatrixType::get(&context, 3, f32), 48, 16);
  expectLayout(MatrixType::get(&context, 4, f32), 64, 16);
}

TEST_F(IRLayoutTest, Arrays) {
  expectLayout(ArrayType::get(&context, builder.getF32Type(), 5), 20, 4);
  expectLayout(ArrayType::get(&context, vec(3, builder.getF32Type()), 2), 32, 16);
  expectLayout(ArrayType::get(&context, builder.getI1Type(), 3), 3, 1);
}

TEST_F(IRLayoutTest, StructsFollowCRules) {
  Type i8 = builder.getI8Type(), i32 = builder.getI32Type();
  Type f64 = builder.getF64Type(), f32 = builder.getF32Type();

  struct CharInt { int8_t a; int32_t b; };
  auto charInt = StructType::get(&context, "CharInt", {i8, i32});
  expectLayout(charInt, sizeof(CharInt), alignof(CharInt));
  EXPECT_EQ(getStructMemberOffsets(charInt),
            (SmallVector<uint64_t>{offsetof(CharInt, a), offsetof(CharInt, b)}));

  struct DoubleChar { double a; int8_t b; };
  auto doubleChar = StructType::get(&context, "DoubleChar", {f64, i8});
  expectLayout(doubleChar, sizeof(DoubleChar), alignof(DoubleChar));

  struct Nested { int8_t c; DoubleChar inner; float f; };
  auto nested = StructType::get(&context, "Nested", {i8, doubleChar, f32});
  expectLayout(nested, sizeof(Nested), alignof(Nested));
  EXPECT_EQ(getStructMemberOffsets(nested),
            (SmallVector<uint64_t>{offsetof(Nested, c), offsetof(Nested, inner),
                                   offsetof(Nested, f)}));
}

TEST_F(IRLayoutTest, Float3MembersTakeSixteenBytes) {
  Type f32 = builder.getF32Type();
  Type float3 = vec(3, f32);
  auto ray = StructType::get(&context, "Ray", {float3, f32, float3, f32});
  expectLayout(ray, 64, 16);
  EXPECT_EQ(getStructMemberOffsets(ray), (SmallVector<uint64_t>{0, 16, 32, 48}));
}

TEST_F(IRLayoutTest, ExplicitAlignmentRoundsTheSizeUp) {
  Type i8 = builder.getI8Type(), i32 = builder.getI32Type();
  auto aligned = StructType::get(&context, "Aligned", {i8, i32}, 16);
  expectLayout(aligned, 16, 16);
  struct alignas(16) Aligned { int8_t a; int32_t b; };
  EXPECT_EQ(sizeof(Aligned), 16u);
  EXPECT_EQ(alignof(Aligned), 16u);
}

TEST_F(IRLayoutTest, ResourcesAndReferencesHaveNoLayout) {
  Type f32 = builder.getF32Type();
  EXPECT_FALSE(getTypeLayout(BufferType::get(&context, f32)).has_value());
  EXPECT_FALSE(getTypeLayout(RefType::get(f32)).has_value());
  EXPECT_FALSE(getTypeLayout(AccelType::get(&context)).has_value());
  EXPECT_FALSE(getTypeLayout(builder.getIndexType()).has_value());
}

} // namespace

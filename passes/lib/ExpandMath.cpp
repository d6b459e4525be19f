//===- ExpandMath.cpp - vector, geometry and matrix math to arith ---------===//
//
// Expands the luisa math ops that have no single machine instruction into
// `arith` and `vector` ops. The evaluation order is part of the op's
// definition (docs/ir.md, "Evaluation order of the math ops"): sums run left
// to right, no operation is fused, so every backend rounds the same way and
// the conformance suite can state ULP bounds against a host computation.
//
//===----------------------------------------------------------------------===//

#include "luisa/passes/Passes.h"

#include "luisa/ir/LuisaOps.h"
#include "luisa/ir/LuisaTypes.h"

#include "mlir/Dialect/Arith/IR/Arith.h"
#include "mlir/Dialect/Math/IR/Math.h"
#include "mlir/Dialect/Vector/IR/VectorOps.h"
#include "mlir/IR/PatternMatch.h"
#include "mlir/Transforms/GreedyPatternRewriteDriver.h"

namespace luisa::ir {
#define GEN_PASS_DEF_EXPANDMATH
#include "luisa/passes/Passes.h.inc"
} // namespace luisa::ir

using namespace mlir;
using namespace luisa::ir;

namespace {

/// Builds the arithmetic of the expansions at one location.
class MathBuilder {
public:
  MathBuilder(OpBuilder &builder, Location loc) : b(builder), loc(loc) {}

  Value add(Value x, Value y) { return b.create<arith::AddFOp>(loc, x, y); }
  Value sub(Value x, Value y) { return b.create<arith::SubFOp>(loc, x, y); }
  Value mul(Value x, Value y) { return b.create<arith::MulFOp>(loc, x, y); }
  Value div(Value x, Value y) { return b.create<arith::DivFOp>(loc, x, y); }
  Value neg(Value x) { return b.create<arith::NegFOp>(loc, x); }
  Value sqrt(Value x) { return b.create<math::SqrtOp>(loc, x); }
  Value minNum(Value x, Value y) { return b.create<arith::MinNumFOp>(loc, x, y); }
  Value maxNum(Value x, Value y) { return b.create<arith::MaxNumFOp>(loc, x, y); }
  Value select(Value c, Value x, Value y) {
    return b.create<arith::SelectOp>(loc, c, x, y);
  }
  Value lessThanZero(Value x) {
    return b.create<arith::CmpFOp>(loc, arith::CmpFPredicate::OLT, x,
                                   constant(x.getType(), 0.0));
  }

  Value constant(Type type, double value) {
    Type element = getElementTypeOrSelf(type);
    auto scalar = b.getFloatAttr(element, value);
    if (auto vector = dyn_cast<VectorType>(type))
      return b.create<arith::ConstantOp>(loc,
                                         DenseElementsAttr::get(vector, scalar));
    return b.create<arith::ConstantOp>(loc, scalar);
  }

  Value component(Value vector, int64_t i) {
    return b.create<vector::ExtractOp>(loc, vector, i);
  }
  Value splat(Value scalar, Type vectorType) {
    return b.create<vector::BroadcastOp>(loc, vectorType, scalar);
  }
  Value fromElements(VectorType type, ValueRange elements) {
    return b.create<vector::FromElementsOp>(loc, type, elements);
  }
  Value column(Value matrix, int64_t j) {
    return b.create<ExtractOp>(loc, matrix, j);
  }
  Value makeMatrix(Type type, ValueRange columns) {
    return b.create<MakeOp>(loc, type, columns);
  }

  /// sum_i x[i] * y[i], left to right.
  Value dot(Value x, Value y) {
    int64_t n = cast<VectorType>(x.getType()).getNumElements();
    Value sum = mul(component(x, 0), component(y, 0));
    for (int64_t i = 1; i < n; ++i)
      sum = add(sum, mul(component(x, i), component(y, i)));
    return sum;
  }

  /// The columns of a matrix value.
  SmallVector<Value, 4> columns(Value matrix) {
    unsigned n = cast<MatrixType>(matrix.getType()).getDimension();
    SmallVector<Value, 4> result;
    for (unsigned j = 0; j < n; ++j)
      result.push_back(column(matrix, j));
    return result;
  }

  /// Element (row, col) of every column, as scalars: elements[col][row].
  SmallVector<SmallVector<Value, 4>, 4> elements(Value matrix) {
    SmallVector<SmallVector<Value, 4>, 4> result;
    for (Value c : columns(matrix)) {
      auto &col = result.emplace_back();
      for (int64_t i = 0, n = cast<VectorType>(c.getType()).getNumElements();
           i < n; ++i)
        col.push_back(component(c, i));
    }
    return result;
  }

  /// matrix * vector = sum_j column_j * v[j], left to right.
  Value matVec(ArrayRef<Value> cols, Value v) {
    Type t = v.getType();
    Value sum = mul(cols[0], splat(component(v, 0), t));
    for (size_t j = 1; j < cols.size(); ++j)
      sum = add(sum, mul(cols[j], splat(component(v, j), t)));
    return sum;
  }

  /// The determinant of the square matrix whose element (row r, column c)
  /// is at[c][r], restricted to the given rows and columns: cofactor
  /// expansion along the first remaining column; a 2x2 minor is ad - bc.
  Value determinant(ArrayRef<SmallVector<Value, 4>> at, ArrayRef<unsigned> rows,
                    ArrayRef<unsigned> cols) {
    if (rows.size() == 1)
      return at[cols[0]][rows[0]];
    if (rows.size() == 2)
      return sub(mul(at[cols[0]][rows[0]], at[cols[1]][rows[1]]),
                 mul(at[cols[1]][rows[0]], at[cols[0]][rows[1]]));
    Value sum;
    for (size_t i = 0; i < rows.size(); ++i) {
      SmallVector<unsigned, 4> minorRows;
      for (size_t k = 0; k < rows.size(); ++k)
        if (k != i)
          minorRows.push_back(rows[k]);
      Value term = mul(at[cols[0]][rows[i]],
                       determinant(at, minorRows, cols.drop_front()));
      if (!sum)
        sum = term;
      else
        sum = i % 2 == 0 ? add(sum, term) : sub(sum, term);
    }
    return sum;
  }

  /// The cofactor C(row, col) = (-1)^(row+col) * det(minor without row, col).
  Value cofactor(ArrayRef<SmallVector<Value, 4>> at, unsigned n, unsigned row,
                 unsigned col) {
    SmallVector<unsigned, 4> rows, cols;
    for (unsigned k = 0; k < n; ++k) {
      if (k != row)
        rows.push_back(k);
      if (k != col)
        cols.push_back(k);
    }
    Value minor = determinant(at, rows, cols);
    return (row + col) % 2 == 0 ? minor : neg(minor);
  }

private:
  OpBuilder &b;
  Location loc;
};

template <typename Op>
struct ExpandPattern : OpRewritePattern<Op> {
  using OpRewritePattern<Op>::OpRewritePattern;

  LogicalResult matchAndRewrite(Op op, PatternRewriter &rewriter) const final {
    MathBuilder m(rewriter, op.getLoc());
    rewriter.replaceOp(op, expand(op, m));
    return success();
  }

  virtual Value expand(Op op, MathBuilder &m) const = 0;
};

struct ExpandDot : ExpandPattern<DotOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(DotOp op, MathBuilder &m) const override {
    return m.dot(op.getLhs(), op.getRhs());
  }
};

struct ExpandCross : ExpandPattern<CrossOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(CrossOp op, MathBuilder &m) const override {
    // (y1 z2 - z1 y2, z1 x2 - x1 z2, x1 y2 - y1 x2)
    auto a = [&](int64_t i) { return m.component(op.getLhs(), i); };
    auto b = [&](int64_t i) { return m.component(op.getRhs(), i); };
    Value x = m.sub(m.mul(a(1), b(2)), m.mul(a(2), b(1)));
    Value y = m.sub(m.mul(a(2), b(0)), m.mul(a(0), b(2)));
    Value z = m.sub(m.mul(a(0), b(1)), m.mul(a(1), b(0)));
    return m.fromElements(cast<VectorType>(op.getType()), {x, y, z});
  }
};

struct ExpandLength : ExpandPattern<LengthOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(LengthOp op, MathBuilder &m) const override {
    Value v = op.getOperand();
    return m.sqrt(m.dot(v, v));
  }
};

struct ExpandNormalize : ExpandPattern<NormalizeOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(NormalizeOp op, MathBuilder &m) const override {
    // v / length(v)
    Value v = op.getOperand();
    return m.div(v, m.splat(m.sqrt(m.dot(v, v)), v.getType()));
  }
};

struct ExpandReflect : ExpandPattern<ReflectOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(ReflectOp op, MathBuilder &m) const override {
    // i - (2 * dot(n, i)) * n
    Value i = op.getIncident(), n = op.getNormal();
    Type scalar = getElementTypeOrSelf(i.getType());
    Value twice = m.mul(m.constant(scalar, 2.0), m.dot(n, i));
    return m.sub(i, m.mul(m.splat(twice, i.getType()), n));
  }
};

struct ExpandFaceForward : ExpandPattern<FaceForwardOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(FaceForwardOp op, MathBuilder &m) const override {
    // dot(reference, incident) < 0 ? normal : -normal
    Value d = m.dot(op.getReference(), op.getIncident());
    Value negative = m.lessThanZero(d);
    return m.select(negative, op.getNormal(), m.neg(op.getNormal()));
  }
};

struct ExpandLerp : ExpandPattern<LerpOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(LerpOp op, MathBuilder &m) const override {
    // a + t * (b - a)
    return m.add(op.getA(), m.mul(op.getT(), m.sub(op.getB(), op.getA())));
  }
};

struct ExpandClamp : ExpandPattern<ClampOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(ClampOp op, MathBuilder &m) const override {
    // minNum(maxNum(x, lo), hi): a NaN x gives lo.
    return m.minNum(m.maxNum(op.getX(), op.getLo()), op.getHi());
  }
};

struct ExpandSaturate : ExpandPattern<SaturateOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(SaturateOp op, MathBuilder &m) const override {
    Type t = op.getType();
    return m.minNum(m.maxNum(op.getOperand(), m.constant(t, 0.0)),
                    m.constant(t, 1.0));
  }
};

struct ExpandMatMul : ExpandPattern<MatMulOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(MatMulOp op, MathBuilder &m) const override {
    SmallVector<Value, 4> lhs = m.columns(op.getLhs());
    if (isa<VectorType>(op.getRhs().getType()))
      return m.matVec(lhs, op.getRhs());
    SmallVector<Value, 4> product;
    for (Value c : m.columns(op.getRhs()))
      product.push_back(m.matVec(lhs, c));
    return m.makeMatrix(op.getType(), product);
  }
};

template <typename Op, bool IsSub>
struct ExpandMatAddSub : ExpandPattern<Op> {
  using ExpandPattern<Op>::ExpandPattern;
  Value expand(Op op, MathBuilder &m) const override {
    SmallVector<Value, 4> lhs = m.columns(op.getLhs());
    SmallVector<Value, 4> rhs = m.columns(op.getRhs());
    SmallVector<Value, 4> result;
    for (size_t j = 0; j < lhs.size(); ++j)
      result.push_back(IsSub ? m.sub(lhs[j], rhs[j]) : m.add(lhs[j], rhs[j]));
    return m.makeMatrix(op.getType(), result);
  }
};

struct ExpandMatScale : ExpandPattern<MatScaleOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(MatScaleOp op, MathBuilder &m) const override {
    SmallVector<Value, 4> result;
    for (Value c : m.columns(op.getMatrix()))
      result.push_back(m.mul(c, m.splat(op.getScale(), c.getType())));
    return m.makeMatrix(op.getType(), result);
  }
};

struct ExpandTranspose : ExpandPattern<TransposeOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(TransposeOp op, MathBuilder &m) const override {
    auto type = cast<MatrixType>(op.getType());
    auto at = m.elements(op.getOperand());
    SmallVector<Value, 4> result;
    for (unsigned j = 0; j < type.getDimension(); ++j) {
      SmallVector<Value, 4> row;
      for (unsigned i = 0; i < type.getDimension(); ++i)
        row.push_back(at[i][j]);
      result.push_back(m.fromElements(type.getColumnType(), row));
    }
    return m.makeMatrix(type, result);
  }
};

struct ExpandDeterminant : ExpandPattern<DeterminantOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(DeterminantOp op, MathBuilder &m) const override {
    auto at = m.elements(op.getOperand());
    SmallVector<unsigned, 4> all;
    for (unsigned k = 0; k < at.size(); ++k)
      all.push_back(k);
    return m.determinant(at, all, all);
  }
};

struct ExpandInverse : ExpandPattern<InverseOp> {
  using ExpandPattern::ExpandPattern;
  Value expand(InverseOp op, MathBuilder &m) const override {
    // inverse(A)(r, c) = C(c, r) / det(A), det(A) = sum_i A(i, 0) C(i, 0).
    auto type = cast<MatrixType>(op.getType());
    unsigned n = type.getDimension();
    auto at = m.elements(op.getOperand());
    SmallVector<SmallVector<Value, 4>, 4> cof(n);
    for (unsigned row = 0; row < n; ++row)
      for (unsigned col = 0; col < n; ++col)
        cof[row].push_back(m.cofactor(at, n, row, col));
    Value det = m.mul(at[0][0], cof[0][0]);
    for (unsigned i = 1; i < n; ++i)
      det = m.add(det, m.mul(at[0][i], cof[i][0]));
    SmallVector<Value, 4> columns;
    for (unsigned c = 0; c < n; ++c) {
      SmallVector<Value, 4> column;
      for (unsigned r = 0; r < n; ++r)
        column.push_back(m.div(cof[c][r], det));
      columns.push_back(m.fromElements(type.getColumnType(), column));
    }
    return m.makeMatrix(type, columns);
  }
};

struct ExpandMathPass : luisa::ir::impl::ExpandMathBase<ExpandMathPass> {
  void runOnOperation() override {
    RewritePatternSet patterns(&getContext());
    populateExpandMathPatterns(patterns);
    FrozenRewritePatternSet frozen(std::move(patterns));
    // Only the math ops are rewritten: a greedy sweep over the whole body
    // would also fold and erase the user's code on the way.
    SmallVector<Operation *> ops;
    getOperation()->walk([&](Operation *op) {
      if (isa<DotOp, CrossOp, LengthOp, NormalizeOp, ReflectOp, FaceForwardOp,
              LerpOp, ClampOp, SaturateOp, MatMulOp, MatAddOp, MatSubOp,
              MatScaleOp, TransposeOp, DeterminantOp, InverseOp>(op))
        ops.push_back(op);
    });
    GreedyRewriteConfig config;
    config.strictMode = GreedyRewriteStrictness::ExistingOps;
    if (failed(applyOpPatternsAndFold(ops, frozen, config)))
      signalPassFailure();
  }
};

} // namespace

void luisa::ir::populateExpandMathPatterns(RewritePatternSet &patterns) {
  patterns.add<ExpandDot, ExpandCross, ExpandLength, ExpandNormalize,
               ExpandReflect, ExpandFaceForward, ExpandLerp, ExpandClamp,
               ExpandSaturate, ExpandMatMul, ExpandMatAddSub<MatAddOp, false>,
               ExpandMatAddSub<MatSubOp, true>, ExpandMatScale,
               ExpandTranspose, ExpandDeterminant, ExpandInverse>(
      patterns.getContext());
}

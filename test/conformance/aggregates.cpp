//===- aggregates.cpp - structs, arrays and bools in memory ---------------===//

#include "conformance.h"

using namespace conformance;

struct Record {
  bool flag;
  int2 pair;
  float3 direction;
  std::array<float, 5> weights;
  bool3 mask;
  half h;
  double d;
};
LUISA_STRUCT(Record, flag, pair, direction, weights, mask, h, d) {};

struct Outer {
  uint id;
  Record inner;
  std::array<int2, 3> pairs;
};
LUISA_STRUCT(Outer, id, inner, pairs) {};

TEST_F(Conformance, StructsAndArraysInBuffers) {
  Kernel1D kernel = [](BufferVar<Outer> buffer) {
    UInt i = dispatch_id().x;
    Var<Outer> o = buffer.read(i);
    o.id = o.id * 3u + 1u;
    o.inner.flag = !o.inner.flag;
    o.inner.pair = o.inner.pair.yx();
    o.inner.direction = o.inner.direction * 2.f;
    // Arrays: run-time indices into a local and a member.
    ArrayVar<float, 5> local;
    $for (k, 0u, 5u) { local[k] = o.inner.weights[4u - k] + cast<float>(k); };
    $for (k, 0u, 5u) { o.inner.weights[k] = local[k]; };
    o.inner.mask = make_bool3(o.inner.mask.z, o.inner.flag, !o.inner.mask.x);
    o.inner.h = o.inner.h + o.inner.h;
    o.inner.d = o.inner.d * 0.5;
    UInt j = i % 3u;
    o.pairs[j] = o.pairs[j] + make_int2(10, 20);
    buffer.write(i, o);
  };
  auto shader = device().compile(kernel);
  constexpr uint32_t n = 97;
  std::vector<Outer> data(n);
  for (uint32_t i = 0; i < n; ++i) {
    Outer &o = data[i];
    o.id = i;
    o.inner.flag = i % 2 == 0;
    o.inner.pair = int2{int(i), -int(i)};
    o.inner.direction = float3{float(i), 0.5f, -1.f};
    for (int k = 0; k < 5; ++k)
      o.inner.weights[k] = float(i * 10 + k);
    o.inner.mask = bool3{i % 3 == 0, true, i % 5 == 0};
    o.inner.h = half(float(i) * 0.25f);
    o.inner.d = double(i) * 1e10;
    for (int k = 0; k < 3; ++k)
      o.pairs[k] = int2{k, int(i)};
  }
  auto buffer = upload(data);
  stream() << shader(buffer).dispatch(n) << synchronize();
  std::vector<Outer> got = download(buffer);
  for (uint32_t i = 0; i < n; ++i) {
    Outer want = data[i];
    want.id = want.id * 3u + 1u;
    want.inner.flag = !want.inner.flag;
    want.inner.pair = int2{data[i].inner.pair.y, data[i].inner.pair.x};
    for (int c = 0; c < 3; ++c)
      want.inner.direction[c] *= 2.f;
    for (int k = 0; k < 5; ++k)
      want.inner.weights[k] = data[i].inner.weights[4 - k] + float(k);
    want.inner.mask = bool3{data[i].inner.mask.z, want.inner.flag,
                            !data[i].inner.mask.x};
    want.inner.h = want.inner.h + want.inner.h;
    want.inner.d *= 0.5;
    want.pairs[i % 3] = int2{want.pairs[i % 3].x + 10, want.pairs[i % 3].y + 20};
    const Outer &g = got[i];
    ASSERT_EQ(g.id, want.id);
    ASSERT_EQ(g.inner.flag, want.inner.flag);
    ASSERT_EQ(g.inner.pair.x, want.inner.pair.x);
    ASSERT_EQ(g.inner.pair.y, want.inner.pair.y);
    for (int c = 0; c < 3; ++c)
      ASSERT_EQ(g.inner.direction[c], want.inner.direction[c]);
    for (int k = 0; k < 5; ++k)
      ASSERT_EQ(g.inner.weights[k], want.inner.weights[k]) << "weight " << k;
    for (int c = 0; c < 3; ++c)
      ASSERT_EQ(g.inner.mask[c], want.inner.mask[c]) << "mask " << c;
    ASSERT_EQ(float(g.inner.h), float(want.inner.h));
    ASSERT_EQ(g.inner.d, want.inner.d);
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(g.pairs[k].x, want.pairs[k].x) << "pair " << k << " of " << i;
      ASSERT_EQ(g.pairs[k].y, want.pairs[k].y) << "pair " << k << " of " << i;
    }
  }
}

// Each execution of a declaration yields a fresh variable: a local declared
// in a loop body starts at zero in every iteration (and at its initializer
// when it has one), whatever the previous iteration left in it.
TEST_F(Conformance, LocalsStartFreshInEveryIteration) {
  Kernel1D kernel = [](BufferVar<int> out) {
    UInt i = dispatch_id().x;
    Int sum = 0;
    $for (k, 0u, 5u) {
      ArrayVar<int, 4> a;
      Int x;
      Int y = 3;
      sum += a[(i + k) % 4u] + x * 10 + y * 100;
      a[(i + k) % 4u] = 7;
      x = 9;
      y = 11;
      sum += a[(i + k) % 4u] - 7;
    };
    out.write(i, sum);
  };
  auto shader = device().compile(kernel);
  Buffer<int> out = zeros<int>(64);
  stream() << shader(out).dispatch(64);
  for (int v : download(out))
    EXPECT_EQ(v, 5 * 300);
}

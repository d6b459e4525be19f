//===- atomics.cpp - atomics under contention -----------------------------===//
//
// Tens of thousands of threads hit a handful of elements; the totals must be
// exact and exchanges must lose no value.
//
//===----------------------------------------------------------------------===//

#include "conformance.h"

#include <algorithm>
#include <numeric>

using namespace conformance;

TEST_F(Conformance, AtomicArithmeticUnderContention) {
  Kernel1D kernel = [](BufferInt ints, BufferUInt uints, BufferFloat floats,
                       BufferVar<ulong> longs) {
    Int i = cast<int>(dispatch_id().x);
    ints.atomic(0u).fetch_add(1);
    ints.atomic(1u).fetch_sub(i);
    ints.atomic(2u).fetch_min(1000 - i);
    ints.atomic(3u).fetch_max(i - 1000);
    ints.atomic(4u).fetch_xor(i);
    uints.atomic(0u).fetch_or(1u << (cast<uint>(i) % 32u));
    uints.atomic(1u).fetch_and(~(1u << (cast<uint>(i) % 31u)));
    uints.atomic(2u).fetch_min(cast<uint>(i) + 7u);
    uints.atomic(3u).fetch_max(cast<uint>(i) * 3u);
    floats.atomic(0u).fetch_add(1.f);
    floats.atomic(1u).fetch_sub(0.5f);
    floats.atomic(2u).fetch_min(cast<float>(i) - 5.f);
    floats.atomic(3u).fetch_max(cast<float>(i) * 0.5f);
    longs.atomic(0u).fetch_add(cast<ulong>(i) << ulong(20));
  };
  auto shader = device().compile(kernel);
  constexpr int n = 65536;
  auto ints = upload(std::vector<int>{0, 0, INT32_MAX, INT32_MIN, 0});
  auto uints = upload(std::vector<uint32_t>{0u, ~0u, ~0u, 0u});
  auto floats = upload(std::vector<float>{0.f, 0.f, 1e30f, -1e30f});
  auto longs = upload(std::vector<uint64_t>{0u});
  stream() << shader(ints, uints, floats, longs).dispatch(n) << synchronize();
  std::vector<int> gi = download(ints);
  std::vector<uint32_t> gu = download(uints);
  std::vector<float> gf = download(floats);
  std::vector<uint64_t> gl = download(longs);
  int xor_all = 0;
  int64_t sum = 0;
  for (int i = 0; i < n; ++i) {
    xor_all ^= i;
    sum += i;
  }
  EXPECT_EQ(gi[0], n);
  EXPECT_EQ(gi[1], int(uint32_t(0) - uint32_t(sum)));
  EXPECT_EQ(gi[2], 1000 - (n - 1));
  EXPECT_EQ(gi[3], (n - 1) - 1000);
  EXPECT_EQ(gi[4], xor_all);
  EXPECT_EQ(gu[0], ~0u);
  EXPECT_EQ(gu[1], 1u << 31);
  EXPECT_EQ(gu[2], 7u);
  EXPECT_EQ(gu[3], uint32_t(n - 1) * 3u);
  EXPECT_EQ(gf[0], float(n));
  EXPECT_EQ(gf[1], -0.5f * float(n));
  EXPECT_EQ(gf[2], -5.f);
  EXPECT_EQ(gf[3], float(n - 1) * 0.5f);
  EXPECT_EQ(gl[0], uint64_t(sum) << 20);
}

TEST_F(Conformance, AtomicExchangeAndCompareExchange) {
  // Exchange: every thread swaps its id into one slot and keeps the old
  // value; together with the final value the ids form a permutation.
  // Compare-exchange: a lock-free increment loop and a spin lock.
  Kernel1D kernel = [](BufferInt slot, BufferInt olds, BufferInt counter,
                       BufferFloat fcounter) {
    Int i = cast<int>(dispatch_id().x);
    olds.write(dispatch_id().x, slot.atomic(0u).exchange(i + 1));
    $loop {
      Int seen = counter.read(0u);
      $if (counter.atomic(0u).compare_exchange(seen, seen + 2) == seen) { $break; };
    };
    $loop {
      Float seen = fcounter.read(0u);
      $if (as<int>(fcounter.atomic(0u).compare_exchange(seen, seen + 1.f)) ==
           as<int>(seen)) {
        $break;
      };
    };
  };
  auto shader = device().compile(kernel);
  constexpr int n = 20000;
  auto slot = upload(std::vector<int>{0});
  auto olds = zeros<int>(n);
  auto counter = upload(std::vector<int>{0});
  auto fcounter = upload(std::vector<float>{0.f});
  stream() << shader(slot, olds, counter, fcounter).dispatch(n) << synchronize();
  std::vector<int> values = download(olds);
  values.push_back(download(slot)[0]);
  std::sort(values.begin(), values.end());
  for (int i = 0; i <= n; ++i)
    ASSERT_EQ(values[i], i) << "exchange lost or duplicated a value";
  EXPECT_EQ(download(counter)[0], 2 * n);
  EXPECT_EQ(download(fcounter)[0], float(n));
}

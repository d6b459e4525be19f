//===- integer.cpp - integer arithmetic at edge values --------------------===//
//
// Two's-complement wrapping for + - * and negation, C semantics for / and %
// (truncating; division by zero and INT_MIN / -1 are undefined and not
// tested), shifts by less than the bit width (larger amounts are
// undefined), bit counts with clz(0) = ctz(0) = 32. All bit-exact.
//
//===----------------------------------------------------------------------===//

#include "conformance.h"

using namespace conformance;

namespace {

struct Pairs {
  std::vector<int> a, b;
};

Pairs all_pairs(const std::vector<int> &values) {
  Pairs p;
  for (int x : values)
    for (int y : values) {
      p.a.push_back(x);
      p.b.push_back(y);
    }
  return p;
}

uint32_t u(int x) { return uint32_t(x); }

} // namespace

TEST_F(Conformance, SignedIntegerArithmetic) {
  static constexpr uint32_t K = 16;
  Kernel1D kernel = [](BufferInt a, BufferInt b, BufferInt out) {
    UInt i = dispatch_id().x;
    Int x = a.read(i);
    Int y = b.read(i);
    UInt o = i * K;
    out.write(o + 0u, x + y);
    out.write(o + 1u, x - y);
    out.write(o + 2u, x * y);
    out.write(o + 3u, -x);
    out.write(o + 4u, x & y);
    out.write(o + 5u, x | y);
    out.write(o + 6u, x ^ y);
    out.write(o + 7u, ~x);
    out.write(o + 8u, min(x, y));
    out.write(o + 9u, max(x, y));
    out.write(o + 10u, abs(x));
    out.write(o + 11u, x << (y & 31));
    out.write(o + 12u, x >> (y & 31));
    Bool defined = y != 0 & !(x == std::numeric_limits<int>::min() & y == -1);
    Int safe_y = ite(defined, y, 1);
    out.write(o + 13u, ite(defined, x / safe_y, 0));
    out.write(o + 14u, ite(defined, x % safe_y, 0));
    out.write(o + 15u, cast<int>(x < y) | (cast<int>(x <= y) << 1) |
                           (cast<int>(x == y) << 2) | (cast<int>(x != y) << 3) |
                           (cast<int>(x > y) << 4) | (cast<int>(x >= y) << 5));
  };
  auto shader = device().compile(kernel);
  Pairs p = all_pairs(int_edge_values());
  size_t n = p.a.size();
  auto a = upload(p.a), b = upload(p.b);
  auto out = zeros<int>(n * K);
  stream() << shader(a, b, out).dispatch(n) << synchronize();
  std::vector<int> got = download(out);
  for (size_t i = 0; i < n; ++i) {
    int x = p.a[i], y = p.b[i];
    bool defined = y != 0 && !(x == std::numeric_limits<int>::min() && y == -1);
    int want[K] = {int(u(x) + u(y)),
                   int(u(x) - u(y)),
                   int(u(x) * u(y)),
                   int(0u - u(x)),
                   x & y,
                   x | y,
                   x ^ y,
                   ~x,
                   std::min(x, y),
                   std::max(x, y),
                   x < 0 ? int(0u - u(x)) : x,
                   int(u(x) << (y & 31)),
                   x >> (y & 31),
                   defined ? x / y : 0,
                   defined ? x % y : 0,
                   (x < y) | (x <= y) << 1 | (x == y) << 2 | (x != y) << 3 |
                       (x > y) << 4 | (x >= y) << 5};
    for (uint32_t k = 0; k < K; ++k)
      ASSERT_EQ(got[i * K + k], want[k])
          << "op #" << k << " on x = " << x << ", y = " << y;
  }
}

TEST_F(Conformance, UnsignedIntegerArithmetic) {
  static constexpr uint32_t K = 12;
  Kernel1D kernel = [](BufferUInt a, BufferUInt b, BufferUInt out) {
    UInt i = dispatch_id().x;
    UInt x = a.read(i);
    UInt y = b.read(i);
    UInt o = i * K;
    out.write(o + 0u, x + y);
    out.write(o + 1u, x - y);
    out.write(o + 2u, x * y);
    UInt safe_y = ite(y == 0u, 1u, y);
    out.write(o + 3u, ite(y == 0u, 0u, x / safe_y));
    out.write(o + 4u, ite(y == 0u, 0u, x % safe_y));
    out.write(o + 5u, min(x, y));
    out.write(o + 6u, max(x, y));
    out.write(o + 7u, x >> (y & 31u));
    out.write(o + 8u, cast<uint>(x < y) | (cast<uint>(x >= y) << 1u));
    out.write(o + 9u, popcount(x));
    out.write(o + 10u, clz(x));
    out.write(o + 11u, ctz(x));
  };
  auto shader = device().compile(kernel);
  std::vector<uint32_t> values;
  for (int v : int_edge_values())
    values.push_back(uint32_t(v));
  std::vector<uint32_t> va, vb;
  for (uint32_t x : values)
    for (uint32_t y : values) {
      va.push_back(x);
      vb.push_back(y);
    }
  size_t n = va.size();
  auto a = upload(va), b = upload(vb);
  auto out = zeros<uint32_t>(n * K);
  stream() << shader(a, b, out).dispatch(n) << synchronize();
  std::vector<uint32_t> got = download(out);
  for (size_t i = 0; i < n; ++i) {
    uint32_t x = va[i], y = vb[i];
    uint32_t want[K] = {x + y,
                        x - y,
                        x * y,
                        y ? x / y : 0u,
                        y ? x % y : 0u,
                        std::min(x, y),
                        std::max(x, y),
                        x >> (y & 31u),
                        uint32_t(x < y) | uint32_t(x >= y) << 1,
                        uint32_t(std::popcount(x)),
                        uint32_t(std::countl_zero(x)),
                        uint32_t(std::countr_zero(x))};
    for (uint32_t k = 0; k < K; ++k)
      ASSERT_EQ(got[i * K + k], want[k])
          << "op #" << k << " on x = " << x << ", y = " << y;
  }
}

TEST_F(Conformance, SixtyFourBitIntegers) {
  static constexpr uint32_t K = 7;
  Kernel1D kernel = [](BufferVar<slong> a, BufferVar<slong> b,
                       BufferVar<slong> out) {
    UInt i = dispatch_id().x;
    SLong x = a.read(i);
    SLong y = b.read(i);
    UInt o = i * K;
    out.write(o + 0u, x + y);
    out.write(o + 1u, x * y);
    out.write(o + 2u, x ^ y);
    out.write(o + 3u, x >> (y & 63));
    out.write(o + 4u, cast<slong>(cast<ulong>(x) >> cast<ulong>(y & 63)));
    out.write(o + 5u, min(x, y));
    out.write(o + 6u, cast<slong>(cast<int>(x)));
  };
  auto shader = device().compile(kernel);
  std::vector<int64_t> values = {0, 1, -1, INT64_MAX, INT64_MIN, 1ll << 40,
                                 -(1ll << 33), 0x123456789abcdefll, 63, 64};
  std::vector<int64_t> va, vb;
  for (int64_t x : values)
    for (int64_t y : values) {
      va.push_back(x);
      vb.push_back(y);
    }
  size_t n = va.size();
  auto a = upload(va), b = upload(vb);
  auto out = zeros<int64_t>(n * K);
  stream() << shader(a, b, out).dispatch(n) << synchronize();
  std::vector<int64_t> got = download(out);
  for (size_t i = 0; i < n; ++i) {
    int64_t x = va[i], y = vb[i];
    int64_t want[K] = {int64_t(uint64_t(x) + uint64_t(y)),
                       int64_t(uint64_t(x) * uint64_t(y)),
                       x ^ y,
                       x >> (y & 63),
                       int64_t(uint64_t(x) >> uint64_t(y & 63)),
                       std::min(x, y),
                       int64_t(int32_t(x))};
    for (uint32_t k = 0; k < K; ++k)
      ASSERT_EQ(got[i * K + k], want[k])
          << "op #" << k << " on x = " << x << ", y = " << y;
  }
}

TEST_F(Conformance, NarrowIntegersAndConversions) {
  static constexpr uint32_t K = 8;
  Kernel1D kernel = [](BufferInt a, BufferInt out) {
    UInt i = dispatch_id().x;
    Int x = a.read(i);
    UInt o = i * K;
    // Truncation to 16 and 8 bits, sign and zero extension back.
    out.write(o + 0u, cast<int>(cast<short>(x)));
    out.write(o + 1u, cast<int>(cast<ushort>(x)));
    out.write(o + 2u, cast<int>(cast<byte>(x)));
    out.write(o + 3u, cast<int>(cast<ubyte>(x)));
    // 16-bit arithmetic promotes to int, as in C++.
    Short s = cast<short>(x);
    out.write(o + 4u, s * s);
    // int -> float rounds to nearest even; bit patterns round-trip.
    out.write(o + 5u, as<int>(cast<float>(x)));
    out.write(o + 6u, as<int>(as<float>(x)));
    out.write(o + 7u, cast<int>(cast<uint>(x) >> 1u));
  };
  auto shader = device().compile(kernel);
  std::vector<int> values = int_edge_values();
  auto a = upload(values);
  auto out = zeros<int>(values.size() * K);
  stream() << shader(a, out).dispatch(values.size()) << synchronize();
  std::vector<int> got = download(out);
  for (size_t i = 0; i < values.size(); ++i) {
    int x = values[i];
    int want[K] = {int16_t(x),
                   uint16_t(x),
                   int8_t(x),
                   uint8_t(x),
                   int16_t(x) * int16_t(x),
                   std::bit_cast<int>(float(x)),
                   x,
                   int(uint32_t(x) >> 1)};
    for (uint32_t k = 0; k < K; ++k)
      ASSERT_EQ(got[i * K + k], want[k]) << "op #" << k << " on x = " << x;
  }
}

//===- float.cpp - IEEE arithmetic at edge values -------------------------===//
//
// + - * / sqrt fma, comparisons, min/max, rounding, fmod, copysign, isnan and
// isinf over signed zeros, denormals, extremes, infinities and NaN: every
// result bit-exact (any NaN matches any NaN), except that min/max of two
// zeros may return either zero (IEEE minNum/maxNum).
//
//===----------------------------------------------------------------------===//

#include "conformance.h"

using namespace conformance;

namespace {

struct FloatPairs {
  std::vector<float> a, b;
};

FloatPairs all_pairs() {
  FloatPairs p;
  for (float x : float_edge_values())
    for (float y : float_edge_values()) {
      p.a.push_back(x);
      p.b.push_back(y);
    }
  return p;
}

} // namespace

TEST_F(Conformance, FloatArithmeticIsIEEE) {
  static constexpr uint32_t K = 15;
  Kernel1D kernel = [](BufferFloat a, BufferFloat b, BufferFloat out) {
    UInt i = dispatch_id().x;
    Float x = a.read(i);
    Float y = b.read(i);
    UInt o = i * K;
    out.write(o + 0u, x + y);
    out.write(o + 1u, x - y);
    out.write(o + 2u, x * y);
    out.write(o + 3u, x / y);
    out.write(o + 4u, -x);
    out.write(o + 5u, fma(x, y, 1.5f));
    out.write(o + 6u, fmod(x, y));
    out.write(o + 7u, copysign(x, y));
    out.write(o + 8u, min(x, y));
    out.write(o + 9u, max(x, y));
    out.write(o + 10u, abs(x));
    out.write(o + 11u, cast<float>(cast<int>(x < y) | (cast<int>(x <= y) << 1) |
                                   (cast<int>(x == y) << 2) |
                                   (cast<int>(x != y) << 3) |
                                   (cast<int>(x > y) << 4) |
                                   (cast<int>(x >= y) << 5)));
    out.write(o + 12u, cast<float>(cast<int>(isnan(x)) | (cast<int>(isinf(x)) << 1)));
    out.write(o + 13u, x - y * (x / y));
    out.write(o + 14u, clamp(x, -1.f, 1.f));
  };
  auto shader = device().compile(kernel);
  FloatPairs p = all_pairs();
  size_t n = p.a.size();
  auto a = upload(p.a), b = upload(p.b);
  auto out = zeros<float>(n * K);
  stream() << shader(a, b, out).dispatch(n) << synchronize();
  std::vector<float> got = download(out);
  for (size_t i = 0; i < n; ++i) {
    float x = p.a[i], y = p.b[i];
    float want[K] = {x + y,
                     x - y,
                     x * y,
                     x / y,
                     -x,
                     std::fma(x, y, 1.5f),
                     std::fmod(x, y),
                     std::copysign(x, y),
                     std::fmin(x, y),
                     std::fmax(x, y),
                     std::fabs(x),
                     float((x < y) | (x <= y) << 1 | (x == y) << 2 |
                           (x != y) << 3 | (x > y) << 4 | (x >= y) << 5),
                     float(int(std::isnan(x)) | int(std::isinf(x)) << 1),
                     x - y * (x / y),
                     std::fmin(std::fmax(x, -1.f), 1.f)};
    for (uint32_t k = 0; k < K; ++k) {
      float g = got[i * K + k];
      bool zeros = (k == 8 || k == 9) && g == 0.f && want[k] == 0.f;
      ASSERT_TRUE(zeros || same_float(g, want[k]))
          << "op #" << k << " on x = " << x << ", y = " << y << ": got " << g
          << ", want " << want[k];
    }
  }
}

TEST_F(Conformance, FloatRoundingAndConversions) {
  static constexpr uint32_t K = 9;
  Kernel1D kernel = [](BufferFloat a, BufferFloat out) {
    UInt i = dispatch_id().x;
    Float x = a.read(i);
    UInt o = i * K;
    out.write(o + 0u, floor(x));
    out.write(o + 1u, ceil(x));
    out.write(o + 2u, round(x));
    out.write(o + 3u, trunc(x));
    out.write(o + 4u, fract(x));
    out.write(o + 5u, sqrt(x));
    out.write(o + 6u, saturate(x));
    // Through double and half: widening is exact, narrowing rounds to
    // nearest even.
    out.write(o + 7u, cast<float>(cast<double>(x) * 3.0));
    out.write(o + 8u, cast<float>(cast<half>(x)));
  };
  auto shader = device().compile(kernel);
  std::vector<float> values = float_edge_values();
  for (float v : {2.5f, -2.5f, 0.49999997f, 1.5f, -0.5f, 65504.f, 65520.f,
                  6e-8f, 1e-5f, 2049.f})
    values.push_back(v);
  auto a = upload(values);
  auto out = zeros<float>(values.size() * K);
  stream() << shader(a, out).dispatch(values.size()) << synchronize();
  std::vector<float> got = download(out);
  for (size_t i = 0; i < values.size(); ++i) {
    float x = values[i];
    float want[K] = {std::floor(x),
                     std::ceil(x),
                     std::round(x),
                     std::trunc(x),
                     x - std::floor(x),
                     std::sqrt(x),
                     std::fmin(std::fmax(x, 0.f), 1.f),
                     float(double(x) * 3.0),
                     float(_Float16(x))};
    for (uint32_t k = 0; k < K; ++k)
      ASSERT_TRUE(same_float(got[i * K + k], want[k]))
          << "op #" << k << " on x = " << x << ": got " << got[i * K + k]
          << ", want " << want[k];
  }
}

TEST_F(Conformance, HalfAndDoubleArithmetic) {
  Kernel1D kernel = [](BufferVar<half> h, BufferVar<double> d) {
    UInt i = dispatch_id().x;
    Half x = h.read(i);
    h.write(i, x * x + x);
    Double y = d.read(i);
    d.write(i, sqrt(y) / 3.0 + y * y);
  };
  auto shader = device().compile(kernel);
  std::vector<half> hs;
  std::vector<double> ds;
  for (float v : float_edge_values()) {
    hs.push_back(half(v));
    ds.push_back(double(v) * 1.25);
  }
  auto hb = upload(hs);
  auto db = upload(ds);
  stream() << shader(hb, db).dispatch(hs.size()) << synchronize();
  std::vector<half> hg = download(hb);
  std::vector<double> dg = download(db);
  for (size_t i = 0; i < hs.size(); ++i) {
    half want = hs[i] * hs[i] + hs[i];
    ASSERT_TRUE(same_float(float(hg[i]), float(want)))
        << "half x * x + x on " << float(hs[i]);
    double y = ds[i];
    double want_d = std::sqrt(y) / 3.0 + y * y;
    ASSERT_TRUE((std::isnan(want_d) && std::isnan(dg[i])) ||
                std::bit_cast<uint64_t>(want_d) == std::bit_cast<uint64_t>(dg[i]))
        << "double on " << y << ": got " << dg[i] << ", want " << want_d;
  }
}

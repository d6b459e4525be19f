//===- matrices.cpp - matrix built-ins ------------------------------------===//

#include "conformance.h"

using namespace conformance;

namespace {

/// Diagonally dominant, hence well-conditioned, 4x4 matrices.
std::vector<float4x4> sample_matrices(size_t n) {
  std::vector<float4x4> m(n);
  uint32_t state = 7;
  auto next = [&] {
    state = state * 1664525u + 1013904223u;
    return float(state >> 8) / float(1u << 24) - 0.5f;
  };
  for (auto &x : m)
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r)
        x[c][r] = next() + (c == r ? 4.f : 0.f);
  return m;
}

/// Double-precision reference helpers over column-major 4x4 data.
using D4 = std::array<std::array<double, 4>, 4>;
D4 widen(const float4x4 &m) {
  D4 d;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      d[c][r] = m[c][r];
  return d;
}
double det(const D4 &m, int n, std::array<int, 4> rows, std::array<int, 4> cols) {
  if (n == 1)
    return m[cols[0]][rows[0]];
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    std::array<int, 4> minor_rows{};
    for (int k = 0, j = 0; k < n; ++k)
      if (k != i)
        minor_rows[j++] = rows[k];
    std::array<int, 4> minor_cols{};
    for (int k = 1; k < n; ++k)
      minor_cols[k - 1] = cols[k];
    double term = m[cols[0]][rows[i]] * det(m, n - 1, minor_rows, minor_cols);
    sum += i % 2 ? -term : term;
  }
  return sum;
}

} // namespace

TEST_F(Conformance, MatrixBuiltins) {
  Kernel1D kernel = [](BufferVar<float4x4> in, BufferVar<float4x4> out,
                       BufferVar<float4> vectors, BufferFloat dets) {
    UInt i = dispatch_id().x;
    Float4x4 m = in.read(i);
    Float4 v = make_float4(1.f, -2.f, 0.5f, 3.f);
    out.write(i * 4u, m * m);
    out.write(i * 4u + 1u, transpose(m));
    out.write(i * 4u + 2u, inverse(m));
    out.write(i * 4u + 3u, m * 2.f + m - m);
    vectors.write(i, m * v);
    dets.write(i, determinant(m));
    Float3x3 m3 = make_float3x3(m[0].xyz(), m[1].xyz(), m[2].xyz());
    Float2x2 m2 = make_float2x2(m[0].xy(), m[1].xy());
    dets.write(i + in.size(), determinant(m3) + determinant(m2) * 0.f);
  };
  auto shader = device().compile(kernel);
  std::vector<float4x4> ms = sample_matrices(256);
  auto in = upload(ms);
  auto out = zeros<float4x4>(ms.size() * 4);
  auto vectors = zeros<float4>(ms.size());
  auto dets = zeros<float>(ms.size() * 2);
  stream() << shader(in, out, vectors, dets).dispatch(ms.size()) << synchronize();
  std::vector<float4x4> got = download(out);
  std::vector<float4> gv = download(vectors);
  std::vector<float> gd = download(dets);
  double worst_mul = 0, worst_inv = 0, worst_det = 0, worst_mv = 0;
  for (size_t i = 0; i < ms.size(); ++i) {
    D4 m = widen(ms[i]);
    double v[4] = {1, -2, 0.5, 3};
    std::array<int, 4> all{0, 1, 2, 3};
    double d = det(m, 4, all, all);
    // The inverse is measured normwise: in ulps of its largest element.
    D4 inv{};
    double inv_max = 0;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) {
        double mm = 0, scale = 0;
        for (int k = 0; k < 4; ++k) {
          mm += m[k][r] * m[c][k];
          scale += std::abs(m[k][r] * m[c][k]);
        }
        worst_mul = std::max(worst_mul, std::abs(got[i * 4][c][r] - mm) /
                                            (scale * 0x1p-24));
        ASSERT_EQ(got[i * 4 + 1][c][r], ms[i][r][c]) << "transpose";
        // inverse(r, c) = cofactor(c, r) / det
        std::array<int, 4> rows{}, cols{};
        for (int k = 0, j = 0; k < 4; ++k)
          if (k != c)
            rows[j++] = k;
        for (int k = 0, j = 0; k < 4; ++k)
          if (k != r)
            cols[j++] = k;
        double cof = det(m, 3, rows, cols) * ((r + c) % 2 ? -1 : 1);
        inv[c][r] = cof / d;
        inv_max = std::max(inv_max, std::abs(inv[c][r]));
        float lin = ms[i][c][r] * 2.f + ms[i][c][r] - ms[i][c][r];
        ASSERT_TRUE(same_float(got[i * 4 + 3][c][r], lin)) << "m * 2 + m - m";
      }
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r)
        worst_inv = std::max(worst_inv, std::abs(got[i * 4 + 2][c][r] - inv[c][r]) /
                                            (inv_max * 0x1p-24));
    for (int r = 0; r < 4; ++r) {
      double mv = 0, scale = 0;
      for (int k = 0; k < 4; ++k) {
        mv += m[k][r] * v[k];
        scale += std::abs(m[k][r] * v[k]);
      }
      worst_mv = std::max(worst_mv, std::abs(gv[i][r] - mv) / (scale * 0x1p-24));
    }
    worst_det = std::max(worst_det, ulp_error(gd[i], d));
    std::array<int, 4> three{0, 1, 2, 3};
    worst_det = std::max(worst_det, ulp_error(gd[i + ms.size()], det(m, 3, three, three)));
  }
  // docs/dsl.md: products like dot (N*2 relative to the terms), determinant
  // 4, inverse 8 normwise (for well-conditioned matrices), transpose exact.
  std::printf("[ measured ] matrix product %.2f, matrix-vector %.2f, "
              "determinant %.2f, inverse %.2f ulp\n",
              worst_mul, worst_mv, worst_det, worst_inv);
  EXPECT_LE(worst_mul, 8.0) << "matrix product";
  EXPECT_LE(worst_mv, 8.0) << "matrix-vector product";
  EXPECT_LE(worst_det, 4.0) << "determinant";
  EXPECT_LE(worst_inv, 8.0) << "inverse";
}

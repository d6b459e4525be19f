//===- vectors.cpp - vector and geometry built-ins ------------------------===//
//
// Component-wise operators, swizzles, select, any/all, reductions and the
// geometry built-ins. The geometry built-ins are defined as an exact
// sequence of float operations (docs/ir.md, "Evaluation order"): the host
// computes the same sequence and the results must agree within the
// docs/dsl.md bound, measured against a double-precision reference.
//
//===----------------------------------------------------------------------===//

#include "conformance.h"

using namespace conformance;

namespace {

std::vector<float3> sample_vectors(size_t n, uint32_t seed) {
  std::vector<float3> v;
  uint32_t state = seed;
  auto next = [&] {
    state = state * 1664525u + 1013904223u;
    return float(state >> 8) / float(1u << 24);
  };
  for (size_t i = 0; i < n; ++i)
    v.push_back(float3{next() * 4.f - 2.f, next() * 4.f - 2.f, next() * 4.f - 2.f});
  return v;
}

double dot_d(float3 a, float3 b) {
  return double(a.x) * b.x + double(a.y) * b.y + double(a.z) * b.z;
}

} // namespace

TEST_F(Conformance, VectorOperatorsAndSwizzles) {
  Kernel1D kernel = [](BufferVar<float3> a, BufferVar<float3> b,
                       BufferVar<float4> out, BufferVar<int4> bits) {
    UInt i = dispatch_id().x;
    Float3 x = a.read(i);
    Float3 y = b.read(i);
    Float3 s = x * y + x / 2.f - y;
    out.write(i * 4u, make_float4(s, s.x));
    out.write(i * 4u + 1u, make_float4(x.zyx(), y.y));
    out.write(i * 4u + 2u, make_float4(select(x, y, x < y), reduce_sum(x)));
    out.write(i * 4u + 3u, make_float4(min(x, y), reduce_max(y)));
    Bool3 lt = x < y;
    bits.write(i, make_int4(cast<int>(any(lt)), cast<int>(all(lt)),
                            cast<int>(lt.x), cast<int>(none(lt))));
  };
  auto shader = device().compile(kernel);
  std::vector<float3> xs = sample_vectors(512, 1), ys = sample_vectors(512, 2);
  auto a = upload(xs), b = upload(ys);
  auto out = zeros<float4>(xs.size() * 4);
  auto bits = zeros<int4>(xs.size());
  stream() << shader(a, b, out, bits).dispatch(xs.size()) << synchronize();
  std::vector<float4> got = download(out);
  std::vector<int4> gb = download(bits);
  for (size_t i = 0; i < xs.size(); ++i) {
    float3 x = xs[i], y = ys[i];
    float s[3] = {x.x * y.x + x.x / 2.f - y.x, x.y * y.y + x.y / 2.f - y.y,
                  x.z * y.z + x.z / 2.f - y.z};
    float4 want[4] = {
        {s[0], s[1], s[2], s[0]},
        {x.z, x.y, x.x, y.y},
        {x.x < y.x ? y.x : x.x, x.y < y.y ? y.y : x.y, x.z < y.z ? y.z : x.z,
         (x.x + x.y) + x.z},
        {std::fmin(x.x, y.x), std::fmin(x.y, y.y), std::fmin(x.z, y.z),
         std::fmax(std::fmax(y.x, y.y), y.z)}};
    for (int k = 0; k < 4; ++k)
      for (int c = 0; c < 4; ++c)
        ASSERT_TRUE(same_float(got[i * 4 + k][c], want[k][c]))
            << "row " << k << " component " << c << " of element " << i;
    bool lt[3] = {x.x < y.x, x.y < y.y, x.z < y.z};
    int4 wb{int(lt[0] || lt[1] || lt[2]), int(lt[0] && lt[1] && lt[2]),
            int(lt[0]), int(!(lt[0] || lt[1] || lt[2]))};
    for (int c = 0; c < 4; ++c)
      ASSERT_EQ(gb[i][c], wb[c]) << "bool reduction " << c << " of element " << i;
  }
}

TEST_F(Conformance, GeometryBuiltins) {
  // dot, length, cross, normalize, reflect, faceforward, lerp, distance.
  Kernel1D kernel = [](BufferVar<float3> a, BufferVar<float3> b,
                       BufferVar<float3> normals, BufferVar<float3> out,
                       BufferFloat scalars) {
    UInt i = dispatch_id().x;
    Float3 x = a.read(i);
    Float3 y = b.read(i);
    out.write(i * 5u, cross(x, y));
    out.write(i * 5u + 1u, normalize(x));
    out.write(i * 5u + 2u, reflect(x, normals.read(i)));
    out.write(i * 5u + 3u, faceforward(x, y, x + y));
    out.write(i * 5u + 4u, lerp(x, y, make_float3(0.25f)));
    scalars.write(i * 3u, dot(x, y));
    scalars.write(i * 3u + 1u, length(x));
    scalars.write(i * 3u + 2u, distance(x, y));
  };
  auto shader = device().compile(kernel);
  std::vector<float3> xs = sample_vectors(1024, 3), ys = sample_vectors(1024, 4);
  // Unit normals, rounded to float on the host: reflect's own error is
  // measured, not that of a normalization before it.
  std::vector<float3> ns;
  for (float3 y : ys) {
    double l = std::sqrt(dot_d(y, y));
    ns.push_back(float3{float(y.x / l), float(y.y / l), float(y.z / l)});
  }
  auto a = upload(xs), b = upload(ys), normals = upload(ns);
  auto out = zeros<float3>(xs.size() * 5);
  auto scalars = zeros<float>(xs.size() * 3);
  stream() << shader(a, b, normals, out, scalars).dispatch(xs.size())
           << synchronize();
  std::vector<float3> got = download(out);
  std::vector<float> gs = download(scalars);
  double worst[8] = {};
  for (size_t i = 0; i < xs.size(); ++i) {
    float3 x = xs[i], y = ys[i];
    double lx = std::sqrt(dot_d(x, x));
    double ny[3] = {ns[i].x, ns[i].y, ns[i].z};
    double d_xn = x.x * ny[0] + x.y * ny[1] + x.z * ny[2];
    double xs3[3] = {x.x, x.y, x.z}, ys3[3] = {y.x, y.y, y.z};
    double cr[3] = {xs3[1] * ys3[2] - xs3[2] * ys3[1],
                    xs3[2] * ys3[0] - xs3[0] * ys3[2],
                    xs3[0] * ys3[1] - xs3[1] * ys3[0]};
    double s = (xs3[0] + ys3[0]) * ys3[0] + (xs3[1] + ys3[1]) * ys3[1] +
               (xs3[2] + ys3[2]) * ys3[2];
    for (int c = 0; c < 3; ++c) {
      // Cross products cancel: measure against the magnitude of the terms.
      double scale = std::abs(xs3[(c + 1) % 3] * ys3[(c + 2) % 3]) +
                     std::abs(xs3[(c + 2) % 3] * ys3[(c + 1) % 3]);
      worst[0] = std::max(worst[0], std::abs(got[i * 5][c] - cr[c]) /
                                        (scale * 0x1p-24 + 1e-30));
      worst[1] = std::max(worst[1], ulp_error(got[i * 5 + 1][c], xs3[c] / lx));
      // reflect keeps the length of i: measured normwise, in ulps of |i|.
      double r = xs3[c] - 2.0 * d_xn * ny[c];
      worst[2] = std::max(worst[2], std::abs(got[i * 5 + 2][c] - r) /
                                        (lx * 0x1p-24 + 1e-30));
      float ff = s < 0 ? float(xs3[c]) : -float(xs3[c]);
      ASSERT_TRUE(same_float(got[i * 5 + 3][c], ff)) << "faceforward of element " << i;
      worst[3] = std::max(worst[3], ulp_error(got[i * 5 + 4][c],
                                              xs3[c] + 0.25 * (ys3[c] - xs3[c])));
    }
    double dterms = std::abs(xs3[0] * ys3[0]) + std::abs(xs3[1] * ys3[1]) +
                    std::abs(xs3[2] * ys3[2]);
    worst[4] = std::max(worst[4], std::abs(gs[i * 3] - dot_d(x, y)) /
                                      (dterms * 0x1p-24 + 1e-30));
    worst[5] = std::max(worst[5], ulp_error(gs[i * 3 + 1], lx));
    double dx[3] = {xs3[0] - ys3[0], xs3[1] - ys3[1], xs3[2] - ys3[2]};
    worst[6] = std::max(worst[6], ulp_error(gs[i * 3 + 2],
                                            std::sqrt(dx[0] * dx[0] + dx[1] * dx[1] +
                                                      dx[2] * dx[2])));
  }
  // docs/dsl.md: cross 2 and dot N*2 (relative to the sum of the
  // magnitudes of the terms), normalize 3, reflect 8 (normwise, in ulps of
  // |i|), lerp 2, length 3, distance 3.
  const char *names[7] = {"cross", "normalize", "reflect", "lerp", "dot", "length", "distance"};
  for (int k = 0; k < 7; ++k)
    std::printf("[ measured ] %s: %.2f ulp\n", names[k], worst[k]);
  EXPECT_LE(worst[0], 2.0) << "cross";
  EXPECT_LE(worst[1], 3.0) << "normalize";
  EXPECT_LE(worst[2], 8.0) << "reflect";
  EXPECT_LE(worst[3], 2.0) << "lerp";
  EXPECT_LE(worst[4], 6.0) << "dot";
  EXPECT_LE(worst[5], 3.0) << "length";
  EXPECT_LE(worst[6], 3.0) << "distance";
}

TEST_F(Conformance, ReductionsClampAndHints) {
  // Integer reductions wrap like the host's unsigned arithmetic; clamp on
  // integers is exact; float reductions and length_squared are within N
  // ulps; assume() and an unreachable() that never runs change nothing.
  Kernel1D kernel = [](BufferVar<int4> a, BufferVar<int4> b, BufferInt ints,
                       BufferVar<float4> f, BufferFloat floats, UInt n) {
    UInt i = dispatch_id().x;
    assume(i < n);
    Int4 x = a.read(i);
    Int4 y = b.read(i);
    ints.write(i * 8u, reduce_sum(x));
    ints.write(i * 8u + 1u, reduce_product(x));
    ints.write(i * 8u + 2u, reduce_min(x));
    ints.write(i * 8u + 3u, reduce_max(x));
    Int lo = min(y.x, y.y), hi = max(y.x, y.y);
    ints.write(i * 8u + 4u, clamp(x.x, lo, hi));
    UInt ulo = min(as<uint>(y.z), as<uint>(y.w)), uhi = max(as<uint>(y.z), as<uint>(y.w));
    ints.write(i * 8u + 5u, as<int>(clamp(as<uint>(x.y), ulo, uhi)));
    Int4 c = clamp(x, make_int4(-100), make_int4(100));
    ints.write(i * 8u + 6u, reduce_sum(c));
    $switch (i % 3u) {
      $case (0u) { ints.write(i * 8u + 7u, 10); };
      $case (1u) { ints.write(i * 8u + 7u, 11); };
      $case (2u) { ints.write(i * 8u + 7u, 12); };
      $default { unreachable(); };
    };
    Float4 v = f.read(i);
    floats.write(i * 5u, reduce_sum(v));
    floats.write(i * 5u + 1u, reduce_product(v));
    floats.write(i * 5u + 2u, reduce_min(v));
    floats.write(i * 5u + 3u, reduce_max(v));
    floats.write(i * 5u + 4u, length_squared(v));
  };
  auto shader = device().compile(kernel);
  std::vector<int> edges = int_edge_values();
  const size_t n = 1000;
  std::vector<int4> xs(n), ys(n);
  std::vector<float4> vs(n);
  std::vector<float3> r = sample_vectors(n * 2, 9);
  for (size_t i = 0; i < n; ++i) {
    auto e = [&](size_t k) { return edges[(i * 7 + k * 5 + i / 3) % edges.size()]; };
    xs[i] = int4{e(0), e(1), e(2), e(3)};
    ys[i] = int4{e(4), e(5), e(6), e(7)};
    vs[i] = float4{r[2 * i].x, r[2 * i].y, r[2 * i + 1].z, r[2 * i + 1].x};
  }
  auto a = upload(xs), b = upload(ys);
  auto f = upload(vs);
  auto ints = zeros<int>(n * 8);
  auto floats = zeros<float>(n * 5);
  stream() << shader(a, b, ints, f, floats, uint(n)).dispatch(n) << synchronize();
  std::vector<int> gi = download(ints);
  std::vector<float> gf = download(floats);
  double worst[5] = {};
  for (size_t i = 0; i < n; ++i) {
    int4 x = xs[i], y = ys[i];
    auto u = [](int v) { return uint32_t(v); };
    ASSERT_EQ(gi[i * 8], int(u(x.x) + u(x.y) + u(x.z) + u(x.w))) << i;
    ASSERT_EQ(gi[i * 8 + 1], int(u(x.x) * u(x.y) * u(x.z) * u(x.w))) << i;
    ASSERT_EQ(gi[i * 8 + 2], std::min({x.x, x.y, x.z, x.w})) << i;
    ASSERT_EQ(gi[i * 8 + 3], std::max({x.x, x.y, x.z, x.w})) << i;
    ASSERT_EQ(gi[i * 8 + 4], std::clamp(x.x, std::min(y.x, y.y), std::max(y.x, y.y))) << i;
    ASSERT_EQ(u(gi[i * 8 + 5]),
              std::clamp(u(x.y), std::min(u(y.z), u(y.w)), std::max(u(y.z), u(y.w))))
        << i;
    uint32_t cs = 0;
    for (int c = 0; c < 4; ++c)
      cs += u(std::clamp(x[c], -100, 100));
    ASSERT_EQ(gi[i * 8 + 6], int(cs)) << i;
    ASSERT_EQ(gi[i * 8 + 7], int(10 + i % 3)) << i;
    float4 v = vs[i];
    double sum = 0, product = 1, squares = 0, magnitude = 0;
    for (int c = 0; c < 4; ++c) {
      sum += v[c];
      magnitude += std::abs(v[c]);
      product *= v[c];
      squares += double(v[c]) * v[c];
    }
    // Sums cancel: measured against the magnitude of the terms.
    worst[0] = std::max(worst[0], std::abs(gf[i * 5] - sum) / (magnitude * 0x1p-24));
    worst[1] = std::max(worst[1], ulp_error(gf[i * 5 + 1], product));
    ASSERT_EQ(gf[i * 5 + 2], std::min({v.x, v.y, v.z, v.w})) << i;
    ASSERT_EQ(gf[i * 5 + 3], std::max({v.x, v.y, v.z, v.w})) << i;
    worst[4] = std::max(worst[4], ulp_error(gf[i * 5 + 4], squares));
  }
  std::printf("[ measured ] reduce_sum: %.2f ulp, reduce_product: %.2f ulp, "
              "length_squared: %.2f ulp\n", worst[0], worst[1], worst[4]);
  EXPECT_LE(worst[0], 4.0) << "reduce_sum";
  EXPECT_LE(worst[1], 4.0) << "reduce_product";
  EXPECT_LE(worst[4], 4.0) << "length_squared";
}

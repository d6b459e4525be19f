//===- math.cpp - transcendental built-ins within their ULP bounds --------===//
//
// Each built-in is compared with the double-precision result of the same
// function on the host; the bound is the one docs/dsl.md states. Special
// values (signed zeros, infinities, NaN, out-of-domain arguments) must
// match exactly the C library's results.
//
//===----------------------------------------------------------------------===//

#include "conformance.h"

#include <functional>

using namespace conformance;

namespace {

struct UnaryCase {
  const char *name;
  double bound;
  double (*reference)(double);
  float lo, hi;
};

/// Inputs: a sweep over [lo, hi] plus the edge values.
std::vector<float> inputs(float lo, float hi) {
  std::vector<float> values = float_edge_values();
  for (int i = 0; i <= 2000; ++i)
    values.push_back(lo + (hi - lo) * float(i) / 2000.f);
  return values;
}

void check(const char *name, double bound, const std::vector<float> &x,
           const std::vector<float> &got, const std::function<double(size_t)> &want) {
  double worst = 0.0;
  size_t worst_index = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    double error = ulp_error(got[i], want(i));
    if (error > worst) {
      worst = error;
      worst_index = i;
    }
  }
  EXPECT_LE(worst, bound) << name << ": worst error " << worst << " ulp at x = "
                          << x[worst_index] << " (got " << got[worst_index]
                          << ", want " << want(worst_index) << ")";
  ::testing::Test::RecordProperty(std::string(name) + "_max_ulp", std::to_string(worst));
  std::printf("[ measured ] %s: %.2f ulp (bound %g)\n", name, worst, bound);
}

double reference_exp10(double x) { return std::pow(10.0, x); }
double reference_rsqrt(double x) { return 1.0 / std::sqrt(x); }

} // namespace

TEST_F(Conformance, TranscendentalFunctions) {
  // One kernel computes every unary built-in for every input.
  static constexpr uint32_t K = 21;
  Kernel1D kernel = [](BufferFloat in, BufferFloat out) {
    UInt i = dispatch_id().x;
    Float x = in.read(i);
    UInt o = i * K;
    out.write(o + 0u, sin(x));
    out.write(o + 1u, cos(x));
    out.write(o + 2u, tan(x));
    out.write(o + 3u, asin(x));
    out.write(o + 4u, acos(x));
    out.write(o + 5u, atan(x));
    out.write(o + 6u, sinh(x));
    out.write(o + 7u, cosh(x));
    out.write(o + 8u, tanh(x));
    out.write(o + 9u, asinh(x));
    out.write(o + 10u, acosh(x));
    out.write(o + 11u, atanh(x));
    out.write(o + 12u, exp(x));
    out.write(o + 13u, exp2(x));
    out.write(o + 14u, exp10(x));
    out.write(o + 15u, log(x));
    out.write(o + 16u, log2(x));
    out.write(o + 17u, log10(x));
    out.write(o + 18u, sqrt(x));
    out.write(o + 19u, rsqrt(x));
    out.write(o + 20u, cbrt(x));
  };
  const UnaryCase cases[K] = {
      {"sin", 4, [](double x) { return std::sin(x); }, -100.f, 100.f},
      {"cos", 4, [](double x) { return std::cos(x); }, -100.f, 100.f},
      {"tan", 4, [](double x) { return std::tan(x); }, -10.f, 10.f},
      {"asin", 4, [](double x) { return std::asin(x); }, -1.f, 1.f},
      {"acos", 4, [](double x) { return std::acos(x); }, -1.f, 1.f},
      {"atan", 4, [](double x) { return std::atan(x); }, -100.f, 100.f},
      {"sinh", 4, [](double x) { return std::sinh(x); }, -80.f, 80.f},
      {"cosh", 4, [](double x) { return std::cosh(x); }, -80.f, 80.f},
      {"tanh", 4, [](double x) { return std::tanh(x); }, -20.f, 20.f},
      {"asinh", 4, [](double x) { return std::asinh(x); }, -1000.f, 1000.f},
      {"acosh", 4, [](double x) { return std::acosh(x); }, 1.f, 1000.f},
      {"atanh", 4, [](double x) { return std::atanh(x); }, -0.999f, 0.999f},
      {"exp", 3, [](double x) { return std::exp(x); }, -80.f, 80.f},
      {"exp2", 3, [](double x) { return std::exp2(x); }, -120.f, 120.f},
      {"exp10", 16, &reference_exp10, -30.f, 30.f},
      {"log", 3, [](double x) { return std::log(x); }, 1e-6f, 1e6f},
      {"log2", 3, [](double x) { return std::log2(x); }, 1e-6f, 1e6f},
      {"log10", 3, [](double x) { return std::log10(x); }, 1e-6f, 1e6f},
      {"sqrt", 3, [](double x) { return std::sqrt(x); }, 0.f, 1e6f},
      {"rsqrt", 2, &reference_rsqrt, 1e-6f, 1e6f},
      {"cbrt", 2, [](double x) { return std::cbrt(x); }, -1e6f, 1e6f},
  };
  auto shader = device().compile(kernel);
  for (uint32_t k = 0; k < K; ++k) {
    std::vector<float> x = inputs(cases[k].lo, cases[k].hi);
    auto in = upload(x);
    auto out = zeros<float>(x.size() * K);
    stream() << shader(in, out).dispatch(x.size()) << synchronize();
    std::vector<float> all = download(out);
    std::vector<float> got(x.size());
    for (size_t i = 0; i < x.size(); ++i)
      got[i] = all[i * K + k];
    check(cases[k].name, cases[k].bound, x, got,
          [&](size_t i) { return cases[k].reference(double(x[i])); });
  }
}

TEST_F(Conformance, BinaryMathFunctions) {
  Kernel1D kernel = [](BufferFloat a, BufferFloat b, BufferFloat out) {
    UInt i = dispatch_id().x;
    Float x = a.read(i);
    Float y = b.read(i);
    out.write(i * 2u, pow(x, y));
    out.write(i * 2u + 1u, atan2(x, y));
  };
  auto shader = device().compile(kernel);
  std::vector<float> xs, ys;
  for (int i = 0; i <= 60; ++i)
    for (int j = 0; j <= 60; ++j) {
      xs.push_back(float(i) * 0.25f);
      ys.push_back(float(j - 30) * 0.4f);
    }
  for (float x : float_edge_values())
    for (float y : {0.f, -0.f, 1.f, -1.f, 0.5f, 2.f, 3.f,
                    std::numeric_limits<float>::infinity(),
                    std::numeric_limits<float>::quiet_NaN()}) {
      xs.push_back(x);
      ys.push_back(y);
    }
  auto a = upload(xs), b = upload(ys);
  auto out = zeros<float>(xs.size() * 2);
  stream() << shader(a, b, out).dispatch(xs.size()) << synchronize();
  std::vector<float> all = download(out);
  std::vector<float> pow_got(xs.size()), atan2_got(xs.size());
  for (size_t i = 0; i < xs.size(); ++i) {
    pow_got[i] = all[2 * i];
    atan2_got[i] = all[2 * i + 1];
  }
  check("pow", 16, xs, pow_got,
        [&](size_t i) { return std::pow(double(xs[i]), double(ys[i])); });
  check("atan2", 6, xs, atan2_got,
        [&](size_t i) { return std::atan2(double(xs[i]), double(ys[i])); });
}

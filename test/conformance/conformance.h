//===- conformance.h - the cross-backend conformance harness ----*- C++ -*-===//
//
// Every test records DSL kernels, runs them on the backend under test and
// compares the results with the same computation on the host: integers
// bit-exact, floats within the ULP bound docs/dsl.md states for the
// built-in. The backend comes from `--backend=<name>` (default cpu); when the
// program was built without it, every test is skipped with a message.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include <gtest/gtest.h>

#include <bit>
#include <cstdio>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace conformance {

using namespace luisa;
using namespace luisa::compute;

/// The device and stream of the backend under test.
struct Backend {
  static std::string &name();
  static Device &device();
  static Stream &stream();
};

inline Device &device() { return Backend::device(); }
inline Stream &stream() { return Backend::stream(); }

template <typename T>
Buffer<T> upload(const std::vector<T> &data) {
  Buffer<T> buffer = device().create_buffer<T>(data.size());
  stream() << buffer.copy_from(data.data()) << synchronize();
  return buffer;
}

template <typename T>
std::vector<T> download(const Buffer<T> &buffer) {
  std::vector<T> data(buffer.size());
  stream() << buffer.copy_to(data.data()) << synchronize();
  return data;
}

template <typename T>
Buffer<T> zeros(size_t n) {
  return upload(std::vector<T>(n));
}

/// Distance of `got` from the exact value `want` in units in the last place
/// of the float nearest to `want`. Infinite when one is NaN and the other
/// not, or when an infinity is not matched exactly.
inline double ulp_error(float got, double want) {
  if (std::isnan(want) || std::isnan(got))
    return std::isnan(want) && std::isnan(got)
               ? 0.0
               : std::numeric_limits<double>::infinity();
  auto nearest = static_cast<float>(want);
  if (std::isinf(nearest) || std::isinf(got))
    return got == nearest ? 0.0 : std::numeric_limits<double>::infinity();
  float magnitude = std::abs(nearest);
  double ulp = double(std::nextafter(magnitude, std::numeric_limits<float>::infinity())) -
               double(magnitude);
  return std::abs(double(got) - want) / ulp;
}

/// Bitwise equality, treating every NaN as equal to every NaN.
inline bool same_float(float a, float b) {
  if (std::isnan(a) || std::isnan(b))
    return std::isnan(a) && std::isnan(b);
  return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b);
}

/// Interesting float inputs: signed zeros, denormals, extremes, infinities,
/// NaN, and ordinary values of both signs.
inline std::vector<float> float_edge_values() {
  using limits = std::numeric_limits<float>;
  return {0.0f,          -0.0f,         1.0f,          -1.0f,
          0.5f,          -2.5f,         3.0f,          1e-3f,
          limits::min(), -limits::min(), limits::denorm_min(),
          -limits::denorm_min(),        1e-40f,        limits::max(),
          -limits::max(), limits::infinity(),          -limits::infinity(),
          limits::quiet_NaN(),          1e30f,         -1e30f,
          123.456f,      7.0f,          0.1f,          16777216.0f};
}

inline std::vector<int> int_edge_values() {
  using limits = std::numeric_limits<int>;
  return {0, 1, -1, 2, -2, 7, -7, 31, 32, 100, -100, 65535, 65536,
          limits::max(), limits::min(), limits::max() - 1, limits::min() + 1,
          0x55555555, int(0xaaaaaaaau), 12345678, -87654321};
}

} // namespace conformance

/// The fixture every conformance test uses: skipped when the backend is
/// not available.
class Conformance : public ::testing::Test {
protected:
  void SetUp() override;
};

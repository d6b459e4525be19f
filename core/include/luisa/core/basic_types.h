//===- basic_types.h - host scalars, vectors and matrices -------*- C++ -*-===//
//
// The host-side counterparts of the kernel language's value types, with the
// memory layout of docs/ir.md: vector<3> is padded to four elements, matrices
// are arrays of columns. A Buffer<float3> holds exactly what a kernel reads.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace luisa {

using uint = uint32_t;
using ushort = uint16_t;
using ubyte = uint8_t;
using byte = int8_t;
using slong = int64_t;
using ulong = uint64_t;
using half = _Float16;

/// The scalar types of the kernel language.
template <typename T>
concept scalar = std::is_same_v<T, bool> || std::is_same_v<T, byte> ||
                 std::is_same_v<T, ubyte> || std::is_same_v<T, short> ||
                 std::is_same_v<T, ushort> || std::is_same_v<T, int> ||
                 std::is_same_v<T, uint> || std::is_same_v<T, slong> ||
                 std::is_same_v<T, ulong> || std::is_same_v<T, half> ||
                 std::is_same_v<T, float> || std::is_same_v<T, double>;

namespace vector_detail {

template <typename T, size_t N>
struct VectorStorage;

template <typename T>
struct alignas(sizeof(T) * 2) VectorStorage<T, 2> {
  T x, y;
};

template <typename T>
struct alignas(sizeof(T) * 4) VectorStorage<T, 3> {
  T x, y, z;
};

template <typename T>
struct alignas(sizeof(T) * 4) VectorStorage<T, 4> {
  T x, y, z, w;
};

} // namespace vector_detail

/// A host vector of N ∈ {2, 3, 4} scalars.
template <typename T, size_t N>
  requires scalar<T> && (N >= 2 && N <= 4)
struct Vector : vector_detail::VectorStorage<T, N> {
  using value_type = T;
  static constexpr size_t dimension = N;

  constexpr Vector() noexcept : vector_detail::VectorStorage<T, N>{} {}
  constexpr explicit Vector(T s) noexcept : Vector() {
    for (size_t i = 0; i < N; ++i)
      (*this)[i] = s;
  }
  template <typename... Args>
    requires(sizeof...(Args) == N && (std::is_convertible_v<Args, T> && ...))
  constexpr Vector(Args... args) noexcept
      : vector_detail::VectorStorage<T, N>{static_cast<T>(args)...} {}

  constexpr T &operator[](size_t i) noexcept { return (&this->x)[i]; }
  constexpr const T &operator[](size_t i) const noexcept {
    return (&this->x)[i];
  }
};

/// A host N×N float matrix stored as N column vectors.
template <size_t N>
  requires(N >= 2 && N <= 4)
struct Matrix {
  static constexpr size_t dimension = N;
  std::array<Vector<float, N>, N> cols{};

  constexpr Matrix() noexcept = default;
  /// The identity scaled by `diagonal`.
  constexpr explicit Matrix(float diagonal) noexcept {
    for (size_t i = 0; i < N; ++i)
      cols[i][i] = diagonal;
  }
  template <typename... Cols>
    requires(sizeof...(Cols) == N &&
             (std::is_same_v<Cols, Vector<float, N>> && ...))
  constexpr Matrix(Cols... c) noexcept : cols{c...} {}

  constexpr Vector<float, N> &operator[](size_t i) noexcept { return cols[i]; }
  constexpr const Vector<float, N> &operator[](size_t i) const noexcept {
    return cols[i];
  }
};

#define LUISA_VECTOR_ALIASES(T, name)                                          \
  using name##2 = Vector<T, 2>;                                                \
  using name##3 = Vector<T, 3>;                                                \
  using name##4 = Vector<T, 4>;

LUISA_VECTOR_ALIASES(bool, bool)
LUISA_VECTOR_ALIASES(byte, byte)
LUISA_VECTOR_ALIASES(ubyte, ubyte)
LUISA_VECTOR_ALIASES(short, short)
LUISA_VECTOR_ALIASES(ushort, ushort)
LUISA_VECTOR_ALIASES(int, int)
LUISA_VECTOR_ALIASES(uint, uint)
LUISA_VECTOR_ALIASES(slong, slong)
LUISA_VECTOR_ALIASES(ulong, ulong)
LUISA_VECTOR_ALIASES(half, half)
LUISA_VECTOR_ALIASES(float, float)
LUISA_VECTOR_ALIASES(double, double)
#undef LUISA_VECTOR_ALIASES

using float2x2 = Matrix<2>;
using float3x3 = Matrix<3>;
using float4x4 = Matrix<4>;

static_assert(sizeof(float3) == 16 && alignof(float3) == 16);
static_assert(sizeof(float2) == 8 && alignof(float2) == 8);
static_assert(sizeof(bool3) == 4 && alignof(bool3) == 4);
static_assert(sizeof(float3x3) == 48 && alignof(float3x3) == 16);
static_assert(sizeof(float2x2) == 16 && alignof(float2x2) == 8);

template <typename T>
struct is_vector : std::false_type {};
template <typename T, size_t N>
struct is_vector<Vector<T, N>> : std::true_type {};
template <typename T>
inline constexpr bool is_vector_v = is_vector<T>::value;

template <typename T>
struct is_matrix : std::false_type {};
template <size_t N>
struct is_matrix<Matrix<N>> : std::true_type {};
template <typename T>
inline constexpr bool is_matrix_v = is_matrix<T>::value;

// Element-wise host arithmetic, enough for host reference computations.
#define LUISA_VECTOR_BINARY(op)                                                \
  template <typename T, size_t N>                                              \
  constexpr auto operator op(const Vector<T, N> &a,                            \
                             const Vector<T, N> &b) noexcept {                 \
    Vector<std::remove_cvref_t<decltype(a.x op b.x)>, N> r;                    \
    for (size_t i = 0; i < N; ++i)                                             \
      r[i] = a[i] op b[i];                                                     \
    return r;                                                                  \
  }                                                                            \
  template <typename T, size_t N>                                              \
  constexpr auto operator op(const Vector<T, N> &a, T s) noexcept {            \
    return a op Vector<T, N>{s};                                               \
  }                                                                            \
  template <typename T, size_t N>                                              \
  constexpr auto operator op(T s, const Vector<T, N> &b) noexcept {            \
    return Vector<T, N>{s} op b;                                               \
  }
LUISA_VECTOR_BINARY(+)
LUISA_VECTOR_BINARY(-)
LUISA_VECTOR_BINARY(*)
LUISA_VECTOR_BINARY(/)
#undef LUISA_VECTOR_BINARY

template <typename T, size_t N>
constexpr bool operator==(const Vector<T, N> &a,
                          const Vector<T, N> &b) noexcept {
  for (size_t i = 0; i < N; ++i)
    if (!(a[i] == b[i]))
      return false;
  return true;
}

} // namespace luisa

//===- builtin.h - the DSL's built-in functions -----------------*- C++ -*-===//
//
// Each built-in records one op (or a short sequence) and is listed with its
// semantics and precision in docs/dsl.md. Arguments mix DSL and host values
// under the rules of operators.h; at least one must be a DSL value.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/dsl/expr.h"

namespace luisa::compute {

namespace detail {

template <typename Target, typename T>
const Expression *convert_broadcast(const T &value) {
  using V = expr_value_t<T>;
  if constexpr (is_vector_v<Target> && !is_vector_v<V>) {
    const Expression *s = convert<typename Target::value_type>(value);
    std::array<const Expression *, Target::dimension> parts;
    parts.fill(s);
    return builder()->make(Type::of<Target>(), parts);
  } else {
    return convert<Target>(value);
  }
}

/// The type two arguments of an element-wise built-in are unified to.
template <typename A, typename B>
using common_operand_t = vector_or_scalar_t<
    typename binary_traits<BinaryOp::EQUAL, A, B>::scalar,
    binary_traits<BinaryOp::EQUAL, A, B>::dimension>;

template <typename A, typename B>
concept unifiable = binary_traits<BinaryOp::EQUAL, A, B>::valid;

template <typename R, typename... Args>
Expr<R> call(CallOp op, SourceLocation location, const Args &...args) {
  std::array<const Expression *, sizeof...(Args)> expressions{args...};
  FunctionBuilder *b = builder();
  const Expression *e = b->call(Type::of<R>(), op, expressions);
  b->mark(location);
  return Expr<R>{e};
}

inline void call_void(CallOp op, SourceLocation location,
                      std::span<const Expression *const> args) {
  FunctionBuilder *b = builder();
  b->call(nullptr, op, args);
  b->mark(location);
}

template <typename T>
concept float_like = dsl_value<T> && is_floating_v<scalar_of_t<expr_value_t<T>>> &&
                     (scalar<expr_value_t<T>> || is_vector_v<expr_value_t<T>>);
template <typename T>
concept int_like = dsl_value<T> && is_integer_v<scalar_of_t<expr_value_t<T>>> &&
                   (scalar<expr_value_t<T>> || is_vector_v<expr_value_t<T>>);
template <typename T>
concept numeric_like = float_like<T> || int_like<T>;
template <typename T>
concept bool_vector_like =
    dsl_value<T> && is_vector_v<expr_value_t<T>> &&
    std::is_same_v<scalar_of_t<expr_value_t<T>>, bool>;
template <typename T>
concept float_vector_like = float_like<T> && is_vector_v<expr_value_t<T>>;
template <typename T>
concept matrix_like = dsl_value<T> && is_matrix_v<expr_value_t<T>>;

} // namespace detail

// ---- Thread queries ----------------------------------------------------

#define LUISA_DSL_THREAD_QUERY(name, op)                                       \
  [[nodiscard]] inline Expr<uint3> name(                                       \
      SourceLocation location = SourceLocation::current()) {                   \
    return detail::call<uint3>(detail::CallOp::op, location);                  \
  }
LUISA_DSL_THREAD_QUERY(dispatch_id, DISPATCH_ID)
LUISA_DSL_THREAD_QUERY(thread_id, THREAD_ID)
LUISA_DSL_THREAD_QUERY(block_id, BLOCK_ID)
LUISA_DSL_THREAD_QUERY(dispatch_size, DISPATCH_SIZE)
LUISA_DSL_THREAD_QUERY(block_size, BLOCK_SIZE)
#undef LUISA_DSL_THREAD_QUERY

// ---- Element-wise math ---------------------------------------------------

#define LUISA_DSL_FLOAT_UNARY(name, op)                                        \
  template <typename T>                                                        \
    requires detail::float_like<T>                                             \
  [[nodiscard]] auto name(const T &x,                                          \
                          SourceLocation location = SourceLocation::current()) { \
    return detail::call<expr_value_t<T>>(detail::CallOp::op, location,         \
                                         x.expression());                      \
  }
LUISA_DSL_FLOAT_UNARY(sin, SIN)
LUISA_DSL_FLOAT_UNARY(cos, COS)
LUISA_DSL_FLOAT_UNARY(tan, TAN)
LUISA_DSL_FLOAT_UNARY(asin, ASIN)
LUISA_DSL_FLOAT_UNARY(acos, ACOS)
LUISA_DSL_FLOAT_UNARY(atan, ATAN)
LUISA_DSL_FLOAT_UNARY(sinh, SINH)
LUISA_DSL_FLOAT_UNARY(cosh, COSH)
LUISA_DSL_FLOAT_UNARY(tanh, TANH)
LUISA_DSL_FLOAT_UNARY(asinh, ASINH)
LUISA_DSL_FLOAT_UNARY(acosh, ACOSH)
LUISA_DSL_FLOAT_UNARY(atanh, ATANH)
LUISA_DSL_FLOAT_UNARY(exp, EXP)
LUISA_DSL_FLOAT_UNARY(exp2, EXP2)
LUISA_DSL_FLOAT_UNARY(exp10, EXP10)
LUISA_DSL_FLOAT_UNARY(log, LOG)
LUISA_DSL_FLOAT_UNARY(log2, LOG2)
LUISA_DSL_FLOAT_UNARY(log10, LOG10)
LUISA_DSL_FLOAT_UNARY(sqrt, SQRT)
LUISA_DSL_FLOAT_UNARY(rsqrt, RSQRT)
LUISA_DSL_FLOAT_UNARY(cbrt, CBRT)
LUISA_DSL_FLOAT_UNARY(floor, FLOOR)
LUISA_DSL_FLOAT_UNARY(ceil, CEIL)
LUISA_DSL_FLOAT_UNARY(round, ROUND)
LUISA_DSL_FLOAT_UNARY(trunc, TRUNC)
LUISA_DSL_FLOAT_UNARY(fract, FRACT)
LUISA_DSL_FLOAT_UNARY(saturate, SATURATE)
#undef LUISA_DSL_FLOAT_UNARY

template <typename T>
  requires detail::numeric_like<T>
[[nodiscard]] auto abs(const T &x,
                       SourceLocation location = SourceLocation::current()) {
  return detail::call<expr_value_t<T>>(detail::CallOp::ABS, location,
                                       x.expression());
}

template <typename T>
  requires detail::float_like<T>
[[nodiscard]] auto isnan(const T &x,
                         SourceLocation location = SourceLocation::current()) {
  using R = detail::vector_or_scalar_t<bool, detail::dimension_of_v<expr_value_t<T>>>;
  return detail::call<R>(detail::CallOp::ISNAN, location, x.expression());
}

template <typename T>
  requires detail::float_like<T>
[[nodiscard]] auto isinf(const T &x,
                         SourceLocation location = SourceLocation::current()) {
  using R = detail::vector_or_scalar_t<bool, detail::dimension_of_v<expr_value_t<T>>>;
  return detail::call<R>(detail::CallOp::ISINF, location, x.expression());
}

#define LUISA_DSL_INT_UNARY(name, op)                                          \
  template <typename T>                                                        \
    requires detail::int_like<T>                                               \
  [[nodiscard]] auto name(const T &x,                                          \
                          SourceLocation location = SourceLocation::current()) { \
    return detail::call<expr_value_t<T>>(detail::CallOp::op, location,         \
                                         x.expression());                      \
  }
LUISA_DSL_INT_UNARY(popcount, POPCOUNT)
LUISA_DSL_INT_UNARY(clz, CLZ)
LUISA_DSL_INT_UNARY(ctz, CTZ)
#undef LUISA_DSL_INT_UNARY

#define LUISA_DSL_BINARY(name, op, requirement)                                \
  template <typename A, typename B>                                            \
    requires(detail::unifiable<A, B> &&                                        \
             requirement<Expr<detail::common_operand_t<A, B>>>)                \
  [[nodiscard]] auto name(const A &a, const B &b,                              \
                          SourceLocation location = SourceLocation::current()) { \
    using T = detail::common_operand_t<A, B>;                                  \
    return detail::call<T>(detail::CallOp::op, location,                       \
                           detail::convert_broadcast<T>(a),                    \
                           detail::convert_broadcast<T>(b));                   \
  }
LUISA_DSL_BINARY(min, MIN, detail::numeric_like)
LUISA_DSL_BINARY(max, MAX, detail::numeric_like)
LUISA_DSL_BINARY(pow, POW, detail::float_like)
LUISA_DSL_BINARY(atan2, ATAN2, detail::float_like)
LUISA_DSL_BINARY(copysign, COPYSIGN, detail::float_like)
#undef LUISA_DSL_BINARY

/// The floating-point remainder with the sign of x, as std::fmod.
template <typename A, typename B>
  requires(detail::unifiable<A, B> &&
           detail::float_like<Expr<detail::common_operand_t<A, B>>>)
[[nodiscard]] auto fmod(const A &a, const B &b,
                        SourceLocation location = SourceLocation::current()) {
  using T = detail::common_operand_t<A, B>;
  detail::FunctionBuilder *fb = detail::builder();
  const detail::Expression *e =
      fb->binary(Type::of<T>(), detail::BinaryOp::MOD,
                 detail::convert_broadcast<T>(a), detail::convert_broadcast<T>(b));
  fb->mark(location);
  return Expr<T>{e};
}

#define LUISA_DSL_TERNARY(name, op, requirement)                               \
  template <typename A, typename B, typename C>                                \
    requires(detail::unifiable<A, B> &&                                        \
             detail::unifiable<Expr<detail::common_operand_t<A, B>>, C> &&     \
             requirement<Expr<detail::common_operand_t<                        \
                 Expr<detail::common_operand_t<A, B>>, C>>>)                   \
  [[nodiscard]] auto name(const A &a, const B &b, const C &c,                  \
                          SourceLocation location = SourceLocation::current()) { \
    using T = detail::common_operand_t<Expr<detail::common_operand_t<A, B>>, C>; \
    return detail::call<T>(detail::CallOp::op, location,                       \
                           detail::convert_broadcast<T>(a),                    \
                           detail::convert_broadcast<T>(b),                    \
                           detail::convert_broadcast<T>(c));                   \
  }
LUISA_DSL_TERNARY(clamp, CLAMP, detail::numeric_like)
LUISA_DSL_TERNARY(lerp, LERP, detail::float_like)
LUISA_DSL_TERNARY(fma, FMA, detail::float_like)
#undef LUISA_DSL_TERNARY

/// `condition ? t : f`, component-wise for vector conditions.
template <typename C, typename T, typename F>
  requires(expr_like<C> && std::is_same_v<detail::scalar_of_t<expr_value_t<C>>, bool> &&
           detail::unifiable<T, F>)
[[nodiscard]] auto ite(const C &condition, const T &t, const F &f,
                       SourceLocation location = SourceLocation::current()) {
  using V = detail::common_operand_t<T, F>;
  using CV = expr_value_t<C>;
  static_assert(detail::dimension_of_v<CV> == 1 ||
                    detail::dimension_of_v<CV> == detail::dimension_of_v<V>,
                "the condition of ite must be a bool or match the vectors");
  return detail::call<V>(detail::CallOp::SELECT, location,
                         detail::convert_broadcast<V>(f),
                         detail::convert_broadcast<V>(t),
                         detail::extract_expression(condition));
}

/// `condition ? t : f`, argument order of LuisaCompute's select.
template <typename F, typename T, typename C>
  requires(expr_like<C> && std::is_same_v<detail::scalar_of_t<expr_value_t<C>>, bool> &&
           detail::unifiable<T, F>)
[[nodiscard]] auto select(const F &f, const T &t, const C &condition,
                          SourceLocation location = SourceLocation::current()) {
  return ite(condition, t, f, location);
}

// ---- Vectors and geometry ----------------------------------------------------

template <typename T>
  requires detail::bool_vector_like<T>
[[nodiscard]] Expr<bool> any(const T &v,
                             SourceLocation location = SourceLocation::current()) {
  return detail::call<bool>(detail::CallOp::ANY, location, v.expression());
}

template <typename T>
  requires detail::bool_vector_like<T>
[[nodiscard]] Expr<bool> all(const T &v,
                             SourceLocation location = SourceLocation::current()) {
  return detail::call<bool>(detail::CallOp::ALL, location, v.expression());
}

template <typename T>
  requires detail::bool_vector_like<T>
[[nodiscard]] Expr<bool> none(const T &v,
                              SourceLocation location = SourceLocation::current()) {
  return !any(v, location);
}

#define LUISA_DSL_VECTOR_BINARY(name, op, result)                              \
  template <typename A, typename B>                                            \
    requires(detail::unifiable<A, B> &&                                        \
             detail::float_vector_like<Expr<detail::common_operand_t<A, B>>>)  \
  [[nodiscard]] auto name(const A &a, const B &b,                              \
                          SourceLocation location = SourceLocation::current()) { \
    using T = detail::common_operand_t<A, B>;                                  \
    return detail::call<result>(detail::CallOp::op, location,                  \
                                detail::convert_broadcast<T>(a),               \
                                detail::convert_broadcast<T>(b));              \
  }
LUISA_DSL_VECTOR_BINARY(dot, DOT, typename T::value_type)
LUISA_DSL_VECTOR_BINARY(distance, DISTANCE, typename T::value_type)
LUISA_DSL_VECTOR_BINARY(reflect, REFLECT, T)
#undef LUISA_DSL_VECTOR_BINARY

template <typename A, typename B>
  requires(detail::unifiable<A, B> &&
           detail::float_vector_like<Expr<detail::common_operand_t<A, B>>> &&
           detail::common_operand_t<A, B>::dimension == 3)
[[nodiscard]] auto cross(const A &a, const B &b,
                         SourceLocation location = SourceLocation::current()) {
  using T = detail::common_operand_t<A, B>;
  return detail::call<T>(detail::CallOp::CROSS, location,
                         detail::convert_broadcast<T>(a),
                         detail::convert_broadcast<T>(b));
}

template <typename N, typename I, typename R>
  requires(detail::float_vector_like<N> && detail::unifiable<N, I> &&
           detail::unifiable<N, R>)
[[nodiscard]] auto faceforward(const N &n, const I &i, const R &nref,
                               SourceLocation location = SourceLocation::current()) {
  using T = expr_value_t<N>;
  return detail::call<T>(detail::CallOp::FACEFORWARD, location, n.expression(),
                         detail::convert_broadcast<T>(i),
                         detail::convert_broadcast<T>(nref));
}

#define LUISA_DSL_VECTOR_UNARY(name, op, result)                               \
  template <typename V>                                                        \
    requires detail::float_vector_like<V>                                      \
  [[nodiscard]] auto name(const V &v,                                          \
                          SourceLocation location = SourceLocation::current()) { \
    using T = expr_value_t<V>;                                                 \
    return detail::call<result>(detail::CallOp::op, location, v.expression()); \
  }
LUISA_DSL_VECTOR_UNARY(length, LENGTH, typename T::value_type)
LUISA_DSL_VECTOR_UNARY(length_squared, LENGTH_SQUARED, typename T::value_type)
LUISA_DSL_VECTOR_UNARY(normalize, NORMALIZE, T)
#undef LUISA_DSL_VECTOR_UNARY

#define LUISA_DSL_REDUCE(name, op)                                             \
  template <typename V>                                                        \
    requires(dsl_value<V> && is_vector_v<expr_value_t<V>> &&                   \
             !std::is_same_v<detail::scalar_of_t<expr_value_t<V>>, bool>)      \
  [[nodiscard]] auto name(const V &v,                                          \
                          SourceLocation location = SourceLocation::current()) { \
    using T = typename expr_value_t<V>::value_type;                            \
    return detail::call<T>(detail::CallOp::op, location, v.expression());      \
  }
LUISA_DSL_REDUCE(reduce_sum, REDUCE_SUM)
LUISA_DSL_REDUCE(reduce_product, REDUCE_PRODUCT)
LUISA_DSL_REDUCE(reduce_min, REDUCE_MIN)
LUISA_DSL_REDUCE(reduce_max, REDUCE_MAX)
#undef LUISA_DSL_REDUCE

// ---- Construction ----------------------------------------------------------

namespace detail {

/// Appends the scalars of `value` (a scalar or the components of a vector),
/// converted to S.
template <typename S, typename T>
void flatten(std::vector<const Expression *> &out, const T &value) {
  using V = expr_value_t<T>;
  if constexpr (is_vector_v<V>) {
    const Expression *v = extract_expression(value);
    for (uint32_t i = 0; i < V::dimension; ++i) {
      const Expression *c =
          builder()->member(Type::of<typename V::value_type>(), v, i);
      out.push_back(builder()->cast(Type::of<S>(), c));
    }
  } else {
    out.push_back(convert<S>(value));
  }
}

template <typename T>
inline constexpr size_t component_count_v = dimension_of_v<expr_value_t<T>>;

} // namespace detail

/// make_vector<float, 3>(x, y, z), (xy, z), (x, yz), or a single scalar
/// broadcast to every component.
template <typename S, size_t N, typename... Args>
  requires(scalar<S> && (expr_like<Args> && ...) &&
           ((detail::component_count_v<Args> + ...) == N ||
            (sizeof...(Args) == 1 && (detail::component_count_v<Args> + ...) == 1)))
[[nodiscard]] Expr<Vector<S, N>> make_vector(const Args &...args) {
  std::vector<const detail::Expression *> parts;
  (detail::flatten<S>(parts, args), ...);
  if (parts.size() == 1)
    parts.assign(N, parts.front());
  return Expr<Vector<S, N>>{
      detail::builder()->make(Type::of<Vector<S, N>>(), parts)};
}

#define LUISA_DSL_MAKE_VECTOR(S, name)                                         \
  template <typename... Args>                                                  \
    requires requires(const Args &...args) { make_vector<S, 2>(args...); }     \
  [[nodiscard]] auto make_##name##2(const Args &...args) {                     \
    return make_vector<S, 2>(args...);                                         \
  }                                                                            \
  template <typename... Args>                                                  \
    requires requires(const Args &...args) { make_vector<S, 3>(args...); }     \
  [[nodiscard]] auto make_##name##3(const Args &...args) {                     \
    return make_vector<S, 3>(args...);                                         \
  }                                                                            \
  template <typename... Args>                                                  \
    requires requires(const Args &...args) { make_vector<S, 4>(args...); }     \
  [[nodiscard]] auto make_##name##4(const Args &...args) {                     \
    return make_vector<S, 4>(args...);                                         \
  }
LUISA_DSL_MAKE_VECTOR(float, float)
LUISA_DSL_MAKE_VECTOR(int, int)
LUISA_DSL_MAKE_VECTOR(uint, uint)
LUISA_DSL_MAKE_VECTOR(bool, bool)
LUISA_DSL_MAKE_VECTOR(half, half)
LUISA_DSL_MAKE_VECTOR(short, short)
LUISA_DSL_MAKE_VECTOR(ushort, ushort)
LUISA_DSL_MAKE_VECTOR(slong, slong)
LUISA_DSL_MAKE_VECTOR(ulong, ulong)
LUISA_DSL_MAKE_VECTOR(double, double)
#undef LUISA_DSL_MAKE_VECTOR

/// A matrix from N column vectors.
template <size_t N, typename... Cols>
  requires(sizeof...(Cols) == N &&
           (std::is_same_v<expr_value_t<Cols>, Vector<float, N>> && ...))
[[nodiscard]] Expr<Matrix<N>> make_matrix(const Cols &...cols) {
  std::array<const detail::Expression *, N> parts{
      detail::extract_expression(cols)...};
  return Expr<Matrix<N>>{detail::builder()->make(Type::of<Matrix<N>>(), parts)};
}

template <typename... Cols>
[[nodiscard]] auto make_float2x2(const Cols &...cols) {
  return make_matrix<2>(cols...);
}
template <typename... Cols>
[[nodiscard]] auto make_float3x3(const Cols &...cols) {
  return make_matrix<3>(cols...);
}
template <typename... Cols>
[[nodiscard]] auto make_float4x4(const Cols &...cols) {
  return make_matrix<4>(cols...);
}

// ---- Matrices ------------------------------------------------------------------

template <typename M>
  requires detail::matrix_like<M>
[[nodiscard]] auto transpose(const M &m,
                             SourceLocation location = SourceLocation::current()) {
  return detail::call<expr_value_t<M>>(detail::CallOp::TRANSPOSE, location,
                                       m.expression());
}

template <typename M>
  requires detail::matrix_like<M>
[[nodiscard]] Expr<float>
determinant(const M &m, SourceLocation location = SourceLocation::current()) {
  return detail::call<float>(detail::CallOp::DETERMINANT, location,
                             m.expression());
}

template <typename M>
  requires detail::matrix_like<M>
[[nodiscard]] auto inverse(const M &m,
                           SourceLocation location = SourceLocation::current()) {
  return detail::call<expr_value_t<M>>(detail::CallOp::INVERSE, location,
                                       m.expression());
}

// ---- Hints and synchronization ------------------------------------------------

/// Promises that `condition` holds; undefined behaviour otherwise.
template <typename C>
  requires(dsl_value<C> && std::is_same_v<expr_value_t<C>, bool>)
void assume(const C &condition,
            SourceLocation location = SourceLocation::current()) {
  const detail::Expression *args[] = {condition.expression()};
  detail::call_void(detail::CallOp::ASSUME, location, args);
}

/// Marks a point control never reaches.
inline void unreachable(SourceLocation location = SourceLocation::current()) {
  detail::call_void(detail::CallOp::UNREACHABLE, location, {});
}

/// Synchronizes the threads of a block (see luisa.barrier in docs/ir.md).
inline void barrier(SourceLocation location = SourceLocation::current()) {
  detail::call_void(detail::CallOp::BARRIER, location, {});
}

} // namespace luisa::compute

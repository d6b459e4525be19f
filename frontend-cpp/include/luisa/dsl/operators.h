//===- operators.h - C++ operators on DSL values ----------------*- C++ -*-===//
//
// Included by expr.h. The rules (documented in docs/dsl.md):
//  - arithmetic (+ - * /) on numbers, % on integers, & | ^ on integers and
//    bools, << >> on integers, && || on bools (not short-circuiting), < > <=
//    >= on numbers, == != on any scalar; vectors component-wise;
//  - two DSL scalars: the usual arithmetic conversions of C++ (int + float
//    is float, int + uint is uint);
//  - a host scalar adopts the DSL operand's type (Float * 2 is a float
//    product, Int * 0.5f is a float product);
//  - vectors of one element type and dimension combine; a scalar of that
//    element type (or a host scalar) is broadcast; anything else does not
//    compile;
//  - matrices: + and - of equal matrices; * of two matrices, of a matrix
//    and a column vector, and of a matrix and a float scalar.
//
//===----------------------------------------------------------------------===//

#pragma once

namespace luisa::compute::detail {

enum class OpClass : uint8_t {
  ARITHMETIC,
  MODULO,
  BITWISE,
  SHIFT,
  LOGICAL,
  RELATIONAL,
  EQUALITY,
};

constexpr OpClass op_class(BinaryOp op) {
  switch (op) {
  case BinaryOp::ADD:
  case BinaryOp::SUB:
  case BinaryOp::MUL:
  case BinaryOp::DIV:
    return OpClass::ARITHMETIC;
  case BinaryOp::MOD:
    return OpClass::MODULO;
  case BinaryOp::BIT_AND:
  case BinaryOp::BIT_OR:
  case BinaryOp::BIT_XOR:
    return OpClass::BITWISE;
  case BinaryOp::SHL:
  case BinaryOp::SHR:
    return OpClass::SHIFT;
  case BinaryOp::AND:
  case BinaryOp::OR:
    return OpClass::LOGICAL;
  case BinaryOp::EQUAL:
  case BinaryOp::NOT_EQUAL:
    return OpClass::EQUALITY;
  default:
    return OpClass::RELATIONAL;
  }
}

template <typename S>
inline constexpr bool is_floating_v =
    std::is_floating_point_v<S> || std::is_same_v<S, half>;
template <typename S>
inline constexpr bool is_integer_v =
    std::is_integral_v<S> && !std::is_same_v<S, bool>;

/// The result of an analysis: whether the operation is valid, the type both
/// operands are converted to (per dimension) and the result type.
template <bool Valid, typename Scalar = void, size_t N = 1,
          typename Result = void>
struct BinaryInfo {
  static constexpr bool valid = Valid;
  using scalar = Scalar;
  static constexpr size_t dimension = N;
  using result_type = Result;
};

template <typename S, OpClass c>
constexpr bool scalar_fits() {
  switch (c) {
  case OpClass::ARITHMETIC:
  case OpClass::RELATIONAL:
    return !std::is_same_v<S, bool>;
  case OpClass::MODULO:
  case OpClass::SHIFT:
    return is_integer_v<S>;
  case OpClass::BITWISE:
    return std::is_integral_v<S>;
  case OpClass::LOGICAL:
    return std::is_same_v<S, bool>;
  case OpClass::EQUALITY:
    return true;
  }
  return false;
}

/// The common scalar of two DSL scalars: C++'s usual arithmetic conversions,
/// except that bool with bool stays bool (for & | ^ == !=).
template <typename A, typename B>
consteval auto promote_dsl() {
  if constexpr (std::is_same_v<A, bool> && std::is_same_v<B, bool>)
    return std::type_identity<bool>{};
  else
    return std::type_identity<
        std::remove_cvref_t<decltype(std::declval<A>() + std::declval<B>())>>{};
}

/// A host scalar H meets a DSL scalar D: the host value adopts D, except
/// that a floating host value makes an integer operation a float one.
template <typename D, typename H>
consteval auto promote_host() {
  if constexpr (is_floating_v<D>)
    return std::type_identity<D>{};
  else if constexpr (is_floating_v<H>)
    return std::type_identity<float>{};
  else if constexpr (std::is_same_v<D, bool> && !std::is_same_v<H, bool>)
    return std::type_identity<int>{};
  else
    return std::type_identity<D>{};
}

template <BinaryOp op, typename LV, typename RV, bool LD, bool RD>
consteval auto analyze_matrix() {
  constexpr bool lm = is_matrix_v<LV>, rm = is_matrix_v<RV>;
  if constexpr (op == BinaryOp::ADD || op == BinaryOp::SUB) {
    if constexpr (lm && rm && std::is_same_v<LV, RV>)
      return BinaryInfo<true, float, 1, LV>{};
    else
      return BinaryInfo<false>{};
  } else if constexpr (op == BinaryOp::MUL) {
    if constexpr (lm && rm && std::is_same_v<LV, RV>)
      return BinaryInfo<true, float, 1, LV>{};
    else if constexpr (lm && is_vector_v<RV>) {
      if constexpr (std::is_same_v<RV, Vector<float, LV::dimension>>)
        return BinaryInfo<true, float, 1, RV>{};
      else
        return BinaryInfo<false>{};
    } else if constexpr (lm && scalar<RV> && (!RD || std::is_same_v<RV, float>))
      return BinaryInfo<true, float, 1, LV>{};
    else if constexpr (rm && scalar<LV> && (!LD || std::is_same_v<LV, float>))
      return BinaryInfo<true, float, 1, RV>{};
    else
      return BinaryInfo<false>{};
  } else {
    return BinaryInfo<false>{};
  }
}

template <BinaryOp op, typename L, typename R>
consteval auto analyze_binary() {
  using LV = expr_value_t<L>;
  using RV = expr_value_t<R>;
  constexpr bool ld = dsl_value<L>, rd = dsl_value<R>;
  constexpr OpClass c = op_class(op);
  if constexpr (!(ld || rd) || !(expr_like<L> && expr_like<R>)) {
    return BinaryInfo<false>{};
  } else if constexpr (is_matrix_v<LV> || is_matrix_v<RV>) {
    return analyze_matrix<op, LV, RV, ld, rd>();
  } else if constexpr (!(scalar<scalar_of_t<LV>> && scalar<scalar_of_t<RV>>)) {
    return BinaryInfo<false>{};
  } else {
    using LS = scalar_of_t<LV>;
    using RS = scalar_of_t<RV>;
    constexpr size_t ln = dimension_of_v<LV>, rn = dimension_of_v<RV>;
    constexpr size_t n = ln > rn ? ln : rn;
    if constexpr (ln > 1 && rn > 1 && (ln != rn || !std::is_same_v<LS, RS>)) {
      return BinaryInfo<false>{}; // vectors of other sizes or element types
    } else {
      // The operand scalar S.
      constexpr auto s = [] {
        if constexpr (c == OpClass::SHIFT)
          return std::type_identity<LS>{};
        else if constexpr (ln > 1 && rn > 1)
          return std::type_identity<LS>{};
        else if constexpr (ln > 1)
          return std::type_identity<LS>{};
        else if constexpr (rn > 1)
          return std::type_identity<RS>{};
        else if constexpr (ld && rd)
          return promote_dsl<LS, RS>();
        else if constexpr (ld)
          return promote_host<LS, RS>();
        else
          return promote_host<RS, LS>();
      }();
      using S = typename decltype(s)::type;
      // A scalar meeting a vector must be of the vector's element type
      // (DSL) or convert to it implicitly (host).
      constexpr bool broadcast_ok = [] {
        if constexpr (c == OpClass::SHIFT)
          return is_integer_v<RS> && (rn == 1 || rn == ln);
        else if constexpr (ln > 1 && rn == 1)
          return rd ? std::is_same_v<RS, LS>
                    : host_scalar_convertible<RS, LS>;
        else if constexpr (rn > 1 && ln == 1)
          return ld ? std::is_same_v<LS, RS>
                    : host_scalar_convertible<LS, RS>;
        else
          return true;
      }();
      if constexpr (!broadcast_ok || !scalar_fits<S, c>()) {
        return BinaryInfo<false>{};
      } else {
        using Operand = vector_or_scalar_t<S, n>;
        using Result =
            std::conditional_t<c == OpClass::RELATIONAL || c == OpClass::EQUALITY,
                               vector_or_scalar_t<bool, n>, Operand>;
        return BinaryInfo<true, S, n, Result>{};
      }
    }
  }
}

template <BinaryOp op, typename L, typename R>
struct binary_traits : decltype(analyze_binary<op, L, R>()) {};

template <BinaryOp op, typename L, typename R>
auto record_binary(const L &lhs, const R &rhs) {
  using Info = binary_traits<op, L, R>;
  static_assert(Info::valid, "invalid operands for this DSL operator");
  using Result = typename Info::result_type;
  using LV = expr_value_t<L>;
  using RV = expr_value_t<R>;
  const Expression *a;
  const Expression *b;
  if constexpr (is_matrix_v<LV> || is_matrix_v<RV>) {
    if constexpr (scalar<LV>) {
      // The builder scales with the matrix first.
      a = extract_expression(rhs);
      b = convert<float>(lhs);
    } else if constexpr (scalar<RV>) {
      a = extract_expression(lhs);
      b = convert<float>(rhs);
    } else {
      a = extract_expression(lhs);
      b = extract_expression(rhs);
    }
  } else {
    using S = typename Info::scalar;
    using LS = scalar_of_t<LV>;
    if constexpr (op_class(op) == OpClass::SHIFT) {
      a = convert<LV>(lhs);
      b = convert<vector_or_scalar_t<LS, dimension_of_v<RV>>>(rhs);
    } else {
      a = convert<vector_or_scalar_t<S, dimension_of_v<LV>>>(lhs);
      b = convert<vector_or_scalar_t<S, dimension_of_v<RV>>>(rhs);
    }
  }
  return Expr<Result>{builder()->binary(Type::of<Result>(), op, a, b)};
}

template <UnaryOp op, typename T>
auto record_unary(const T &operand) {
  using V = expr_value_t<T>;
  return Expr<V>{
      builder()->unary(Type::of<V>(), op, operand.expression())};
}

} // namespace luisa::compute::detail

namespace luisa::compute {

#define LUISA_DSL_BINARY_OPERATOR(op, kind)                                    \
  template <typename L, typename R>                                            \
    requires detail::binary_traits<detail::BinaryOp::kind, L, R>::valid        \
  [[nodiscard]] auto operator op(const L &lhs, const R &rhs) {                 \
    return detail::record_binary<detail::BinaryOp::kind>(lhs, rhs);            \
  }
LUISA_DSL_BINARY_OPERATOR(+, ADD)
LUISA_DSL_BINARY_OPERATOR(-, SUB)
LUISA_DSL_BINARY_OPERATOR(*, MUL)
LUISA_DSL_BINARY_OPERATOR(/, DIV)
LUISA_DSL_BINARY_OPERATOR(%, MOD)
LUISA_DSL_BINARY_OPERATOR(&, BIT_AND)
LUISA_DSL_BINARY_OPERATOR(|, BIT_OR)
LUISA_DSL_BINARY_OPERATOR(^, BIT_XOR)
LUISA_DSL_BINARY_OPERATOR(<<, SHL)
LUISA_DSL_BINARY_OPERATOR(>>, SHR)
LUISA_DSL_BINARY_OPERATOR(&&, AND)
LUISA_DSL_BINARY_OPERATOR(||, OR)
LUISA_DSL_BINARY_OPERATOR(<, LESS)
LUISA_DSL_BINARY_OPERATOR(>, GREATER)
LUISA_DSL_BINARY_OPERATOR(<=, LESS_EQUAL)
LUISA_DSL_BINARY_OPERATOR(>=, GREATER_EQUAL)
LUISA_DSL_BINARY_OPERATOR(==, EQUAL)
LUISA_DSL_BINARY_OPERATOR(!=, NOT_EQUAL)
#undef LUISA_DSL_BINARY_OPERATOR

template <typename T>
  requires(dsl_value<T> && !std::is_same_v<detail::scalar_of_t<expr_value_t<T>>, bool> &&
           (scalar<expr_value_t<T>> || is_vector_v<expr_value_t<T>> ||
            is_matrix_v<expr_value_t<T>>))
[[nodiscard]] auto operator-(const T &x) {
  if constexpr (is_matrix_v<expr_value_t<T>>)
    return detail::record_binary<detail::BinaryOp::MUL>(x, -1.f);
  else
    return detail::record_unary<detail::UnaryOp::MINUS>(x);
}

template <typename T>
  requires(dsl_value<T> && !std::is_same_v<detail::scalar_of_t<expr_value_t<T>>, bool> &&
           (scalar<expr_value_t<T>> || is_vector_v<expr_value_t<T>>))
[[nodiscard]] auto operator+(const T &x) {
  return detail::record_unary<detail::UnaryOp::PLUS>(x);
}

template <typename T>
  requires(dsl_value<T> && std::is_same_v<detail::scalar_of_t<expr_value_t<T>>, bool> &&
           (scalar<expr_value_t<T>> || is_vector_v<expr_value_t<T>>))
[[nodiscard]] auto operator!(const T &x) {
  return detail::record_unary<detail::UnaryOp::NOT>(x);
}

template <typename T>
  requires(dsl_value<T> && detail::is_integer_v<detail::scalar_of_t<expr_value_t<T>>> &&
           (scalar<expr_value_t<T>> || is_vector_v<expr_value_t<T>>))
[[nodiscard]] auto operator~(const T &x) {
  return detail::record_unary<detail::UnaryOp::BIT_NOT>(x);
}

} // namespace luisa::compute

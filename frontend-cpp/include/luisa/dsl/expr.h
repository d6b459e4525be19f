//===- expr.h - DSL values: Expr<T>, Ref<T>, Var<T> --------------*- C++ -*-===//
//
// Expr<T> is a read-only value of the kernel being recorded, Ref<T> an
// assignable one (a variable or part of one), Var<T> declares a new
// variable. Operators on them record ops instead of computing; misuse (mixed
// vector sizes, assigning to a temporary) is a compile error.
//
// Conversions: host values (literals, captured host variables) convert
// implicitly, adopting the DSL operand's type as shader languages do
// (`x * 2` with a Float x multiplies by 2.0f). Between DSL values the usual
// arithmetic conversions of C++ apply to scalars in binary operators; vectors
// must match exactly, except that a scalar of the vector's element type is
// broadcast. Every other conversion is explicit: cast<T>(x), as<T>(x).
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/dsl/builder.h"

#include <array>
#include <concepts>
#include <cstdint>
#include <source_location>
#include <type_traits>
#include <utility>

namespace luisa::compute {

template <typename T>
struct Expr;
template <typename T>
struct Ref;
template <typename T>
struct Var;

namespace detail {

template <typename T, uint32_t I, bool Assignable>
struct VectorComponent;

template <typename T>
struct dsl_traits {
  static constexpr bool is_dsl = false;
  using value_type = T;
};
template <typename T>
struct dsl_traits<Expr<T>> {
  static constexpr bool is_dsl = true;
  using value_type = T;
};
template <typename T>
struct dsl_traits<Ref<T>> {
  static constexpr bool is_dsl = true;
  using value_type = T;
};
template <typename T>
struct dsl_traits<Var<T>> {
  static constexpr bool is_dsl = true;
  using value_type = T;
};
template <typename T, uint32_t I, bool A>
struct dsl_traits<VectorComponent<T, I, A>> {
  static constexpr bool is_dsl = true;
  using value_type = T;
};

template <typename T>
struct is_std_array : std::false_type {};
template <typename T, size_t N>
struct is_std_array<std::array<T, N>> : std::true_type {};

template <typename T>
concept reflected_struct = requires { struct_reflection<T>::name; };

template <typename T>
inline constexpr bool is_resource_tag_v = false;
template <typename T>
inline constexpr bool is_resource_tag_v<Buffer<T>> = true;
template <typename T>
inline constexpr bool is_resource_tag_v<Image<T>> = true;
template <typename T>
inline constexpr bool is_resource_tag_v<Volume<T>> = true;
template <>
inline constexpr bool is_resource_tag_v<BindlessArray> = true;
template <>
inline constexpr bool is_resource_tag_v<Accel> = true;

} // namespace detail

/// The value type of a DSL value or of a host value.
template <typename T>
using expr_value_t =
    typename detail::dsl_traits<std::remove_cvref_t<T>>::value_type;

/// Expr, Ref, Var and vector components.
template <typename T>
concept dsl_value = detail::dsl_traits<std::remove_cvref_t<T>>::is_dsl;

/// A type of the kernel language's values.
template <typename T>
concept value_type = scalar<T> || is_vector_v<T> || is_matrix_v<T> ||
                     detail::is_std_array<T>::value ||
                     detail::reflected_struct<T>;

/// A host value that can become a constant of the kernel.
template <typename T>
concept host_constant =
    !dsl_value<T> && (scalar<std::remove_cvref_t<T>> ||
                      is_vector_v<std::remove_cvref_t<T>> ||
                      is_matrix_v<std::remove_cvref_t<T>>);

/// Anything an operator or built-in of the DSL accepts.
template <typename T>
concept expr_like = dsl_value<T> || host_constant<T>;

namespace detail {

inline FunctionBuilder *builder() { return FunctionBuilder::current(); }

template <typename T>
const Expression *literal(const T &value) {
  return builder()->literal(Type::of<T>(), &value);
}

/// The expression of a DSL value; a host value is recorded as a constant.
template <typename T>
const Expression *extract_expression(const T &value) {
  if constexpr (dsl_value<T>)
    return value.expression();
  else
    return literal(value);
}

/// A value and the source location of the expression that produced it.
/// Assignments take their right-hand side through it: the default argument
/// is evaluated where the user wrote the assignment.
template <typename E>
struct Located {
  E value;
  SourceLocation location;
  template <typename U>
    requires std::convertible_to<U, E>
  Located(U &&u, SourceLocation loc = SourceLocation::current())
      : value(std::forward<U>(u)), location(loc) {}
};

template <typename T>
struct scalar_of {
  using type = T;
};
template <typename T, size_t N>
struct scalar_of<Vector<T, N>> {
  using type = T;
};
template <typename T>
using scalar_of_t = typename scalar_of<T>::type;

template <typename T>
inline constexpr size_t dimension_of_v = 1;
template <typename T, size_t N>
inline constexpr size_t dimension_of_v<Vector<T, N>> = N;

template <typename T, size_t N>
struct vector_or_scalar {
  using type = Vector<T, N>;
};
template <typename T>
struct vector_or_scalar<T, 1> {
  using type = T;
};
template <typename T, size_t N>
using vector_or_scalar_t = typename vector_or_scalar<T, N>::type;

/// Converts a DSL or host value to `Target` (same dimension), recording a
/// cast or a constant.
template <typename Target, typename T>
const Expression *convert(const T &value) {
  if constexpr (dsl_value<T>) {
    const Expression *e = value.expression();
    if constexpr (std::is_same_v<expr_value_t<T>, Target>)
      return e;
    else
      return builder()->cast(Type::of<Target>(), e);
  } else if constexpr (scalar<std::remove_cvref_t<T>>) {
    return literal(static_cast<Target>(value));
  } else {
    static_assert(std::is_same_v<std::remove_cvref_t<T>, Target>,
                  "host vectors convert only to themselves");
    return literal(value);
  }
}

} // namespace detail

// ---------------------------------------------------------------------------
// Scalars
// ---------------------------------------------------------------------------

namespace detail {

/// Which host scalars convert implicitly to a DSL scalar T.
template <typename From, typename To>
concept host_scalar_convertible =
    scalar<From> &&
    (std::is_same_v<From, To> || std::is_floating_point_v<To> ||
     std::is_same_v<To, half> ||
     (std::is_integral_v<To> && !std::is_same_v<To, bool> &&
      std::is_integral_v<From>));

} // namespace detail

template <typename T>
  requires scalar<T>
struct Expr<T> {
  using value_type = T;
  explicit Expr(const detail::Expression *expression) noexcept
      : _expression{expression} {}
  Expr(T value) : _expression{detail::literal(value)} {}
  template <typename U>
    requires(!std::is_same_v<U, T> && detail::host_scalar_convertible<U, T>)
  Expr(U value) : Expr(static_cast<T>(value)) {}
  /// An explicit conversion between DSL scalars, as static_cast would.
  template <typename U>
    requires(!std::is_same_v<expr_value_t<U>, T> && dsl_value<U> &&
             scalar<expr_value_t<U>>)
  explicit Expr(const U &other)
      : _expression{detail::builder()->cast(Type::of<T>(), other.expression())} {}
  Expr(const Expr &) = default;
  Expr &operator=(const Expr &) = delete;

  [[nodiscard]] const detail::Expression *expression() const noexcept {
    return _expression;
  }

private:
  const detail::Expression *_expression;
};

// ---------------------------------------------------------------------------
// Assignment, shared by every Ref<T>
// ---------------------------------------------------------------------------

namespace detail {

template <typename T>
void assign(const Expression *target, const Expression *value,
            SourceLocation location) {
  FunctionBuilder *b = builder();
  b->assign(target, value);
  b->mark(location);
}

template <BinaryOp op, typename L, typename R>
auto record_binary(const L &lhs, const R &rhs);

/// The analysis of `L op R` (valid, operand and result types); defined in
/// operators.h.
template <BinaryOp op, typename L, typename R>
struct binary_traits;

/// True when `T op= U` is well-formed: `T op U` is valid and gives a T.
template <BinaryOp op, typename T, typename U>
inline constexpr bool compound_assignable =
    binary_traits<op, Expr<T>, Expr<U>>::valid &&
    std::is_same_v<typename binary_traits<op, Expr<T>, Expr<U>>::result_type,
                   T>;

/// The assignment operators of an lvalue of type T. `Self` is the class
/// using it (Ref<T> or a vector component).
template <typename Self, typename T>
struct Assignable {
  Self &operator=(Located<Expr<T>> rhs) {
    assign<T>(self().expression(), rhs.value.expression(), rhs.location);
    return self();
  }
#define LUISA_COMPOUND_ASSIGN(op, kind)                                        \
  Self &operator op##=(Located<Expr<T>> rhs)                                   \
    requires compound_assignable<BinaryOp::kind, T, T>                         \
  {                                                                            \
    auto result = record_binary<BinaryOp::kind>(Expr<T>{self().expression()},  \
                                                rhs.value);                    \
    assign<T>(self().expression(), result.expression(), rhs.location);         \
    return self();                                                             \
  }                                                                            \
  Self &operator op##=(Located<Expr<scalar_of_t<T>>> rhs)                      \
    requires(!std::is_same_v<scalar_of_t<T>, T> &&                             \
             compound_assignable<BinaryOp::kind, T, scalar_of_t<T>>)           \
  {                                                                            \
    auto result = record_binary<BinaryOp::kind>(Expr<T>{self().expression()},  \
                                                rhs.value);                    \
    assign<T>(self().expression(), result.expression(), rhs.location);         \
    return self();                                                             \
  }
  LUISA_COMPOUND_ASSIGN(+, ADD)
  LUISA_COMPOUND_ASSIGN(-, SUB)
  LUISA_COMPOUND_ASSIGN(*, MUL)
  LUISA_COMPOUND_ASSIGN(/, DIV)
  LUISA_COMPOUND_ASSIGN(%, MOD)
  LUISA_COMPOUND_ASSIGN(&, BIT_AND)
  LUISA_COMPOUND_ASSIGN(|, BIT_OR)
  LUISA_COMPOUND_ASSIGN(^, BIT_XOR)
  LUISA_COMPOUND_ASSIGN(<<, SHL)
  LUISA_COMPOUND_ASSIGN(>>, SHR)
#undef LUISA_COMPOUND_ASSIGN

private:
  Self &self() { return static_cast<Self &>(*this); }
};

} // namespace detail

template <typename T>
  requires scalar<T>
struct Ref<T> : detail::Assignable<Ref<T>, T> {
  using value_type = T;
  using detail::Assignable<Ref<T>, T>::operator=;
  explicit Ref(const detail::Expression *expression) noexcept
      : _expression{expression} {}
  Ref(const Ref &) = default;
  /// Assigns the value, as a C++ reference would.
  Ref &operator=(const Ref &rhs) {
    detail::builder()->assign(_expression, rhs.expression());
    return *this;
  }
  operator Expr<T>() const noexcept { return Expr<T>{_expression}; }
  [[nodiscard]] const detail::Expression *expression() const noexcept {
    return _expression;
  }

  /// ++x and --x on integers and floats; x++ and x-- return the old value.
  Ref &operator++()
    requires(!std::is_same_v<T, bool>)
  {
    *this += T(1);
    return *this;
  }
  Ref &operator--()
    requires(!std::is_same_v<T, bool>)
  {
    *this -= T(1);
    return *this;
  }
  Expr<T> operator++(int)
    requires(!std::is_same_v<T, bool>)
  {
    Expr<T> old{detail::builder()->load(_expression)};
    *this += T(1);
    return old;
  }
  Expr<T> operator--(int)
    requires(!std::is_same_v<T, bool>)
  {
    Expr<T> old{detail::builder()->load(_expression)};
    *this -= T(1);
    return old;
  }

private:
  const detail::Expression *_expression;
};

// ---------------------------------------------------------------------------
// Vectors
// ---------------------------------------------------------------------------

namespace detail {

/// Element `index` (a host constant or a DSL integer) of a vector, matrix
/// (column) or array: an lvalue when the container is assignable.
template <typename Elem, bool Assignable, typename I>
auto element_at(const Expression *base, const I &index) {
  const Expression *e;
  if constexpr (dsl_value<I>)
    e = builder()->access(Type::of<Elem>(), base, convert<uint>(index));
  else
    e = builder()->member(Type::of<Elem>(), base, static_cast<uint32_t>(index));
  if constexpr (Assignable)
    return Ref<Elem>{e};
  else
    return Expr<Elem>{e};
}

/// v.x, v.y, v.z, v.w: recorded when used, so an unused component costs
/// nothing in the IR.
template <typename T, uint32_t I>
struct ComponentBase {
  explicit ComponentBase(const Expression *vector) noexcept : _vector{vector} {}
  [[nodiscard]] const Expression *expression() const {
    return builder()->member(Type::of<T>(), _vector, I);
  }
  operator Expr<T>() const { return Expr<T>{expression()}; }

private:
  const Expression *_vector;
};

template <typename T, uint32_t I>
struct VectorComponent<T, I, false> : ComponentBase<T, I> {
  using ComponentBase<T, I>::ComponentBase;
  VectorComponent(const VectorComponent &) = default;
  VectorComponent &operator=(const VectorComponent &) = delete;
};

template <typename T, uint32_t I>
struct VectorComponent<T, I, true>
    : ComponentBase<T, I>, Assignable<VectorComponent<T, I, true>, T> {
  using ComponentBase<T, I>::ComponentBase;
  using ComponentBase<T, I>::expression;
  using Assignable<VectorComponent<T, I, true>, T>::operator=;
  VectorComponent(const VectorComponent &) = default;
  VectorComponent &operator=(const VectorComponent &rhs) {
    builder()->assign(expression(), rhs.expression());
    return *this;
  }
  operator Ref<T>() const { return Ref<T>{expression()}; }
};

template <typename T, size_t N, bool A>
struct VectorComponents;

template <typename T, bool A>
struct VectorComponents<T, 2, A> {
  VectorComponent<T, 0, A> x;
  VectorComponent<T, 1, A> y;
  explicit VectorComponents(const Expression *e) noexcept : x{e}, y{e} {}
};

template <typename T, bool A>
struct VectorComponents<T, 3, A> {
  VectorComponent<T, 0, A> x;
  VectorComponent<T, 1, A> y;
  VectorComponent<T, 2, A> z;
  explicit VectorComponents(const Expression *e) noexcept
      : x{e}, y{e}, z{e} {}
};

template <typename T, bool A>
struct VectorComponents<T, 4, A> {
  VectorComponent<T, 0, A> x;
  VectorComponent<T, 1, A> y;
  VectorComponent<T, 2, A> z;
  VectorComponent<T, 3, A> w;
  explicit VectorComponents(const Expression *e) noexcept
      : x{e}, y{e}, z{e}, w{e} {}
};

/// What Expr and Ref of a vector share: components, swizzles, indexing.
template <typename T, size_t N, bool A>
struct VectorValue : VectorComponents<T, N, A> {
  using value_type = Vector<T, N>;
  static constexpr size_t dimension = N;

  explicit VectorValue(const Expression *e) noexcept
      : VectorComponents<T, N, A>{e}, _expression{e} {}
  [[nodiscard]] const Expression *expression() const noexcept {
    return _expression;
  }

  template <uint32_t... I>
  [[nodiscard]] auto swizzle() const {
    constexpr uint32_t indices[] = {I...};
    const Type *type = Type::of<vector_or_scalar_t<T, sizeof...(I)>>();
    return Expr<vector_or_scalar_t<T, sizeof...(I)>>{
        builder()->swizzle(type, _expression, indices)};
  }
#include "luisa/dsl/swizzle.inl"

  /// The component at a run-time index (an lvalue in Ref).
  template <typename I>
    requires std::is_integral_v<expr_value_t<I>>
  [[nodiscard]] auto operator[](const I &index) const {
    return element_at<T, A>(_expression, index);
  }

protected:
  const Expression *_expression;
};

} // namespace detail

template <typename T, size_t N>
struct Expr<Vector<T, N>> : detail::VectorValue<T, N, false> {
  explicit Expr(const detail::Expression *e) noexcept
      : detail::VectorValue<T, N, false>{e} {}
  Expr(const Vector<T, N> &value) : Expr(detail::literal(value)) {}
  /// An explicit element-wise conversion between DSL vectors.
  template <typename U>
    requires(dsl_value<U> && is_vector_v<expr_value_t<U>> &&
             expr_value_t<U>::dimension == N &&
             !std::is_same_v<expr_value_t<U>, Vector<T, N>>)
  explicit Expr(const U &other)
      : Expr(detail::builder()->cast(Type::of<Vector<T, N>>(),
                                     other.expression())) {}
  Expr(const Expr &) = default;
  Expr &operator=(const Expr &) = delete;
};

template <typename T, size_t N>
struct Ref<Vector<T, N>>
    : detail::VectorValue<T, N, true>,
      detail::Assignable<Ref<Vector<T, N>>, Vector<T, N>> {
  using detail::Assignable<Ref<Vector<T, N>>, Vector<T, N>>::operator=;
  using detail::VectorValue<T, N, true>::expression;
  explicit Ref(const detail::Expression *e) noexcept
      : detail::VectorValue<T, N, true>{e} {}
  Ref(const Ref &) = default;
  Ref &operator=(const Ref &rhs) {
    detail::builder()->assign(this->expression(), rhs.expression());
    return *this;
  }
  operator Expr<Vector<T, N>>() const noexcept {
    return Expr<Vector<T, N>>{this->expression()};
  }
};

// ---------------------------------------------------------------------------
// Matrices
// ---------------------------------------------------------------------------

namespace detail {

template <size_t N, bool A>
struct MatrixValue {
  using value_type = Matrix<N>;
  static constexpr size_t dimension = N;
  explicit MatrixValue(const Expression *e) noexcept : _expression{e} {}
  [[nodiscard]] const Expression *expression() const noexcept {
    return _expression;
  }
  /// Column `index`.
  template <typename I>
    requires std::is_integral_v<expr_value_t<I>>
  [[nodiscard]] auto operator[](const I &index) const {
    return element_at<Vector<float, N>, A>(_expression, index);
  }

protected:
  const Expression *_expression;
};

} // namespace detail

template <size_t N>
struct Expr<Matrix<N>> : detail::MatrixValue<N, false> {
  explicit Expr(const detail::Expression *e) noexcept
      : detail::MatrixValue<N, false>{e} {}
  Expr(const Matrix<N> &value) : Expr(detail::literal(value)) {}
  Expr(const Expr &) = default;
  Expr &operator=(const Expr &) = delete;
};

template <size_t N>
struct Ref<Matrix<N>> : detail::MatrixValue<N, true>,
                        detail::Assignable<Ref<Matrix<N>>, Matrix<N>> {
  using detail::Assignable<Ref<Matrix<N>>, Matrix<N>>::operator=;
  using detail::MatrixValue<N, true>::expression;
  explicit Ref(const detail::Expression *e) noexcept
      : detail::MatrixValue<N, true>{e} {}
  Ref(const Ref &) = default;
  Ref &operator=(const Ref &rhs) {
    detail::builder()->assign(this->expression(), rhs.expression());
    return *this;
  }
  operator Expr<Matrix<N>>() const noexcept {
    return Expr<Matrix<N>>{this->expression()};
  }
};

// ---------------------------------------------------------------------------
// Arrays
// ---------------------------------------------------------------------------

namespace detail {

template <typename T, size_t N, bool A>
struct ArrayValue {
  using value_type = std::array<T, N>;
  static constexpr size_t size = N;
  explicit ArrayValue(const Expression *e) noexcept : _expression{e} {}
  [[nodiscard]] const Expression *expression() const noexcept {
    return _expression;
  }
  template <typename I>
    requires std::is_integral_v<expr_value_t<I>>
  [[nodiscard]] auto operator[](const I &index) const {
    return element_at<T, A>(_expression, index);
  }

protected:
  const Expression *_expression;
};

} // namespace detail

template <typename T, size_t N>
struct Expr<std::array<T, N>> : detail::ArrayValue<T, N, false> {
  explicit Expr(const detail::Expression *e) noexcept
      : detail::ArrayValue<T, N, false>{e} {}
  Expr(const Expr &) = default;
  Expr &operator=(const Expr &) = delete;
};

template <typename T, size_t N>
struct Ref<std::array<T, N>>
    : detail::ArrayValue<T, N, true>,
      detail::Assignable<Ref<std::array<T, N>>, std::array<T, N>> {
  using detail::Assignable<Ref<std::array<T, N>>, std::array<T, N>>::operator=;
  using detail::ArrayValue<T, N, true>::expression;
  explicit Ref(const detail::Expression *e) noexcept
      : detail::ArrayValue<T, N, true>{e} {}
  Ref(const Ref &) = default;
  Ref &operator=(const Ref &rhs) {
    detail::builder()->assign(this->expression(), rhs.expression());
    return *this;
  }
  operator Expr<std::array<T, N>>() const noexcept {
    return Expr<std::array<T, N>>{this->expression()};
  }
};

// ---------------------------------------------------------------------------
// Var
// ---------------------------------------------------------------------------

/// `Var<T> v{uninitialized};`: a variable whose content is undefined until
/// written, for scratch arrays (a traversal stack) where zeroing costs.
struct Uninitialized {};
inline constexpr Uninitialized uninitialized{};

/// Declares a variable of the kernel. Copying a Var declares another one.
/// (Resource parameters, Var<Buffer<T>> and friends, are specialized in
/// resource.h.)
template <typename T>
struct Var : Ref<T> {
  static_assert(value_type<T>, "Var<T> needs a value type of the kernel "
                               "language");
  using Ref<T>::operator=;

  /// A zero-initialized variable.
  Var(SourceLocation location = SourceLocation::current())
      : Ref<T>{declare(nullptr, location)} {}
  /// A variable undefined until written (reading it first is undefined).
  explicit Var(Uninitialized, SourceLocation location = SourceLocation::current())
      : Ref<T>{declare(nullptr, location, true)} {}
  template <typename U>
    requires(!std::is_same_v<std::remove_cvref_t<U>, Var> &&
             std::convertible_to<U, Expr<T>>)
  Var(U &&init, SourceLocation location = SourceLocation::current())
      : Ref<T>{declare(Expr<T>(std::forward<U>(init)).expression(), location)} {}
  Var(const Var &other, SourceLocation location = SourceLocation::current())
      : Ref<T>{declare(other.expression(), location)} {}
  Var(Var &&other, SourceLocation location = SourceLocation::current())
      : Ref<T>{declare(other.expression(), location)} {}
  /// Assigns another variable's value. Taking a non-const reference keeps
  /// this copy assignment out of the way of `x = 1`, which the Located
  /// overloads of Ref handle (with the assignment's source location).
  Var &operator=(Var &rhs) {
    Ref<T>::operator=(rhs);
    return *this;
  }

  /// Wraps an existing lvalue (a by-reference argument) without declaring a
  /// variable.
  static Var alias(const detail::Expression *lvalue) {
    return Var{AliasTag{}, lvalue};
  }

private:
  struct AliasTag {};
  Var(AliasTag, const detail::Expression *lvalue) : Ref<T>{lvalue} {}

  static const detail::Expression *declare(const detail::Expression *init,
                                           SourceLocation location,
                                           bool uninitialized = false) {
    detail::FunctionBuilder *b = detail::builder();
    const detail::Expression *e = b->local(Type::of<T>(), init, uninitialized);
    b->mark(location);
    return e;
  }
};

template <typename T>
Var(T &&) -> Var<expr_value_t<T>>;

/// A new variable holding `value`, its type deduced: `auto x = def(1.f);`.
template <typename T>
  requires expr_like<T>
[[nodiscard]] Var<expr_value_t<T>>
def(T &&value, SourceLocation location = SourceLocation::current()) {
  return Var<expr_value_t<T>>(Expr<expr_value_t<T>>(std::forward<T>(value)),
                              location);
}

/// A value conversion, as static_cast does on the host.
template <typename To, typename From>
  requires(expr_like<From> && value_type<To>)
[[nodiscard]] Expr<To> cast(const From &value) {
  // Through the builder even when the type stays: the cast reads a variable
  // where it is written.
  if constexpr (dsl_value<From>)
    return Expr<To>{
        detail::builder()->cast(Type::of<To>(), value.expression())};
  else
    return Expr<To>{detail::convert<To>(value)};
}

/// Reinterprets the bits of a value of the same size, as std::bit_cast.
template <typename To, typename From>
  requires(expr_like<From> && value_type<To> &&
           sizeof(To) == sizeof(expr_value_t<From>))
[[nodiscard]] Expr<To> as(const From &value) {
  return Expr<To>{detail::builder()->bitcast(
      Type::of<To>(), detail::extract_expression(value))};
}

// Capitalized aliases.
#define LUISA_DSL_ALIASES(T, Name)                                             \
  using Name = Var<T>;                                                         \
  using Name##2 = Var<Vector<T, 2>>;                                           \
  using Name##3 = Var<Vector<T, 3>>;                                           \
  using Name##4 = Var<Vector<T, 4>>;
LUISA_DSL_ALIASES(bool, Bool)
LUISA_DSL_ALIASES(short, Short)
LUISA_DSL_ALIASES(ushort, UShort)
LUISA_DSL_ALIASES(int, Int)
LUISA_DSL_ALIASES(uint, UInt)
LUISA_DSL_ALIASES(slong, SLong)
LUISA_DSL_ALIASES(ulong, ULong)
LUISA_DSL_ALIASES(half, Half)
LUISA_DSL_ALIASES(float, Float)
LUISA_DSL_ALIASES(double, Double)
#undef LUISA_DSL_ALIASES
using Float2x2 = Var<float2x2>;
using Float3x3 = Var<float3x3>;
using Float4x4 = Var<float4x4>;
template <typename T, size_t N>
using ArrayVar = Var<std::array<T, N>>;

} // namespace luisa::compute

#include "luisa/dsl/operators.h"

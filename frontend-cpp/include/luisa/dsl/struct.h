//===- struct.h - reflecting host structs into the DSL ----------*- C++ -*-===//
//
//   struct BSDFSample { float3 f; float3 w; float pdf; };
//   LUISA_STRUCT(BSDFSample, f, w, pdf) {
//     [[nodiscard]] auto valid() const { return pdf > 0.f; }
//   };
//
// registers the struct with the kernel type system (`!luisa.struct<
// "BSDFSample", ...>`) and gives Expr<BSDFSample> and Var<BSDFSample> one
// member per field (`s.pdf`). The braces after the macro hold device member
// functions, reached with `s->valid()`. The macro checks at compile time
// that every member is listed, in order, and that the host layout is the
// one kernels use (docs/ir.md). Use it at global namespace scope.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/dsl/expr.h"

#include <cstddef>
#include <string_view>
#include <vector>

namespace luisa::compute::detail {

/// The device member functions of a reflected struct; LUISA_STRUCT opens
/// the body of its specialization.
template <typename T>
struct StructExtension;

/// `s->method()`: reaches the device member functions with the struct's
/// members as read-only values. StructExtension<T> derives from Expr<T> and
/// declares no constructor, so it is an aggregate initialized from one.
/// Delays naming T until a template is instantiated.
template <typename T, int>
struct dependent {
  using type = T;
};

template <typename T>
struct StructExtensionProxy {
  StructExtension<T> value;
  const StructExtension<T> *operator->() const { return &value; }
};

template <typename T>
struct StructMember {
  static const Expression *of(const Expression *base, uint32_t index) {
    return builder()->member(Type::of<T>(), base, index);
  }
};

/// Converts to anything: counts the members of an aggregate by how many
/// initializers T{...} accepts (never evaluated).
struct AnyMember {
  template <typename T>
  constexpr operator T() const noexcept;
};

template <typename T, typename... A>
consteval size_t aggregate_arity() {
  if constexpr (requires { T{A{}..., AnyMember{}}; })
    return aggregate_arity<T, A..., AnyMember>();
  else
    return sizeof...(A);
}

/// The number of members of an aggregate T, or `listed` for other structs
/// (whose members cannot be counted).
template <typename T>
consteval size_t member_count_or(size_t listed) {
  if constexpr (std::is_aggregate_v<T>)
    return aggregate_arity<T>();
  else
    return listed;
}

/// The C layout rules of docs/ir.md, evaluated on host types at compile
/// time: the end offset of members laid out in order.
constexpr size_t align_up(size_t offset, size_t alignment) {
  return (offset + alignment - 1) / alignment * alignment;
}

} // namespace luisa::compute::detail

// LUISA_MAP(f, x...) applies f to each argument (up to 63 of them).
// check_layout() below: each member sits where the C layout rules put it
// after the previous one and nothing follows the last, so every member is
// listed, in declaration order.
#define LUISA_MAP_EVAL0(...) __VA_ARGS__
#define LUISA_MAP_EVAL1(...) LUISA_MAP_EVAL0(LUISA_MAP_EVAL0(LUISA_MAP_EVAL0(__VA_ARGS__)))
#define LUISA_MAP_EVAL2(...) LUISA_MAP_EVAL1(LUISA_MAP_EVAL1(LUISA_MAP_EVAL1(__VA_ARGS__)))
#define LUISA_MAP_EVAL3(...) LUISA_MAP_EVAL2(LUISA_MAP_EVAL2(LUISA_MAP_EVAL2(__VA_ARGS__)))
#define LUISA_MAP_EVAL(...) LUISA_MAP_EVAL3(LUISA_MAP_EVAL3(__VA_ARGS__))
#define LUISA_MAP_END(...)
#define LUISA_MAP_OUT
#define LUISA_MAP_GET_END2() 0, LUISA_MAP_END
#define LUISA_MAP_GET_END1(...) LUISA_MAP_GET_END2
#define LUISA_MAP_GET_END(...) LUISA_MAP_GET_END1
#define LUISA_MAP_NEXT0(test, next, ...) next LUISA_MAP_OUT
#define LUISA_MAP_NEXT1(test, next) LUISA_MAP_NEXT0(test, next, 0)
#define LUISA_MAP_NEXT(test, next) LUISA_MAP_NEXT1(LUISA_MAP_GET_END test, next)
#define LUISA_MAP0(f, c, x, peek, ...)                                         \
  f(c, x) LUISA_MAP_NEXT(peek, LUISA_MAP1)(f, c, peek, __VA_ARGS__)
#define LUISA_MAP1(f, c, x, peek, ...)                                         \
  f(c, x) LUISA_MAP_NEXT(peek, LUISA_MAP0)(f, c, peek, __VA_ARGS__)
/// Applies f(context, x) to every x.
#define LUISA_MAP(f, c, ...)                                                   \
  LUISA_MAP_EVAL(LUISA_MAP1(f, c, __VA_ARGS__, ()()(), ()()(), ()()(), 0))

#define LUISA_STRUCT_COUNT_MEMBER(S, m) +1
#define LUISA_STRUCT_MEMBER_TYPE(S, m) ::luisa::compute::Type::of<decltype(S::m)>(),
#define LUISA_STRUCT_EXPR_MEMBER(S, m) ::luisa::compute::Expr<decltype(S::m)> m;
#define LUISA_STRUCT_REF_MEMBER(S, m) ::luisa::compute::Ref<decltype(S::m)> m;
#define LUISA_STRUCT_INIT_MEMBER(S, m)                                         \
  , m{::luisa::compute::detail::StructMember<decltype(S::m)>::of(e, _index++)}
#define LUISA_STRUCT_CHECK_MEMBER(S, m)                                        \
  ok = ok && offsetof(S, m) ==                                                 \
                 ::luisa::compute::detail::align_up(end, alignof(decltype(S::m))); \
  end = offsetof(S, m) + sizeof(decltype(S::m));

#define LUISA_STRUCT(S, ...)                                                   \
  template <>                                                                  \
  struct luisa::compute::struct_reflection<S> {                                \
    static constexpr std::string_view name = #S;                               \
    static std::vector<const ::luisa::compute::Type *> members() {             \
      return {LUISA_MAP(LUISA_STRUCT_MEMBER_TYPE, S, __VA_ARGS__)};            \
    }                                                                          \
    static consteval bool check_layout() {                                     \
      bool ok = true;                                                          \
      size_t end = 0;                                                          \
      LUISA_MAP(LUISA_STRUCT_CHECK_MEMBER, S, __VA_ARGS__)                     \
      return ok && ::luisa::compute::detail::align_up(end, alignof(S)) == sizeof(S); \
    }                                                                          \
  };                                                                           \
  static_assert(::luisa::compute::struct_reflection<S>::check_layout(),        \
                "LUISA_STRUCT(" #S "): the members listed do not match the "   \
                "host struct's layout; list every member, in declaration "     \
                "order");                                                      \
  static_assert(::luisa::compute::detail::member_count_or<S>(                  \
                    0 LUISA_MAP(LUISA_STRUCT_COUNT_MEMBER, S, __VA_ARGS__)) == \
                    (0 LUISA_MAP(LUISA_STRUCT_COUNT_MEMBER, S, __VA_ARGS__)),  \
                "LUISA_STRUCT(" #S "): the host struct has members that are "  \
                "not listed (in padding between listed ones, perhaps)");       \
  template <>                                                                  \
  struct luisa::compute::Expr<S> {                                             \
    using value_type = S;                                                      \
    explicit Expr(const ::luisa::compute::detail::Expression *e)               \
        : Expr(e, 0) {}                                                        \
    Expr(const Expr &) = default;                                              \
    Expr &operator=(const Expr &) = delete;                                    \
    [[nodiscard]] const ::luisa::compute::detail::Expression *                 \
    expression() const noexcept {                                              \
      return _expression;                                                      \
    }                                                                          \
    /* A template: StructExtension<S> is complete only when it is used. */    \
    template <int I = 0>                                                       \
    auto operator->() const {                                                  \
      using Self = typename ::luisa::compute::detail::dependent<S, I>::type;   \
      return ::luisa::compute::detail::StructExtensionProxy<Self>{{*this}};    \
    }                                                                          \
                                                                               \
  private:                                                                     \
    const ::luisa::compute::detail::Expression *_expression;                   \
    uint32_t _index;                                                           \
    Expr(const ::luisa::compute::detail::Expression *e, uint32_t)              \
        : _expression{e}, _index{0} LUISA_MAP(LUISA_STRUCT_INIT_MEMBER, S,     \
                                              __VA_ARGS__) {}                  \
                                                                               \
  public:                                                                      \
    LUISA_MAP(LUISA_STRUCT_EXPR_MEMBER, S, __VA_ARGS__)                        \
  };                                                                           \
  template <>                                                                  \
  struct luisa::compute::Ref<S>                                                \
      : ::luisa::compute::detail::Assignable<::luisa::compute::Ref<S>, S> {    \
    using value_type = S;                                                      \
    using ::luisa::compute::detail::Assignable<::luisa::compute::Ref<S>,       \
                                               S>::operator=;                  \
    explicit Ref(const ::luisa::compute::detail::Expression *e) : Ref(e, 0) {} \
    Ref(const Ref &) = default;                                                \
    Ref &operator=(const Ref &rhs) {                                           \
      ::luisa::compute::detail::builder()->assign(_expression,                 \
                                                  rhs.expression());           \
      return *this;                                                            \
    }                                                                          \
    operator ::luisa::compute::Expr<S>() const {                               \
      return ::luisa::compute::Expr<S>{_expression};                           \
    }                                                                          \
    [[nodiscard]] const ::luisa::compute::detail::Expression *                 \
    expression() const noexcept {                                              \
      return _expression;                                                      \
    }                                                                          \
    template <int I = 0>                                                       \
    auto operator->() const {                                                  \
      using Self = typename ::luisa::compute::detail::dependent<S, I>::type;   \
      return ::luisa::compute::detail::StructExtensionProxy<Self>{             \
          {::luisa::compute::Expr<S>{_expression}}};                           \
    }                                                                          \
                                                                               \
  private:                                                                     \
    const ::luisa::compute::detail::Expression *_expression;                   \
    uint32_t _index;                                                           \
    Ref(const ::luisa::compute::detail::Expression *e, uint32_t)               \
        : _expression{e}, _index{0} LUISA_MAP(LUISA_STRUCT_INIT_MEMBER, S,     \
                                              __VA_ARGS__) {}                  \
                                                                               \
  public:                                                                      \
    LUISA_MAP(LUISA_STRUCT_REF_MEMBER, S, __VA_ARGS__)                         \
  };                                                                           \
  template <>                                                                  \
  struct luisa::compute::detail::StructExtension<S>                            \
      : ::luisa::compute::Expr<S>

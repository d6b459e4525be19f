//===- stmt.h - control flow of the DSL -------------------------*- C++ -*-===//
//
// C++ cannot overload `if` or `while`, so the DSL spells its statements with
// `$`-prefixed macros whose bodies are lambdas (hence the braces and the
// trailing semicolon):
//
//   $if (x > 0.f) { ... } $elif (x < 0.f) { ... } $else { ... };
//   $loop { ... $break; ... };
//   $while (i < n) { ... };
//   $for (i, 0, n) { ... };           // also (i, n) and (i, begin, end, step)
//   $for (i, range(0, n).unroll(4)) { ... };
//   $switch (tag) { $case (0) { ... }; $default { ... }; };
//   $break; $continue; $return(value);
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/dsl/expr.h"

#include <exception>
#include <utility>

namespace luisa::compute {

/// The bounds, step and unroll hint of a $for.
template <typename T>
struct ForRange {
  Expr<T> begin;
  Expr<T> end;
  Expr<T> step;
  int32_t unroll_hint = -1;

  /// Unroll by `factor`; without an argument, unroll completely.
  [[nodiscard]] ForRange unroll(int32_t factor = 0) const {
    ForRange r = *this;
    r.unroll_hint = factor;
    return r;
  }
};

namespace detail {

/// The type of a $for: that of its DSL bounds (host bounds adopt it), which
/// must agree.
template <typename B, typename E>
consteval auto range_type() {
  if constexpr (dsl_value<B> && dsl_value<E>) {
    static_assert(std::is_same_v<expr_value_t<B>, expr_value_t<E>>,
                  "the bounds of a $for must have the same type; cast one");
    return std::type_identity<expr_value_t<B>>{};
  } else if constexpr (dsl_value<E>) {
    return std::type_identity<expr_value_t<E>>{};
  } else {
    return std::type_identity<expr_value_t<B>>{};
  }
}
template <typename B, typename E>
using range_value_t = typename decltype(range_type<B, E>())::type;

template <typename T, typename S>
Expr<T> range_step(const S &step, SourceLocation location) {
  if constexpr (dsl_value<S>) {
    static_assert(std::is_same_v<expr_value_t<S>, T>,
                  "the step of a $for must have the type of its bounds");
    return Expr<T>{step.expression()};
  } else {
    if constexpr (std::is_signed_v<S> && std::is_unsigned_v<T>)
      if (step < 0)
        throw DslError(std::string(location.file_name()) + ":" +
                       std::to_string(location.line()) +
                       ": a negative step for an unsigned $for never ends "
                       "the way it reads; use signed bounds");
    if (step == 0)
      throw DslError(std::string(location.file_name()) + ":" +
                     std::to_string(location.line()) +
                     ": a $for with a zero step");
    return Expr<T>{static_cast<T>(step)};
  }
}

} // namespace detail

template <typename E>
  requires std::is_integral_v<expr_value_t<E>>
[[nodiscard]] auto range(const E &end) {
  using T = expr_value_t<E>;
  return ForRange<T>{Expr<T>{T(0)}, Expr<T>{detail::convert<T>(end)},
                     Expr<T>{T(1)}};
}

template <typename B, typename E>
  requires(std::is_integral_v<expr_value_t<B>> &&
           std::is_integral_v<expr_value_t<E>>)
[[nodiscard]] auto range(const B &begin, const E &end) {
  using T = detail::range_value_t<B, E>;
  return ForRange<T>{Expr<T>{detail::convert<T>(begin)},
                     Expr<T>{detail::convert<T>(end)}, Expr<T>{T(1)}};
}

template <typename B, typename E, typename S>
  requires(std::is_integral_v<expr_value_t<B>> &&
           std::is_integral_v<expr_value_t<E>> &&
           std::is_integral_v<expr_value_t<S>>)
[[nodiscard]] auto range(const B &begin, const E &end, const S &step,
                         SourceLocation location = SourceLocation::current()) {
  using T = detail::range_value_t<B, E>;
  return ForRange<T>{Expr<T>{detail::convert<T>(begin)},
                     Expr<T>{detail::convert<T>(end)},
                     detail::range_step<T>(step, location)};
}

namespace detail {

inline Expr<bool> to_condition(const Expr<bool> &condition) { return condition; }

/// Closes the else regions a `$elif` chain opened, when the chain's last
/// temporary dies at the end of the statement.
class IfChain {
public:
  IfChain(void *op, uint32_t open_regions) noexcept
      : _op{op}, _open{open_regions} {}
  IfChain(IfChain &&other) noexcept
      : _op{other._op}, _open{std::exchange(other._open, 0)} {}
  IfChain(const IfChain &) = delete;
  ~IfChain() noexcept(false) {
    // During unwinding the recording is abandoned; nothing to close.
    if (std::uncaught_exceptions() > 0)
      return;
    for (; _open > 0; --_open)
      builder()->region_exit();
  }

  template <typename Then>
  IfChain operator%(Then &&then) && {
    builder()->if_then(_op, std::forward<Then>(then));
    return std::move(*this);
  }
  template <typename Else>
  void operator/(Else &&otherwise) && {
    builder()->if_else(_op, std::forward<Else>(otherwise));
    IfChain closing = std::move(*this);
  }
  /// `$elif`: the next if goes in this one's else region.
  template <typename Condition>
  IfChain operator*(Condition &&condition) && {
    builder()->region_enter_else(_op);
    uint32_t open = std::exchange(_open, 0) + 1;
    Expr<bool> c = to_condition(condition.first());
    void *nested = builder()->if_begin(c.expression(), condition.second);
    return IfChain{nested, open};
  }

private:
  void *_op;
  uint32_t _open;
};

template <typename F>
struct ElifCondition {
  F first;
  SourceLocation second;
};
template <typename F>
ElifCondition(F, SourceLocation) -> ElifCondition<F>;

inline IfChain make_if(const Expr<bool> &condition, SourceLocation location) {
  return IfChain{builder()->if_begin(condition.expression(), location), 0};
}

struct LoopBuilder {
  SourceLocation location;
  template <typename Body>
  void operator%(Body &&body) && {
    builder()->loop(std::forward<Body>(body), location);
  }
};

template <typename Condition>
struct WhileBuilder {
  Condition condition;
  SourceLocation location;
  template <typename Body>
  void operator%(Body &&body) && {
    FunctionBuilder *b = builder();
    b->loop(
        [&] {
          Expr<bool> c = to_condition(condition());
          void *exit = b->if_begin((!c).expression(), location);
          b->if_then(exit, [&] { b->break_(location); });
          body();
        },
        location);
  }
};
template <typename C>
WhileBuilder(C, SourceLocation) -> WhileBuilder<C>;

template <typename T>
struct ForBuilder {
  ForRange<T> range;
  SourceLocation location;
  template <typename Body>
  void operator%(Body &&body) && {
    builder()->for_(
        range.begin.expression(), range.end.expression(),
        range.step.expression(), range.unroll_hint,
        [&](const Expression *i) { body(Expr<T>{i}); }, location);
  }
};

template <typename E>
auto make_for(SourceLocation location, const E &end) {
  auto r = luisa::compute::range(end);
  return ForBuilder<typename decltype(r.begin)::value_type>{r, location};
}
template <typename B, typename E>
auto make_for(SourceLocation location, const B &begin, const E &end) {
  auto r = luisa::compute::range(begin, end);
  return ForBuilder<typename decltype(r.begin)::value_type>{r, location};
}
template <typename B, typename E, typename S>
auto make_for(SourceLocation location, const B &begin, const E &end,
              const S &step) {
  auto r = luisa::compute::range(begin, end, step, location);
  return ForBuilder<typename decltype(r.begin)::value_type>{r, location};
}
template <typename T>
auto make_for(SourceLocation location, const ForRange<T> &r) {
  return ForBuilder<T>{r, location};
}

struct SwitchBuilder {
  SourceLocation location;
  template <typename Body>
  void operator%(Body &&body) && {
    body();
    builder()->switch_end();
  }
};

template <typename V>
  requires std::is_integral_v<expr_value_t<V>>
SwitchBuilder make_switch(const V &value, SourceLocation location) {
  builder()->switch_begin(extract_expression(value), location);
  return SwitchBuilder{location};
}

struct CaseBuilder {
  int64_t value;
  SourceLocation location;
  template <typename Body>
  void operator%(Body &&body) && {
    builder()->switch_case(value, std::forward<Body>(body), location);
  }
};

struct DefaultBuilder {
  SourceLocation location;
  template <typename Body>
  void operator%(Body &&body) && {
    builder()->switch_default(std::forward<Body>(body), location);
  }
};

inline void break_(SourceLocation location) { builder()->break_(location); }
inline void continue_(SourceLocation location) {
  builder()->continue_(location);
}
inline void return_(SourceLocation location) {
  builder()->return_(nullptr, location);
}
template <typename T>
  requires expr_like<T>
void return_(SourceLocation location, const T &value) {
  builder()->return_(extract_expression(value), location);
}

} // namespace detail
} // namespace luisa::compute

#define LUISA_DSL_HERE ::std::source_location::current()

#define $if(...)                                                               \
  ::luisa::compute::detail::make_if(                                          \
      ::luisa::compute::detail::to_condition(__VA_ARGS__), LUISA_DSL_HERE) %   \
      [&]() -> void
#define $elif(...)                                                             \
  *::luisa::compute::detail::ElifCondition{[&] { return (__VA_ARGS__); },     \
                                           LUISA_DSL_HERE} %                   \
      [&]() -> void
#define $else / [&]() -> void
#define $loop ::luisa::compute::detail::LoopBuilder{LUISA_DSL_HERE} % [&]() -> void
#define $while(...)                                                            \
  ::luisa::compute::detail::WhileBuilder{[&] { return (__VA_ARGS__); },       \
                                         LUISA_DSL_HERE} %                     \
      [&]() -> void
#define $for(x, ...)                                                           \
  ::luisa::compute::detail::make_for(LUISA_DSL_HERE, __VA_ARGS__) %            \
      [&](auto x) -> void
#define $switch(...)                                                           \
  ::luisa::compute::detail::make_switch(__VA_ARGS__, LUISA_DSL_HERE) %         \
      [&]() -> void
#define $case(...)                                                             \
  ::luisa::compute::detail::CaseBuilder{(__VA_ARGS__), LUISA_DSL_HERE} %       \
      [&]() -> void
#define $default ::luisa::compute::detail::DefaultBuilder{LUISA_DSL_HERE} % [&]() -> void
#define $break ::luisa::compute::detail::break_(LUISA_DSL_HERE)
#define $continue ::luisa::compute::detail::continue_(LUISA_DSL_HERE)
#define $return(...) ::luisa::compute::detail::return_(LUISA_DSL_HERE __VA_OPT__(, ) __VA_ARGS__)

//===- func.h - kernels and callables ---------------------------*- C++ -*-===//
//
// Kernel1D/2D/3D and Callable are constructed from C++ functions (usually
// lambdas) whose parameters are DSL values; constructing one records the
// function. Their template arguments are deduced from the lambda:
//
//   Callable to_srgb = [](Float3 x) { ... return x; };   // Callable<float3(float3)>
//   Kernel2D fill = [&](Float k) { ... };                 // Kernel2D<void(float)>
//
// Parameters: Var<T> is a by-value parameter the body may modify (a local
// copy), Expr<T> a read-only one, Var<T>& a by-reference parameter of a
// callable. Plain C++ functions called inside a body are not recorded as
// functions: they inline into it (a meta-stage).
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/dsl/expr.h"
#include "luisa/runtime/rhi/device_interface.h"

#include <memory>
#include <string_view>
#include <utility>

namespace luisa::compute {

template <size_t N, typename... Args>
class Shader;

namespace detail {

/// How a lambda parameter type P maps to a kernel or callable parameter.
template <typename P>
struct parameter_traits {
  static_assert(sizeof(P) == 0,
                "kernel and callable parameters must be Var<T>, Expr<T> or "
                "(for callables) Var<T>&");
};
template <typename T>
struct parameter_traits<Var<T>> {
  using value = T;
  using signature = T;
  static constexpr bool by_reference = false;
};
template <typename T>
struct parameter_traits<const Var<T> &> : parameter_traits<Var<T>> {};
template <typename T>
struct parameter_traits<Expr<T>> : parameter_traits<Var<T>> {};
template <typename T>
struct parameter_traits<const Expr<T> &> : parameter_traits<Var<T>> {};
template <typename T>
struct parameter_traits<const Expr<T>> : parameter_traits<Var<T>> {};
template <typename T>
struct parameter_traits<Var<T> &> {
  using value = T;
  using signature = T &;
  static constexpr bool by_reference = true;
};

/// Makes the object a lambda parameter of type P is initialized from.
template <typename P>
struct ArgumentHolder {
  // A read-only parameter: the argument itself.
  Expr<typename parameter_traits<P>::value> value;
  ArgumentHolder(const Expression *e, SourceLocation) : value{e} {}
  Expr<typename parameter_traits<P>::value> get() const { return value; }
};
template <typename T>
struct ArgumentHolder<Var<T>> {
  // A by-value Var parameter: a new variable holding the argument, made
  // where the function is defined and handed over without another copy.
  const Expression *argument;
  SourceLocation location;
  ArgumentHolder(const Expression *e, SourceLocation loc)
      : argument{e}, location{loc} {}
  Var<T> get() const { return Var<T>(Expr<T>{argument}, location); }
};
template <typename T>
struct ArgumentHolder<const Var<T> &> : ArgumentHolder<Var<T>> {
  using ArgumentHolder<Var<T>>::ArgumentHolder;
};
template <typename T>
struct ArgumentHolder<Var<T> &> {
  Var<T> variable;
  ArgumentHolder(const Expression *e, SourceLocation)
      : variable{Var<T>::alias(e)} {}
  Var<T> &get() { return variable; }
};

template <typename F>
struct function_traits : function_traits<decltype(&std::remove_cvref_t<F>::operator())> {};
template <typename R, typename... P>
struct function_traits<R (*)(P...)> {
  using result = R;
  using parameters = std::tuple<P...>;
};
template <typename R, typename... P>
struct function_traits<R(P...)> : function_traits<R (*)(P...)> {};
template <typename C, typename R, typename... P>
struct function_traits<R (C::*)(P...) const> : function_traits<R (*)(P...)> {};
template <typename C, typename R, typename... P>
struct function_traits<R (C::*)(P...)> : function_traits<R (*)(P...)> {};

template <typename R>
struct return_value {
  using type = expr_value_t<R>;
};
template <>
struct return_value<void> {
  using type = void;
};

template <typename F>
struct dsl_signature;
template <typename F>
  requires requires { typename function_traits<F>::parameters; }
struct dsl_signature<F> {
  template <typename Tuple>
  struct make;
  template <typename... P>
  struct make<std::tuple<P...>> {
    using type = typename return_value<typename function_traits<F>::result>::type(
        typename parameter_traits<P>::signature...);
  };
  using type = typename make<typename function_traits<F>::parameters>::type;
};
template <typename F>
using dsl_signature_t = typename dsl_signature<F>::type;

template <typename Def, typename... H>
decltype(auto) invoke_with(Def &def, H &&...holders) {
  return def(holders.get()...);
}

/// Records a kernel or callable whose body is `def`, called with arguments
/// of the lambda's own parameter types.
template <typename Ret, typename... P, typename Def>
std::shared_ptr<const FunctionDefinition>
record(FunctionBuilder::Kind kind, std::string_view name, uint32_t dimension,
       Def &def, SourceLocation location) {
  const FunctionBuilder::Parameter parameters[] = {
      {Type::of<typename parameter_traits<P>::value>(),
       parameter_traits<P>::by_reference}...,
      {nullptr, false}};
  const Type *return_type = nullptr;
  if constexpr (!std::is_void_v<Ret>)
    return_type = Type::of<Ret>();
  return FunctionBuilder::define(
      kind, name, dimension, std::span{parameters, sizeof...(P)}, return_type,
      location, [&](std::span<const Expression *const> args) {
        [&]<size_t... I>(std::index_sequence<I...>) {
          if constexpr (std::is_void_v<Ret>) {
            invoke_with(def, ArgumentHolder<P>{args[I], location}...);
          } else {
            using Result =
                decltype(invoke_with(def, ArgumentHolder<P>{args[I], location}...));
            if constexpr (std::is_void_v<Result>) {
              // The body returns through $return.
              invoke_with(def, ArgumentHolder<P>{args[I], location}...);
            } else {
              auto result = invoke_with(def, ArgumentHolder<P>{args[I], location}...);
              Expr<Ret> value = result;
              // The return statement is the last one the body recorded.
              FunctionBuilder *b = builder();
              b->return_(value.expression(), b->last_location());
            }
          }
        }(std::index_sequence_for<P...>{});
      });
}

template <typename Def, typename Tuple>
struct recorder;
template <typename Def, typename... P>
struct recorder<Def, std::tuple<P...>> {
  template <typename Ret>
  static auto run(FunctionBuilder::Kind kind, std::string_view name,
                  uint32_t dimension, Def &def, SourceLocation location) {
    return record<Ret, P...>(kind, name, dimension, def, location);
  }
};

/// By-value arguments are Expr<T>; by-reference ones must be variables.
template <typename T>
struct call_argument {
  using type = Expr<T>;
};
template <typename T>
struct call_argument<T &> {
  using type = const Ref<T> &;
};

} // namespace detail

/// A function callable from kernels and other callables.
template <typename Signature>
class Callable;

template <typename Ret, typename... Args>
class Callable<Ret(Args...)> {
public:
  /// An empty callable, to be assigned later; calling it is an error.
  Callable() = default;

  template <typename Def>
    requires(!std::is_same_v<std::remove_cvref_t<Def>, Callable>)
  Callable(Def &&def, SourceLocation location = SourceLocation::current())
      : Callable({}, std::forward<Def>(def), location) {}

  template <typename Def>
  Callable(std::string_view name, Def &&def,
           SourceLocation location = SourceLocation::current()) {
    using Parameters = typename detail::function_traits<Def>::parameters;
    _definition = detail::recorder<std::remove_reference_t<Def>, Parameters>::
        template run<Ret>(detail::FunctionBuilder::Kind::CALLABLE,
                          name.empty() ? std::string_view{"callable"} : name, 0,
                          def, location);
  }

  /// Records a call.
  auto operator()(typename detail::call_argument<Args>::type... args,
                  SourceLocation location = SourceLocation::current()) const {
    if (_definition == nullptr)
      throw DslError(std::string(location.file_name()) + ":" +
                     std::to_string(location.line()) +
                     ": calling a callable that has no definition yet "
                     "(recursion is not supported)");
    const detail::Expression *arguments[] = {args.expression()..., nullptr};
    detail::FunctionBuilder *b = detail::builder();
    const Type *type = nullptr;
    if constexpr (!std::is_void_v<Ret>)
      type = Type::of<Ret>();
    const detail::Expression *result =
        b->call(type, _definition, std::span{arguments, sizeof...(Args)});
    b->mark(location);
    if constexpr (!std::is_void_v<Ret>)
      return Expr<Ret>{result};
  }

  [[nodiscard]] const std::shared_ptr<const detail::FunctionDefinition> &
  function() const noexcept {
    return _definition;
  }
  /// The recorded IR, optionally with the DSL source locations.
  [[nodiscard]] std::string dump(bool locations = false) const {
    return detail::to_string(*_definition, locations);
  }

private:
  std::shared_ptr<const detail::FunctionDefinition> _definition;
};

template <typename Def>
Callable(Def &&) -> Callable<detail::dsl_signature_t<Def>>;
template <typename Def>
Callable(std::string_view, Def &&) -> Callable<detail::dsl_signature_t<Def>>;

namespace detail {

template <uint32_t Dimension, typename Signature>
class KernelBase;

template <uint32_t Dimension, typename... Args>
class KernelBase<Dimension, void(Args...)> {
  static_assert(((!std::is_reference_v<Args>) && ...),
                "kernel parameters are passed by value");

public:
  /// What Device::compile makes of this kernel.
  using shader_type = Shader<Dimension, Args...>;

  template <typename Def>
    requires(!std::is_base_of_v<KernelBase, std::remove_cvref_t<Def>>)
  KernelBase(Def &&def, SourceLocation location = SourceLocation::current())
      : KernelBase({}, std::forward<Def>(def), location) {}

  template <typename Def>
  KernelBase(std::string_view name, Def &&def,
             SourceLocation location = SourceLocation::current()) {
    using Parameters = typename function_traits<Def>::parameters;
    _definition = recorder<std::remove_reference_t<Def>, Parameters>::
        template run<void>(FunctionBuilder::Kind::KERNEL,
                           name.empty() ? std::string_view{"kernel"} : name,
                           Dimension, def, location);
  }

  /// Kernels are dispatched through a stream, never called.
  template <typename... A>
  void operator()(A &&...) const = delete;

  [[nodiscard]] const std::shared_ptr<const FunctionDefinition> &
  function() const noexcept {
    return _definition;
  }
  [[nodiscard]] std::string dump(bool locations = false) const {
    return to_string(*_definition, locations);
  }
  /// The kernel's IR for a backend.
  [[nodiscard]] ShaderModule shader_module() const {
    return ShaderModule{std::string(name_of(*_definition)), Dimension,
                        to_bytecode(*_definition), captures_of(*_definition)};
  }

private:
  std::shared_ptr<const FunctionDefinition> _definition;
};

} // namespace detail

#define LUISA_DSL_KERNEL(N)                                                    \
  template <typename Signature>                                                \
  class Kernel##N##D : public detail::KernelBase<N, Signature> {               \
  public:                                                                      \
    using detail::KernelBase<N, Signature>::KernelBase;                        \
  };                                                                           \
  template <typename Def>                                                      \
  Kernel##N##D(Def &&) -> Kernel##N##D<detail::dsl_signature_t<Def>>;          \
  template <typename Def>                                                      \
  Kernel##N##D(std::string_view, Def &&)                                       \
      -> Kernel##N##D<detail::dsl_signature_t<Def>>;
LUISA_DSL_KERNEL(1)
LUISA_DSL_KERNEL(2)
LUISA_DSL_KERNEL(3)
#undef LUISA_DSL_KERNEL

} // namespace luisa::compute

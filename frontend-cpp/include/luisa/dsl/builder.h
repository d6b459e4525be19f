//===- builder.h - the recording API behind the DSL -------------*- C++ -*-===//
//
// FunctionBuilder records kernels and callables into the luisa dialect. This
// header is deliberately free of MLIR: expressions are opaque handles and the
// implementation (src/function_builder.cpp) is the only place that sees the
// IR. User code normally never touches it; Var<T>, Expr<T>, the statement
// macros and Kernel/Callable drive it.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/core/type.h"
#include "luisa/runtime/rhi/device_interface.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <source_location>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

namespace luisa::compute {

/// A DSL program error found while recording, e.g. `$break` outside a loop.
/// The message starts with the file:line of the offending statement.
class DslError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

using SourceLocation = std::source_location;

namespace detail {

/// An expression of the function being recorded: an SSA value, or the
/// address of a variable (an lvalue). Opaque outside the recorder.
class Expression;

/// A recorded kernel or callable together with the callables it calls.
class FunctionDefinition;

enum class UnaryOp : uint8_t { PLUS, MINUS, NOT, BIT_NOT };

enum class BinaryOp : uint8_t {
  ADD,
  SUB,
  MUL,
  DIV,
  MOD,
  BIT_AND,
  BIT_OR,
  BIT_XOR,
  SHL,
  SHR,
  AND,
  OR,
  LESS,
  GREATER,
  LESS_EQUAL,
  GREATER_EQUAL,
  EQUAL,
  NOT_EQUAL,
};

/// The built-in functions, each documented in docs/dsl.md.
enum class CallOp : uint16_t {
  // Thread queries.
  DISPATCH_ID,
  THREAD_ID,
  BLOCK_ID,
  DISPATCH_SIZE,
  BLOCK_SIZE,
  // Element-wise math.
  ABS,
  MIN,
  MAX,
  CLAMP,
  SATURATE,
  LERP,
  FMA,
  SIN,
  COS,
  TAN,
  ASIN,
  ACOS,
  ATAN,
  ATAN2,
  SINH,
  COSH,
  TANH,
  ASINH,
  ACOSH,
  ATANH,
  EXP,
  EXP2,
  EXP10,
  LOG,
  LOG2,
  LOG10,
  POW,
  SQRT,
  RSQRT,
  CBRT,
  FLOOR,
  CEIL,
  ROUND,
  TRUNC,
  FRACT,
  COPYSIGN,
  ISNAN,
  ISINF,
  SELECT,
  POPCOUNT,
  CLZ,
  CTZ,
  // Vectors and geometry.
  ANY,
  ALL,
  DOT,
  CROSS,
  LENGTH,
  LENGTH_SQUARED,
  NORMALIZE,
  DISTANCE,
  REFLECT,
  FACEFORWARD,
  REDUCE_SUM,
  REDUCE_PRODUCT,
  REDUCE_MIN,
  REDUCE_MAX,
  // Matrices.
  MATRIX_MULTIPLY,
  TRANSPOSE,
  DETERMINANT,
  INVERSE,
  // Resources: (buffer, index[, value...]) and (image, coordinate[, texel]).
  BUFFER_READ,
  BUFFER_WRITE,
  BUFFER_SIZE,
  ATOMIC_EXCHANGE,
  ATOMIC_COMPARE_EXCHANGE,
  ATOMIC_FETCH_ADD,
  ATOMIC_FETCH_SUB,
  ATOMIC_FETCH_AND,
  ATOMIC_FETCH_OR,
  ATOMIC_FETCH_XOR,
  ATOMIC_FETCH_MIN,
  ATOMIC_FETCH_MAX,
  IMAGE_READ,
  IMAGE_WRITE,
  IMAGE_SIZE,
  // Ray queries: (accel, origin, direction, t_min, t_max, mask) and
  // (accel, instance).
  TRACE_CLOSEST,
  TRACE_ANY,
  INSTANCE_TRANSFORM,
  // Bindless arrays: (heap, slot, index) for buffer reads (the result type
  // is the element's); (heap, slot, coordinate[, level]) for texture reads
  // and samples; (heap, slot[, level]) for texture sizes.
  BINDLESS_BUFFER_READ,
  BINDLESS_READ,
  BINDLESS_SAMPLE,
  BINDLESS_SIZE,
  // Hints and synchronization.
  ASSUME,
  UNREACHABLE,
  BARRIER,
};

class FunctionBuilder {
public:
  enum class Kind : uint8_t { KERNEL, CALLABLE };

  struct Parameter {
    const Type *type;
    bool by_reference;
  };

  /// The builder recording on this thread. Throws DslError when no kernel
  /// or callable is being recorded.
  [[nodiscard]] static FunctionBuilder *current();
  /// Like current(), but null when nothing is being recorded.
  [[nodiscard]] static FunctionBuilder *current_or_null() noexcept;

  /// Records a kernel or callable: opens a function with the given
  /// parameters, runs `body` (which receives the argument expressions) with
  /// this builder current, closes and verifies the function. Nesting is
  /// allowed: a callable may be recorded while a kernel is being recorded.
  static std::shared_ptr<const FunctionDefinition>
  define(Kind kind, std::string_view name, uint32_t dimension,
         std::span<const Parameter> parameters, const Type *return_type,
         SourceLocation location,
         const std::function<void(std::span<const Expression *const>)> &body);

  // ---- Expressions -----------------------------------------------------

  /// A constant. `data` holds the host representation of a value of `type`
  /// (scalar, vector or matrix) with the layout of docs/ir.md.
  const Expression *literal(const Type *type, const void *data);
  /// A new local variable, zero-initialized or initialized to `init`, or
  /// (without `init`) left undefined until written when `uninitialized`.
  const Expression *local(const Type *type, const Expression *init,
                          bool uninitialized = false);
  /// Block-shared memory of `type` (kernels only), declared at the top of
  /// the kernel body wherever the DSL declares it; its content starts
  /// undefined.
  const Expression *shared(const Type *type);
  /// The current value of an expression (a load of an lvalue, which later
  /// stores do not change).
  const Expression *load(const Expression *expression);
  const Expression *unary(const Type *type, UnaryOp op,
                          const Expression *operand);
  /// Operands must have the result's type, except that a scalar operand of
  /// a vector operation is broadcast, and comparisons produce bools.
  const Expression *binary(const Type *type, BinaryOp op, const Expression *lhs,
                           const Expression *rhs);
  /// Member `index` of a struct, element of an array, column of a matrix or
  /// component of a vector; an lvalue when `base` is one.
  const Expression *member(const Type *type, const Expression *base,
                           uint32_t index);
  /// Element at a run-time index; an lvalue when `base` is one.
  const Expression *access(const Type *type, const Expression *base,
                           const Expression *index);
  const Expression *swizzle(const Type *type, const Expression *base,
                            std::span<const uint32_t> components);
  /// A value conversion, as static_cast does on the host.
  const Expression *cast(const Type *type, const Expression *operand);
  /// Reinterprets the bits of a value of the same size.
  const Expression *bitcast(const Type *type, const Expression *operand);
  /// Builds a vector, matrix, array or struct from its parts.
  const Expression *make(const Type *type,
                         std::span<const Expression *const> parts);
  /// Calls a built-in; `type` is null for built-ins without a result.
  const Expression *call(const Type *type, CallOp op,
                         std::span<const Expression *const> arguments);
  /// The element count of the buffer in a bindless slot, viewed as
  /// elements of `element` (`luisa.bindless_buffer_size`).
  const Expression *bindless_buffer_size(const Type *element, const Expression *heap,
                                         const Expression *slot);
  /// Calls a recorded callable returning `type` (null for void).
  const Expression *call(const Type *type,
                         const std::shared_ptr<const FunctionDefinition> &callee,
                         std::span<const Expression *const> arguments);
  /// Stores `value` into the lvalue `target`.
  void assign(const Expression *target, const Expression *value);
  /// A runtime resource (of the resource `type`) used without being a
  /// parameter: a hidden parameter after the declared ones, which every
  /// dispatch binds (kernels) or every call passes (callables: the caller
  /// captures it in turn). The same view captured twice is one parameter.
  const Expression *capture(const Type *type, const CapturedResource &resource,
                            SourceLocation location);


  // ---- Statements ------------------------------------------------------
  //
  // Statements take the location of the DSL statement that makes them (the
  // control-flow macros pass their own); bodies run with the insertion point
  // inside the new region. Anything recorded after a break, continue or
  // return in the same region is unreachable and dropped.

  /// Opens `if (condition)`; returns the op for if_then/if_else.
  void *if_begin(const Expression *condition, SourceLocation location);
  void if_then(void *if_op, const std::function<void()> &body);
  void if_else(void *if_op, const std::function<void()> &body);
  /// Moves the insertion point into the else region of an if, for a
  /// `$elif` whose parts arrive one operator at a time; region_exit()
  /// closes it and returns to where the if is.
  void region_enter_else(void *if_op);
  void region_exit();
  void loop(const std::function<void()> &body, SourceLocation location);
  /// A counted loop over an integer type; `body` receives the induction
  /// variable. `unroll` is -1 (no hint), 0 (unroll fully) or a factor.
  void for_(const Expression *begin, const Expression *end,
            const Expression *step, int32_t unroll,
            const std::function<void(const Expression *)> &body,
            SourceLocation location);
  /// `$switch (value) { $case (1) {...}; $default {...}; };`: the body of
  /// the switch may hold only cases and a default, each recorded into the
  /// innermost open switch.
  void switch_begin(const Expression *value, SourceLocation location);
  void switch_case(int64_t value, const std::function<void()> &body,
                   SourceLocation location);
  void switch_default(const std::function<void()> &body,
                      SourceLocation location);
  /// Closes the innermost switch; tagged with `interface` when it is a
  /// polymorphic dispatch.
  void switch_end(std::string_view interface = {});
  void break_(SourceLocation location);
  void continue_(SourceLocation location);
  /// Returns from the function; `value` is null in kernels and void
  /// callables.
  void return_(const Expression *value, SourceLocation location);
  /// Between these, $break and $continue cannot reach enclosing loops or
  /// switches (a Polymorphic dispatch, which may or may not be a switch).
  void begin_opaque_scope(std::string_view what);
  void end_opaque_scope();

  // ---- Source locations ------------------------------------------------

  /// Gives `location` to every op recorded since the previous call, which
  /// together make up the statement at `location`.
  void mark(SourceLocation location);

  /// The location of the most recent statement.
  [[nodiscard]] SourceLocation last_location() const noexcept;
  [[nodiscard]] Kind kind() const noexcept;
  [[nodiscard]] std::string_view name() const noexcept;

  FunctionBuilder(const FunctionBuilder &) = delete;
  FunctionBuilder &operator=(const FunctionBuilder &) = delete;
  ~FunctionBuilder();

private:
  struct Impl;
  explicit FunctionBuilder(std::unique_ptr<Impl> impl) noexcept;
  std::unique_ptr<Impl> _impl;
};

/// The IR of a recorded function (and the callables it calls) as text.
std::string to_string(const FunctionDefinition &definition,
                      bool with_locations = false);
/// The IR of a recorded function as MLIR bytecode, with debug locations:
/// what a backend compiles.
std::string to_bytecode(const FunctionDefinition &definition);
/// The symbol name of a recorded function.
std::string_view name_of(const FunctionDefinition &definition) noexcept;
/// True when the function is a kernel.
bool is_kernel(const FunctionDefinition &definition) noexcept;
/// The resources the function captures, in the order of their hidden
/// parameters.
std::vector<CapturedResource> captures_of(const FunctionDefinition &definition);

} // namespace detail
} // namespace luisa::compute

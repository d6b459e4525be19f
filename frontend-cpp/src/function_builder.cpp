//===- function_builder.cpp - recording the DSL into the luisa dialect ----===//
//
// The only translation unit of the DSL that sees MLIR. Every DSL expression
// becomes ops of the luisa, arith, math or vector dialect in the module of
// the function being recorded; statements become structured luisa ops.
//
//===----------------------------------------------------------------------===//

#include "luisa/dsl/builder.h"

#include "luisa/ir/LuisaOps.h"
#include "luisa/ir/ModuleIO.h"

#include "mlir/IR/Builders.h"
#include "mlir/IR/BuiltinOps.h"
#include "mlir/IR/Diagnostics.h"
#include "mlir/IR/MLIRContext.h"
#include "mlir/IR/SymbolTable.h"
#include "mlir/IR/Verifier.h"
#include "mlir/Interfaces/SideEffectInterfaces.h"
#include "llvm/Support/raw_ostream.h"

#include <atomic>
#include <cstring>
#include <deque>

namespace ir = luisa::ir;

namespace luisa::compute::detail {

/// What a handle names. Handles are not pointers to these: a handle is the
/// recording's serial number and the expression's index, so a handle of a
/// finished recording can be recognised without touching freed memory and
/// can never alias an expression of a later one.
class Expression {
public:
  mlir::Value value; // the value, or the address of an lvalue
  const Type *type;
  bool lvalue;
};

class FunctionDefinition {
public:
  std::string name;
  FunctionBuilder::Kind kind;
  /// The function and, after it, every callable it reaches.
  mlir::OwningOpRef<mlir::ModuleOp> module;
  /// The resources it captures, with their DSL types, in the order of the
  /// hidden parameters that follow the declared ones.
  std::vector<std::pair<const Type *, CapturedResource>> captures;
};

namespace {

mlir::MLIRContext &dsl_context() {
  // Shared by every recording thread; MLIRContext uniques types and
  // attributes under its own locks. Never destroyed: definitions keep
  // modules alive until the end of the program.
  static mlir::MLIRContext *context = [] {
    mlir::DialectRegistry registry;
    ir::registerLuisaDialects(registry);
    auto *ctx = new mlir::MLIRContext(registry);
    ctx->loadAllAvailableDialects();
    return ctx;
  }();
  return *context;
}

std::string format_location(SourceLocation location) {
  return std::string(location.file_name()) + ":" +
         std::to_string(location.line());
}

[[noreturn]] void fail(SourceLocation location, const std::string &message) {
  throw DslError(format_location(location) + ": " + message);
}

mlir::Location to_mlir(mlir::MLIRContext *context, SourceLocation location) {
  return mlir::FileLineColLoc::get(context, location.file_name(),
                                   location.line(), location.column());
}

mlir::Type to_mlir(mlir::MLIRContext *context, const Type *type) {
  mlir::Builder b(context);
  using Tag = Type::Tag;
  switch (type->tag()) {
  case Tag::BOOL:
    return b.getI1Type();
  case Tag::INT8:
  case Tag::UINT8:
    return b.getI8Type();
  case Tag::INT16:
  case Tag::UINT16:
    return b.getI16Type();
  case Tag::INT32:
  case Tag::UINT32:
    return b.getI32Type();
  case Tag::INT64:
  case Tag::UINT64:
    return b.getI64Type();
  case Tag::FLOAT16:
    return b.getF16Type();
  case Tag::FLOAT32:
    return b.getF32Type();
  case Tag::FLOAT64:
    return b.getF64Type();
  case Tag::VECTOR:
    return mlir::VectorType::get({static_cast<int64_t>(type->dimension())},
                                 to_mlir(context, type->element()));
  case Tag::MATRIX:
    return ir::MatrixType::get(context, type->dimension(), b.getF32Type());
  case Tag::ARRAY:
    return ir::ArrayType::get(context, to_mlir(context, type->element()),
                              type->dimension());
  case Tag::STRUCTURE: {
    llvm::SmallVector<mlir::Type> members;
    for (const Type *member : type->members())
      members.push_back(to_mlir(context, member));
    return ir::StructType::get(context, type->name(), members,
                               type->explicit_alignment());
  }
  case Tag::BUFFER:
    return ir::BufferType::get(context, to_mlir(context, type->element()));
  case Tag::IMAGE:
  case Tag::VOLUME: {
    ir::PixelKind kind = type->element()->tag() == Tag::FLOAT32
                             ? ir::PixelKind::Float
                             : (type->element()->tag() == Tag::INT32
                                    ? ir::PixelKind::Int
                                    : ir::PixelKind::UInt);
    if (type->tag() == Tag::IMAGE)
      return ir::ImageType::get(context, kind);
    return ir::VolumeType::get(context, kind);
  }
  case Tag::BINDLESS_ARRAY:
    return ir::BindlessType::get(context);
  case Tag::ACCEL:
    return ir::AccelType::get(context);
  }
  return {};
}

/// What kind of statement encloses the insertion point; break and continue
/// look for the innermost loop or switch.
enum class Scope : uint8_t { IF, LOOP, SWITCH, OPAQUE };

struct SwitchState {
  const Expression *value;
  mlir::OpBuilder::InsertPoint insertion;
  mlir::Location location;
  std::vector<int64_t> cases;
  std::vector<std::unique_ptr<mlir::Region>> case_regions;
  std::unique_ptr<mlir::Region> default_region;
  std::unique_ptr<mlir::Block> body; // must stay empty: code goes in cases
};

thread_local std::vector<FunctionBuilder *> builder_stack;
std::atomic<uint64_t> function_counter{0};
std::atomic<uint32_t> recording_serial{1};

} // namespace

struct FunctionBuilder::Impl {
  Kind kind;
  std::string name;
  const Type *return_type;
  mlir::MLIRContext *context;
  mlir::OwningOpRef<mlir::ModuleOp> module;
  mlir::Operation *function = nullptr;
  mlir::OpBuilder builder;
  mlir::Location function_location;
  uint32_t serial = recording_serial.fetch_add(1);
  std::deque<Expression> expressions;
  std::vector<mlir::Operation *> pending;
  std::vector<Scope> scopes;
  std::vector<std::unique_ptr<mlir::Block>> dead_blocks;
  std::vector<std::unique_ptr<SwitchState>> switches;
  std::vector<std::shared_ptr<const FunctionDefinition>> callees;
  struct Capture {
    const Type *type;
    CapturedResource resource;
    const Expression *expression;
  };
  std::vector<Capture> captures;
  struct OpenRegion {
    mlir::OpBuilder::InsertPoint saved;
    mlir::Block *block;
    bool has_scope;
  };
  std::vector<OpenRegion> open_regions;
  SourceLocation last_location;

  /// After a DslError the recording is abandoned with detached blocks still
  /// around; cut their links to the module before anything is destroyed.
  ~Impl() {
    for (auto &block : dead_blocks)
      block->dropAllReferences();
    for (auto &state : switches) {
      state->body->dropAllReferences();
      for (auto &region : state->case_regions)
        region->dropAllReferences();
      if (state->default_region)
        state->default_region->dropAllReferences();
    }
    if (module)
      module->getBodyRegion().dropAllReferences();
  }

  Impl(Kind kind, std::string name, const Type *return_type,
       SourceLocation location)
      : kind(kind), name(std::move(name)), return_type(return_type),
        context(&dsl_context()), builder(context),
        function_location(to_mlir(context, location)),
        last_location(location) {
    module = mlir::ModuleOp::create(function_location);
  }

  // -- Op creation ---------------------------------------------------------

  /// Code after a terminator in the same block can never run; it is
  /// recorded into a detached block and dropped when the function closes.
  void prepare_insertion() {
    mlir::Block *block = builder.getInsertionBlock();
    if (!block->empty() &&
        block->back().hasTrait<mlir::OpTrait::IsTerminator>()) {
      dead_blocks.push_back(std::make_unique<mlir::Block>());
      builder.setInsertionPointToEnd(dead_blocks.back().get());
    }
  }

  template <typename Op, typename... Args>
  Op create(Args &&...args) {
    prepare_insertion();
    Op op = builder.create<Op>(function_location, std::forward<Args>(args)...);
    pending.push_back(op.getOperation());
    return op;
  }

  const Expression *make_expression(mlir::Value value, const Type *type,
                                    bool lvalue) {
    uint64_t index = expressions.size();
    if (index > UINT32_MAX)
      fail(last_location, "@" + name + " has more than 2^32 expressions");
    expressions.push_back(Expression{value, type, lvalue});
    return reinterpret_cast<const Expression *>(
        (static_cast<uintptr_t>(serial) << 32) | static_cast<uintptr_t>(index));
  }

  /// What `handle` names, after checking that it is an expression of this
  /// recording.
  const Expression &resolve(const Expression *handle) {
    if (handle == nullptr)
      fail(last_location, "a null expression was recorded");
    auto bits = reinterpret_cast<uintptr_t>(handle);
    uint64_t index = bits & 0xffffffffu;
    if ((bits >> 32) != serial || index >= expressions.size())
      fail(last_location,
           "a value of another kernel or callable is used in @" + name +
               "; pass it as an argument instead of capturing it");
    return expressions[index];
  }

  /// The value of an expression, loading it when it is an lvalue.
  mlir::Value read(const Expression *handle) {
    const Expression &e = resolve(handle);
    if (!e.lvalue)
      return e.value;
    return create<ir::LoadOp>(e.value).getResult();
  }

  mlir::Type mlir_type(const Type *type) { return to_mlir(context, type); }

  // -- Structured regions --------------------------------------------------

  /// Removes the yields the structured ops' builders put in their regions:
  /// recording appends to the block, and the region is closed later.
  void clear_terminator(mlir::Region &region) {
    mlir::Block &block = region.front();
    if (!block.empty() && mlir::isa<ir::YieldOp>(block.back()))
      erase(&block.back());
  }

  void enter_region(mlir::Region &region, std::optional<Scope> scope) {
    // The op's builder ended the region with a yield; recording appends to
    // the block and exit_region() closes it again.
    clear_terminator(region);
    open_regions.push_back(
        {builder.saveInsertionPoint(), &region.front(), scope.has_value()});
    builder.setInsertionPointToEnd(&region.front());
    if (scope)
      scopes.push_back(*scope);
  }

  /// Closes the innermost open region with its implicit yield and returns
  /// to where the op that owns it is.
  void exit_region() {
    OpenRegion region = open_regions.back();
    open_regions.pop_back();
    if (region.has_scope)
      scopes.pop_back();
    mlir::Block *block = region.block;
    if (block->empty() ||
        !block->back().hasTrait<mlir::OpTrait::IsTerminator>()) {
      builder.setInsertionPointToEnd(block);
      builder.create<ir::YieldOp>(to_mlir(context, last_location));
    }
    builder.restoreInsertionPoint(region.saved);
  }

  /// Records `body` into `region`. An exception abandons the whole
  /// recording, so the region need not be closed on that path.
  void with_region(mlir::Region &region, std::optional<Scope> scope,
                   const std::function<void()> &body) {
    enter_region(region, scope);
    body();
    exit_region();
  }

  SwitchState &innermost_switch(SourceLocation location, const char *what) {
    if (switches.empty() ||
        builder.getInsertionBlock() != switches.back()->body.get())
      fail(location, std::string(what) + " must be directly inside a $switch");
    return *switches.back();
  }

  void mark(SourceLocation location) {
    mlir::Location loc = to_mlir(context, location);
    for (mlir::Operation *op : pending)
      op->setLoc(loc);
    pending.clear();
    last_location = location;
  }

  /// Erases an op that is still waiting for its location.
  void erase(mlir::Operation *op) {
    op->walk([&](mlir::Operation *nested) {
      auto it = std::find(pending.begin(), pending.end(), nested);
      if (it != pending.end())
        pending.erase(it);
    });
    op->erase();
  }

  /// Whether a loop or switch of `kinds` encloses the insertion point
  /// without an opaque scope in between.
  bool inside(std::initializer_list<Scope> kinds) const {
    for (Scope s : llvm::reverse(scopes)) {
      if (s == Scope::OPAQUE)
        return false;
      for (Scope k : kinds)
        if (s == k)
          return true;
    }
    return false;
  }

  std::vector<std::string> opaque_names;

  // -- Closing ---------------------------------------------------------------

  std::shared_ptr<const FunctionDefinition> finish() {
    mlir::Block &entry = function->getRegion(0).front();
    if (entry.empty() ||
        !entry.back().hasTrait<mlir::OpTrait::IsTerminator>()) {
      mark(last_location);
      builder.setInsertionPointToEnd(&entry);
      mlir::Location end = to_mlir(context, last_location);
      if (kind == Kind::KERNEL || return_type == nullptr)
        builder.create<ir::ReturnOp>(end);
      else
        // Falling off the end of a callable that returns a value.
        builder.create<ir::UnreachableOp>(end, mlir::StringAttr());
    }
    pending.clear();
    drop_dead_blocks();
    erase_dead_ops();
    link_callees();
    verify_module();

    auto definition = std::make_shared<FunctionDefinition>();
    definition->name = name;
    definition->kind = kind;
    definition->module = std::move(module);
    for (const Capture &capture : captures)
      definition->captures.emplace_back(capture.type, capture.resource);
    return definition;
  }

  /// True when `op` is (nested in) unreachable code.
  bool is_dead(mlir::Operation *op) const {
    while (mlir::Operation *parent = op->getParentOp())
      op = parent;
    for (const auto &block : dead_blocks)
      if (op->getBlock() == block.get())
        return true;
    return false;
  }

  void drop_dead_blocks() {
    for (auto &block : dead_blocks)
      block->walk([&](mlir::Operation *op) {
        for (mlir::Value result : op->getResults())
          for (mlir::Operation *user : result.getUsers())
            if (!is_dead(user))
              fail(last_location,
                   "a value computed after $break, $continue or $return is "
                   "used where that code never runs");
      });
    for (auto &block : dead_blocks)
      block->dropAllReferences();
    dead_blocks.clear();
  }

  /// Removes what recording made but never used (the eager component
  /// expressions of vectors and structs, loads of unused reads).
  void erase_dead_ops() {
    bool changed = true;
    while (changed) {
      changed = false;
      llvm::SmallVector<mlir::Operation *> candidates;
      function->walk<mlir::WalkOrder::PreOrder>([&](mlir::Operation *op) {
        if (op != function && mlir::isOpTriviallyDead(op))
          candidates.push_back(op);
      });
      // Reverse pre-order erases nested ops before the ops holding them.
      for (mlir::Operation *op : llvm::reverse(candidates)) {
        op->erase();
        changed = true;
      }
    }
  }

  void link_callees() {
    mlir::SymbolTable symbols(module.get());
    for (const auto &callee : callees)
      for (mlir::Operation &op : *callee->module.get().getBody())
        if (!symbols.lookup(mlir::SymbolTable::getSymbolName(&op)))
          symbols.insert(op.clone());
  }

  void verify_module() {
    std::string messages;
    mlir::ScopedDiagnosticHandler handler(context, [&](mlir::Diagnostic &diag) {
      llvm::raw_string_ostream os(messages);
      os << diag.getLocation() << ": " << diag << "\n";
      return mlir::success();
    });
    if (mlir::failed(mlir::verify(*module)))
      throw DslError("the recording of @" + name +
                     " is not a valid kernel program:\n" + messages);
  }
};

// ---------------------------------------------------------------------------
// Definition
// ---------------------------------------------------------------------------

FunctionBuilder::FunctionBuilder(std::unique_ptr<Impl> impl) noexcept
    : _impl(std::move(impl)) {}

FunctionBuilder::~FunctionBuilder() = default;

FunctionBuilder *FunctionBuilder::current() {
  if (builder_stack.empty())
    throw DslError("a DSL value was used outside of a kernel or callable "
                   "definition");
  return builder_stack.back();
}

FunctionBuilder *FunctionBuilder::current_or_null() noexcept {
  return builder_stack.empty() ? nullptr : builder_stack.back();
}

std::shared_ptr<const FunctionDefinition> FunctionBuilder::define(
    Kind kind, std::string_view name, uint32_t dimension,
    std::span<const Parameter> parameters, const Type *return_type,
    SourceLocation location,
    const std::function<void(std::span<const Expression *const>)> &body) {
  uint64_t id = function_counter.fetch_add(1);
  std::string symbol =
      (name.empty() ? std::string(kind == Kind::KERNEL ? "kernel" : "callable")
                    : std::string(name)) +
      "_" + std::to_string(id);
  auto impl = std::make_unique<Impl>(kind, symbol, return_type, location);
  Impl &f = *impl;

  llvm::SmallVector<mlir::Type> argument_types;
  for (const Parameter &p : parameters) {
    if (kind == Kind::KERNEL && p.by_reference)
      fail(location, "kernel parameters cannot be references");
    mlir::Type type = f.mlir_type(p.type);
    argument_types.push_back(p.by_reference ? ir::RefType::get(type) : type);
  }
  f.builder.setInsertionPointToEnd(f.module->getBody());
  if (kind == Kind::KERNEL) {
    auto kernel = f.builder.create<ir::KernelOp>(f.function_location, symbol,
                                                 argument_types, dimension);
    f.function = kernel;
  } else {
    llvm::SmallVector<mlir::Type, 1> results;
    if (return_type != nullptr)
      results.push_back(f.mlir_type(return_type));
    auto callable = f.builder.create<ir::CallableOp>(
        f.function_location, symbol,
        f.builder.getFunctionType(argument_types, results));
    f.function = callable;
  }
  mlir::Block &entry = f.function->getRegion(0).front();
  f.builder.setInsertionPointToEnd(&entry);

  std::vector<const Expression *> arguments;
  for (auto [index, p] : llvm::enumerate(parameters))
    arguments.push_back(
        f.make_expression(entry.getArgument(index), p.type, p.by_reference));

  FunctionBuilder builder{std::move(impl)};
  builder_stack.push_back(&builder);
  struct Pop {
    ~Pop() { builder_stack.pop_back(); }
  } pop;
  body(arguments);
  return builder._impl->finish();
}

SourceLocation FunctionBuilder::last_location() const noexcept {
  return _impl->last_location;
}

FunctionBuilder::Kind FunctionBuilder::kind() const noexcept {
  return _impl->kind;
}

std::string_view FunctionBuilder::name() const noexcept { return _impl->name; }

void FunctionBuilder::mark(SourceLocation location) { _impl->mark(location); }

// ---------------------------------------------------------------------------
// Expressions
// ---------------------------------------------------------------------------

namespace {

mlir::Attribute scalar_attribute(mlir::Builder &b, const Type *type,
                                 const std::byte *data) {
  using Tag = Type::Tag;
  auto read = [&]<typename T>(T *) {
    T value;
    std::memcpy(&value, data, sizeof(T));
    return value;
  };
  switch (type->tag()) {
  case Tag::BOOL:
    return b.getBoolAttr(read((bool *)nullptr));
  case Tag::INT8:
  case Tag::UINT8:
    return b.getIntegerAttr(b.getI8Type(), read((uint8_t *)nullptr));
  case Tag::INT16:
  case Tag::UINT16:
    return b.getIntegerAttr(b.getI16Type(), read((uint16_t *)nullptr));
  case Tag::INT32:
  case Tag::UINT32:
    return b.getIntegerAttr(b.getI32Type(),
                            llvm::APInt(32, read((uint32_t *)nullptr)));
  case Tag::INT64:
  case Tag::UINT64:
    return b.getIntegerAttr(b.getI64Type(),
                            llvm::APInt(64, read((uint64_t *)nullptr)));
  case Tag::FLOAT16:
    return b.getFloatAttr(
        b.getF16Type(),
        llvm::APFloat(llvm::APFloat::IEEEhalf(),
                      llvm::APInt(16, read((uint16_t *)nullptr))));
  case Tag::FLOAT32:
    return b.getF32FloatAttr(read((float *)nullptr));
  case Tag::FLOAT64:
    return b.getF64FloatAttr(read((double *)nullptr));
  default:
    return {};
  }
}

} // namespace

const Expression *FunctionBuilder::literal(const Type *type, const void *data) {
  Impl &f = *_impl;
  mlir::Builder b(f.context);
  auto bytes = static_cast<const std::byte *>(data);
  if (type->is_scalar()) {
    auto attr = mlir::cast<mlir::TypedAttr>(scalar_attribute(b, type, bytes));
    return f.make_expression(f.create<mlir::arith::ConstantOp>(attr), type,
                             false);
  }
  if (type->is_vector()) {
    llvm::SmallVector<mlir::Attribute> elements;
    for (uint32_t i = 0; i < type->dimension(); ++i)
      elements.push_back(scalar_attribute(b, type->element(),
                                          bytes + i * type->element()->size()));
    auto vector_type = mlir::cast<mlir::VectorType>(f.mlir_type(type));
    auto dense = mlir::DenseElementsAttr::get(vector_type, elements);
    return f.make_expression(f.create<mlir::arith::ConstantOp>(dense), type,
                             false);
  }
  if (type->is_matrix()) {
    const Type *column = type->element();
    llvm::SmallVector<const Expression *> columns;
    for (uint32_t i = 0; i < type->dimension(); ++i)
      columns.push_back(literal(column, bytes + i * column->size()));
    return make(type, columns);
  }
  fail(f.last_location, "literals of type " + type->description() +
                            " are not supported; build them from parts");
}

const Expression *FunctionBuilder::local(const Type *type,
                                         const Expression *init, bool uninitialized) {
  Impl &f = *_impl;
  mlir::Value value = init ? f.read(init) : mlir::Value();
  auto var = init ? f.create<ir::VarOp>(value)
                  : f.create<ir::VarOp>(f.mlir_type(type), uninitialized);
  return f.make_expression(var.getResult(), type, true);
}

const Expression *FunctionBuilder::shared(const Type *type) {
  Impl &f = *_impl;
  if (f.kind != Kind::KERNEL)
    fail(f.last_location, "shared memory can only be declared in a kernel, "
                          "not in callable @" + f.name);
  // The verifier wants luisa.shared directly in the kernel body: declared
  // inside a $if or $for, it still belongs to the whole block.
  mlir::OpBuilder top(f.context);
  top.setInsertionPointToStart(&f.function->getRegion(0).front());
  auto op = top.create<ir::SharedOp>(
      f.function_location,
      ir::RefType::get(f.context, f.mlir_type(type), ir::AddressSpace::Shared));
  f.pending.push_back(op.getOperation());
  return f.make_expression(op.getResult(), type, true);
}

const Expression *FunctionBuilder::load(const Expression *expression) {
  Impl &f = *_impl;
  const Type *type = f.resolve(expression).type;
  return f.make_expression(f.read(expression), type, false);
}

namespace {

mlir::Value all_ones(mlir::OpBuilder &b, mlir::Location loc, mlir::Type type) {
  mlir::Type element = mlir::getElementTypeOrSelf(type);
  auto attr = b.getIntegerAttr(element, llvm::APInt::getAllOnes(
                                            element.getIntOrFloatBitWidth()));
  if (auto vector = mlir::dyn_cast<mlir::VectorType>(type))
    return b.create<mlir::arith::ConstantOp>(
        loc, mlir::DenseElementsAttr::get(vector, mlir::Attribute(attr)));
  return b.create<mlir::arith::ConstantOp>(loc, attr);
}

mlir::Value zero_of(mlir::OpBuilder &b, mlir::Location loc, mlir::Type type) {
  return b.create<mlir::arith::ConstantOp>(loc, b.getZeroAttr(type));
}

} // namespace

const Expression *FunctionBuilder::unary(const Type *type, UnaryOp op,
                                         const Expression *operand) {
  Impl &f = *_impl;
  mlir::Value x = f.read(operand);
  const Type *scalar = type->scalar_type();
  mlir::Value result;
  switch (op) {
  case UnaryOp::PLUS:
    result = x;
    break;
  case UnaryOp::MINUS:
    if (scalar->is_floating_point()) {
      result = f.create<mlir::arith::NegFOp>(x);
    } else {
      f.prepare_insertion();
      mlir::Value zero = zero_of(f.builder, f.function_location, x.getType());
      f.pending.push_back(zero.getDefiningOp());
      result = f.create<mlir::arith::SubIOp>(zero, x);
    }
    break;
  case UnaryOp::NOT:
  case UnaryOp::BIT_NOT: {
    f.prepare_insertion();
    mlir::Value ones = all_ones(f.builder, f.function_location, x.getType());
    f.pending.push_back(ones.getDefiningOp());
    result = f.create<mlir::arith::XOrIOp>(x, ones);
    break;
  }
  }
  return f.make_expression(result, type, false);
}

const Expression *FunctionBuilder::binary(const Type *type, BinaryOp op,
                                          const Expression *lhs,
                                          const Expression *rhs) {
  Impl &f = *_impl;
  const Type *lhs_type = f.resolve(lhs).type;
  const Type *rhs_type = f.resolve(rhs).type;
  mlir::Value a = f.read(lhs), b = f.read(rhs);
  if (lhs_type->is_matrix() || rhs_type->is_matrix()) {
    // The DSL puts the matrix first when it scales one.
    mlir::Value result;
    if (op == BinaryOp::ADD)
      result = f.create<ir::MatAddOp>(a, b);
    else if (op == BinaryOp::SUB)
      result = f.create<ir::MatSubOp>(a, b);
    else if (rhs_type->is_scalar())
      result = f.create<ir::MatScaleOp>(a, b);
    else
      result = f.create<ir::MatMulOp>(a, b);
    return f.make_expression(result, type, false);
  }
  // Broadcast a scalar operand of a vector operation.
  auto broadcast = [&](mlir::Value &scalar, mlir::Value vector) {
    if (mlir::isa<mlir::VectorType>(vector.getType()) &&
        !mlir::isa<mlir::VectorType>(scalar.getType()))
      scalar = f.create<mlir::vector::BroadcastOp>(vector.getType(), scalar);
  };
  broadcast(a, b);
  broadcast(b, a);
  const Type *operand_scalar = lhs_type->scalar_type();
  bool is_float = operand_scalar->is_floating_point();
  bool is_signed = operand_scalar->is_signed();
  namespace arith = mlir::arith;
  mlir::Value result;
  auto compare = [&](arith::CmpFPredicate fp, arith::CmpIPredicate si,
                     arith::CmpIPredicate ui) {
    if (is_float)
      return f.create<arith::CmpFOp>(fp, a, b).getResult();
    return f.create<arith::CmpIOp>(is_signed ? si : ui, a, b).getResult();
  };
  switch (op) {
  case BinaryOp::ADD:
    result = is_float ? f.create<arith::AddFOp>(a, b).getResult()
                      : f.create<arith::AddIOp>(a, b).getResult();
    break;
  case BinaryOp::SUB:
    result = is_float ? f.create<arith::SubFOp>(a, b).getResult()
                      : f.create<arith::SubIOp>(a, b).getResult();
    break;
  case BinaryOp::MUL:
    result = is_float ? f.create<arith::MulFOp>(a, b).getResult()
                      : f.create<arith::MulIOp>(a, b).getResult();
    break;
  case BinaryOp::DIV:
    result = is_float    ? f.create<arith::DivFOp>(a, b).getResult()
             : is_signed ? f.create<arith::DivSIOp>(a, b).getResult()
                         : f.create<arith::DivUIOp>(a, b).getResult();
    break;
  case BinaryOp::MOD:
    result = is_float    ? f.create<arith::RemFOp>(a, b).getResult()
             : is_signed ? f.create<arith::RemSIOp>(a, b).getResult()
                         : f.create<arith::RemUIOp>(a, b).getResult();
    break;
  case BinaryOp::BIT_AND:
  case BinaryOp::AND:
    result = f.create<arith::AndIOp>(a, b);
    break;
  case BinaryOp::BIT_OR:
  case BinaryOp::OR:
    result = f.create<arith::OrIOp>(a, b);
    break;
  case BinaryOp::BIT_XOR:
    result = f.create<arith::XOrIOp>(a, b);
    break;
  case BinaryOp::SHL:
    result = f.create<arith::ShLIOp>(a, b);
    break;
  case BinaryOp::SHR:
    result = is_signed ? f.create<arith::ShRSIOp>(a, b).getResult()
                       : f.create<arith::ShRUIOp>(a, b).getResult();
    break;
  case BinaryOp::LESS:
    result = compare(arith::CmpFPredicate::OLT, arith::CmpIPredicate::slt,
                     arith::CmpIPredicate::ult);
    break;
  case BinaryOp::GREATER:
    result = compare(arith::CmpFPredicate::OGT, arith::CmpIPredicate::sgt,
                     arith::CmpIPredicate::ugt);
    break;
  case BinaryOp::LESS_EQUAL:
    result = compare(arith::CmpFPredicate::OLE, arith::CmpIPredicate::sle,
                     arith::CmpIPredicate::ule);
    break;
  case BinaryOp::GREATER_EQUAL:
    result = compare(arith::CmpFPredicate::OGE, arith::CmpIPredicate::sge,
                     arith::CmpIPredicate::uge);
    break;
  case BinaryOp::EQUAL:
    result = compare(arith::CmpFPredicate::OEQ, arith::CmpIPredicate::eq,
                     arith::CmpIPredicate::eq);
    break;
  case BinaryOp::NOT_EQUAL:
    // C++ semantics: NaN != x is true.
    result = compare(arith::CmpFPredicate::UNE, arith::CmpIPredicate::ne,
                     arith::CmpIPredicate::ne);
    break;
  }
  return f.make_expression(result, type, false);
}

const Expression *FunctionBuilder::member(const Type *type,
                                          const Expression *base,
                                          uint32_t index) {
  Impl &f = *_impl;
  const Expression b = f.resolve(base);
  if (b.lvalue)
    return f.make_expression(
        f.create<ir::MemberOp>(b.value, index).getResult(), type, true);
  if (b.type->is_vector())
    return f.make_expression(
        f.create<mlir::vector::ExtractOp>(b.value, int64_t(index)).getResult(),
        type, false);
  return f.make_expression(
      f.create<ir::ExtractOp>(b.value, index).getResult(), type, false);
}

const Expression *FunctionBuilder::access(const Type *type,
                                          const Expression *base,
                                          const Expression *index) {
  Impl &f = *_impl;
  const Expression b = f.resolve(base);
  mlir::Value i = f.read(index);
  if (b.lvalue)
    return f.make_expression(f.create<ir::IndexOp>(b.value, i).getResult(),
                             type, true);
  if (b.type->is_vector())
    return f.make_expression(
        f.create<mlir::vector::ExtractElementOp>(b.value, i).getResult(), type,
        false);
  // An array or matrix value indexed at run time lives in a variable.
  const Expression *spilled = local(b.type, base);
  return access(type, spilled, index);
}

const Expression *FunctionBuilder::swizzle(const Type *type,
                                           const Expression *base,
                                           std::span<const uint32_t> components) {
  Impl &f = *_impl;
  mlir::Value v = f.read(base);
  if (components.size() == 1)
    return f.make_expression(
        f.create<mlir::vector::ExtractOp>(v, int64_t(components[0]))
            .getResult(),
        type, false);
  llvm::SmallVector<int64_t, 4> mask(components.begin(), components.end());
  return f.make_expression(
      f.create<mlir::vector::ShuffleOp>(v, v, mask).getResult(), type, false);
}

const Expression *FunctionBuilder::cast(const Type *type,
                                        const Expression *operand) {
  Impl &f = *_impl;
  const Type *source = f.resolve(operand).type;
  // Always a value, read now: cast<T>(x) of a variable snapshots it whether
  // or not the type changes.
  mlir::Value x = f.read(operand);
  if (source == type)
    return f.make_expression(x, type, false);
  if ((source->is_vector() ? source->dimension() : 1) !=
      (type->is_vector() ? type->dimension() : 1))
    fail(f.last_location, "cannot convert " + source->description() + " to " +
                              type->description());
  const Type *from = source->scalar_type();
  const Type *to = type->scalar_type();
  mlir::Type target = f.mlir_type(type);
  namespace arith = mlir::arith;
  mlir::Value result;
  if (to->is_bool()) {
    f.prepare_insertion();
    mlir::Value zero = zero_of(f.builder, f.function_location, x.getType());
    f.pending.push_back(zero.getDefiningOp());
    result = from->is_floating_point()
                 ? f.create<arith::CmpFOp>(arith::CmpFPredicate::UNE, x, zero)
                       .getResult()
                 : f.create<arith::CmpIOp>(arith::CmpIPredicate::ne, x, zero)
                       .getResult();
  } else if (from->is_bool()) {
    result = to->is_floating_point()
                 ? f.create<arith::UIToFPOp>(target, x).getResult()
                 : f.create<arith::ExtUIOp>(target, x).getResult();
  } else if (from->is_floating_point() && to->is_floating_point()) {
    result = from->size() < to->size()
                 ? f.create<arith::ExtFOp>(target, x).getResult()
                 : f.create<arith::TruncFOp>(target, x).getResult();
  } else if (from->is_floating_point()) {
    result = to->is_signed() ? f.create<arith::FPToSIOp>(target, x).getResult()
                             : f.create<arith::FPToUIOp>(target, x).getResult();
  } else if (to->is_floating_point()) {
    result = from->is_signed()
                 ? f.create<arith::SIToFPOp>(target, x).getResult()
                 : f.create<arith::UIToFPOp>(target, x).getResult();
  } else if (from->size() < to->size()) {
    result = from->is_signed() ? f.create<arith::ExtSIOp>(target, x).getResult()
                               : f.create<arith::ExtUIOp>(target, x).getResult();
  } else if (from->size() > to->size()) {
    result = f.create<arith::TruncIOp>(target, x);
  } else {
    result = x; // Same width, other signedness: the IR is signless.
  }
  return f.make_expression(result, type, false);
}

const Expression *FunctionBuilder::bitcast(const Type *type,
                                           const Expression *operand) {
  Impl &f = *_impl;
  mlir::Value x = f.read(operand);
  if (x.getType() == f.mlir_type(type))
    return f.make_expression(x, type, false);
  return f.make_expression(
      f.create<mlir::arith::BitcastOp>(f.mlir_type(type), x).getResult(), type,
      false);
}

const Expression *FunctionBuilder::make(const Type *type,
                                        std::span<const Expression *const> parts) {
  Impl &f = *_impl;
  llvm::SmallVector<mlir::Value> values;
  for (const Expression *part : parts)
    values.push_back(f.read(part));
  mlir::Type target = f.mlir_type(type);
  if (type->is_vector())
    return f.make_expression(
        f.create<mlir::vector::FromElementsOp>(
             mlir::cast<mlir::VectorType>(target), values)
            .getResult(),
        type, false);
  return f.make_expression(f.create<ir::MakeOp>(target, values).getResult(),
                           type, false);
}

void FunctionBuilder::assign(const Expression *target, const Expression *value) {
  Impl &f = *_impl;
  const Expression t = f.resolve(target);
  if (!t.lvalue)
    fail(f.last_location, "cannot assign to a value that is not a variable");
  mlir::Value v = f.read(value);
  f.create<ir::StoreOp>(v, t.value);
}

// ---------------------------------------------------------------------------
// Built-in calls
// ---------------------------------------------------------------------------

const Expression *FunctionBuilder::call(const Type *type, CallOp op,
                                        std::span<const Expression *const> arguments) {
  Impl &f = *_impl;
  llvm::SmallVector<mlir::Value, 4> args;
  for (const Expression *argument : arguments)
    args.push_back(f.read(argument));
  auto operand_type = [&](size_t i) {
    return f.resolve(arguments[i]).type->scalar_type();
  };
  namespace arith = mlir::arith;
  namespace math = mlir::math;
  auto unary_float = [&]<typename Op>(Op *) { return f.create<Op>(args[0]).getResult(); };
  mlir::Value result;
  switch (op) {
  case CallOp::DISPATCH_ID:
    result = f.create<ir::DispatchIdOp>();
    break;
  case CallOp::THREAD_ID:
    result = f.create<ir::ThreadIdOp>();
    break;
  case CallOp::BLOCK_ID:
    result = f.create<ir::BlockIdOp>();
    break;
  case CallOp::DISPATCH_SIZE:
    result = f.create<ir::DispatchSizeOp>();
    break;
  case CallOp::BLOCK_SIZE:
    result = f.create<ir::BlockSizeOp>();
    break;
  case CallOp::ABS:
    result = operand_type(0)->is_floating_point()
                 ? f.create<math::AbsFOp>(args[0]).getResult()
             : operand_type(0)->is_signed()
                 ? f.create<math::AbsIOp>(args[0]).getResult()
                 : args[0];
    break;
  case CallOp::MIN:
  case CallOp::MAX: {
    bool is_min = op == CallOp::MIN;
    const Type *s = operand_type(0);
    if (s->is_floating_point())
      result = is_min ? f.create<arith::MinNumFOp>(args[0], args[1]).getResult()
                      : f.create<arith::MaxNumFOp>(args[0], args[1]).getResult();
    else if (s->is_signed())
      result = is_min ? f.create<arith::MinSIOp>(args[0], args[1]).getResult()
                      : f.create<arith::MaxSIOp>(args[0], args[1]).getResult();
    else
      result = is_min ? f.create<arith::MinUIOp>(args[0], args[1]).getResult()
                      : f.create<arith::MaxUIOp>(args[0], args[1]).getResult();
    break;
  }
  case CallOp::CLAMP: {
    const Type *s = operand_type(0);
    if (s->is_floating_point()) {
      result = f.create<ir::ClampOp>(args[0], args[1], args[2]);
    } else if (s->is_signed()) {
      mlir::Value lo = f.create<arith::MaxSIOp>(args[0], args[1]);
      result = f.create<arith::MinSIOp>(lo, args[2]);
    } else {
      mlir::Value lo = f.create<arith::MaxUIOp>(args[0], args[1]);
      result = f.create<arith::MinUIOp>(lo, args[2]);
    }
    break;
  }
  case CallOp::SATURATE:
    result = f.create<ir::SaturateOp>(args[0]);
    break;
  case CallOp::LERP:
    result = f.create<ir::LerpOp>(args[0], args[1], args[2]);
    break;
  case CallOp::FMA:
    result = f.create<math::FmaOp>(args[0], args[1], args[2]);
    break;
  case CallOp::SIN:
    result = unary_float((math::SinOp *)nullptr);
    break;
  case CallOp::COS:
    result = unary_float((math::CosOp *)nullptr);
    break;
  case CallOp::TAN:
    result = unary_float((math::TanOp *)nullptr);
    break;
  case CallOp::ASIN:
    result = unary_float((math::AsinOp *)nullptr);
    break;
  case CallOp::ACOS:
    result = unary_float((math::AcosOp *)nullptr);
    break;
  case CallOp::ATAN:
    result = unary_float((math::AtanOp *)nullptr);
    break;
  case CallOp::ATAN2:
    result = f.create<math::Atan2Op>(args[0], args[1]);
    break;
  case CallOp::SINH:
    result = unary_float((math::SinhOp *)nullptr);
    break;
  case CallOp::COSH:
    result = unary_float((math::CoshOp *)nullptr);
    break;
  case CallOp::TANH:
    result = unary_float((math::TanhOp *)nullptr);
    break;
  case CallOp::ASINH:
    result = unary_float((math::AsinhOp *)nullptr);
    break;
  case CallOp::ACOSH:
    result = unary_float((math::AcoshOp *)nullptr);
    break;
  case CallOp::ATANH:
    result = unary_float((math::AtanhOp *)nullptr);
    break;
  case CallOp::EXP:
    result = unary_float((math::ExpOp *)nullptr);
    break;
  case CallOp::EXP2:
    result = unary_float((math::Exp2Op *)nullptr);
    break;
  case CallOp::EXP10: {
    f.prepare_insertion();
    mlir::Type t = args[0].getType();
    mlir::Value ten = f.builder.create<arith::ConstantOp>(
        f.function_location,
        mlir::isa<mlir::VectorType>(t)
            ? mlir::TypedAttr(mlir::DenseElementsAttr::get(
                  mlir::cast<mlir::ShapedType>(t),
                  mlir::Attribute(f.builder.getFloatAttr(
                      mlir::getElementTypeOrSelf(t), 10.0))))
            : mlir::TypedAttr(f.builder.getFloatAttr(t, 10.0)));
    f.pending.push_back(ten.getDefiningOp());
    result = f.create<math::PowFOp>(ten, args[0]);
    break;
  }
  case CallOp::LOG:
    result = unary_float((math::LogOp *)nullptr);
    break;
  case CallOp::LOG2:
    result = unary_float((math::Log2Op *)nullptr);
    break;
  case CallOp::LOG10:
    result = unary_float((math::Log10Op *)nullptr);
    break;
  case CallOp::POW:
    result = f.create<math::PowFOp>(args[0], args[1]);
    break;
  case CallOp::SQRT:
    result = unary_float((math::SqrtOp *)nullptr);
    break;
  case CallOp::RSQRT:
    result = unary_float((math::RsqrtOp *)nullptr);
    break;
  case CallOp::CBRT:
    result = unary_float((math::CbrtOp *)nullptr);
    break;
  case CallOp::FLOOR:
    result = unary_float((math::FloorOp *)nullptr);
    break;
  case CallOp::CEIL:
    result = unary_float((math::CeilOp *)nullptr);
    break;
  case CallOp::ROUND:
    result = unary_float((math::RoundOp *)nullptr);
    break;
  case CallOp::TRUNC:
    result = unary_float((math::TruncOp *)nullptr);
    break;
  case CallOp::FRACT: {
    mlir::Value floor = f.create<math::FloorOp>(args[0]);
    result = f.create<arith::SubFOp>(args[0], floor);
    break;
  }
  case CallOp::COPYSIGN:
    result = f.create<math::CopySignOp>(args[0], args[1]);
    break;
  case CallOp::ISNAN:
    result = f.create<ir::IsNanOp>(args[0]);
    break;
  case CallOp::ISINF:
    result = f.create<ir::IsInfOp>(args[0]);
    break;
  case CallOp::SELECT:
    // select(false_value, true_value, condition), as in LuisaCompute.
    result = f.create<arith::SelectOp>(args[2], args[1], args[0]);
    break;
  case CallOp::POPCOUNT:
    result = f.create<math::CtPopOp>(args[0]);
    break;
  case CallOp::CLZ:
    result = f.create<math::CountLeadingZerosOp>(args[0]);
    break;
  case CallOp::CTZ:
    result = f.create<math::CountTrailingZerosOp>(args[0]);
    break;
  case CallOp::ANY:
    result = f.create<ir::AnyOp>(args[0]);
    break;
  case CallOp::ALL:
    result = f.create<ir::AllOp>(args[0]);
    break;
  case CallOp::DOT:
    result = f.create<ir::DotOp>(args[0], args[1]);
    break;
  case CallOp::CROSS:
    result = f.create<ir::CrossOp>(args[0], args[1]);
    break;
  case CallOp::LENGTH:
    result = f.create<ir::LengthOp>(args[0]);
    break;
  case CallOp::LENGTH_SQUARED:
    result = f.create<ir::DotOp>(args[0], args[0]);
    break;
  case CallOp::NORMALIZE:
    result = f.create<ir::NormalizeOp>(args[0]);
    break;
  case CallOp::DISTANCE: {
    mlir::Value d = f.create<arith::SubFOp>(args[0], args[1]);
    result = f.create<ir::LengthOp>(d);
    break;
  }
  case CallOp::REFLECT:
    result = f.create<ir::ReflectOp>(args[0], args[1]);
    break;
  case CallOp::FACEFORWARD:
    result = f.create<ir::FaceForwardOp>(args[0], args[1], args[2]);
    break;
  case CallOp::REDUCE_SUM:
  case CallOp::REDUCE_PRODUCT:
  case CallOp::REDUCE_MIN:
  case CallOp::REDUCE_MAX: {
    namespace vector = mlir::vector;
    const Type *s = operand_type(0);
    bool fp = s->is_floating_point(), sg = s->is_signed();
    vector::CombiningKind kind =
        op == CallOp::REDUCE_SUM       ? vector::CombiningKind::ADD
        : op == CallOp::REDUCE_PRODUCT ? vector::CombiningKind::MUL
        : op == CallOp::REDUCE_MIN
            ? (fp ? vector::CombiningKind::MINNUMF
                  : sg ? vector::CombiningKind::MINSI
                       : vector::CombiningKind::MINUI)
            : (fp ? vector::CombiningKind::MAXNUMF
                  : sg ? vector::CombiningKind::MAXSI
                       : vector::CombiningKind::MAXUI);
    result = f.create<vector::ReductionOp>(kind, args[0]);
    break;
  }
  case CallOp::MATRIX_MULTIPLY:
    result = f.create<ir::MatMulOp>(args[0], args[1]);
    break;
  case CallOp::TRANSPOSE:
    result = f.create<ir::TransposeOp>(args[0]);
    break;
  case CallOp::DETERMINANT:
    result = f.create<ir::DeterminantOp>(args[0]);
    break;
  case CallOp::INVERSE:
    result = f.create<ir::InverseOp>(args[0]);
    break;
  case CallOp::BUFFER_READ:
    result = f.create<ir::BufferReadOp>(f.mlir_type(type), args[0], args[1]);
    break;
  case CallOp::BUFFER_WRITE:
    f.create<ir::BufferWriteOp>(args[0], args[1], args[2]);
    return nullptr;
  case CallOp::BUFFER_SIZE:
    result = f.create<ir::BufferSizeOp>(args[0]);
    break;
  case CallOp::ATOMIC_COMPARE_EXCHANGE:
    result = f.create<ir::AtomicCompareExchangeOp>(args[0], args[1], args[2],
                                                   args[3]);
    break;
  case CallOp::ATOMIC_EXCHANGE:
  case CallOp::ATOMIC_FETCH_ADD:
  case CallOp::ATOMIC_FETCH_SUB:
  case CallOp::ATOMIC_FETCH_AND:
  case CallOp::ATOMIC_FETCH_OR:
  case CallOp::ATOMIC_FETCH_XOR:
  case CallOp::ATOMIC_FETCH_MIN:
  case CallOp::ATOMIC_FETCH_MAX: {
    bool is_unsigned = type->is_integral() && !type->is_signed();
    ir::AtomicKind kind = [&] {
      switch (op) {
      case CallOp::ATOMIC_EXCHANGE:
        return ir::AtomicKind::Exchange;
      case CallOp::ATOMIC_FETCH_ADD:
        return ir::AtomicKind::Add;
      case CallOp::ATOMIC_FETCH_SUB:
        return ir::AtomicKind::Sub;
      case CallOp::ATOMIC_FETCH_AND:
        return ir::AtomicKind::And;
      case CallOp::ATOMIC_FETCH_OR:
        return ir::AtomicKind::Or;
      case CallOp::ATOMIC_FETCH_XOR:
        return ir::AtomicKind::Xor;
      case CallOp::ATOMIC_FETCH_MIN:
        return is_unsigned ? ir::AtomicKind::UMin : ir::AtomicKind::Min;
      default:
        return is_unsigned ? ir::AtomicKind::UMax : ir::AtomicKind::Max;
      }
    }();
    result = f.create<ir::AtomicOp>(kind, args[0], args[1], args[2]);
    break;
  }
  case CallOp::IMAGE_READ:
    result = f.create<ir::ImageReadOp>(f.mlir_type(type), args[0], args[1]);
    break;
  case CallOp::IMAGE_WRITE:
    f.create<ir::ImageWriteOp>(args[0], args[1], args[2]);
    return nullptr;
  case CallOp::IMAGE_SIZE:
    result = f.create<ir::ImageSizeOp>(f.mlir_type(type), args[0]);
    break;
  case CallOp::BINDLESS_BUFFER_READ:
    result = f.create<ir::BindlessBufferReadOp>(f.mlir_type(type), args[0], args[1], args[2]);
    break;
  case CallOp::BINDLESS_READ:
    result = f.create<ir::BindlessReadOp>(f.mlir_type(type), args[0], args[1], args[2],
                                          args.size() > 3 ? args[3] : mlir::Value());
    break;
  case CallOp::BINDLESS_SAMPLE:
    result = f.create<ir::BindlessSampleOp>(f.mlir_type(type), args[0], args[1], args[2],
                                            args.size() > 3 ? args[3] : mlir::Value());
    break;
  case CallOp::BINDLESS_SIZE:
    result = f.create<ir::BindlessSizeOp>(f.mlir_type(type), args[0], args[1],
                                          args.size() > 2 ? args[2] : mlir::Value());
    break;
  case CallOp::TRACE_CLOSEST: {
    auto trace = f.create<ir::TraceClosestOp>(args[0], args[1], args[2], args[3],
                                              args[4], args[5]);
    mlir::Value members[] = {trace.getInstance(), trace.getPrimitive(),
                             trace.getBarycentrics(), trace.getDistance()};
    result = f.create<ir::MakeOp>(f.mlir_type(type), members);
    break;
  }
  case CallOp::TRACE_ANY:
    result = f.create<ir::TraceAnyOp>(args[0], args[1], args[2], args[3], args[4],
                                      args[5]);
    break;
  case CallOp::INSTANCE_TRANSFORM:
    result = f.create<ir::InstanceTransformOp>(args[0], args[1]);
    break;
  case CallOp::ASSUME:
    f.create<ir::AssumeOp>(args[0], mlir::StringAttr());
    return nullptr;
  case CallOp::UNREACHABLE:
    f.create<ir::UnreachableOp>(mlir::StringAttr());
    return nullptr;
  case CallOp::BARRIER:
    f.create<ir::BarrierOp>();
    return nullptr;
  }
  if (type == nullptr)
    return nullptr;
  return f.make_expression(result, type, false);
}

const Expression *FunctionBuilder::bindless_buffer_size(const Type *element,
                                                        const Expression *heap,
                                                        const Expression *slot) {
  Impl &f = *_impl;
  auto op = f.create<ir::BindlessBufferSizeOp>(f.read(heap), f.read(slot),
                                               mlir::TypeAttr::get(f.mlir_type(element)));
  return f.make_expression(op.getResult(), Type::of<uint>(), false);
}

const Expression *FunctionBuilder::call(
    const Type *type, const std::shared_ptr<const FunctionDefinition> &definition,
    std::span<const Expression *const> arguments) {
  Impl &f = *_impl;
  const FunctionDefinition &callee = *definition;
  if (callee.kind != Kind::CALLABLE)
    fail(f.last_location, "@" + callee.name + " is a kernel; only callables "
                                              "can be called");
  auto function =
      callee.module.get().lookupSymbol<ir::CallableOp>(callee.name);
  mlir::FunctionType signature = function.getFunctionType();
  llvm::SmallVector<mlir::Value> args;
  for (auto [index, argument] : llvm::enumerate(arguments)) {
    const Expression a = f.resolve(argument);
    bool by_reference = mlir::isa<ir::RefType>(signature.getInput(index));
    if (by_reference) {
      if (!a.lvalue)
        fail(f.last_location, "argument #" + std::to_string(index) + " of @" +
                                  callee.name +
                                  " is passed by reference and must be a "
                                  "variable");
      args.push_back(a.value);
    } else {
      args.push_back(f.read(argument));
    }
  }
  // What the callee captures, the caller captures and passes on.
  for (const auto &[capture_type, resource] : callee.captures)
    args.push_back(
        f.resolve(capture(capture_type, resource, f.last_location)).value);
  // Kept alive until the function closes: the callee is linked into its
  // module then, and a Callable defined inside the body may be gone by then.
  if (std::find(f.callees.begin(), f.callees.end(), definition) ==
      f.callees.end())
    f.callees.push_back(definition);
  auto call = f.create<ir::CallOp>(
      signature.getResults(),
      mlir::FlatSymbolRefAttr::get(f.context, callee.name), args);
  if (call.getNumResults() == 0)
    return nullptr;
  return f.make_expression(call.getResult(0), type, false);
}

const Expression *FunctionBuilder::capture(const Type *type,
                                           const CapturedResource &resource,
                                           SourceLocation location) {
  Impl &f = *_impl;
  if (!type->is_resource())
    fail(location, "only buffers, images, volumes and accels can be captured, "
                          "not " + type->description());
  if (resource.handle == invalid_resource_handle)
    fail(location, "@" + f.name + " captures a " +
                              type->description() +
                              " that was moved from or never created");
  for (const Impl::Capture &c : f.captures)
    if (c.type == type && c.resource == resource)
      return c.expression;
  auto function = mlir::cast<mlir::FunctionOpInterface>(f.function);
  unsigned index = function.getNumArguments();
  function.insertArgument(index, f.mlir_type(type), mlir::DictionaryAttr(),
                          to_mlir(f.context, location));
  const Expression *expression =
      f.make_expression(function.getArgument(index), type, false);
  f.captures.push_back({type, resource, expression});
  return expression;
}

// ---------------------------------------------------------------------------
// Statements
// ---------------------------------------------------------------------------

void *FunctionBuilder::if_begin(const Expression *condition,
                                SourceLocation location) {
  Impl &f = *_impl;
  mlir::Value c = f.read(condition);
  auto op = f.create<ir::IfOp>(c);
  mark(location);
  return op.getOperation();
}

void FunctionBuilder::if_then(void *if_op, const std::function<void()> &body) {
  auto op = mlir::cast<ir::IfOp>(static_cast<mlir::Operation *>(if_op));
  _impl->with_region(op.getThenRegion(), Scope::IF, body);
}

void FunctionBuilder::if_else(void *if_op, const std::function<void()> &body) {
  auto op = mlir::cast<ir::IfOp>(static_cast<mlir::Operation *>(if_op));
  _impl->with_region(op.getElseRegion(), Scope::IF, body);
}

void FunctionBuilder::region_enter_else(void *if_op) {
  auto op = mlir::cast<ir::IfOp>(static_cast<mlir::Operation *>(if_op));
  _impl->enter_region(op.getElseRegion(), Scope::IF);
}

void FunctionBuilder::region_exit() { _impl->exit_region(); }

void FunctionBuilder::loop(const std::function<void()> &body,
                           SourceLocation location) {
  Impl &f = *_impl;
  auto op = f.create<ir::LoopOp>();
  mark(location);
  f.with_region(op.getBody(), Scope::LOOP, body);
}

void FunctionBuilder::for_(const Expression *begin, const Expression *end,
                           const Expression *step, int32_t unroll,
                           const std::function<void(const Expression *)> &body,
                           SourceLocation location) {
  Impl &f = *_impl;
  const Type *type = f.resolve(begin).type;
  if (f.resolve(end).type != type || f.resolve(step).type != type)
    fail(location, "the bounds and the step of a $for must have one type");
  if (!type->is_integral())
    fail(location, "$for needs integer bounds, got " + type->description());
  mlir::Value lb = f.read(begin), ub = f.read(end), st = f.read(step);
  auto op = f.create<ir::ForOp>(lb, ub, st, !type->is_signed());
  if (unroll >= 0)
    op.setUnroll(static_cast<uint32_t>(unroll));
  mark(location);
  const Expression *iv = f.make_expression(op.getInductionVar(), type, false);
  f.with_region(op.getBody(), Scope::LOOP, [&] { body(iv); });
}

void FunctionBuilder::switch_begin(const Expression *value,
                                   SourceLocation location) {
  Impl &f = *_impl;
  const Type *type = f.resolve(value).type;
  if (!type->is_integral())
    fail(location, "$switch needs an integer, got " + type->description());
  // Read the value now, where the switch will be.
  const Expression *read = f.make_expression(f.read(value), type, false);
  mark(location);
  auto state = std::make_unique<SwitchState>(SwitchState{
      read, f.builder.saveInsertionPoint(), to_mlir(f.context, location), {},
      {}, nullptr, std::make_unique<mlir::Block>()});
  f.builder.setInsertionPointToEnd(state->body.get());
  f.switches.push_back(std::move(state));
}

void FunctionBuilder::switch_case(int64_t value,
                                  const std::function<void()> &body,
                                  SourceLocation location) {
  Impl &f = *_impl;
  SwitchState &state =
      f.innermost_switch(location, "$case");
  for (int64_t existing : state.cases)
    if (existing == value)
      fail(location, "duplicate $case(" + std::to_string(value) + ")");
  state.cases.push_back(value);
  auto &region =
      state.case_regions.emplace_back(std::make_unique<mlir::Region>());
  region->push_back(new mlir::Block());
  mark(location);
  f.with_region(*region, Scope::SWITCH, body);
}

void FunctionBuilder::switch_default(const std::function<void()> &body,
                                     SourceLocation location) {
  Impl &f = *_impl;
  SwitchState &state =
      f.innermost_switch(location, "$default");
  if (state.default_region)
    fail(location, "a $switch has at most one $default");
  state.default_region = std::make_unique<mlir::Region>();
  state.default_region->push_back(new mlir::Block());
  mark(location);
  f.with_region(*state.default_region, Scope::SWITCH, body);
}

void FunctionBuilder::switch_end(std::string_view interface) {
  Impl &f = *_impl;
  SwitchState *state = f.switches.back().get();
  // Nothing may be recorded outside the cases. The state stays owned by the
  // recording while the error propagates, so that it is torn down safely.
  if (!state->body->empty()) {
    // Report the first stray statement where it is.
    std::string where = format_location(f.last_location);
    if (auto loc = mlir::dyn_cast<mlir::FileLineColLoc>(state->body->front().getLoc()))
      where = loc.getFilename().str() + ":" + std::to_string(loc.getLine());
    throw DslError(where + ": statements in a $switch must be inside a $case "
                           "or $default");
  }
  f.builder.restoreInsertionPoint(state->insertion);
  auto op = f.create<ir::SwitchOp>(f.resolve(state->value).value, state->cases,
                                   interface);
  f.pending.pop_back(); // It has its location already.
  op->setLoc(state->location);
  for (auto [region, recorded] :
       llvm::zip(op.getCaseRegions(), state->case_regions))
    region.takeBody(*recorded);
  if (state->default_region)
    op.getDefaultRegion().takeBody(*state->default_region);
  f.switches.pop_back();
}

void FunctionBuilder::begin_opaque_scope(std::string_view what) {
  _impl->scopes.push_back(Scope::OPAQUE);
  _impl->opaque_names.emplace_back(what);
}

void FunctionBuilder::end_opaque_scope() {
  _impl->scopes.pop_back();
  _impl->opaque_names.pop_back();
}

void FunctionBuilder::break_(SourceLocation location) {
  Impl &f = *_impl;
  if (!f.inside({Scope::LOOP, Scope::SWITCH})) {
    if (!f.opaque_names.empty() && !f.scopes.empty() &&
        std::find(f.scopes.begin(), f.scopes.end(), Scope::OPAQUE) != f.scopes.end())
      fail(location, "$break cannot leave " + f.opaque_names.back());
    fail(location, "$break must be inside a $loop, $while, $for or $switch");
  }
  f.create<ir::BreakOp>();
  mark(location);
}

void FunctionBuilder::continue_(SourceLocation location) {
  Impl &f = *_impl;
  if (!f.inside({Scope::LOOP})) {
    if (!f.opaque_names.empty())
      fail(location, "$continue cannot leave " + f.opaque_names.back());
    fail(location, "$continue must be inside a $loop, $while or $for");
  }
  f.create<ir::ContinueOp>();
  mark(location);
}

void FunctionBuilder::return_(const Expression *value, SourceLocation location) {
  Impl &f = *_impl;
  if (value != nullptr && (f.kind == Kind::KERNEL || f.return_type == nullptr))
    fail(location, "@" + f.name + " returns nothing, but $return has a value");
  if (value == nullptr && f.kind == Kind::CALLABLE && f.return_type != nullptr)
    fail(location, "@" + f.name + " returns " + f.return_type->description() +
                       ", but $return has no value");
  if (value != nullptr)
    f.create<ir::ReturnOp>(mlir::ValueRange{f.read(value)});
  else
    f.create<ir::ReturnOp>(mlir::ValueRange{});
  mark(location);
}

// ---------------------------------------------------------------------------
// Definitions
// ---------------------------------------------------------------------------

std::string to_string(const FunctionDefinition &definition,
                      bool with_locations) {
  std::string text;
  llvm::raw_string_ostream os(text);
  mlir::OpPrintingFlags flags;
  if (with_locations)
    flags.enableDebugInfo(/*enable=*/true, /*prettyForm=*/false);
  definition.module.get()->print(os, flags);
  return text;
}

std::string to_bytecode(const FunctionDefinition &definition) {
  std::string bytes;
  llvm::raw_string_ostream os(bytes);
  if (mlir::failed(ir::writeModule(definition.module.get(), os, /*bytecode=*/true)))
    throw DslError("cannot write the IR of @" + definition.name + " as bytecode");
  os.flush();
  return bytes;
}

std::string_view name_of(const FunctionDefinition &definition) noexcept {
  return definition.name;
}

bool is_kernel(const FunctionDefinition &definition) noexcept {
  return definition.kind == FunctionBuilder::Kind::KERNEL;
}

std::vector<CapturedResource> captures_of(const FunctionDefinition &definition) {
  std::vector<CapturedResource> resources;
  for (const auto &capture : definition.captures)
    resources.push_back(capture.second);
  return resources;
}

} // namespace luisa::compute::detail

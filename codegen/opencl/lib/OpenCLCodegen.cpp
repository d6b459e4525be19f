//===- OpenCLCodegen.cpp - luisa dialect to OpenCL C 1.2 -----------------===//
//
// A printer, not a lowering: every op becomes one statement, every SSA value
// a local of its register type, and structured control flow stays
// structured. Values have two representations (docs/codegen.md, "OpenCL"):
//
//   register  bool for i1, int vectors of -1/0 for vectors of i1, float for
//             f16; unsigned types for every integer (signless in the IR;
//             signed operations convert)
//   storage   what memory holds, in the kernel layout: uchar for i1, ushort
//             for f16, and the structs, arrays and matrices built from them
//
// Loads and stores convert between the two; everything else works on
// registers.
//
//===----------------------------------------------------------------------===//

#include "luisa/codegen/opencl/OpenCLCodegen.h"

#include "Preamble.h"

#include "luisa/ir/Layout.h"
#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/LuisaOps.h"
#include "luisa/ir/ModuleIO.h"
#include "luisa/passes/Passes.h"

#include "mlir/Dialect/Arith/IR/Arith.h"
#include "mlir/Dialect/Math/IR/Math.h"
#include "mlir/Dialect/Vector/IR/VectorOps.h"
#include "mlir/IR/BuiltinAttributes.h"
#include "mlir/IR/BuiltinTypes.h"
#include "mlir/IR/Diagnostics.h"
#include "mlir/IR/Matchers.h"
#include "mlir/Pass/PassManager.h"
#include "mlir/Tools/mlir-translate/Translation.h"
#include "llvm/ADT/DenseMap.h"
#include "llvm/ADT/StringExtras.h"
#include "llvm/ADT/TypeSwitch.h"
#include "llvm/Support/FormatVariadic.h"
#include "llvm/Support/raw_ostream.h"

#include <algorithm>
#include <map>
#include <set>

using namespace mlir;
using namespace luisa::ir;

// kBoundsCheckPreamble's luisa_record_error writes these indices.
static_assert(luisa::opencl::kErrorCount == 0 && luisa::opencl::kErrorClaimed == 1 &&
                  luisa::opencl::kErrorArgument == 2 && luisa::opencl::kErrorIndex == 3 &&
                  luisa::opencl::kErrorSize == 4 && luisa::opencl::kErrorSite == 5 &&
                  luisa::opencl::kErrorKind == 6 && luisa::opencl::kErrorY == 7 &&
                  luisa::opencl::kErrorZ == 8 && luisa::opencl::kErrorHeight == 9 &&
                  luisa::opencl::kErrorDepth == 10 && luisa::opencl::kErrorCountHigh == 11 &&
                  luisa::opencl::kErrorRecordSize == 12 &&
                  luisa::opencl::kErrorKindBuffer == 0 && luisa::opencl::kErrorKindTexel == 1,
              "the ErrorRecord layout is spelled out in Preamble.h");

namespace luisa::opencl {

namespace {

std::string hexFloat(const APFloat &value, bool isDouble) {
  // Finite values as exact hexadecimal literals, the rest by their bits.
  APInt bits = value.bitcastToAPInt();
  if (!value.isFinite())
    return isDouble ? "as_double(0x" + llvm::utohexstr(bits.getZExtValue()) + "ul)"
                    : "as_float(0x" + llvm::utohexstr(bits.getZExtValue()) + "u)";
  llvm::SmallString<32> text;
  double d = value.convertToDouble();
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%a", d);
  std::string s = buffer;
  return isDouble ? s : s + "f";
}

/// The C name of a kernel or callable: prefixed, so that no symbol can
/// clash with an OpenCL built-in (`dot`, `main`, ...).
std::string functionName(Operation *function) {
  std::string result = isa<KernelOp>(function) ? "luisa_kernel_" : "luisa_callable_";
  for (char c : SymbolTable::getSymbolName(function).getValue())
    result += llvm::isAlnum(c) ? c : '_';
  return result;
}


/// "file:line:col" of the innermost file location in `loc` (as the CPU code
/// generator names bounds-check sites), "<unknown>" without one.
std::string siteOf(Location loc) {
  std::string site = "<unknown>";
  loc->walk([&](Location inner) {
    if (auto file = dyn_cast<FileLineColLoc>(inner)) {
      site = (file.getFilename().getValue() + ":" + Twine(file.getLine()) +
              ":" + Twine(file.getColumn()))
                 .str();
      return WalkResult::interrupt();
    }
    return WalkResult::advance();
  });
  return site;
}

/// Whether `function` accesses a buffer or an image, directly or through
/// calls: with bounds checks such a callable takes `luisa_errors`.
bool accessesResources(Operation *function, ModuleOp module,
                       llvm::DenseMap<Operation *, bool> &memo) {
  if (auto it = memo.find(function); it != memo.end())
    return it->second;
  memo[function] = false;
  bool result = false;
  function->walk([&](Operation *op) {
    if (isa<BufferReadOp, BufferWriteOp, AtomicOp, AtomicCompareExchangeOp,
            ImageReadOp, ImageWriteOp>(op)) {
      result = true;
      return WalkResult::interrupt();
    }
    if (auto call = dyn_cast<CallOp>(op))
      if (Operation *callee = module.lookupSymbol(call.getCalleeAttr()))
        if (accessesResources(callee, module, memo)) {
          result = true;
          return WalkResult::interrupt();
        }
    return WalkResult::advance();
  });
  return memo[function] = result;
}

class Emitter {
public:
  Emitter(ModuleOp module, const CodegenOptions &options)
      : module(module), options(options) {}

  LogicalResult run(std::string &result, SmallVectorImpl<KernelInfo> *kernels);

private:
  // ---- Types ---------------------------------------------------------------
  std::string scalarName(Type type, bool storage);
  std::string regType(Type type);
  std::string storageType(Type type);
  std::string aggregateName(Type type);
  /// The C type of a pointer to `ref`'s pointee.
  std::string pointerType(RefType ref);
  bool isVector(Type type) { return isa<VectorType>(type); }
  unsigned lanes(Type type) {
    auto v = dyn_cast<VectorType>(type);
    return v ? v.getNumElements() : 1;
  }
  Type elementOf(Type type) { return getElementTypeOrSelf(type); }
  bool isBool(Type type) { return elementOf(type).isInteger(1); }
  bool isHalf(Type type) { return elementOf(type).isF16(); }
  unsigned bits(Type type) { return elementOf(type).getIntOrFloatBitWidth(); }

  // ---- Conversions between representations --------------------------------
  std::string toStorage(Type type, const std::string &e);
  std::string fromStorage(Type type, const std::string &e);
  std::string signedView(Type type, const std::string &e);
  std::string unsignedView(Type type, const std::string &e);
  /// Rounds a float register to half precision when `type` is f16.
  std::string roundHalf(Type type, const std::string &e);
  std::string boolVector(unsigned n, const std::string &scalars);

  // ---- Values --------------------------------------------------------------
  std::string name(Value value);
  void define(Value result, const std::string &expression);
  std::string fresh(StringRef prefix) { return (prefix + Twine(counter++)).str(); }

  // ---- Statements ----------------------------------------------------------
  raw_ostream &line(Operation *op = nullptr);
  void endLine(Operation *op);
  LogicalResult emitFunction(Operation *function);
  LogicalResult emitBlock(Block &block);
  LogicalResult emitRegion(Region &region) { return emitBlock(region.front()); }
  LogicalResult emitOp(Operation &op);
  LogicalResult emitArith(Operation &op);
  LogicalResult emitMath(Operation &op);
  LogicalResult emitVector(Operation &op);
  LogicalResult emitLuisa(Operation &op);
  std::string constant(Attribute attr, Type type);

  // ---- Bounds checks -------------------------------------------------------
  /// Whether `function` takes `luisa_errors`: with bounds checks, every
  /// kernel and callable that accesses a buffer or an image (directly or
  /// through calls).
  bool takesErrors(Operation *function) {
    return options.boundsChecks && accessesResources(function, module, accessMemo);
  }
  /// The id of `op`'s location in the site table.
  unsigned site(Operation *op);
  /// The kernel argument index of resource `value`: a constant in kernels,
  /// the `aN_arg` parameter in callables.
  std::string argumentOf(Value value);
  /// `luisa_check_index(...)` for the access `op` of `buffer[index]`.
  std::string checkIndex(Operation *op, Value buffer, Value index);
  /// Defines `result` as `expression`, an access of `buffer[index]`; with
  /// bounds checks only in range, else zero.
  void defineAccess(Operation *op, Value result, const std::string &expression,
                    Value buffer, Value index);
  /// With bounds checks, the statement that checks texel `coord` of `image`.
  void checkTexel(Operation *op, Value image, const std::string &coord);

  ModuleOp module;
  const CodegenOptions &options;
  std::string typedefs;
  llvm::raw_string_ostream typedefStream{typedefs};
  llvm::DenseMap<Type, std::string> aggregateNames;
  std::set<std::string> usedAggregateNames;
  std::string body;
  llvm::raw_string_ostream out{body};
  unsigned indent = 0;
  unsigned counter = 0;
  llvm::DenseMap<Value, std::string> names;
  bool usesDouble = false;
  bool usesInt64Atomics = false;
  bool inKernel = false;
  Type returnType;
  llvm::DenseMap<Operation *, bool> accessMemo;
  llvm::DenseMap<Value, std::string> argumentIndices;
  std::vector<std::string> sites;
  std::map<std::string, unsigned> siteIds;
};

// ---------------------------------------------------------------------------
// Types
// ---------------------------------------------------------------------------

std::string Emitter::scalarName(Type type, bool storage) {
  if (type.isInteger(1))
    return storage ? "uchar" : "bool";
  if (type.isInteger(8))
    return "uchar";
  if (type.isInteger(16))
    return "ushort";
  if (type.isInteger(32))
    return "uint";
  if (type.isInteger(64))
    return "ulong";
  if (type.isF16())
    return storage ? "ushort" : "float";
  if (type.isF32())
    return "float";
  if (type.isF64()) {
    usesDouble = true;
    return "double";
  }
  return "";
}

std::string Emitter::regType(Type type) {
  if (auto vector = dyn_cast<VectorType>(type)) {
    Type element = vector.getElementType();
    std::string n = std::to_string(vector.getNumElements());
    if (element.isInteger(1))
      return "int" + n;
    return scalarName(element, false) + n;
  }
  if (type.isIntOrFloat())
    return scalarName(type, false);
  return aggregateName(type);
}

std::string Emitter::storageType(Type type) {
  if (auto vector = dyn_cast<VectorType>(type))
    return scalarName(vector.getElementType(), true) +
           std::to_string(vector.getNumElements());
  if (type.isIntOrFloat())
    return scalarName(type, true);
  return aggregateName(type);
}

std::string Emitter::aggregateName(Type type) {
  if (auto it = aggregateNames.find(type); it != aggregateNames.end())
    return it->second;
  auto unique = [&](std::string base) {
    std::string candidate = base;
    for (unsigned i = 1; usedAggregateNames.count(candidate); ++i)
      candidate = base + "_" + std::to_string(i);
    usedAggregateNames.insert(candidate);
    return candidate;
  };
  std::string result;
  TypeLayout layout = getTypeLayout(type).value_or(TypeLayout{});
  if (auto matrix = dyn_cast<MatrixType>(type)) {
    unsigned n = matrix.getDimension();
    std::string column = regType(matrix.getColumnType());
    result = unique("luisa_float" + std::to_string(n) + "x" + std::to_string(n));
    typedefStream << "typedef struct { " << column << " c[" << n << "]; } "
                  << result << ";\n";
  } else if (auto array = dyn_cast<ArrayType>(type)) {
    std::string element = storageType(array.getElementType());
    result = unique("luisa_array_" + std::to_string(array.getSize()) + "_" +
                    llvm::join(llvm::split(element, ' '), "_"));
    typedefStream << "typedef struct __attribute__((aligned(" << layout.alignment
                  << "))) { " << element << " a[" << array.getSize() << "]; } "
                  << result << ";\n";
  } else if (auto structure = dyn_cast<StructType>(type)) {
    std::string base;
    for (char c : structure.getName())
      base += llvm::isAlnum(c) ? c : '_';
    if (base.empty() || llvm::isDigit(base[0]))
      base = "s_" + base;
    llvm::SmallVector<std::string> members;
    for (Type member : structure.getMembers())
      members.push_back(storageType(member));
    result = unique("luisa_struct_" + base);
    typedefStream << "typedef struct __attribute__((aligned(" << layout.alignment
                  << "))) {";
    for (auto [i, member] : llvm::enumerate(members))
      typedefStream << " " << member << " m" << i << ";";
    typedefStream << " } " << result << ";\n";
  } else {
    result = "/* unsupported type */ void";
  }
  aggregateNames[type] = result;
  return result;
}

std::string Emitter::pointerType(RefType ref) {
  std::string space =
      ref.getAddressSpace() == AddressSpace::Shared ? "__local " : "";
  return space + storageType(ref.getPointee()) + " *";
}

// ---------------------------------------------------------------------------
// Conversions
// ---------------------------------------------------------------------------

std::string Emitter::toStorage(Type type, const std::string &e) {
  if (!isBool(type) && !isHalf(type))
    return e;
  unsigned n = lanes(type);
  std::string suffix = isVector(type) ? std::to_string(n) : "";
  if (isHalf(type))
    return "luisa_f32_to_f16" + suffix + "(" + e + ")";
  if (!isVector(type))
    return "(uchar)(" + e + ")";
  return "convert_uchar" + suffix + "((" + e + ") & 1)";
}

std::string Emitter::fromStorage(Type type, const std::string &e) {
  if (!isBool(type) && !isHalf(type))
    return e;
  unsigned n = lanes(type);
  std::string suffix = isVector(type) ? std::to_string(n) : "";
  if (isHalf(type))
    return "luisa_f16_to_f32" + suffix + "(" + e + ")";
  if (!isVector(type))
    return "((" + e + ") != 0)";
  return "convert_int" + suffix + "((" + e + ") != (uchar" + suffix + ")(0))";
}

std::string Emitter::signedView(Type type, const std::string &e) {
  static const char *names[] = {"char", "short", "int", "long"};
  unsigned width = bits(type);
  const char *s = names[width == 8 ? 0 : width == 16 ? 1 : width == 32 ? 2 : 3];
  if (isVector(type))
    return "as_" + std::string(s) + std::to_string(lanes(type)) + "(" + e + ")";
  return "((" + std::string(s) + ")(" + e + "))";
}

std::string Emitter::unsignedView(Type type, const std::string &e) {
  if (isVector(type))
    return "as_" + regType(type) + "(" + e + ")";
  return "((" + regType(type) + ")(" + e + "))";
}

std::string Emitter::roundHalf(Type type, const std::string &e) {
  if (!isHalf(type))
    return e;
  return "luisa_rh" + (isVector(type) ? std::to_string(lanes(type)) : "") + "(" +
         e + ")";
}

std::string Emitter::boolVector(unsigned n, const std::string &scalars) {
  return "(int" + std::to_string(n) + ")(" + scalars + ")";
}

// ---------------------------------------------------------------------------
// Values and lines
// ---------------------------------------------------------------------------

std::string Emitter::name(Value value) {
  auto it = names.find(value);
  if (it != names.end())
    return it->second;
  return "/* unnamed value */";
}

raw_ostream &Emitter::line(Operation *) {
  for (unsigned i = 0; i < indent; ++i)
    out << "  ";
  return out;
}

void Emitter::endLine(Operation *op) {
  if (op && options.locationComments) {
    Location loc = op->getLoc();
    if (auto fused = dyn_cast<FusedLoc>(loc))
      if (!fused.getLocations().empty())
        loc = fused.getLocations().front();
    if (auto file = dyn_cast<FileLineColLoc>(loc)) {
      StringRef path = file.getFilename().getValue();
      out << " // " << path.substr(path.find_last_of('/') + 1) << ":"
          << file.getLine();
    }
  }
  out << "\n";
}

void Emitter::define(Value result, const std::string &expression) {
  std::string n = fresh("v");
  names[result] = n;
  line() << regType(result.getType()) << " " << n << " = " << expression << ";";
  endLine(result.getDefiningOp());
}

std::string Emitter::constant(Attribute attr, Type type) {
  auto scalar = [&](Attribute a, Type t) -> std::string {
    if (auto i = dyn_cast<IntegerAttr>(a)) {
      if (t.isInteger(1))
        return i.getValue().isZero() ? "false" : "true";
      std::string digits = llvm::utostr(i.getValue().getZExtValue());
      if (t.isInteger(64))
        return digits + "ul";
      if (t.isInteger(32))
        return digits + "u";
      return "((" + scalarName(t, false) + ")" + digits + "u)";
    }
    if (auto f = dyn_cast<FloatAttr>(a)) {
      if (t.isF64())
        return hexFloat(f.getValue(), true);
      APFloat value = f.getValue();
      bool lost;
      value.convert(APFloat::IEEEsingle(), APFloat::rmNearestTiesToEven, &lost);
      return hexFloat(value, false);
    }
    return "/* bad constant */";
  };
  if (auto dense = dyn_cast<DenseElementsAttr>(attr)) {
    auto vector = cast<VectorType>(type);
    Type element = vector.getElementType();
    llvm::SmallVector<std::string> parts;
    for (Attribute a : dense.getValues<Attribute>()) {
      std::string s = scalar(a, element);
      parts.push_back(element.isInteger(1) ? (s == "true" ? "-1" : "0") : s);
    }
    return "(" + regType(type) + ")(" + llvm::join(parts, ", ") + ")";
  }
  return scalar(attr, type);
}

// ---------------------------------------------------------------------------
// Bounds checks
// ---------------------------------------------------------------------------

unsigned Emitter::site(Operation *op) {
  std::string text = siteOf(op->getLoc());
  auto [it, inserted] = siteIds.try_emplace(text, unsigned(sites.size()));
  if (inserted)
    sites.push_back(text);
  return it->second;
}

std::string Emitter::argumentOf(Value value) {
  auto it = argumentIndices.find(value);
  return it != argumentIndices.end() ? it->second : "0xffffffffu";
}

std::string Emitter::checkIndex(Operation *op, Value buffer, Value index) {
  return "luisa_check_index(luisa_errors, " + argumentOf(buffer) + ", " +
         name(index) + ", " + name(buffer) + "_size, " +
         std::to_string(site(op)) + "u)";
}

void Emitter::defineAccess(Operation *op, Value result,
                           const std::string &expression, Value buffer,
                           Value index) {
  if (!options.boundsChecks)
    return define(result, expression);
  Type type = result.getType();
  std::string n = fresh("v");
  names[result] = n;
  bool aggregate = !type.isIntOrFloat() && !isVector(type);
  line() << regType(type) << " " << n << " = "
         << (aggregate ? "{0}" : "(" + regType(type) + ")(0)") << ";";
  endLine(op);
  line() << "if (" << checkIndex(op, buffer, index) << ") " << n << " = "
         << expression << ";";
  endLine(op);
}

void Emitter::checkTexel(Operation *op, Value image, const std::string &coord) {
  if (!options.boundsChecks)
    return;
  line() << "luisa_check_texel(luisa_errors, " << argumentOf(image) << ", "
         << name(image) << "_desc, " << coord << ", " << site(op) << "u);";
  endLine(op);
}

// ---------------------------------------------------------------------------
// Functions
// ---------------------------------------------------------------------------

LogicalResult Emitter::emitFunction(Operation *function) {
  auto kernel = dyn_cast<KernelOp>(function);
  inKernel = bool(kernel);
  auto iface = cast<FunctionOpInterface>(function);
  Block &entry = function->getRegion(0).front();
  names.clear();
  argumentIndices.clear();
  counter = 0;
  std::string symbol = functionName(function);
  bool errors = takesErrors(function);
  llvm::SmallVector<std::string> parameters;
  llvm::SmallVector<std::string> prologue;
  for (auto [i, argument] : llvm::enumerate(entry.getArguments())) {
    std::string n = "a" + std::to_string(i);
    names[argument] = n;
    Type type = argument.getType();
    if (auto buffer = dyn_cast<BufferType>(type)) {
      std::string element = storageType(buffer.getElementType());
      if (kernel) {
        parameters.push_back("__global " + element + " *" + n + "_data");
        parameters.push_back("uint " + n + "_offset");
        prologue.push_back("__global " + element + " *" + n + " = " + n +
                           "_data + " + n + "_offset;");
      } else {
        parameters.push_back("__global " + element + " *" + n);
      }
      parameters.push_back("uint " + n + "_size");
    } else if (isa<ImageType, VolumeType>(type)) {
      parameters.push_back("__global uchar *" + n);
      parameters.push_back("uint4 " + n + "_desc");
    } else if (auto ref = dyn_cast<RefType>(type)) {
      parameters.push_back(pointerType(ref) + n);
    } else if (isa<BindlessType, AccelType>(type)) {
      return function->emitError()
             << "OpenCL code generation takes no " << type
             << " arguments: lower them first (luisa-lower-bindless, luisa-lower-ray-queries)";
    } else if (kernel && (isBool(type) || isHalf(type))) {
      // Kernel values arrive in their storage representation.
      parameters.push_back(storageType(type) + " " + n + "_storage");
      prologue.push_back(regType(type) + " " + n + " = " +
                         fromStorage(type, n + "_storage") + ";");
    } else {
      parameters.push_back((kernel ? storageType(type) : regType(type)) + " " + n);
    }
    if (errors && isa<BufferType, ImageType, VolumeType>(type)) {
      // Errors name the kernel argument: kernels know its index, callables
      // are told it with the resource.
      if (kernel) {
        argumentIndices[argument] = std::to_string(i) + "u";
      } else {
        parameters.push_back("uint " + n + "_arg");
        argumentIndices[argument] = n + "_arg";
      }
    }
  }
  if (kernel)
    parameters.push_back("uint4 luisa_dispatch_size");
  if (errors)
    parameters.push_back("__global uint *luisa_errors");
  if (kernel) {
    auto block = kernel.getBlockSize();
    out << "__kernel __attribute__((reqd_work_group_size(" << block[0] << ", "
        << block[1] << ", " << block[2] << "))) void " << symbol << "("
        << llvm::join(parameters, ", ") << ") {\n";
    returnType = Type();
  } else {
    auto results = iface.getResultTypes();
    returnType = results.empty() ? Type() : results.front();
    out << (returnType ? regType(returnType) : std::string("void")) << " "
        << symbol << "(" << llvm::join(parameters, ", ") << ") {\n";
  }
  indent = 1;
  for (const std::string &p : prologue)
    line() << p << "\n";
  if (kernel) {
    llvm::DenseMap<Operation *, bool> memo;
    if (!usesBarrier(function, module, memo))
      line() << "if (get_global_id(0) >= luisa_dispatch_size.x || "
                "get_global_id(1) >= luisa_dispatch_size.y || "
                "get_global_id(2) >= luisa_dispatch_size.z) return;\n";
  }
  if (failed(emitBlock(entry)))
    return failure();
  out << "}\n\n";
  return success();
}

LogicalResult Emitter::emitBlock(Block &block) {
  for (Operation &op : block)
    if (failed(emitOp(op)))
      return failure();
  return success();
}

LogicalResult Emitter::emitOp(Operation &op) {
  Dialect *dialect = op.getDialect();
  if (isa_and_nonnull<arith::ArithDialect>(dialect))
    return emitArith(op);
  if (isa_and_nonnull<math::MathDialect>(dialect))
    return emitMath(op);
  if (isa_and_nonnull<vector::VectorDialect>(dialect))
    return emitVector(op);
  if (isa_and_nonnull<LuisaDialect>(dialect))
    return emitLuisa(op);
  return op.emitError() << "OpenCL code generation does not support '"
                        << op.getName() << "'";
}

// ---------------------------------------------------------------------------
// arith
// ---------------------------------------------------------------------------

LogicalResult Emitter::emitArith(Operation &op) {
  auto operand = [&](unsigned i) { return name(op.getOperand(i)); };
  auto binary = [&](const char *c) {
    Type t = op.getResult(0).getType();
    std::string e = operand(0) + " " + c + " " + operand(1);
    if (isBool(t) && !isVector(t)) {
      // bool & bool is an int in C.
      return define(op.getResult(0), "(bool)(" + e + ")"), success();
    }
    // Narrow unsigned arithmetic promotes to int: cast back.
    if (!isVector(t) && bits(t) < 32 && !t.isF16())
      e = "(" + regType(t) + ")(" + e + ")";
    define(op.getResult(0), roundHalf(t, e));
    return success();
  };
  auto signedBinary = [&](const char *c) {
    Type t = op.getResult(0).getType();
    std::string e = signedView(t, operand(0)) + " " + c + " " +
                    signedView(t, operand(1));
    define(op.getResult(0), unsignedView(t, e));
    return success();
  };
  auto builtin2 = [&](const std::string &f, bool isSigned) {
    Type t = op.getResult(0).getType();
    if (isSigned)
      define(op.getResult(0),
             unsignedView(t, f + "(" + signedView(t, operand(0)) + ", " +
                                 signedView(t, operand(1)) + ")"));
    else
      define(op.getResult(0), roundHalf(t, f + "(" + operand(0) + ", " + operand(1) + ")"));
    return success();
  };
  auto compare = [&](Type operandType, std::string e, bool negate) {
    // Scalar comparisons give an int 0/1, vector ones -1/0 of the operand's
    // element size.
    if (!isVector(operandType))
      return define(op.getResult(0), (negate ? "!(" : "(") + e + ")"), success();
    std::string v = "convert_int" + std::to_string(lanes(operandType)) + "(" + e + ")";
    define(op.getResult(0), negate ? "~" + v : v);
    return success();
  };
  auto convert = [&](Type to, std::string e) {
    if (isVector(to))
      return "convert_" + regType(to) + "(" + e + ")";
    return "(" + regType(to) + ")(" + e + ")";
  };

  return llvm::TypeSwitch<Operation *, LogicalResult>(&op)
      .Case([&](arith::ConstantOp c) {
        define(c.getResult(), constant(c.getValue(), c.getType()));
        return success();
      })
      .Case([&](arith::AddIOp) { return binary("+"); })
      .Case([&](arith::SubIOp) { return binary("-"); })
      .Case([&](arith::MulIOp) { return binary("*"); })
      .Case([&](arith::DivUIOp) { return binary("/"); })
      .Case([&](arith::RemUIOp) { return binary("%"); })
      .Case([&](arith::DivSIOp) { return signedBinary("/"); })
      .Case([&](arith::RemSIOp) { return signedBinary("%"); })
      .Case([&](arith::AndIOp) {
        Type t = op.getResult(0).getType();
        return isBool(t) && !isVector(t) ? binary("&&") : binary("&");
      })
      .Case([&](arith::OrIOp) {
        Type t = op.getResult(0).getType();
        return isBool(t) && !isVector(t) ? binary("||") : binary("|");
      })
      .Case([&](arith::XOrIOp) {
        Type t = op.getResult(0).getType();
        return isBool(t) && !isVector(t) ? binary("!=") : binary("^");
      })
      .Case([&](arith::ShLIOp) { return binary("<<"); })
      .Case([&](arith::ShRUIOp) { return binary(">>"); })
      .Case([&](arith::ShRSIOp) { return signedBinary(">>"); })
      .Case([&](arith::MinSIOp) { return builtin2("min", true); })
      .Case([&](arith::MaxSIOp) { return builtin2("max", true); })
      .Case([&](arith::MinUIOp) { return builtin2("min", false); })
      .Case([&](arith::MaxUIOp) { return builtin2("max", false); })
      .Case([&](arith::AddFOp) { return binary("+"); })
      .Case([&](arith::SubFOp) { return binary("-"); })
      .Case([&](arith::MulFOp) { return binary("*"); })
      .Case([&](arith::DivFOp) { return binary("/"); })
      .Case([&](arith::RemFOp) { return builtin2("fmod", false); })
      .Case([&](arith::MinNumFOp) { return builtin2("fmin", false); })
      .Case([&](arith::MaxNumFOp) { return builtin2("fmax", false); })
      .Case([&](arith::MinimumFOp m) -> LogicalResult {
        if (isVector(m.getType()) || !m.getType().isF32())
          return op.emitError("OpenCL code generation supports arith.minimumf on f32 scalars only");
        return builtin2("luisa_minimumf", false);
      })
      .Case([&](arith::MaximumFOp m) -> LogicalResult {
        if (isVector(m.getType()) || !m.getType().isF32())
          return op.emitError("OpenCL code generation supports arith.maximumf on f32 scalars only");
        return builtin2("luisa_maximumf", false);
      })
      .Case([&](arith::NegFOp n) {
        define(n.getResult(), "-" + operand(0));
        return success();
      })
      .Case([&](arith::CmpIOp c) {
        Type t = c.getLhs().getType();
        std::string a = operand(0), b = operand(1);
        using P = arith::CmpIPredicate;
        P p = c.getPredicate();
        bool isSigned = p == P::slt || p == P::sle || p == P::sgt || p == P::sge;
        if (isSigned) {
          a = signedView(t, a);
          b = signedView(t, b);
        }
        const char *symbol = "==";
        switch (p) {
        case P::eq: symbol = "=="; break;
        case P::ne: symbol = "!="; break;
        case P::slt: case P::ult: symbol = "<"; break;
        case P::sle: case P::ule: symbol = "<="; break;
        case P::sgt: case P::ugt: symbol = ">"; break;
        case P::sge: case P::uge: symbol = ">="; break;
        }
        return compare(t, a + " " + symbol + " " + b, false);
      })
      .Case([&](arith::CmpFOp c) -> LogicalResult {
        Type t = c.getLhs().getType();
        std::string args = "(" + operand(0) + ", " + operand(1) + ")";
        using P = arith::CmpFPredicate;
        switch (c.getPredicate()) {
        case P::OEQ: return compare(t, "isequal" + args, false);
        case P::ONE: return compare(t, "islessgreater" + args, false);
        case P::OLT: return compare(t, "isless" + args, false);
        case P::OLE: return compare(t, "islessequal" + args, false);
        case P::OGT: return compare(t, "isgreater" + args, false);
        case P::OGE: return compare(t, "isgreaterequal" + args, false);
        case P::ORD: return compare(t, "isordered" + args, false);
        case P::UNO: return compare(t, "isunordered" + args, false);
        case P::UEQ: return compare(t, "islessgreater" + args, true);
        case P::UNE: return compare(t, "isnotequal" + args, false);
        case P::ULT: return compare(t, "isgreaterequal" + args, true);
        case P::ULE: return compare(t, "isgreater" + args, true);
        case P::UGT: return compare(t, "islessequal" + args, true);
        case P::UGE: return compare(t, "isless" + args, true);
        case P::AlwaysTrue:
          define(c.getResult(), isVector(t) ? boolVector(lanes(t), "-1") : "true");
          return success();
        case P::AlwaysFalse:
          define(c.getResult(), isVector(t) ? boolVector(lanes(t), "0") : "false");
          return success();
        }
        return failure();
      })
      .Case([&](arith::SelectOp s) {
        Type t = s.getType();
        Type c = s.getCondition().getType();
        if (!isVector(c)) {
          define(s.getResult(), operand(0) + " ? " + operand(1) + " : " + operand(2));
          return success();
        }
        // select(f, t, c) wants c of the operands' element size.
        std::string condition = operand(0);
        unsigned width = isBool(t) ? 32 : (isHalf(t) ? 32 : bits(t));
        static const char *masks[] = {"char", "short", "int", "long"};
        const char *mask = masks[width == 8 ? 0 : width == 16 ? 1 : width == 32 ? 2 : 3];
        if (width != 32)
          condition = "convert_" + std::string(mask) + std::to_string(lanes(t)) + "(" +
                      condition + ")";
        define(s.getResult(), "select(" + operand(2) + ", " + operand(1) + ", " +
                                  condition + ")");
        return success();
      })
      .Case([&](arith::ExtUIOp e) {
        Type from = e.getIn().getType(), to = e.getType();
        std::string v = operand(0);
        if (isBool(from) && isVector(from))
          v = "(" + v + " & 1)";
        define(e.getResult(), convert(to, v));
        return success();
      })
      .Case([&](arith::ExtSIOp e) {
        Type from = e.getIn().getType(), to = e.getType();
        std::string v = operand(0);
        if (isBool(from)) {
          if (isVector(from))
            define(e.getResult(), convert(to, v)); // -1 / 0 already
          else
            define(e.getResult(), v + " ? (" + regType(to) + ")(0 - 1u) : (" +
                                      regType(to) + ")0");
          return success();
        }
        define(e.getResult(), convert(to, signedView(from, v)));
        return success();
      })
      .Case([&](arith::TruncIOp t) {
        Type to = t.getType();
        if (isBool(to)) {
          if (isVector(to))
            define(t.getResult(), "-" + convert(to, "(" + operand(0) + ") & 1"));
          else
            define(t.getResult(), "((" + operand(0) + ") & 1) != 0");
          return success();
        }
        define(t.getResult(), convert(to, operand(0)));
        return success();
      })
      .Case([&](arith::UIToFPOp c) {
        define(c.getResult(), roundHalf(c.getType(), convert(c.getType(), operand(0))));
        return success();
      })
      .Case([&](arith::SIToFPOp c) {
        define(c.getResult(),
               roundHalf(c.getType(),
                         convert(c.getType(), signedView(c.getIn().getType(), operand(0)))));
        return success();
      })
      .Case([&](arith::FPToUIOp c) {
        define(c.getResult(), convert(c.getType(), operand(0)));
        return success();
      })
      .Case([&](arith::FPToSIOp c) {
        // Through the signed type of the result's width, then its bits.
        Type to = c.getType();
        static const char *names[] = {"char", "short", "int", "long"};
        unsigned width = bits(to);
        std::string s = names[width == 8 ? 0 : width == 16 ? 1 : width == 32 ? 2 : 3];
        std::string v = isVector(to) ? "convert_" + s + std::to_string(lanes(to)) + "(" +
                                           operand(0) + ")"
                                     : "(" + s + ")(" + operand(0) + ")";
        define(c.getResult(), unsignedView(to, v));
        return success();
      })
      .Case([&](arith::ExtFOp c) {
        Type from = c.getIn().getType(), to = c.getType();
        if (isHalf(from) && !elementOf(to).isF64())
          define(c.getResult(), operand(0)); // f16 registers are floats
        else
          define(c.getResult(), convert(to, operand(0)));
        return success();
      })
      .Case([&](arith::TruncFOp c) {
        Type from = c.getIn().getType(), to = c.getType();
        if (isHalf(to) && elementOf(from).isF64() && !isVector(to))
          // One rounding, straight from double.
          define(c.getResult(), "luisa_f16_to_f32(luisa_f64_to_f16(" + operand(0) + "))");
        else if (isHalf(to))
          define(c.getResult(), roundHalf(to, convert(to, operand(0))));
        else
          define(c.getResult(), convert(to, operand(0)));
        return success();
      })
      .Case([&](arith::BitcastOp c) {
        Type from = c.getIn().getType(), to = c.getType();
        if (isHalf(from))
          define(c.getResult(), toStorage(from, operand(0)));
        else if (isHalf(to))
          define(c.getResult(), fromStorage(to, operand(0)));
        else
          define(c.getResult(), "as_" + regType(to) + "(" + operand(0) + ")");
        return success();
      })
      .Default([&](Operation *o) {
        return o->emitError() << "OpenCL code generation does not support '"
                              << o->getName() << "'";
      });
}

// ---------------------------------------------------------------------------
// math
// ---------------------------------------------------------------------------

LogicalResult Emitter::emitMath(Operation &op) {
  Type t = op.getResult(0).getType();
  auto call = [&](const std::string &f) {
    llvm::SmallVector<std::string> args;
    for (Value v : op.getOperands())
      args.push_back(name(v));
    define(op.getResult(0), roundHalf(t, f + "(" + llvm::join(args, ", ") + ")"));
    return success();
  };
  auto integer = [&](const std::string &f) {
    std::string e = f + "(" + name(op.getOperand(0)) + ")";
    if (!isVector(t))
      e = "(" + regType(t) + ")(" + e + ")";
    define(op.getResult(0), e);
    return success();
  };
  return llvm::TypeSwitch<Operation *, LogicalResult>(&op)
      .Case([&](math::SinOp) { return call("sin"); })
      .Case([&](math::CosOp) { return call("cos"); })
      .Case([&](math::TanOp) { return call("tan"); })
      .Case([&](math::AsinOp) { return call("asin"); })
      .Case([&](math::AcosOp) { return call("acos"); })
      .Case([&](math::AtanOp) { return call("atan"); })
      .Case([&](math::Atan2Op) { return call("atan2"); })
      .Case([&](math::SinhOp) { return call("sinh"); })
      .Case([&](math::CoshOp) { return call("cosh"); })
      .Case([&](math::TanhOp) { return call("tanh"); })
      .Case([&](math::AsinhOp) { return call("asinh"); })
      .Case([&](math::AcoshOp) { return call("acosh"); })
      .Case([&](math::AtanhOp) { return call("atanh"); })
      .Case([&](math::ExpOp) { return call("exp"); })
      .Case([&](math::Exp2Op) { return call("exp2"); })
      .Case([&](math::ExpM1Op) { return call("expm1"); })
      .Case([&](math::LogOp) { return call("log"); })
      .Case([&](math::Log2Op) { return call("log2"); })
      .Case([&](math::Log10Op) { return call("log10"); })
      .Case([&](math::Log1pOp) { return call("log1p"); })
      .Case([&](math::PowFOp) { return call("pow"); })
      .Case([&](math::SqrtOp) { return call("sqrt"); })
      .Case([&](math::RsqrtOp) { return call("rsqrt"); })
      .Case([&](math::CbrtOp) { return call("cbrt"); })
      .Case([&](math::FloorOp) { return call("floor"); })
      .Case([&](math::CeilOp) { return call("ceil"); })
      .Case([&](math::RoundOp) { return call("round"); })
      .Case([&](math::RoundEvenOp) { return call("rint"); })
      .Case([&](math::TruncOp) { return call("trunc"); })
      .Case([&](math::FmaOp) { return call("fma"); })
      .Case([&](math::AbsFOp) { return call("fabs"); })
      .Case([&](math::CopySignOp) { return call("copysign"); })
      .Case([&](math::AbsIOp) {
        // OpenCL's abs of a signed integer is already unsigned.
        std::string e = "abs(" + signedView(t, name(op.getOperand(0))) + ")";
        define(op.getResult(0), e);
        return success();
      })
      .Case([&](math::CtPopOp) { return integer("popcount"); })
      .Case([&](math::CountLeadingZerosOp) { return integer("clz"); })
      .Case([&](math::CountTrailingZerosOp) -> LogicalResult {
        if (isVector(t))
          return op.emitError("OpenCL code generation supports math.cttz on scalars only");
        return integer("luisa_ctz" + std::to_string(bits(t)));
      })
      .Default([&](Operation *o) {
        return o->emitError() << "OpenCL code generation does not support '"
                              << o->getName() << "'";
      });
}

// ---------------------------------------------------------------------------
// vector
// ---------------------------------------------------------------------------

LogicalResult Emitter::emitVector(Operation &op) {
  auto component = [&](Type vectorType, const std::string &v, int64_t i) {
    // Bool lanes are -1/0 ints.
    std::string e = v + ".s" + llvm::utohexstr(i, /*LowerCase=*/true);
    return isBool(vectorType) ? "(" + e + " != 0)" : e;
  };
  auto lane = [&](Type vectorType, const std::string &scalar) {
    return isBool(vectorType) ? "(" + scalar + " ? -1 : 0)" : scalar;
  };
  return llvm::TypeSwitch<Operation *, LogicalResult>(&op)
      .Case([&](vector::BroadcastOp b) -> LogicalResult {
        if (isVector(b.getSourceType()))
          return op.emitError("OpenCL code generation supports vector.broadcast of scalars only");
        define(b.getResult(), "(" + regType(b.getType()) + ")(" +
                                  lane(b.getType(), name(b.getSource())) + ")");
        return success();
      })
      .Case([&](vector::SplatOp s) {
        define(s.getResult(), "(" + regType(s.getType()) + ")(" +
                                  lane(s.getType(), name(s.getInput())) + ")");
        return success();
      })
      .Case([&](vector::FromElementsOp f) {
        llvm::SmallVector<std::string> parts;
        for (Value v : f.getElements())
          parts.push_back(lane(f.getType(), name(v)));
        define(f.getResult(), "(" + regType(f.getType()) + ")(" + llvm::join(parts, ", ") + ")");
        return success();
      })
      .Case([&](vector::ExtractOp e) -> LogicalResult {
        Type source = e.getSourceVectorType();
        if (e.getNumIndices() != 1)
          return op.emitError("OpenCL code generation supports 1-D vector.extract only");
        OpFoldResult position = e.getMixedPosition()[0];
        if (auto attr = dyn_cast<Attribute>(position)) {
          define(e.getResult(),
                 component(source, name(e.getVector()), cast<IntegerAttr>(attr).getInt()));
          return success();
        }
        // A run-time lane: through a private copy, as OpenCL C 1.2 vectors
        // cannot be indexed.
        std::string copy = fresh("t");
        line() << regType(source) << " " << copy << " = " << name(e.getVector()) << ";\n";
        std::string element = isBool(source) ? "int" : scalarName(elementOf(source), false);
        std::string e2 = "((" + element + " *)&" + copy + ")[" +
                         name(cast<Value>(position)) + "]";
        define(e.getResult(), isBool(source) ? "(" + e2 + " != 0)" : e2);
        return success();
      })
      .Case([&](vector::ExtractElementOp e) {
        Type source = e.getSourceVectorType();
        std::string copy = fresh("t");
        line() << regType(source) << " " << copy << " = " << name(e.getVector()) << ";\n";
        std::string element = isBool(source) ? "int" : scalarName(elementOf(source), false);
        std::string e2 = "((" + element + " *)&" + copy + ")[" + name(e.getPosition()) + "]";
        define(e.getResult(), isBool(source) ? "(" + e2 + " != 0)" : e2);
        return success();
      })
      .Case([&](vector::InsertOp i) -> LogicalResult {
        Type dest = i.getDestVectorType();
        if (i.getNumIndices() != 1 || !isa<Attribute>(i.getMixedPosition()[0]))
          return op.emitError("OpenCL code generation supports vector.insert at a constant lane only");
        int64_t p = cast<IntegerAttr>(cast<Attribute>(i.getMixedPosition()[0])).getInt();
        define(i.getResult(), name(i.getDest()));
        line() << name(i.getResult()) << ".s" << llvm::utohexstr(p, true) << " = "
               << lane(dest, name(i.getSource())) << ";\n";
        return success();
      })
      .Case([&](vector::InsertElementOp i) {
        Type dest = i.getDestVectorType();
        define(i.getResult(), name(i.getDest()));
        std::string element = isBool(dest) ? "int" : scalarName(elementOf(dest), false);
        line() << "((" << element << " *)&" << name(i.getResult()) << ")["
               << name(i.getPosition()) << "] = " << lane(dest, name(i.getSource()))
               << ";\n";
        return success();
      })
      .Case([&](vector::ShuffleOp s) {
        auto mask = s.getMask();
        Type v1 = s.getV1VectorType();
        int64_t n1 = cast<VectorType>(v1).getNumElements();
        llvm::SmallVector<std::string> parts;
        for (Attribute attr : mask) {
          int64_t m = cast<IntegerAttr>(attr).getInt();
          std::string e = m < n1 ? component(v1, name(s.getV1()), m)
                                 : component(s.getV2VectorType(), name(s.getV2()), m - n1);
          parts.push_back(lane(s.getResultVectorType(), e));
        }
        define(s.getResult(), "(" + regType(s.getResultVectorType()) + ")(" +
                                  llvm::join(parts, ", ") + ")");
        return success();
      })
      .Case([&](vector::FMAOp f) {
        define(f.getResult(), roundHalf(f.getType(), "fma(" + name(f.getLhs()) + ", " +
                                                         name(f.getRhs()) + ", " +
                                                         name(f.getAcc()) + ")"));
        return success();
      })
      .Case([&](vector::ReductionOp r) -> LogicalResult {
        Type source = r.getSourceVectorType();
        Type element = elementOf(source);
        std::string v = name(r.getVector());
        unsigned n = lanes(source);
        auto at = [&](unsigned i) { return component(source, v, i); };
        using K = vector::CombiningKind;
        std::string e = at(0);
        for (unsigned i = 1; i < n; ++i) {
          std::string x = at(i);
          switch (r.getKind()) {
          case K::ADD: e = "(" + e + " + " + x + ")"; break;
          case K::MUL: e = "(" + e + " * " + x + ")"; break;
          case K::MINUI: e = "min(" + e + ", " + x + ")"; break;
          case K::MAXUI: e = "max(" + e + ", " + x + ")"; break;
          case K::MINSI:
            e = "(" + scalarName(element, false) + ")min(" + signedView(element, e) + ", " +
                signedView(element, x) + ")";
            break;
          case K::MAXSI:
            e = "(" + scalarName(element, false) + ")max(" + signedView(element, e) + ", " +
                signedView(element, x) + ")";
            break;
          case K::MINNUMF: e = "fmin(" + e + ", " + x + ")"; break;
          case K::MAXNUMF: e = "fmax(" + e + ", " + x + ")"; break;
          case K::MINIMUMF: e = "luisa_minimumf(" + e + ", " + x + ")"; break;
          case K::MAXIMUMF: e = "luisa_maximumf(" + e + ", " + x + ")"; break;
          case K::AND: e = "(" + e + " & " + x + ")"; break;
          case K::OR: e = "(" + e + " | " + x + ")"; break;
          case K::XOR: e = "(" + e + " ^ " + x + ")"; break;
          }
          if (isHalf(element))
            e = "luisa_rh(" + e + ")";
          else if (element.isInteger() && bits(element) < 32 && !isBool(element))
            e = "(" + scalarName(element, false) + ")(" + e + ")";
        }
        if (r.getAcc())
          return op.emitError("OpenCL code generation does not support vector.reduction with an accumulator");
        if (isBool(element))
          e = "(bool)(" + e + ")";
        define(r.getResult(), e);
        return success();
      })
      .Default([&](Operation *o) {
        return o->emitError() << "OpenCL code generation does not support '"
                              << o->getName() << "'";
      });
}

// ---------------------------------------------------------------------------
// luisa
// ---------------------------------------------------------------------------

LogicalResult Emitter::emitLuisa(Operation &op) {
  auto vec3 = [](const char *f) {
    return std::string("(uint3)(") + f + "(0), " + f + "(1), " + f + "(2))";
  };
  auto member = [&](Type aggregate, const std::string &base, const std::string &index,
                    bool pointer) -> std::string {
    std::string access = pointer ? "->" : ".";
    if (isa<StructType>(aggregate))
      return base + access + "m" + index;
    if (isa<ArrayType>(aggregate))
      return base + access + "a[" + index + "]";
    if (isa<MatrixType>(aggregate))
      return base + access + "c[" + index + "]";
    return "/* not an aggregate */";
  };
  return llvm::TypeSwitch<Operation *, LogicalResult>(&op)
      .Case([&](VarOp v) {
        Type pointee = cast<RefType>(v.getType()).getPointee();
        std::string storage = fresh("l");
        if (v.getInit()) {
          line() << storageType(pointee) << " " << storage << " = "
                 << toStorage(pointee, name(v.getInit())) << ";";
        } else if (v.getUninitialized()) {
          line() << storageType(pointee) << " " << storage << ";";
        } else if (pointee.isIntOrFloat() || isVector(pointee)) {
          line() << storageType(pointee) << " " << storage << " = ("
                 << storageType(pointee) << ")(0);";
        } else {
          line() << storageType(pointee) << " " << storage << " = {0};";
        }
        endLine(&op);
        names[v.getResult()] = "(&" + storage + ")";
        return success();
      })
      .Case([&](SharedOp s) {
        Type pointee = cast<RefType>(s.getType()).getPointee();
        std::string storage = fresh("shared");
        line() << "__local " << storageType(pointee) << " " << storage << ";";
        endLine(&op);
        names[s.getResult()] = "(&" + storage + ")";
        return success();
      })
      .Case([&](LoadOp l) {
        define(l.getResult(), fromStorage(l.getType(), "*" + name(l.getRef())));
        return success();
      })
      .Case([&](StoreOp s) {
        Type t = s.getValue().getType();
        line() << "*" << name(s.getRef()) << " = " << toStorage(t, name(s.getValue())) << ";";
        endLine(&op);
        return success();
      })
      .Case([&](MemberOp m) {
        Type base = cast<RefType>(m.getBase().getType()).getPointee();
        if (isVector(base))
          names[m.getResult()] = "(((" + pointerType(cast<RefType>(m.getType())) + ")" +
                                 name(m.getBase()) + ") + " + std::to_string(m.getIndex()) + ")";
        else
          names[m.getResult()] = "(&" + member(base, name(m.getBase()),
                                               std::to_string(m.getIndex()), true) + ")";
        return success();
      })
      .Case([&](IndexOp i) {
        Type base = cast<RefType>(i.getBase().getType()).getPointee();
        auto ref = cast<RefType>(i.getType());
        std::string p = fresh("p");
        std::string target;
        if (isVector(base))
          target = "((" + pointerType(ref) + ")" + name(i.getBase()) + ") + " +
                   name(i.getIndex());
        else
          target = "&" + member(base, name(i.getBase()), name(i.getIndex()), true);
        line() << pointerType(ref) << p << " = " << target << ";";
        endLine(&op);
        names[i.getResult()] = p;
        return success();
      })
      .Case([&](MakeOp m) {
        Type t = m.getType();
        std::string n = fresh("v");
        names[m.getResult()] = n;
        line() << regType(t) << " " << n << ";";
        endLine(&op);
        for (auto [i, part] : llvm::enumerate(m.getMembers()))
          line() << member(t, n, std::to_string(i), false) << " = "
                 << toStorage(part.getType(), name(part)) << ";\n";
        return success();
      })
      .Case([&](ExtractOp e) {
        Type t = e.getAggregate().getType();
        define(e.getResult(),
               fromStorage(e.getType(), member(t, name(e.getAggregate()),
                                               std::to_string(e.getIndex()), false)));
        return success();
      })
      .Case([&](InsertOp i) {
        Type t = i.getAggregate().getType();
        define(i.getResult(), name(i.getAggregate()));
        line() << member(t, name(i.getResult()), std::to_string(i.getIndex()), false)
               << " = " << toStorage(i.getValue().getType(), name(i.getValue())) << ";\n";
        return success();
      })
      .Case([&](DispatchIdOp d) {
        define(d.getResult(), vec3("get_global_id"));
        return success();
      })
      .Case([&](ThreadIdOp d) {
        define(d.getResult(), vec3("get_local_id"));
        return success();
      })
      .Case([&](BlockIdOp d) {
        define(d.getResult(), vec3("get_group_id"));
        return success();
      })
      .Case([&](BlockSizeOp d) {
        define(d.getResult(), vec3("get_local_size"));
        return success();
      })
      .Case([&](DispatchSizeOp d) -> LogicalResult {
        if (!inKernel)
          return op.emitError("OpenCL code generation supports luisa.dispatch_size in kernels only");
        define(d.getResult(), "luisa_dispatch_size.xyz");
        return success();
      })
      .Case([&](BarrierOp) {
        line() << "barrier(CLK_LOCAL_MEM_FENCE | CLK_GLOBAL_MEM_FENCE);";
        endLine(&op);
        return success();
      })
      .Case([&](AddressReadOp) {
        return op.emitError("OpenCL C 1.2 has no buffer device addresses: lower "
                            "bindless arrays without addresses=true");
      })
      .Case([&](BufferReadOp r) {
        defineAccess(&op, r.getResult(),
                     fromStorage(r.getType(), name(r.getBuffer()) + "[" +
                                                  name(r.getIndex()) + "]"),
                     r.getBuffer(), r.getIndex());
        return success();
      })
      .Case([&](BufferWriteOp w) {
        line();
        if (options.boundsChecks)
          out << "if (" << checkIndex(&op, w.getBuffer(), w.getIndex()) << ") ";
        out << name(w.getBuffer()) << "[" << name(w.getIndex()) << "] = "
            << toStorage(w.getValue().getType(), name(w.getValue())) << ";";
        endLine(&op);
        return success();
      })
      .Case([&](BufferSizeOp s) {
        define(s.getResult(), name(s.getBuffer()) + "_size");
        return success();
      })
      .Case([&](AtomicOp a) -> LogicalResult {
        Type t = a.getType();
        std::string address = "&" + name(a.getBuffer()) + "[" + name(a.getIndex()) + "]";
        std::string v = name(a.getValue());
        auto access = [&](const std::string &e) {
          defineAccess(&op, a.getResult(), e, a.getBuffer(), a.getIndex());
        };
        using K = AtomicKind;
        K kind = a.getKind();
        if (t.isF32()) {
          std::string p = "(volatile __global float *)" + address;
          switch (kind) {
          case K::Exchange: access("atomic_xchg(" + p + ", " + v + ")"); break;
          case K::Add: access("luisa_atomic_add_f32(" + p + ", " + v + ")"); break;
          case K::Sub: access("luisa_atomic_sub_f32(" + p + ", " + v + ")"); break;
          case K::Min: access("luisa_atomic_min_f32(" + p + ", " + v + ")"); break;
          case K::Max: access("luisa_atomic_max_f32(" + p + ", " + v + ")"); break;
          default: return op.emitError("this atomic operation does not apply to floats");
          }
          return success();
        }
        bool wide = t.isInteger(64);
        if (wide)
          usesInt64Atomics = true;
        bool isSigned = kind == K::Min || kind == K::Max;
        std::string type = wide ? (isSigned ? "long" : "ulong") : (isSigned ? "int" : "uint");
        std::string prefix = wide ? "atom_" : "atomic_";
        const char *f = "add";
        switch (kind) {
        case K::Exchange: f = "xchg"; break;
        case K::Add: f = "add"; break;
        case K::Sub: f = "sub"; break;
        case K::And: f = "and"; break;
        case K::Or: f = "or"; break;
        case K::Xor: f = "xor"; break;
        case K::Min: case K::UMin: f = "min"; break;
        case K::Max: case K::UMax: f = "max"; break;
        }
        std::string call = prefix + f + "((volatile __global " + type + " *)" + address +
                           ", (" + type + ")" + v + ")";
        access("(" + regType(t) + ")" + call);
        return success();
      })
      .Case([&](AtomicCompareExchangeOp a) {
        Type t = a.getType();
        std::string address = "&" + name(a.getBuffer()) + "[" + name(a.getIndex()) + "]";
        std::string expected = name(a.getExpected()), desired = name(a.getDesired());
        auto access = [&](const std::string &e) {
          defineAccess(&op, a.getResult(), e, a.getBuffer(), a.getIndex());
        };
        if (t.isF32()) {
          access("as_float(atomic_cmpxchg((volatile __global uint *)" + address +
                 ", as_uint(" + expected + "), as_uint(" + desired + ")))");
        } else if (t.isInteger(64)) {
          usesInt64Atomics = true;
          access("atom_cmpxchg((volatile __global ulong *)" + address + ", " + expected +
                 ", " + desired + ")");
        } else {
          access("atomic_cmpxchg((volatile __global uint *)" + address + ", " + expected +
                 ", " + desired + ")");
        }
        return success();
      })
      .Case([&](ImageReadOp r) {
        Type image = r.getImage().getType();
        bool volume = isa<VolumeType>(image);
        PixelKind kind = volume ? cast<VolumeType>(image).getPixelKind()
                                : cast<ImageType>(image).getPixelKind();
        std::string coord = volume ? name(r.getCoord())
                                   : "(uint3)(" + name(r.getCoord()) + ", 0u)";
        checkTexel(&op, r.getImage(), coord);
        std::string args = name(r.getImage()) + ", " + name(r.getImage()) + "_desc, " + coord;
        if (kind == PixelKind::Float)
          define(r.getResult(), "luisa_image_read_float(" + args + ")");
        else
          define(r.getResult(), "luisa_image_read_int(" + args + ", " +
                                    (kind == PixelKind::Int ? "true" : "false") + ")");
        return success();
      })
      .Case([&](ImageWriteOp w) {
        Type image = w.getImage().getType();
        bool volume = isa<VolumeType>(image);
        PixelKind kind = volume ? cast<VolumeType>(image).getPixelKind()
                                : cast<ImageType>(image).getPixelKind();
        std::string coord = volume ? name(w.getCoord())
                                   : "(uint3)(" + name(w.getCoord()) + ", 0u)";
        checkTexel(&op, w.getImage(), coord);
        line() << (kind == PixelKind::Float ? "luisa_image_write_float("
                                            : "luisa_image_write_int(")
               << name(w.getImage()) << ", " << name(w.getImage()) << "_desc, " << coord
               << ", " << name(w.getValue()) << ");";
        endLine(&op);
        return success();
      })
      .Case([&](ImageSizeOp s) {
        bool volume = isa<VolumeType>(s.getImage().getType());
        define(s.getResult(), name(s.getImage()) + "_desc." + (volume ? "xyz" : "xy"));
        return success();
      })
      .Case([&](IsNanOp i) {
        Type t = i.getOperand().getType();
        std::string e = "isnan(" + name(i.getOperand()) + ")";
        define(i.getResult(), isVector(t) ? "convert_int" + std::to_string(lanes(t)) +
                                                "(" + e + ")"
                                          : "(" + e + " != 0)");
        return success();
      })
      .Case([&](IsInfOp i) {
        Type t = i.getOperand().getType();
        std::string e = "isinf(" + name(i.getOperand()) + ")";
        define(i.getResult(), isVector(t) ? "convert_int" + std::to_string(lanes(t)) +
                                                "(" + e + ")"
                                          : "(" + e + " != 0)");
        return success();
      })
      .Case([&](AnyOp a) {
        define(a.getResult(), "(any(" + name(a.getOperand()) + ") != 0)");
        return success();
      })
      .Case([&](AllOp a) {
        define(a.getResult(), "(all(" + name(a.getOperand()) + ") != 0)");
        return success();
      })
      .Case([&](CallOp c) {
        llvm::SmallVector<std::string> args;
        auto callee = module.lookupSymbol<CallableOp>(c.getCalleeAttr());
        bool errors = takesErrors(callee);
        for (Value v : c.getOperands()) {
          Type t = v.getType();
          args.push_back(name(v));
          if (isa<BufferType>(t))
            args.push_back(name(v) + "_size");
          else if (isa<ImageType, VolumeType>(t))
            args.push_back(name(v) + "_desc");
          if (errors && isa<BufferType, ImageType, VolumeType>(t))
            args.push_back(argumentOf(v));
        }
        if (errors)
          args.push_back("luisa_errors");
        std::string call = functionName(callee) + "(" + llvm::join(args, ", ") + ")";
        if (c.getNumResults() == 0) {
          line() << call << ";";
          endLine(&op);
        } else {
          define(c.getResult(0), call);
        }
        return success();
      })
      .Case([&](ReturnOp r) {
        if (r.getNumOperands() == 0)
          line() << "return;";
        else
          line() << "return " << name(r.getOperand(0)) << ";";
        endLine(&op);
        return success();
      })
      .Case([&](UnreachableOp) {
        // Undefined behaviour if reached; end the path so that the compiler
        // sees no missing return.
        if (returnType) {
          std::string undefined = fresh("undef");
          line() << "{ " << regType(returnType) << " " << undefined << "; return "
                 << undefined << "; } /* unreachable */";
        } else {
          line() << "return; /* unreachable */";
        }
        endLine(&op);
        return success();
      })
      .Case([&](AssumeOp a) {
        line() << "/* assume " << name(a.getCondition()) << " */";
        endLine(&op);
        return success();
      })
      .Case([&](YieldOp) { return success(); })
      .Case([&](BreakOp) {
        line() << "break;";
        endLine(&op);
        return success();
      })
      .Case([&](ContinueOp) {
        line() << "continue;";
        endLine(&op);
        return success();
      })
      .Case([&](IfOp i) -> LogicalResult {
        line() << "if (" << name(i.getCondition()) << ") {";
        endLine(&op);
        ++indent;
        if (failed(emitRegion(i.getThenRegion())))
          return failure();
        --indent;
        if (!i.getElseRegion().empty() && !i.getElseRegion().front().without_terminator().empty()) {
          line() << "} else {\n";
          ++indent;
          if (failed(emitRegion(i.getElseRegion())))
            return failure();
          --indent;
        } else if (!i.getElseRegion().empty() &&
                   !isa<YieldOp>(i.getElseRegion().front().back())) {
          line() << "} else {\n";
          ++indent;
          if (failed(emitRegion(i.getElseRegion())))
            return failure();
          --indent;
        }
        line() << "}\n";
        return success();
      })
      .Case([&](LoopOp l) -> LogicalResult {
        line() << "for (;;) {";
        endLine(&op);
        ++indent;
        if (failed(emitRegion(l.getBody())))
          return failure();
        --indent;
        line() << "}\n";
        return success();
      })
      .Case([&](ForOp f) -> LogicalResult {
        Type t = f.getLowerBound().getType();
        std::string i = fresh("i");
        names[f.getInductionVar()] = i;
        std::string lb = name(f.getLowerBound()), ub = name(f.getUpperBound()),
                    step = name(f.getStep());
        bool isUnsigned = f.getIsUnsigned();
        std::string iv = isUnsigned ? i : signedView(t, i);
        std::string ubv = isUnsigned ? ub : signedView(t, ub);
        std::string condition;
        APInt constantStep;
        if (matchPattern(f.getStep(), m_ConstantInt(&constantStep)))
          condition = constantStep.isNegative() ? iv + " > " + ubv : iv + " < " + ubv;
        else
          condition = "(" + signedView(t, step) + " > 0 ? " + iv + " < " + ubv + " : " +
                      iv + " > " + ubv + ")";
        std::string increment = i + " += " + step;
        if (bits(t) < 32)
          increment = i + " = (" + regType(t) + ")(" + i + " + " + step + ")";
        line() << "for (" << regType(t) << " " << i << " = " << lb << "; " << condition
               << "; " << increment << ") {";
        endLine(&op);
        ++indent;
        if (failed(emitRegion(f.getBody())))
          return failure();
        --indent;
        line() << "}\n";
        return success();
      })
      .Case([&](SwitchOp s) -> LogicalResult {
        Type t = s.getValue().getType();
        line() << "switch (" << name(s.getValue()) << ") {";
        endLine(&op);
        ++indent;
        auto caseLabel = [&](int64_t value) {
          APInt v(bits(t), uint64_t(value), /*isSigned=*/true);
          std::string digits = llvm::utostr(v.getZExtValue());
          return t.isInteger(64) ? digits + "ul" : digits + "u";
        };
        auto emitCase = [&](Region &region) -> LogicalResult {
          ++indent;
          if (failed(emitRegion(region)))
            return failure();
          // A region that ends normally leaves the switch (no fall-through).
          if (isa<YieldOp>(region.front().back()))
            line() << "break;\n";
          --indent;
          line() << "}\n";
          return success();
        };
        for (auto [value, region] : llvm::zip(s.getCases(), s.getCaseRegions())) {
          line() << "case " << caseLabel(value) << ": {\n";
          if (failed(emitCase(region)))
            return failure();
        }
        line() << "default: {\n";
        if (failed(emitCase(s.getDefaultRegion())))
          return failure();
        --indent;
        line() << "}\n";
        return success();
      })
      .Default([&](Operation *o) {
        return o->emitError() << "OpenCL code generation does not support '"
                              << o->getName() << "' yet";
      });
}

// ---------------------------------------------------------------------------
// Module
// ---------------------------------------------------------------------------

LogicalResult Emitter::run(std::string &result, SmallVectorImpl<KernelInfo> *kernels) {
  // Callables first, callees before callers: OpenCL C needs declarations
  // before use and has no recursion.
  llvm::SmallVector<Operation *> order;
  llvm::DenseSet<Operation *> visited;
  std::function<void(Operation *)> visit = [&](Operation *function) {
    if (!visited.insert(function).second)
      return;
    function->walk([&](CallOp call) {
      if (Operation *callee = module.lookupSymbol(call.getCalleeAttr()))
        visit(callee);
    });
    order.push_back(function);
  };
  for (Operation &op : *module.getBody())
    if (isa<CallableOp>(op))
      visit(&op);
  for (Operation &op : *module.getBody())
    if (isa<KernelOp>(op))
      visit(&op);
  for (Operation *function : order)
    if (failed(emitFunction(function)))
      return failure();

  if (kernels) {
    llvm::DenseMap<Operation *, bool> memo;
    for (auto kernel : module.getOps<KernelOp>()) {
      KernelInfo &info = kernels->emplace_back();
      info.name = kernel.getSymName().str();
      info.entryName = functionName(kernel);
      info.dimension = kernel.getDimension();
      for (auto [i, extent] : llvm::enumerate(kernel.getBlockSize()))
        if (i < 3)
          info.blockSize[i] = extent;
      info.usesBarrier = usesBarrier(kernel, module, memo);
      unsigned parameter = 0;
      for (Type type : kernel.getArgumentTypes()) {
        ArgumentInfo &arg = info.arguments.emplace_back();
        arg.firstParameter = parameter;
        if (auto buffer = dyn_cast<BufferType>(type)) {
          arg.kind = ArgumentInfo::Kind::Buffer;
          arg.elementStride = getTypeLayout(buffer.getElementType())->size;
          parameter += 3;
        } else if (auto image = dyn_cast<ImageType>(type)) {
          arg.kind = ArgumentInfo::Kind::Image;
          arg.pixelKind = unsigned(image.getPixelKind());
          parameter += 2;
        } else if (auto volume = dyn_cast<VolumeType>(type)) {
          arg.kind = ArgumentInfo::Kind::Volume;
          arg.pixelKind = unsigned(volume.getPixelKind());
          parameter += 2;
        } else {
          TypeLayout layout = *getTypeLayout(type);
          arg.size = layout.size;
          arg.alignment = layout.alignment;
          parameter += 1;
        }
      }
      info.dispatchSizeParameter = parameter;
      if (takesErrors(kernel)) {
        info.errorsParameter = parameter + 1;
        info.sites = sites;
      }
    }
  }

  std::string header = "/* Generated by Luisa's OpenCL code generator from the luisa "
                       "dialect. */\n";
  if (usesDouble)
    header += "#pragma OPENCL EXTENSION cl_khr_fp64 : enable\n";
  if (usesInt64Atomics)
    header += "#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable\n"
              "#pragma OPENCL EXTENSION cl_khr_int64_extended_atomics : enable\n";
  header += kPreamble;
  if (options.boundsChecks) {
    header += kBoundsCheckPreamble;
    if (options.locationComments && !sites.empty()) {
      header += "/* Bounds-check sites (luisa_errors[5]):\n";
      for (auto [i, text] : llvm::enumerate(sites)) {
        std::string safe = text;
        for (size_t at = 0; (at = safe.find("*/", at)) != std::string::npos;)
          safe.replace(at, 2, "* /");
        std::replace(safe.begin(), safe.end(), '\n', ' ');
        header += "   " + std::to_string(i) + ": " + safe + "\n";
      }
      header += "*/\n";
    }
  }
  if (usesDouble)
    header += "inline ushort luisa_f64_to_f16(double x) {\n  ushort h;\n"
              "  vstore_half_rte(x, 0, (half *)&h);\n  return h;\n}\n";
  result = header + "\n" + typedefs + (typedefs.empty() ? "" : "\n") + body;
  return success();
}

} // namespace

FailureOr<std::string> translateToOpenCL(ModuleOp module, const CodegenOptions &options,
                                         SmallVectorImpl<KernelInfo> *kernels) {
  PassManager pm(module.getContext());
  pm.addPass(createExpandMath());
  if (failed(pm.run(module)))
    return failure();
  Emitter emitter(module, options);
  std::string source;
  if (failed(emitter.run(source, kernels)))
    return failure();
  return source;
}

std::string buildOptions(const CodegenOptions &options) {
  std::string result = "-cl-std=CL1.2 -cl-fp32-correctly-rounded-divide-sqrt";
  if (options.fastMath)
    result += " -cl-fast-relaxed-math";
  return result;
}

void registerToOpenCLTranslation() {
  static llvm::cl::opt<bool> fastMath(
      "luisa-opencl-fast-math", llvm::cl::desc("OpenCL: build with fast math"),
      llvm::cl::init(false));
  static llvm::cl::opt<bool> noLocations(
      "luisa-opencl-no-locations",
      llvm::cl::desc("OpenCL: no // file:line comments"), llvm::cl::init(false));
  static llvm::cl::opt<bool> boundsChecks(
      "luisa-opencl-bounds-checks",
      llvm::cl::desc("OpenCL: check buffer indices and texel coordinates, "
                     "recording errors in luisa_errors"),
      llvm::cl::init(false));
  TranslateFromMLIRRegistration registration(
      "luisa-to-opencl", "translate the luisa dialect to OpenCL C 1.2",
      [](Operation *op, raw_ostream &output) -> LogicalResult {
        auto module = dyn_cast<ModuleOp>(op);
        if (!module)
          return op->emitError("expected a module");
        CodegenOptions options;
        options.fastMath = fastMath;
        options.boundsChecks = boundsChecks;
        options.locationComments = !noLocations;
        FailureOr<std::string> source = translateToOpenCL(module, options);
        if (failed(source))
          return failure();
        output << "// build options: " << buildOptions(options) << "\n" << *source;
        return success();
      },
      [](DialectRegistry &registry) { registerLuisaDialects(registry); });
}

} // namespace luisa::opencl

//===- prepared_shader.h - what every backend starts a shader from -*- C++ -*-===//
//
// Backend-internal (it sees MLIR; the runtime's public headers do not):
// parses a ShaderModule's bytecode into a context of its own, finds the
// kernel, runs the IR pass pipeline the ShaderOption names (with the host's
// tag sets), for backends that trace rays in the kernel after lowering the
// ray queries to the traversal library (accel_traversal.h), and reads the
// resource usage the pipeline annotated. Errors are
// RuntimeErrors that name the kernel and quote the IR diagnostics.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/ir/LuisaOps.h"
#include "luisa/runtime/rhi/device_interface.h"

#include "mlir/IR/BuiltinOps.h"
#include "mlir/IR/Diagnostics.h"
#include "mlir/IR/MLIRContext.h"
#include "mlir/IR/OwningOpRef.h"

#include <string>
#include <vector>

namespace luisa::compute::backend {

class PreparedShader {
public:
  /// With `ray_query_library` (MLIR bytecode, accel_traversal.h), ray
  /// queries are lowered to calls of it before the pipeline runs; with
  /// `bindless_library` (bindless_heap.h), bindless arrays to heap reads
  /// (buffers at device addresses with `bindless_addresses`).
  PreparedShader(const ShaderModule &module, const ShaderOption &option,
                 const std::string *ray_query_library = nullptr,
                 const std::string *bindless_library = nullptr,
                 bool bindless_addresses = false);
  PreparedShader(const PreparedShader &) = delete;
  PreparedShader &operator=(const PreparedShader &) = delete;

  [[nodiscard]] mlir::ModuleOp module() { return *_module; }
  [[nodiscard]] luisa::ir::KernelOp kernel() { return _kernel; }
  /// "@name (defined at file:line)", for error messages.
  [[nodiscard]] const std::string &display_name() const noexcept { return _display_name; }
  /// How the kernel uses each argument, in argument order.
  [[nodiscard]] const std::vector<ResourceUsage> &usage() const noexcept { return _usage; }
  /// The diagnostics reported so far (each on its own indented line).
  [[nodiscard]] const std::string &diagnostics() const noexcept { return _diagnostics; }

private:
  mlir::MLIRContext _context;
  std::string _diagnostics;
  mlir::ScopedDiagnosticHandler _handler;
  mlir::OwningOpRef<mlir::ModuleOp> _module;
  luisa::ir::KernelOp _kernel;
  std::string _display_name;
  std::vector<ResourceUsage> _usage;
};

} // namespace luisa::compute::backend

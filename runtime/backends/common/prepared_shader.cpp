//===- prepared_shader.cpp - what every backend starts a shader from ------===//

#include "prepared_shader.h"

#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/ModuleIO.h"
#include "luisa/passes/Passes.h"
#include "luisa/runtime/error.h"

#include "llvm/Support/MemoryBuffer.h"
#include "llvm/Support/SourceMgr.h"
#include "llvm/Support/raw_ostream.h"

namespace luisa::compute::backend {

namespace {

mlir::DialectRegistry luisa_registry() {
  mlir::DialectRegistry registry;
  luisa::ir::registerLuisaDialects(registry);
  return registry;
}

} // namespace

PreparedShader::PreparedShader(const ShaderModule &module, const ShaderOption &option,
                               const std::string *ray_query_library,
                               const std::string *bindless_library,
                               bool bindless_addresses)
    : _context{luisa_registry(), mlir::MLIRContext::Threading::DISABLED},
      _handler{&_context, [this](mlir::Diagnostic &d) {
                 llvm::raw_string_ostream os(_diagnostics);
                 os << "\n  " << d.getLocation() << ": " << d;
                 return mlir::success();
               }} {
  std::string where = "kernel @" + module.kernel_symbol;
  llvm::SourceMgr sources;
  sources.AddNewSourceBuffer(
      llvm::MemoryBuffer::getMemBuffer(module.bytecode, module.kernel_symbol,
                                       /*RequiresNullTerminator=*/false),
      llvm::SMLoc());
  _module = luisa::ir::parseModule(sources, &_context);
  if (!_module)
    throw RuntimeError(where + ": the kernel's IR is invalid:" + _diagnostics);
  _kernel = _module->lookupSymbol<luisa::ir::KernelOp>(module.kernel_symbol);
  if (!_kernel)
    throw RuntimeError(where + ": the module holds no such kernel");
  _display_name = "@" + _kernel.getSymName().str();
  if (auto file = mlir::dyn_cast<mlir::FileLineColLoc>(_kernel.getLoc()))
    _display_name += " (defined at " + file.getFilename().str() + ":" +
                     std::to_string(file.getLine()) + ")";

  // The device libraries the module links, written in the DSL.
  auto link = [&](const std::string *bytecode, const char *name, auto lower) {
    if (!bytecode)
      return;
    llvm::SourceMgr library_sources;
    library_sources.AddNewSourceBuffer(
        llvm::MemoryBuffer::getMemBuffer(*bytecode, name, /*RequiresNullTerminator=*/false),
        llvm::SMLoc());
    mlir::OwningOpRef<mlir::ModuleOp> library = luisa::ir::parseModule(library_sources, &_context);
    std::string error;
    if (!library || mlir::failed(lower(*_module, *library, error)))
      throw RuntimeError(where + ": cannot link the " + name + " library: " + error + _diagnostics);
  };
  link(ray_query_library, "ray traversal", luisa::ir::lowerRayQueries);
  link(bindless_library, "bindless",
       [&](mlir::ModuleOp m, mlir::ModuleOp library, std::string &error) {
         return luisa::ir::lowerBindless(m, library, error, bindless_addresses);
       });
  std::vector<luisa::ir::TagSet> tag_sets;
  for (const ShaderTagSet &set : option.tag_sets)
    tag_sets.push_back({set.interface, std::vector<int64_t>(set.tags.begin(), set.tags.end())});
  std::string pipeline_error;
  if (mlir::failed(luisa::ir::runShaderPipeline(*_module, _kernel, option.pipeline, tag_sets,
                                                pipeline_error)))
    throw RuntimeError(where + ": " + pipeline_error + _diagnostics);
  for (unsigned i = 0; i < _kernel.getNumArguments(); ++i) {
    std::optional<luisa::ir::Usage> usage = luisa::ir::getArgumentUsage(_kernel, i);
    _usage.push_back(usage ? static_cast<ResourceUsage>(*usage) : ResourceUsage::NONE);
  }
}

} // namespace luisa::compute::backend

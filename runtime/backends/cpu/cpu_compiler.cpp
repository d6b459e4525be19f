//===- cpu_compiler.cpp - kernels to machine code with ORC LLJIT ----------===//

#include "cpu_device.h"
#include "prepared_shader.h"

#include <cstdlib>

#include "../common/bindless_heap.h"
#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/LuisaOps.h"
#include "luisa/ir/ModuleIO.h"
#include "luisa/passes/Passes.h"
#include "luisa/runtime/error.h"

#include "mlir/IR/MLIRContext.h"
#include "mlir/IR/OperationSupport.h"
#include "mlir/Pass/PassManager.h"

#include "llvm/Config/llvm-config.h"
#include "llvm/ExecutionEngine/Orc/ExecutionUtils.h"
#include "llvm/IR/LegacyPassManager.h"
#include "llvm/Support/raw_ostream.h"
#include "llvm/Target/TargetMachine.h"
#include "llvm/ExecutionEngine/Orc/JITTargetMachineBuilder.h"
#include "llvm/ExecutionEngine/Orc/LLJIT.h"
#include "llvm/ExecutionEngine/Orc/ThreadSafeModule.h"
#include "llvm/IR/LLVMContext.h"
#include "llvm/IR/Module.h"
#include "llvm/Support/MemoryBuffer.h"
#include "llvm/Support/TargetSelect.h"

namespace luisa::compute::cpu {

namespace {

std::string to_string(llvm::Error error) {
  std::string message;
  llvm::handleAllErrors(std::move(error), [&](const llvm::ErrorInfoBase &e) {
    message += e.message();
  });
  return message;
}

/// "@symbol (defined at file:line)" for messages about a kernel.

/// The functions compiled kernels call, by name.
llvm::orc::SymbolMap runtime_symbols(llvm::orc::LLJIT &jit) {
  llvm::orc::SymbolMap symbols;
  auto define = [&](const char *name, auto *function) {
    symbols[jit.mangleAndIntern(name)] = {
        llvm::orc::ExecutorAddr::fromPtr(function),
        llvm::JITSymbolFlags::Exported | llvm::JITSymbolFlags::Callable};
  };
  namespace abi = luisa::cpu::abi;
  define(abi::kBarrierFunction, &luisa_cpu_barrier);
  define(abi::kBoundsErrorFunction, &luisa_cpu_bounds_error);
  define(abi::kImageReadFloatFunction, &luisa_cpu_image_read_float);
  define(abi::kImageReadIntFunction, &luisa_cpu_image_read_int);
  define(abi::kImageWriteFloatFunction, &luisa_cpu_image_write_float);
  define(abi::kImageWriteIntFunction, &luisa_cpu_image_write_int);
  define(abi::kTraceClosestFunction, &luisa_cpu_trace_closest);
  define(abi::kTraceAnyFunction, &luisa_cpu_trace_any);
  define(abi::kInstanceTransformFunction, &luisa_cpu_instance_transform);
  return symbols;
}


} // namespace

CpuDevice::CpuDevice()
    : _disk_cache{std::make_unique<ShaderCache>(ShaderCache::default_directory() / "cpu")},
      _embree{create_embree_device()} {}

CpuDevice::~CpuDevice() noexcept {
  // Streams first: their workers may still run kernels of the shaders; then
  // the shaders release their code from the JIT, and the geometry goes
  // before its Embree device.
  _streams.clear();
  _shaders.clear();
  _accels.clear();
  _meshes.clear();
  release_analytic_scenes();
  release_embree_device(_embree);
}

CpuShader::~CpuShader() {
  if (jit && library)
    llvm::consumeError(jit->getExecutionSession().removeJITDylib(*library));
}

std::vector<ResourceUsage> CpuDevice::shader_argument_usage(uint64_t handle) const {
  std::shared_ptr<CpuShader> shader = _shaders.find(handle);
  return shader ? shader->usage : std::vector<ResourceUsage>{};
}

ResourceCreationInfo CpuDevice::create_shader(const ShaderModule &module,
                                              const ShaderOption &option) {
  std::string where = "kernel @" + module.kernel_symbol;
  backend::PreparedShader prepared{module, option, nullptr, &backend::bindless_library(),
                                  /*bindless_addresses=*/true};
  mlir::ModuleOp ir = prepared.module();
  const std::string &diagnostics = prepared.diagnostics();
  auto shader = std::make_shared<CpuShader>();
  shader->display_name = prepared.display_name();
  shader->usage = prepared.usage();
  for (luisa::cpu::KernelInfo &info : luisa::cpu::getKernelInfo(ir))
    if (info.name == module.kernel_symbol)
      shader->info = std::move(info);

  std::lock_guard lock{_jit_mutex};
  if (!_jit) {
    llvm::InitializeNativeTarget();
    llvm::InitializeNativeTargetAsmPrinter();
    auto target = llvm::orc::JITTargetMachineBuilder::detectHost();
    if (!target)
      throw RuntimeError("cannot target the host CPU: " +
                         to_string(target.takeError()));
    target->setCodeGenOptLevel(llvm::CodeGenOptLevel::Aggressive);
    _target_description = target->getTargetTriple().str() + " " + target->getCPU() +
                          " " + target->getFeatures().getString();
    auto machine = target->createTargetMachine();
    if (!machine)
      throw RuntimeError("cannot target the host CPU: " +
                         to_string(machine.takeError()));
    _target_machine = std::move(*machine);
    auto jit = llvm::orc::LLJITBuilder()
                   .setJITTargetMachineBuilder(std::move(*target))
                   .create();
    if (!jit)
      throw RuntimeError("cannot create the JIT: " + to_string(jit.takeError()));
    _jit = std::move(*jit);
  }

  // The object code, from the shader cache or compiled now: the IR after
  // the pipeline (printed with its locations), the options, the LLVM
  // version and the host CPU decide it.
  luisa::cpu::CodegenOptions options;
  options.fastMath = option.fast_math;
  options.optLevel = std::min<uint32_t>(option.opt_level, 3);
  options.boundsChecks = option.bounds_checks;
  std::string ir_text;
  {
    llvm::raw_string_ostream os(ir_text);
    mlir::OpPrintingFlags flags;
    flags.enableDebugInfo();
    ir->print(os, flags);
  }
  std::string cache_key = ShaderCache::key(
      {"cpu-object", LLVM_VERSION_STRING, _target_description,
       std::to_string(options.fastMath) + std::to_string(options.optLevel) +
           std::to_string(options.boundsChecks),
       ir_text});
  std::optional<std::string> object = _disk_cache->load(cache_key);
  if (object) {
    ++_objects_loaded;
  } else {
    auto llvm_context = std::make_unique<llvm::LLVMContext>();
    std::unique_ptr<llvm::Module> llvm_module =
        luisa::cpu::translateToLLVMIR(ir, *llvm_context, options);
    if (!llvm_module)
      throw RuntimeError("cannot compile kernel " + shader->display_name +
                         " for the cpu:" + diagnostics);
    llvm_module->setDataLayout(_target_machine->createDataLayout());
    llvm_module->setTargetTriple(_target_machine->getTargetTriple().str());
    luisa::cpu::optimizeModule(*llvm_module, options.optLevel, _target_machine.get());
    llvm::SmallVector<char, 0> buffer;
    {
      llvm::raw_svector_ostream os(buffer);
      llvm::legacy::PassManager emit;
      if (_target_machine->addPassesToEmitFile(emit, os, nullptr,
                                               llvm::CodeGenFileType::ObjectFile))
        throw RuntimeError(where + ": the host target cannot emit object code");
      emit.run(*llvm_module);
    }
    object = std::string(buffer.begin(), buffer.end());
    _disk_cache->store(cache_key, *object);
  }

  // One library per shader: kernels of different shaders may share names.
  auto library = _jit->createJITDylib("shader" + std::to_string(_library_counter++));
  if (!library)
    throw RuntimeError(where + ": " + to_string(library.takeError()));
  llvm::orc::JITDylib &dylib = *library;
  if (auto error = dylib.define(llvm::orc::absoluteSymbols(runtime_symbols(*_jit))))
    throw RuntimeError(where + ": " + to_string(std::move(error)));
  // libm for the transcendental functions.
  auto process = llvm::orc::DynamicLibrarySearchGenerator::GetForCurrentProcess(
      _jit->getDataLayout().getGlobalPrefix());
  if (!process)
    throw RuntimeError(where + ": " + to_string(process.takeError()));
  dylib.addGenerator(std::move(*process));
  if (auto error = _jit->addObjectFile(
          dylib, llvm::MemoryBuffer::getMemBufferCopy(*object, module.kernel_symbol)))
    throw RuntimeError(where + ": " + to_string(std::move(error)));
  auto entry = _jit->lookup(dylib, shader->info.entrySymbol);
  if (!entry)
    throw RuntimeError("cannot compile kernel " + shader->display_name +
                       " for the cpu: " + to_string(entry.takeError()));
  if (shader->info.usesBarrier)
    shader->thread_entry = entry->toPtr<luisa::cpu::ThreadEntry>();
  else
    shader->block_entry = entry->toPtr<luisa::cpu::BlockRangeEntry>();
  shader->library = &dylib;
  shader->jit = _jit.get();

  uint64_t handle = next_handle();
  {
    _shaders.insert(handle, shader);
  }
  return {handle, nullptr};
}

} // namespace luisa::compute::cpu

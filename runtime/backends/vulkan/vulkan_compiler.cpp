//===- vulkan_compiler.cpp - kernels to compute pipelines ------------------===//
//
// The ShaderModule's bytecode is parsed into a private MLIRContext and run
// through the IR pass pipeline (backend::PreparedShader), emitted as SPIR-V
// by codegen/spirv (which validates it), then built into a compute pipeline
// by VulkanDevice::create_shader_from_spirv, with a VkPipelineCache kept in
// the ShaderCache.
//
//===----------------------------------------------------------------------===//

#include "vulkan_device.h"
#include "prepared_shader.h"

#include "../common/accel_traversal.h"
#include "../common/bindless_heap.h"
#include "luisa/codegen/spirv/SpirvCodegen.h"
#include "luisa/runtime/error.h"

#include <cstdlib>
#include <fstream>

namespace luisa::compute::vulkan {

namespace {

VulkanArgument::Kind convert(luisa::spirv::ArgumentInfo::Kind kind) {
  using K = luisa::spirv::ArgumentInfo::Kind;
  switch (kind) {
  case K::Value:
    return VulkanArgument::Kind::Value;
  case K::Buffer:
    return VulkanArgument::Kind::Buffer;
  case K::Image:
    return VulkanArgument::Kind::Image;
  case K::Volume:
    return VulkanArgument::Kind::Volume;
  }
  return VulkanArgument::Kind::Value;
}

} // namespace

ResourceCreationInfo VulkanDevice::create_shader(const ShaderModule &module,
                                                 const ShaderOption &option) {
  backend::PreparedShader prepared{module, option, &backend::accel_traversal_library(),
                                  &backend::bindless_library(),
                                  _core->features.buffer_device_address};
  std::string failure = "cannot compile kernel " + prepared.display_name() + " for vulkan:";
  // spirv-opt would only add compile time: the drivers optimize themselves.
  luisa::spirv::CodegenOptions options;
  options.fastMath = option.fast_math;
  // The precise math library computes in f64 with 64-bit integers; without
  // them the driver's GLSL.std.450 built-ins serve (docs/runtime.md).
  options.preciseMath = _core->features.float64 && _core->features.int64;
  options.optimize = false;
  options.boundsChecks = option.bounds_checks;
  options.debugLocations = true;
  llvm::SmallVector<luisa::spirv::KernelInfo> kernels;
  mlir::FailureOr<std::vector<uint32_t>> binary =
      luisa::spirv::translateToSpirv(prepared.module(), options, &kernels);
  if (mlir::failed(binary))
    throw RuntimeError(failure + prepared.diagnostics());
  const luisa::spirv::KernelInfo *kernel = nullptr;
  for (const luisa::spirv::KernelInfo &k : kernels)
    if (k.name == module.kernel_symbol)
      kernel = &k;
  if (!kernel)
    throw RuntimeError(failure + " the code generator reported no such kernel");
  VulkanKernelInfo info;
  info.name = kernel->name;
  info.block_size = kernel->blockSize;
  info.uses_barrier = kernel->usesBarrier;
  info.argument_buffer_size = kernel->argumentBufferSize;
  info.shared_memory_bytes = kernel->sharedMemoryBytes;
  info.capabilities = kernel->capabilities;
  info.errors_binding = kernel->errorsBinding;
  info.sites = kernel->sites;
  for (const luisa::spirv::ArgumentInfo &a : kernel->arguments)
    info.arguments.push_back({convert(a.kind), a.size, a.alignment, a.elementStride,
                              a.pixelKind, a.offset, a.binding, a.rawBinding});

  // For looking at what the code generator emitted.
  if (const char *dump = std::getenv("LUISA_VULKAN_DUMP_DIR"); dump && *dump) {
    std::string base = std::string(dump) + "/" + module.kernel_symbol;
    std::ofstream spv{base + ".spv", std::ios::binary};
    spv.write(reinterpret_cast<const char *>(binary->data()),
              std::streamsize(binary->size() * sizeof(uint32_t)));
    std::ofstream text{base + ".spvasm"};
    text << luisa::spirv::disassemble(*binary);
  }
  std::string key = std::string("fast_math=") + (options.fastMath ? "1" : "0") +
                    ";precise_math=" + (options.preciseMath ? "1" : "0") +
                    ";bounds_checks=" + (options.boundsChecks ? "1" : "0") +
                    ";optimize=" + (options.optimize ? "1" : "0");
  return create_shader_from_spirv(*binary, info, prepared.display_name(), prepared.usage(),
                                  key);
}

} // namespace luisa::compute::vulkan

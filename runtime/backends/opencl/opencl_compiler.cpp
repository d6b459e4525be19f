//===- opencl_compiler.cpp - kernels to OpenCL programs -------------------===//
//
// The ShaderModule's bytecode is parsed into a private MLIRContext, run
// through the IR pass pipeline (ShaderOption::pipeline, LUISA_PIPELINE) and
// luisa-expand-math, printed as OpenCL C by codegen/opencl and built with
// clBuildProgram. Built programs are cached in memory by
// (device, build options, source).
//
//===----------------------------------------------------------------------===//

#include "opencl_device.h"
#include "prepared_shader.h"

#include "../common/accel_traversal.h"
#include "../common/bindless_heap.h"
#include "luisa/codegen/opencl/OpenCLCodegen.h"
#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/LuisaOps.h"
#include "luisa/ir/ModuleIO.h"
#include "luisa/passes/Passes.h"
#include "luisa/runtime/error.h"

#include "mlir/IR/MLIRContext.h"

#include "llvm/Support/MemoryBuffer.h"

#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

namespace luisa::compute::opencl {

namespace {

/// "@symbol (defined at file:line)" for messages about a kernel.

OclArgument::Kind convert(luisa::opencl::ArgumentInfo::Kind kind) {
  using K = luisa::opencl::ArgumentInfo::Kind;
  switch (kind) {
  case K::Value:
    return OclArgument::Kind::Value;
  case K::Buffer:
    return OclArgument::Kind::Buffer;
  case K::Image:
    return OclArgument::Kind::Image;
  case K::Volume:
    return OclArgument::Kind::Volume;
  }
  return OclArgument::Kind::Value;
}

std::vector<std::string> split_lines(const std::string &text) {
  std::vector<std::string> lines;
  std::string line;
  std::istringstream in{text};
  while (std::getline(in, line))
    lines.push_back(line);
  return lines;
}

bool same_file(const std::string &a, const std::string &b) {
  if (a == b)
    return true;
  // One may be a suffix path of the other ("main.cpp" vs "/x/main.cpp").
  const std::string &shorter = a.size() < b.size() ? a : b;
  const std::string &longer = a.size() < b.size() ? b : a;
  return longer.size() > shorter.size() &&
         longer.compare(longer.size() - shorter.size(), shorter.size(),
                        shorter) == 0 &&
         longer[longer.size() - shorter.size() - 1] == '/';
}

} // namespace

/// The build log, then each `file:line:col` it references with the line(s)
/// of the generated source it stands for: the source's own lines, or the
/// lines a `#line` directive attributes to a DSL file.
std::string describe_build_log(const std::string &log, const std::string &source) {
  std::vector<std::string> lines = split_lines(source);
  struct Presumed {
    std::string file; // empty: the generated source itself
    unsigned line;
  };
  std::vector<Presumed> presumed(lines.size());
  std::set<std::string> directive_files;
  {
    static const std::regex directive{R"(^\s*#\s*line\s+(\d+)(\s+\"([^\"]*)\")?)"};
    std::string file;
    unsigned next = 1;
    for (size_t i = 0; i < lines.size(); ++i) {
      presumed[i] = {file, next++};
      std::smatch m;
      if (std::regex_search(lines[i], m, directive)) {
        next = unsigned(std::stoul(m[1].str()));
        if (m[3].matched) {
          file = m[3].str();
          directive_files.insert(file);
        }
      }
    }
  }

  std::string result = "build log:\n" + log;
  if (!result.empty() && result.back() != '\n')
    result += '\n';
  static const std::regex reference{R"(([^\s:'"]+):(\d+):(\d+))"};
  std::set<std::string> seen;
  std::string quoted;
  size_t references = 0;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), reference);
       it != std::sregex_iterator() && references < 20; ++it) {
    const std::smatch &m = *it;
    std::string ref = m[0].str();
    if (!seen.insert(ref).second)
      continue;
    ++references;
    std::string file = m[1].str();
    unsigned line = unsigned(std::stoul(m[2].str()));
    bool dsl_file = false;
    std::string matched_directive_file;
    for (const std::string &f : directive_files)
      if (same_file(f, file)) {
        dsl_file = true;
        matched_directive_file = f;
      }
    std::vector<size_t> hits;
    for (size_t i = 0; i < lines.size(); ++i)
      if (presumed[i].line == line &&
          (dsl_file ? presumed[i].file == matched_directive_file
                    : presumed[i].file.empty()))
        hits.push_back(i);
    if (hits.empty() && !dsl_file && line >= 1 && line <= lines.size())
      hits.push_back(line - 1);
    quoted += "  " + ref + ":";
    if (hits.empty()) {
      quoted += " (not a line of the generated source)\n";
      continue;
    }
    quoted += hits.size() == 1 ? "\n" : " one of\n";
    for (size_t k = 0; k < hits.size() && k < 4; ++k) {
      std::string text = lines[hits[k]];
      if (text.size() > 240)
        text = text.substr(0, 240) + " ...";
      quoted += "    generated line " + std::to_string(hits[k] + 1) + ": " +
                text + "\n";
    }
    if (hits.size() > 4)
      quoted += "    (and " + std::to_string(hits.size() - 4) +
                " more generated lines)\n";
  }
  if (!quoted.empty())
    result += "the generated source at the places the log names:\n" + quoted;
  return result;
}

cl_program OclDevice::build_program(const std::string &source,
                                    const std::string &options,
                                    const std::string &kernel_name) {
  std::string key = _name;
  key += '\0';
  key += options;
  key += '\0';
  key += source;
  {
    std::lock_guard lock{_cache_mutex};
    auto it = _program_cache.find(key);
    if (it != _program_cache.end()) {
      clRetainProgram(it->second);
      return it->second;
    }
  }
  std::string what = "cannot compile kernel " + kernel_name + " for opencl";
  // The program binary from an earlier build, in this or another process.
  std::string disk_key =
      ShaderCache::key({"opencl-program", _name, _driver_version, options, source});
  if (std::optional<std::string> binary = _disk_cache->load(disk_key)) {
    const auto *bits = reinterpret_cast<const unsigned char *>(binary->data());
    size_t size = binary->size();
    cl_int binary_status = CL_SUCCESS, status = CL_SUCCESS;
    cl_program cached = clCreateProgramWithBinary(_context, 1, &_device, &size, &bits,
                                                  &binary_status, &status);
    if (status == CL_SUCCESS && binary_status == CL_SUCCESS &&
        clBuildProgram(cached, 1, &_device, options.c_str(), nullptr, nullptr) ==
            CL_SUCCESS) {
      ++_programs_built;
      ++_programs_loaded;
      std::lock_guard lock{_cache_mutex};
      auto [it, inserted] = _program_cache.emplace(key, cached);
      if (!inserted) {
        clReleaseProgram(cached);
        cached = it->second;
      }
      clRetainProgram(cached);
      return cached;
    }
    // A binary the driver no longer takes: build from source and replace it.
    if (cached)
      clReleaseProgram(cached);
  }
  const char *text = source.c_str();
  size_t length = source.size();
  cl_int status = CL_SUCCESS;
  cl_program program =
      clCreateProgramWithSource(_context, 1, &text, &length, &status);
  check(status, "clCreateProgramWithSource", what);
  status = clBuildProgram(program, 1, &_device, options.c_str(), nullptr, nullptr);
  if (status != CL_SUCCESS) {
    std::string log;
    size_t size = 0;
    if (clGetProgramBuildInfo(program, _device, CL_PROGRAM_BUILD_LOG, 0,
                              nullptr, &size) == CL_SUCCESS &&
        size > 0) {
      log.resize(size);
      clGetProgramBuildInfo(program, _device, CL_PROGRAM_BUILD_LOG, size,
                            log.data(), nullptr);
      while (!log.empty() && log.back() == '\0')
        log.pop_back();
    }
    clReleaseProgram(program);
    throw RuntimeError(what + ": clBuildProgram failed with " +
                       error_name(status) + " on " + _name + " (options \"" +
                       options + "\"); " + describe_build_log(log, source));
  }
  ++_programs_built;
  size_t binary_size = 0;
  if (clGetProgramInfo(program, CL_PROGRAM_BINARY_SIZES, sizeof(binary_size),
                       &binary_size, nullptr) == CL_SUCCESS &&
      binary_size > 0) {
    std::string binary(binary_size, '\0');
    auto *bits = reinterpret_cast<unsigned char *>(binary.data());
    if (clGetProgramInfo(program, CL_PROGRAM_BINARIES, sizeof(bits), &bits, nullptr) ==
        CL_SUCCESS)
      _disk_cache->store(disk_key, binary);
  }
  std::lock_guard lock{_cache_mutex};
  auto [it, inserted] = _program_cache.emplace(key, program);
  if (!inserted) {
    // Another thread built the same program meanwhile: use the cached one.
    clReleaseProgram(program);
    program = it->second;
  }
  clRetainProgram(program);
  return program;
}

ResourceCreationInfo OclDevice::create_shader(const ShaderModule &module,
                                              const ShaderOption &option) {
  std::string where = "kernel @" + module.kernel_symbol;
  backend::PreparedShader prepared{module, option, &backend::accel_traversal_library(),
                                  &backend::bindless_library()};
  mlir::ModuleOp ir = prepared.module();
  const std::string &diagnostics = prepared.diagnostics();
  auto shader = std::make_shared<OclShader>();
  shader->display_name = prepared.display_name();
  shader->usage = prepared.usage();
  std::string failure = "cannot compile kernel " + shader->display_name +
                        " for opencl:";
  // translateToOpenCL runs luisa-expand-math itself.
  luisa::opencl::CodegenOptions options;
  options.fastMath = option.fast_math;
  options.boundsChecks = option.bounds_checks;
  llvm::SmallVector<luisa::opencl::KernelInfo> kernels;
  mlir::FailureOr<std::string> source =
      luisa::opencl::translateToOpenCL(ir, options, &kernels);
  if (mlir::failed(source))
    throw RuntimeError(failure + diagnostics);
  const luisa::opencl::KernelInfo *info = nullptr;
  for (const luisa::opencl::KernelInfo &k : kernels)
    if (k.name == module.kernel_symbol)
      info = &k;
  if (!info)
    throw RuntimeError(failure + " the code generator reported no such kernel");
  shader->entry_name = info->entryName;
  shader->block_size = info->blockSize;
  shader->uses_barrier = info->usesBarrier;
  shader->dispatch_size_parameter = info->dispatchSizeParameter;
  shader->errors_parameter = info->errorsParameter;
  shader->sites = info->sites;
  for (const luisa::opencl::ArgumentInfo &a : info->arguments)
    shader->arguments.push_back({convert(a.kind), a.size, a.elementStride,
                                 a.pixelKind, a.firstParameter});

  // For looking at what the code generator printed.
  if (const char *dump = std::getenv("LUISA_OPENCL_DUMP_DIR"); dump && *dump) {
    std::ofstream out{std::string(dump) + "/" + module.kernel_symbol + ".cl"};
    out << *source;
  }

  std::string build_options = luisa::opencl::buildOptions(options);
  if (option.opt_level == 0)
    build_options += " -cl-opt-disable";
  shader->program = build_program(*source, build_options, shader->display_name);

  cl_int status = CL_SUCCESS;
  shader->kernel =
      clCreateKernel(shader->program, shader->entry_name.c_str(), &status);
  check(status, "clCreateKernel",
        "kernel " + shader->display_name + " (entry " + shader->entry_name + ")");

  size_t threads = size_t(shader->block_size[0]) * shader->block_size[1] *
                   shader->block_size[2];
  size_t kernel_limit = 0;
  if (clGetKernelWorkGroupInfo(shader->kernel, _device,
                               CL_KERNEL_WORK_GROUP_SIZE, sizeof(kernel_limit),
                               &kernel_limit, nullptr) != CL_SUCCESS)
    kernel_limit = _max_work_group_size;
  size_t limit = std::min(kernel_limit, _max_work_group_size);
  if (threads > limit)
    throw RuntimeError("cannot run kernel " + shader->display_name + " on " +
                       _name + ": its block of " + std::to_string(threads) +
                       " threads exceeds the " + std::to_string(limit) +
                       " work-items this device runs in one work-group");
  // Some implementations (PoCL) abort at launch instead of failing it.
  cl_ulong local_bytes = 0;
  if (clGetKernelWorkGroupInfo(shader->kernel, _device, CL_KERNEL_LOCAL_MEM_SIZE,
                               sizeof(local_bytes), &local_bytes,
                               nullptr) == CL_SUCCESS &&
      local_bytes > _local_memory_size)
    throw RuntimeError("cannot run kernel " + shader->display_name + " on " +
                       _name + ": it uses " + std::to_string(local_bytes) +
                       " bytes of shared memory, more than the device's " +
                       std::to_string(_local_memory_size));
  for (int d = 0; d < 3; ++d)
    if (shader->block_size[d] > _max_work_item_sizes[d])
      throw RuntimeError("cannot run kernel " + shader->display_name + " on " +
                         _name + ": its block size " +
                         std::to_string(shader->block_size[d]) +
                         " in dimension " + std::to_string(d) +
                         " exceeds the device's " +
                         std::to_string(_max_work_item_sizes[d]));

  uint64_t handle = next_handle();
  {
    _shaders.insert(handle, shader);
  }
  return {handle, nullptr};
}

} // namespace luisa::compute::opencl

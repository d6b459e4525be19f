//===- context.cpp - the backend registry ----------------------------------===//
//
// Backends are linked into the program (see runtime/CMakeLists.txt); this
// file is the one place that knows which ones were built.
//
//===----------------------------------------------------------------------===//

#include "luisa/runtime/context.h"

#include "luisa/runtime/error.h"

#include <cstdlib>
#include <functional>

namespace luisa::compute {

#ifdef LUISA_BACKEND_CPU
namespace cpu {
std::shared_ptr<DeviceInterface> create_device(const Context &context);
} // namespace cpu
#endif
#ifdef LUISA_BACKEND_OPENCL
namespace opencl {
std::shared_ptr<DeviceInterface> create_device(const Context &context);
} // namespace opencl
#endif
#ifdef LUISA_BACKEND_VULKAN
namespace vulkan {
std::shared_ptr<DeviceInterface> create_device(const Context &context);
} // namespace vulkan
#endif

namespace {

struct Backend {
  const char *name;
  std::shared_ptr<DeviceInterface> (*create)(const Context &);
};

constexpr Backend backends[] = {
#ifdef LUISA_BACKEND_CPU
    {"cpu", &cpu::create_device},
#endif
#ifdef LUISA_BACKEND_OPENCL
    {"opencl", &opencl::create_device},
#endif
#ifdef LUISA_BACKEND_VULKAN
    {"vulkan", &vulkan::create_device},
#endif
};

} // namespace

Context::Context(std::string_view program_path)
    : _program_path{program_path} {}

Context &Context::set_option(std::string_view key, std::string_view value) {
  _options[std::string(key)] = std::string(value);
  return *this;
}

std::optional<std::string> Context::option(std::string_view key) const {
  auto it = _options.find(key);
  if (it == _options.end())
    return std::nullopt;
  return it->second;
}

std::vector<std::string> Context::installed_backends() {
  std::vector<std::string> names;
  for (const Backend &backend : backends)
    names.emplace_back(backend.name);
  return names;
}

Device Context::create_device(std::string_view name) const {
  std::string requested{name};
  if (requested.empty()) {
    const char *env = std::getenv("LUISA_DEVICE");
    requested = env && *env ? env : "cpu";
  }
  for (const Backend &backend : backends)
    if (requested == backend.name)
      return Device{backend.create(*this)};
  std::string known;
  for (const Backend &backend : backends)
    known += (known.empty() ? "" : ", ") + std::string(backend.name);
  throw RuntimeError("unknown backend '" + requested +
                     "' (this build has: " + known + ")");
}

} // namespace luisa::compute

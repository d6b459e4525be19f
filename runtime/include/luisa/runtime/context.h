//===- context.h - finding backends -----------------------------*- C++ -*-===//

#pragma once

#include "luisa/runtime/device.h"

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace luisa::compute {

class Context {
public:
  /// `program_path` is argv[0]; it is kept for backends that look for files
  /// next to the program.
  explicit Context(std::string_view program_path = {});

  /// The backends built into this program ("cpu", …).
  [[nodiscard]] static std::vector<std::string> installed_backends();

  /// A device of the named backend; with an empty name, the backend named by
  /// the LUISA_DEVICE environment variable, else "cpu". Throws RuntimeError
  /// for an unknown or unavailable backend.
  [[nodiscard]] Device create_device(std::string_view backend = {}) const;

  [[nodiscard]] const std::string &program_path() const noexcept {
    return _program_path;
  }

  /// Sets a backend option, read when a device is created; it takes
  /// precedence over the backend's environment variable. Options:
  ///   "opencl.device"  the OpenCL device: an index or a case-insensitive
  ///                    part of "platform / device" (LUISA_OPENCL_DEVICE)
  ///   "vulkan.device"  the Vulkan device: an index, a device type (cpu,
  ///                    integrated, discrete, virtual) or a case-insensitive
  ///                    part of its name (LUISA_VULKAN_DEVICE)
  Context &set_option(std::string_view key, std::string_view value);
  /// The option's value, if it was set.
  [[nodiscard]] std::optional<std::string> option(std::string_view key) const;

private:
  std::string _program_path;
  std::map<std::string, std::string, std::less<>> _options;
};

} // namespace luisa::compute

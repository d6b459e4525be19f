//===- context.h - finding backends -----------------------------*- C++ -*-===//

#pragma once

#include "luisa/runtime/device.h"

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

private:
  std::string _program_path;
};

} // namespace luisa::compute

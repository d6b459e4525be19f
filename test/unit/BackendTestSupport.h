//===- BackendTestSupport.h - what the runtime unit tests share -*- C++ -*-===//
//
// A device per backend created once per test program (null, with the
// reason, where the backend has none here), the REQUIRE_BACKEND skip,
// errors expected by their message, and environment variables set for a
// scope.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/runtime.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <initializer_list>
#include <map>
#include <memory>
#include <optional>
#include <string>

namespace luisa::test {

/// The device of `backend`, or null (with the reason) when there is none.
inline compute::Device *backend_device(const std::string &backend,
                                       std::string *reason = nullptr) {
  struct Entry {
    std::unique_ptr<compute::Device> device;
    std::string why;
  };
  static std::map<std::string, Entry> devices;
  auto [it, inserted] = devices.try_emplace(backend);
  if (inserted) {
    try {
      compute::Context context;
      it->second.device =
          std::make_unique<compute::Device>(context.create_device(backend));
    } catch (const compute::RuntimeError &e) {
      it->second.why = e.what();
    }
  }
  if (reason)
    *reason = it->second.why;
  return it->second.device.get();
}

/// Skips the test, saying so, when `backend` has no device here.
#define LUISA_REQUIRE_BACKEND(backend)                                         \
  std::string skip_reason_;                                                    \
  if (!::luisa::test::backend_device(backend, &skip_reason_))                  \
  GTEST_SKIP() << "SKIPPED: backend " << backend                               \
               << " has no usable device here: " << skip_reason_

/// Runs `f`, expecting a RuntimeError whose message contains every needle.
template <typename F>
void expect_error(F &&f, std::initializer_list<std::string> needles) {
  try {
    f();
    FAIL() << "expected a RuntimeError";
  } catch (const compute::RuntimeError &e) {
    std::string message = e.what();
    for (const std::string &needle : needles)
      EXPECT_NE(message.find(needle), std::string::npos)
          << "message \"" << message << "\" lacks \"" << needle << "\"";
  }
}

/// Sets an environment variable for one scope.
class ScopedEnv {
public:
  ScopedEnv(const char *name, const char *value) : _name{name} {
    if (const char *old = std::getenv(name))
      _old = old;
    if (value)
      setenv(name, value, 1);
    else
      unsetenv(name);
  }
  ~ScopedEnv() {
    if (_old)
      setenv(_name, _old->c_str(), 1);
    else
      unsetenv(_name);
  }
  ScopedEnv(const ScopedEnv &) = delete;
  ScopedEnv &operator=(const ScopedEnv &) = delete;

private:
  const char *_name;
  std::optional<std::string> _old;
};

} // namespace luisa::test

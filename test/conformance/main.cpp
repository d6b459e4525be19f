//===- main.cpp - runs the conformance suite on one backend ---------------===//
//
//   luisa-conformance --backend=cpu [gtest flags]
//
//===----------------------------------------------------------------------===//

#include "conformance.h"

#include <algorithm>
#include <cstring>
#include <iostream>
#include <memory>

namespace conformance {

namespace {
std::optional<Device> the_device;
std::optional<Stream> the_stream;
std::string skip_reason;
} // namespace

std::string &Backend::name() {
  static std::string name = "cpu";
  return name;
}
Device &Backend::device() { return *the_device; }
Stream &Backend::stream() { return *the_stream; }

} // namespace conformance

void Conformance::SetUp() {
  if (!conformance::skip_reason.empty())
    GTEST_SKIP() << conformance::skip_reason;
}

int main(int argc, char **argv) {
  ::testing::InitGoogleTest(&argc, argv);
  for (int i = 1; i < argc; ++i)
    if (std::strncmp(argv[i], "--backend=", 10) == 0)
      conformance::Backend::name() = argv[i] + 10;
  const std::string &backend = conformance::Backend::name();
  auto installed = luisa::compute::Context::installed_backends();
  if (std::find(installed.begin(), installed.end(), backend) == installed.end()) {
    conformance::skip_reason = "backend '" + backend +
                               "' is not built into this program; its "
                               "conformance tests are skipped";
    std::cout << "SKIPPED: " << conformance::skip_reason << std::endl;
  } else {
    luisa::compute::Context context{argv[0]};
    try {
      conformance::the_device.emplace(context.create_device(backend));
      conformance::the_stream.emplace(conformance::the_device->create_stream());
      std::cout << "conformance suite on backend '" << backend << "'" << std::endl;
    } catch (const luisa::compute::RuntimeError &e) {
      // Built in, but this machine has no device for it (no OpenCL ICD, …).
      conformance::the_stream.reset();
      conformance::the_device.reset();
      conformance::skip_reason = "backend '" + backend +
                                 "' has no usable device on this machine (" +
                                 e.what() + "); its conformance tests are skipped";
      std::cout << "SKIPPED: " << conformance::skip_reason << std::endl;
    }
  }
  int result = RUN_ALL_TESTS();
  conformance::the_stream.reset();
  conformance::the_device.reset();
  return result;
}

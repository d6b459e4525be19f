//===- BackendSuiteTest.cpp - runtime behaviour every backend shares ------===//
//
// Runtime tests that are the same on every backend (the backend-specific
// ones stay in OpenCLRuntimeTest.cpp and VulkanRuntimeTest.cpp), run on
// cpu, opencl and vulkan; a backend without a device here is skipped.
//
//===----------------------------------------------------------------------===//

#include "BackendTestSupport.h"

#include <luisa/dsl/syntax.h>

#include <array>
#include <thread>
#include <vector>

using namespace luisa;
using namespace luisa::compute;

namespace {

class BackendSuite : public ::testing::TestWithParam<std::string> {
protected:
  Device &device() { return *test::backend_device(GetParam()); }
};

} // namespace

#define REQUIRE_DEVICE() LUISA_REQUIRE_BACKEND(GetParam())

TEST_P(BackendSuite, ZeroSizeBuffersAreHandles) {
  REQUIRE_DEVICE();
  Stream stream = device().create_stream();
  Buffer<float> empty = device().create_buffer<float>(0);
  EXPECT_TRUE(empty.valid());
  std::vector<float> host(1, 3.f);
  stream << empty.copy_from(host.data()) << empty.copy_to(host.data()) << synchronize();
  EXPECT_EQ(host[0], 3.f);
  Buffer<float> other = device().create_buffer<float>(0);
  stream << other.view().copy_from(empty.view()) << synchronize();
}

TEST_P(BackendSuite, ArrayValueArguments) {
  REQUIRE_DEVICE();
  // A 256-byte value argument reaches the kernel byte for byte.
  Kernel1D small = [](BufferFloat b, ArrayVar<float, 64> a) {
    UInt i = dispatch_id().x;
    b.write(i, a[i]);
  };
  auto shader = device().compile(small);
  Stream stream = device().create_stream();
  Buffer<float> b = device().create_buffer<float>(64);
  std::array<float, 64> values;
  for (int i = 0; i < 64; ++i)
    values[i] = float(i) * 0.5f;
  std::vector<float> got(64);
  stream << shader(b, values).dispatch(64) << b.copy_to(got.data()) << synchronize();
  for (int i = 0; i < 64; ++i)
    ASSERT_EQ(got[i], values[i]) << i;
}

TEST_P(BackendSuite, ShadersReportTheirResourceUsage) {
  REQUIRE_DEVICE();
  Kernel1D k = [](BufferFloat in, BufferFloat out, BufferFloat sized, Float x) {
    UInt i = dispatch_id().x;
    out.write(i, out.read(i) + in.read(i) + x + cast<float>(sized.size()));
  };
  auto shader = device().compile(k);
  using U = ResourceUsage;
  EXPECT_EQ(shader.argument_usage(), (std::vector<U>{U::READ, U::READ_WRITE, U::NONE, U::NONE}));
}

TEST_P(BackendSuite, ResourcesOutliveTheirHandlesUntilCommandsComplete) {
  REQUIRE_DEVICE();
  Kernel1D kernel = [](BufferUInt b) { b.write(dispatch_id().x, 5u); };
  auto shader = device().compile(kernel);
  Stream stream = device().create_stream();
  std::vector<uint> got(1 << 16);
  {
    Buffer<uint> b = device().create_buffer<uint>(1 << 16);
    stream << shader(b).dispatch(1 << 16) << b.copy_to(got.data());
  }
  stream << synchronize();
  for (uint v : got)
    ASSERT_EQ(v, 5u);
}

TEST_P(BackendSuite, StreamsOnManyThreads) {
  REQUIRE_DEVICE();
  // One shader dispatched from several threads at once, each on its own
  // stream with its own buffer.
  Kernel1D kernel = [](BufferUInt b, UInt k) {
    UInt i = dispatch_id().x;
    b.write(i, b.read(i) + k);
  };
  auto shader = device().compile(kernel);
  constexpr int threads = 4, rounds = 25;
  std::vector<std::thread> workers;
  std::vector<std::vector<uint>> results(threads, std::vector<uint>(1000));
  for (int t = 0; t < threads; ++t)
    workers.emplace_back([&, t] {
      Stream stream = device().create_stream();
      Buffer<uint> b = device().create_buffer<uint>(1000);
      for (int r = 0; r < rounds; ++r)
        stream << shader(b, uint(t + 1)).dispatch(1000);
      stream << b.copy_to(results[t].data()) << synchronize();
    });
  for (auto &w : workers)
    w.join();
  for (int t = 0; t < threads; ++t)
    for (uint v : results[t])
      ASSERT_EQ(v, uint(rounds * (t + 1))) << "thread " << t;
}

INSTANTIATE_TEST_SUITE_P(Backends, BackendSuite, ::testing::Values("cpu", "opencl", "vulkan"),
                         [](const auto &info) { return info.param; });

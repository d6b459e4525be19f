//===- BoundsCheckTest.cpp - accesses out of range, on every backend ------===//
//
// With ShaderOption::bounds_checks (the default) every backend skips a
// buffer access or a texel out of range (reads give zero), counts them, and
// makes the first it recorded the error of the stream's next synchronize(),
// naming the kernel, the argument, the index and extent and the DSL line.
// One suite, run on cpu, opencl and vulkan (skipped, saying so, where a
// backend has no device here).
//
//===----------------------------------------------------------------------===//

#include "BackendTestSupport.h"

#include <luisa/dsl/syntax.h>

#include <string>
#include <vector>

using namespace luisa;
using namespace luisa::compute;
using luisa::test::expect_error;

namespace {

class BoundsChecks : public ::testing::TestWithParam<std::string> {
protected:
  Device &device() { return *luisa::test::backend_device(GetParam()); }
};

#define REQUIRE_DEVICE() LUISA_REQUIRE_BACKEND(GetParam())

} // namespace

TEST_P(BoundsChecks, BufferAccessesOutOfRangeAreReportedNotExecuted) {
  REQUIRE_DEVICE();
  Kernel1D kernel = [](BufferFloat small, BufferFloat big) {
    UInt i = dispatch_id().x;
    big.write(i, small.read(i) + 1.f);  // this line is named in the error
  };
  auto shader = device().compile(kernel);
  Stream stream = device().create_stream();
  Buffer<float> small = device().create_buffer<float>(10);
  Buffer<float> big = device().create_buffer<float>(64);
  std::string line = std::to_string(__LINE__ - 6);
  // Threads may run in parallel: the error names the first to record
  // itself, one of the indices 10 to 63, and counts the others.
  std::string message;
  try {
    stream << shader(small, big).dispatch(64) << synchronize();
    FAIL() << "expected a RuntimeError";
  } catch (const RuntimeError &e) {
    message = e.what();
  }
  for (std::string needle : {"kernel @" + shader.name() + " (defined at ",
                             std::string("is out of bounds of argument #0 (a buffer) of 10 elements at "),
                             "BoundsCheckTest.cpp:" + line + ":", std::string("(and 53 more)")})
    EXPECT_NE(message.find(needle), std::string::npos)
        << "message \"" << message << "\" lacks \"" << needle << "\"";
  size_t at = message.find(": index ");
  ASSERT_NE(at, std::string::npos) << message;
  unsigned index = unsigned(std::stoul(message.substr(at + 8)));
  EXPECT_GE(index, 10u) << message;
  EXPECT_LT(index, 64u) << message;
  // The in-range threads ran; the others read zero.
  std::vector<float> got(64);
  stream << big.copy_to(got.data()) << synchronize();
  for (float v : got)
    EXPECT_EQ(v, 1.f);
  // The stream is usable after the error; a clean dispatch reports nothing,
  // also after one with errors in the same list.
  stream << shader(small, big).dispatch(10) << synchronize();
  expect_error([&] {
    stream << shader(small, big).dispatch(10) << shader(small, big).dispatch(11)
           << shader(small, big).dispatch(10) << synchronize();
  }, {"index 10 is out of bounds of argument #0 (a buffer) of 10 elements"});
  stream << shader(small, big).dispatch(10) << synchronize();
}

TEST_P(BoundsChecks, TexelsOutOfRangeAreReported) {
  REQUIRE_DEVICE();
  Kernel2D kernel = [](ImageFloat image) {
    image.write(dispatch_id().xy() + make_uint2(2u), make_float4(1.f));
  };
  auto shader = device().compile(kernel);
  Image<float> image = device().create_image<float>(PixelStorage::FLOAT4, 4, 4);
  Stream stream = device().create_stream();
  expect_error([&] { stream << shader(image).dispatch(4, 4) << synchronize(); },
               {"kernel @" + shader.name(), "is outside argument #0 (an image) of 4 x 4 at ",
                "BoundsCheckTest.cpp:", "(and 11 more)"});
  // Only the texels inside were written.
  std::vector<luisa::float4> texels(16);
  stream << image.copy_to(texels.data()) << synchronize();
  for (uint32_t y = 0; y < 4; ++y)
    for (uint32_t x = 0; x < 4; ++x)
      EXPECT_EQ(texels[y * 4 + x][0], x >= 2 && y >= 2 ? 1.f : 0.f) << x << ", " << y;
  // Reads outside a volume give zero and are reported with z.
  Kernel3D read = [](VolumeVar<float> volume, BufferFloat out) {
    UInt3 p = dispatch_id();
    out.write(p.x, volume.read(p + make_uint3(0u, 0u, 3u)).w);
  };
  auto reader = device().compile(read);
  Volume<float> volume = device().create_volume<float>(PixelStorage::FLOAT4, 2, 2, 2);
  Buffer<float> out = device().create_buffer<float>(1);
  expect_error([&] { stream << reader(volume, out).dispatch(1, 1, 1) << synchronize(); },
               {"texel (0, 0, 3) is outside argument #0 (a volume) of 2 x 2 x 2 at "});
  float w = 1.f;
  stream << out.copy_to(&w) << synchronize();
  EXPECT_EQ(w, 0.f);
}

TEST_P(BoundsChecks, AccessesInCallablesAndCapturesNameTheArgument) {
  REQUIRE_DEVICE();
  Buffer<uint> captured = device().create_buffer<uint>(4);
  Callable fetch = [](BufferUInt b, UInt i) { return b.read(i); };
  Callable count = [&](UInt j) { (void)captured->atomic(j).fetch_add(1u); };
  Kernel1D kernel = [&](BufferUInt in, BufferUInt out, UInt j) {
    UInt i = dispatch_id().x;
    out.write(i, fetch(in, i));
    count(j);
  };
  Stream stream = device().create_stream();
  Buffer<uint> in = device().create_buffer<uint>(8), out = device().create_buffer<uint>(16);
  for (const char *pipeline : {"default", "none"}) {
    ShaderOption option;
    option.pipeline = pipeline;
    auto shader = device().compile(kernel, option);
    // Past `in` (argument #0), through the callable's parameter.
    expect_error([&] { stream << shader(in, out, 0u).dispatch(9) << synchronize(); },
                 {"index 8 is out of bounds of argument #0 (a buffer) of 8 elements at ",
                  "BoundsCheckTest.cpp:"});
    // Past the captured buffer (argument #3) inside a callable.
    expect_error([&] { stream << shader(in, out, 4u).dispatch(8) << synchronize(); },
                 {"index 4 is out of bounds of argument #3 (a captured resource, a buffer) "
                  "of 4 elements at ",
                  "(and 7 more)"});
  }
}

TEST_P(BoundsChecks, CanBeTurnedOff) {
  REQUIRE_DEVICE();
  Kernel1D kernel = [](BufferUInt b) { b.write(dispatch_id().x, 7u); };
  ShaderOption option;
  option.bounds_checks = false;
  auto shader = device().compile(kernel, option);
  Stream stream = device().create_stream();
  Buffer<uint> buffer = device().create_buffer<uint>(256);
  std::vector<uint> got(256);
  stream << shader(buffer).dispatch(256) << buffer.copy_to(got.data()) << synchronize();
  for (uint v : got)
    ASSERT_EQ(v, 7u);
}

INSTANTIATE_TEST_SUITE_P(Backends, BoundsChecks, ::testing::Values("cpu", "opencl", "vulkan"),
                         [](const auto &info) { return info.param; });

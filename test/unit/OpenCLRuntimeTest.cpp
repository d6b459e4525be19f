//===- OpenCLRuntimeTest.cpp - the OpenCL backend -------------------------===//
//
// What only the OpenCL backend does: device selection
// (LUISA_OPENCL_DEVICE), the whole-blocks rule for kernels with barriers,
// build errors and logs, device limits, the program cache, PoCL's cache
// directory and bounds checks. Copies, kernels and argument checks are in
// BackendSuiteTest.cpp. Skipped, loudly, when the machine has no OpenCL
// device.
//
//===----------------------------------------------------------------------===//

#include "opencl_device.h"

#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include "BackendTestSupport.h"

using namespace luisa;
using namespace luisa::compute;

namespace {

using luisa::test::expect_error;
using luisa::test::ScopedEnv;

/// The opencl device, or null (with the reason) when there is none.
Device *opencl_device(std::string *reason = nullptr) {
  return luisa::test::backend_device("opencl", reason);
}

#define REQUIRE_OPENCL() LUISA_REQUIRE_BACKEND("opencl")
#define DEVICE (*opencl_device())

opencl::OclDevice &ocl_backend() {
  return *dynamic_cast<opencl::OclDevice *>(DEVICE.impl());
}

} // namespace

TEST(OpenCL, ErrorCodesHaveNames) {
  EXPECT_EQ(opencl::error_name(CL_OUT_OF_RESOURCES), "CL_OUT_OF_RESOURCES");
  EXPECT_EQ(opencl::error_name(CL_BUILD_PROGRAM_FAILURE), "CL_BUILD_PROGRAM_FAILURE");
  EXPECT_EQ(opencl::error_name(CL_INVALID_KERNEL_ARGS), "CL_INVALID_KERNEL_ARGS");
  EXPECT_EQ(opencl::error_name(-12345), "OpenCL error -12345");
  expect_error([] { opencl::check(CL_INVALID_BUFFER_SIZE, "clCreateBuffer", "a buffer"); },
               {"a buffer: clCreateBuffer failed with CL_INVALID_BUFFER_SIZE (-61)"});
}

TEST(OpenCL, DeviceSelectionRules) {
  // On made-up lists: the index, a case-insensitive part of the name, the
  // first GPU by default, else the first device.
  std::vector<opencl::DeviceEntry> devices{
      {nullptr, nullptr, CL_DEVICE_TYPE_CPU, "Portable Computing Language / pthread-cpu"},
      {nullptr, nullptr, CL_DEVICE_TYPE_GPU, "Acme OpenCL / Rocket GPU 9000"},
      {nullptr, nullptr, CL_DEVICE_TYPE_GPU, "Acme OpenCL / Rocket GPU 100"}};
  EXPECT_EQ(opencl::select_device(devices, nullptr).name, devices[1].name);
  EXPECT_EQ(opencl::select_device(devices, "").name, devices[1].name);
  EXPECT_EQ(opencl::select_device(devices, "0").name, devices[0].name);
  EXPECT_EQ(opencl::select_device(devices, "2").name, devices[2].name);
  EXPECT_EQ(opencl::select_device(devices, "gpu 100").name, devices[2].name);
  EXPECT_EQ(opencl::select_device(devices, "PORTABLE").name, devices[0].name);
  EXPECT_EQ(opencl::select_device(devices, "opencl / rocket").name, devices[1].name);
  std::vector<opencl::DeviceEntry> cpus{devices[0]};
  EXPECT_EQ(opencl::select_device(cpus, nullptr).name, devices[0].name);
  expect_error([&] { (void)opencl::select_device(devices, "3"); },
               {"LUISA_OPENCL_DEVICE=3 is not a device index", "there are 3",
                "#0: Portable Computing Language / pthread-cpu",
                "#2: Acme OpenCL / Rocket GPU 100 (GPU)"});
  expect_error([&] { (void)opencl::select_device(devices, "quantum"); },
               {"LUISA_OPENCL_DEVICE='quantum' matches no OpenCL device",
                "#1: Acme OpenCL / Rocket GPU 9000"});
  expect_error([&] { (void)opencl::select_device({}, nullptr); },
               {"no OpenCL device found"});
}

TEST(OpenCL, DeviceSelectionByContextOption) {
  REQUIRE_OPENCL();
  std::vector<opencl::DeviceEntry> devices = opencl::enumerate_devices();
  ASSERT_FALSE(devices.empty());
  // The Context option wins over the environment variable.
  ScopedEnv env{"LUISA_OPENCL_DEVICE", "no such device anywhere"};
  Context context;
  context.set_option("opencl.device", "0");
  EXPECT_EQ(context.option("opencl.device"), std::optional<std::string>{"0"});
  Device device = context.create_device("opencl");
  EXPECT_EQ(dynamic_cast<opencl::OclDevice *>(device.impl())->device_name(),
            devices[0].name);
  context.set_option("opencl.device", "quantum");
  expect_error([&] { (void)context.create_device("opencl"); },
               {"the Context option opencl.device='quantum' matches no OpenCL device",
                devices[0].name});
}

TEST(OpenCL, DeviceSelectionByEnvironment) {
  REQUIRE_OPENCL();
  std::vector<opencl::DeviceEntry> devices = opencl::enumerate_devices();
  ASSERT_FALSE(devices.empty());
  Context context;
  {
    ScopedEnv env{"LUISA_OPENCL_DEVICE", "0"};
    Device device = context.create_device("opencl");
    EXPECT_EQ(device.backend_name(), "opencl");
    EXPECT_EQ(dynamic_cast<opencl::OclDevice *>(device.impl())->device_name(),
              devices[0].name);
  }
  {
    // A part of the name, in other case.
    std::string part = devices.back().name.substr(0, 5);
    for (char &c : part)
      c = char(std::toupper((unsigned char)c));
    ScopedEnv env{"LUISA_OPENCL_DEVICE", part.c_str()};
    Device device = context.create_device("opencl");
    EXPECT_NE(dynamic_cast<opencl::OclDevice *>(device.impl())->device_name(), "");
  }
  {
    ScopedEnv env{"LUISA_OPENCL_DEVICE", "no such device anywhere"};
    expect_error([&] { (void)context.create_device("opencl"); },
                 {"LUISA_OPENCL_DEVICE='no such device anywhere' matches no OpenCL device",
                  devices[0].name});
  }
  {
    ScopedEnv env{"LUISA_OPENCL_DEVICE", "4096"};
    expect_error([&] { (void)context.create_device("opencl"); },
                 {"is not a device index", devices[0].name});
  }
  {
    ScopedEnv env{"LUISA_DEVICE", "opencl"};
    EXPECT_EQ(context.create_device().backend_name(), "opencl");
  }
}

TEST(OpenCL, BarrierKernelsNeedWholeBlocks) {
  REQUIRE_OPENCL();
  Kernel1D kernel = [](BufferUInt out) {
    Shared<uint> tile{256};
    UInt t = thread_id().x;
    tile[t] = t;
    barrier();
    out.write(dispatch_id().x, tile[255u - t]);
  };
  auto shader = DEVICE.compile(kernel);
  Stream stream = DEVICE.create_stream();
  Buffer<uint> out = DEVICE.create_buffer<uint>(512);
  expect_error([&] { stream << shader(out).dispatch(300); },
               {"kernel @" + shader.name(), "dispatch size (300, 1, 1) is not a "
                "multiple of the block size (256, 1, 1)", "whole blocks"});
  std::vector<uint> got(512);
  stream << shader(out).dispatch(512) << out.copy_to(got.data()) << synchronize();
  for (uint i = 0; i < 512; ++i)
    ASSERT_EQ(got[i], 255u - i % 256u) << i;
}

TEST(OpenCL, ProgramsAreCached) {
  REQUIRE_OPENCL();
  Kernel1D kernel = [](BufferFloat b, Float k) {
    b.write(dispatch_id().x, b.read(dispatch_id().x) * k + 1.f);
  };
  auto first = DEVICE.compile(kernel);
  size_t built = ocl_backend().programs_built();
  auto second = DEVICE.compile(kernel);
  EXPECT_EQ(ocl_backend().programs_built(), built);
  ShaderOption fast;
  fast.fast_math = true;
  auto third = DEVICE.compile(kernel, fast);
  EXPECT_EQ(ocl_backend().programs_built(), built + 1);
  // Both shaders of one program work (each has its own cl_kernel).
  Stream stream = DEVICE.create_stream();
  Buffer<float> b = DEVICE.create_buffer<float>(4);
  std::vector<float> got(4);
  stream << first(b, 2.f).dispatch(4) << second(b, 3.f).dispatch(4)
         << b.copy_to(got.data()) << synchronize();
  for (float v : got)
    EXPECT_EQ(v, 4.f);
}

TEST(OpenCL, BuildLogsQuoteTheGeneratedSource) {
  // Without #line: the log's line numbers are lines of the source.
  std::string source = "__kernel void k(__global int *a) {\n  a[0] = oops;\n}\n";
  std::string log = "error: /tmp/cache/tempfile_X.cl:2:10: use of undeclared "
                    "identifier 'oops'\n";
  std::string text = opencl::describe_build_log(log, source);
  EXPECT_NE(text.find(log), std::string::npos) << text;
  EXPECT_NE(text.find("/tmp/cache/tempfile_X.cl:2:10:\n    generated line 2:   a[0] = oops;"),
            std::string::npos)
      << text;
  // With #line: the log names DSL lines, which map back to generated lines.
  std::string with_lines = "__kernel void k(__global int *a) {\n"
                           "#line 41 \"/src/main.cpp\"\n"
                           "  a[0] = oops;\n"
                           "#line 42 \"/src/main.cpp\"\n"
                           "  a[1] = 2;\n"
                           "}\n";
  text = opencl::describe_build_log("error: main.cpp:41:10: use of undeclared "
                                    "identifier 'oops'\n",
                                    with_lines);
  EXPECT_NE(text.find("main.cpp:41:10:\n    generated line 3:   a[0] = oops;"),
            std::string::npos)
      << text;
}

TEST(OpenCL, DeviceLimitsAreRuntimeErrors) {
  REQUIRE_OPENCL();
  // More shared memory than the device's local memory is refused when the
  // kernel is compiled (PoCL would abort the process at the launch).
  Kernel1D kernel = [](BufferFloat b) {
    Shared<float> huge{1u << 22};
    UInt t = thread_id().x;
    huge[t] = 1.f;
    barrier();
    b.write(dispatch_id().x, huge[255u - t]);
  };
  Buffer<float> b = DEVICE.create_buffer<float>(256);
  Stream stream = DEVICE.create_stream();
  try {
    auto shader = DEVICE.compile(kernel);
    stream << shader(b).dispatch(256) << synchronize();
    GTEST_SKIP() << "this OpenCL device runs 16 MiB of shared memory";
  } catch (const RuntimeError &e) {
    std::string message = e.what();
    EXPECT_NE(message.find("kernel @"), std::string::npos) << message;
    EXPECT_NE(message.find("16777216 bytes of shared memory, more than the device's"),
              std::string::npos)
        << message;
  }
}

TEST(OpenCL, BuildFailuresNameTheKernelAndQuoteTheSource) {
  REQUIRE_OPENCL();
  std::string source = "__kernel void k(__global int *a) {\n"
                       "  int fine = 1;\n"
                       "  a[0] = not_declared + fine;\n"
                       "}\n";
  expect_error([&] { (void)ocl_backend().build_program(source, "-cl-std=CL1.2", "@k_7 (defined at x.cpp:3)"); },
               {"cannot compile kernel @k_7 (defined at x.cpp:3) for opencl",
                "clBuildProgram failed with CL_BUILD_PROGRAM_FAILURE",
                "not_declared", "build log:",
                "generated line 3:   a[0] = not_declared + fine;"});
  // Bad options are named too.
  expect_error([&] { (void)ocl_backend().build_program("__kernel void k() {}\n", "-cl-no-such-option", "@k_8"); },
               {"cannot compile kernel @k_8 for opencl", "CL_INVALID_"});
}

TEST(OpenCL, PoclCacheFollowsLuisaCacheDir) {
  {
    ScopedEnv pocl{"POCL_CACHE_DIR", nullptr};
    ScopedEnv luisa{"LUISA_CACHE_DIR", "/tmp/luisa-cache-test"};
    opencl::configure_pocl_cache();
    ASSERT_NE(std::getenv("POCL_CACHE_DIR"), nullptr);
    EXPECT_STREQ(std::getenv("POCL_CACHE_DIR"), "/tmp/luisa-cache-test/pocl");
  }
  {
    // An explicit POCL_CACHE_DIR wins.
    ScopedEnv pocl{"POCL_CACHE_DIR", "/tmp/explicit-pocl"};
    ScopedEnv luisa{"LUISA_CACHE_DIR", "/tmp/luisa-cache-test"};
    opencl::configure_pocl_cache();
    EXPECT_STREQ(std::getenv("POCL_CACHE_DIR"), "/tmp/explicit-pocl");
  }
  {
    // Neither: PoCL's own default is left alone.
    ScopedEnv pocl{"POCL_CACHE_DIR", nullptr};
    ScopedEnv luisa{"LUISA_CACHE_DIR", nullptr};
    opencl::configure_pocl_cache();
    EXPECT_EQ(std::getenv("POCL_CACHE_DIR"), nullptr);
  }
}

TEST(OpenCL, PassPipelinesAreChosenByTheOption) {
  REQUIRE_OPENCL();
  Kernel1D kernel = [](BufferUInt b) {
    UInt i = dispatch_id().x;
    UInt sum = 0u;
    $for (k, 0u, 8u) { sum += k * i; };
    b.write(i, sum);
  };
  Stream stream = DEVICE.create_stream();
  Buffer<uint> b = DEVICE.create_buffer<uint>(64);
  for (const char *pipeline : {"default", "fast-compile", "none", "luisa-unroll{factor=2}"}) {
    ShaderOption option;
    option.pipeline = pipeline;
    auto shader = DEVICE.compile(kernel, option);
    std::vector<uint> got(64);
    stream << shader(b).dispatch(64) << b.copy_to(got.data()) << synchronize();
    for (uint i = 0; i < 64; ++i)
      ASSERT_EQ(got[i], 28u * i) << pipeline << " " << i;
  }
  ShaderOption bad;
  bad.pipeline = "no-such-pass";
  expect_error([&] { (void)DEVICE.compile(kernel, bad); },
               {"unknown pass pipeline 'no-such-pass'"});
}

TEST(OpenCL, BoundsChecksCanBeTurnedOff) {
  REQUIRE_OPENCL();
  Kernel1D kernel = [](BufferUInt b) { b.write(dispatch_id().x, 7u); };
  std::string dump = "/tmp/luisa-opencl-bounds-checks-" + std::to_string(getpid());
  std::filesystem::create_directories(dump);
  auto source = [&](bool checks) {
    ScopedEnv env{"LUISA_OPENCL_DUMP_DIR", dump.c_str()};
    ShaderOption option;
    option.bounds_checks = checks;
    auto shader = DEVICE.compile(kernel, option);
    std::ifstream in{dump + "/" + shader.name() + ".cl"};
    std::string text{std::istreambuf_iterator<char>(in), {}};
    return std::make_pair(std::move(shader), text);
  };
  auto [checked, checked_source] = source(true);
  auto [unchecked, unchecked_source] = source(false);
  std::filesystem::remove_all(dump);
  EXPECT_NE(checked_source.find("__global uint *luisa_errors"), std::string::npos);
  EXPECT_NE(checked_source.find("luisa_check_index("), std::string::npos);
  // Off: the kernel has no error parameter and no checks.
  ASSERT_FALSE(unchecked_source.empty());
  EXPECT_EQ(unchecked_source.find("luisa_errors"), std::string::npos) << unchecked_source;
  Stream stream = DEVICE.create_stream();
  Buffer<uint> buffer = DEVICE.create_buffer<uint>(256);
  std::vector<uint> got(256);
  stream << unchecked(buffer).dispatch(256) << buffer.copy_to(got.data())
         << synchronize();
  for (uint v : got)
    ASSERT_EQ(v, 7u);
  stream << checked(buffer).dispatch(256) << synchronize();
}

TEST(OpenCL, ProgramBinariesAreKeptInTheShaderCache) {
  REQUIRE_OPENCL();
  std::filesystem::path dir = std::filesystem::temp_directory_path() /
                              ("luisa-opencl-cache-test-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  ScopedEnv env{"LUISA_CACHE_DIR", dir.c_str()};
  Kernel1D kernel = [](BufferFloat b, Float k) {
    b.write(dispatch_id().x, b.read(dispatch_id().x) * k + 2.f);
  };
  auto run = [&](Device &device) {
    auto shader = device.compile(kernel);
    Stream stream = device.create_stream();
    Buffer<float> b = device.create_buffer<float>(4);
    std::vector<float> got(4, 1.f);
    stream << b.copy_from(got.data()) << shader(b, 3.f).dispatch(4) << b.copy_to(got.data())
           << synchronize();
    for (float v : got)
      EXPECT_EQ(v, 5.f);
  };
  Context context;
  {
    // Cold: built from source, the binary stored.
    Device device = context.create_device("opencl");
    run(device);
    auto *ocl = dynamic_cast<opencl::OclDevice *>(device.impl());
    EXPECT_EQ(ocl->programs_loaded(), 0u);
    EXPECT_EQ(ocl->disk_cache().directory(), dir / "opencl");
  }
  size_t entries = 0;
  for (const auto &item : std::filesystem::directory_iterator(dir / "opencl"))
    entries += item.path().extension() == ".bin";
  EXPECT_EQ(entries, 1u);
  {
    // Warm: a new device (as a new process would) loads the binary.
    Device device = context.create_device("opencl");
    run(device);
    EXPECT_EQ(dynamic_cast<opencl::OclDevice *>(device.impl())->programs_loaded(), 1u);
  }
  // A damaged entry is detected, rebuilt from source and replaced.
  for (const auto &item : std::filesystem::directory_iterator(dir / "opencl"))
    std::filesystem::resize_file(item.path(), 64);
  {
    Device device = context.create_device("opencl");
    run(device);
    auto *ocl = dynamic_cast<opencl::OclDevice *>(device.impl());
    EXPECT_EQ(ocl->programs_loaded(), 0u);
    EXPECT_EQ(ocl->disk_cache().corrupted(), 1u);
  }
  {
    Device device = context.create_device("opencl");
    run(device);
    EXPECT_EQ(dynamic_cast<opencl::OclDevice *>(device.impl())->programs_loaded(), 1u);
  }
  std::filesystem::remove_all(dir);
}

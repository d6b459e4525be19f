//===- OpenCLRuntimeTest.cpp - the OpenCL backend -------------------------===//
//
// Device selection (LUISA_OPENCL_DEVICE), copies between the host and
// cl_mem buffers, images held in buffers, kernels with values, buffers and
// images, the argument checks, the whole-blocks rule for kernels with
// barriers, build errors, the program cache and bounds checks. Skipped,
// loudly, when the machine has no OpenCL device.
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

TEST(OpenCL, CopiesRoundTrip) {
  REQUIRE_OPENCL();
  Stream stream = DEVICE.create_stream();
  std::vector<int> a(1000), b(1000, -1);
  std::iota(a.begin(), a.end(), 0);
  Buffer<int> x = DEVICE.create_buffer<int>(1000);
  Buffer<int> y = DEVICE.create_buffer<int>(1000);
  // New buffers are zeroed.
  stream << y.copy_to(b.data()) << synchronize();
  for (int v : b)
    ASSERT_EQ(v, 0);
  std::vector<int> order;
  stream << x.copy_from(a.data()) << [&] { order.push_back(1); }
         << y.view(0, 500).copy_from(x.view(500, 500))
         << y.view(500, 500).copy_from(x.view(0, 500)) << y.copy_to(b.data())
         << [&] { order.push_back(2); } << synchronize();
  EXPECT_EQ(order, (std::vector<int>{1, 2}));
  for (int i = 0; i < 1000; ++i)
    ASSERT_EQ(b[i], (i + 500) % 1000) << i;
  // Sub-view uploads and downloads.
  std::vector<int> part(10, 77), back(30, 0);
  stream << x.view(100, 10).copy_from(part.data())
         << x.view(95, 30).copy_to(back.data()) << synchronize();
  for (int i = 0; i < 30; ++i)
    ASSERT_EQ(back[i], i >= 5 && i < 15 ? 77 : 95 + i) << i;
  // Overlapping copies within one buffer behave as memmove.
  stream << x.copy_from(a.data()) << x.view(10, 100).copy_from(x.view(0, 100))
         << x.copy_to(b.data()) << synchronize();
  for (int i = 0; i < 1000; ++i)
    ASSERT_EQ(b[i], i < 10 || i >= 110 ? i : i - 10) << i;
  // A command list built separately and committed.
  CommandList list;
  list << x.copy_from(b.data()) << x.copy_to(a.data());
  stream << list.commit() << synchronize();
  EXPECT_EQ(a, b);
}

TEST(OpenCL, CallbacksRunBeforeLaterCommands) {
  REQUIRE_OPENCL();
  Stream stream = DEVICE.create_stream();
  Buffer<int> x = DEVICE.create_buffer<int>(4);
  std::vector<int> host{1, 2, 3, 4}, got(4);
  // The callback changes the host memory the next upload reads: the upload
  // must wait for it.
  stream << x.copy_to(got.data()) << [&] { host = {5, 6, 7, 8}; }
         << x.copy_from(host.data()) << x.copy_to(got.data()) << synchronize();
  EXPECT_EQ(got, (std::vector<int>{5, 6, 7, 8}));
  // An exception in a callback surfaces at synchronize; the stream goes on.
  stream << x.copy_to(got.data())
         << [] { throw RuntimeError("callback failed on purpose"); };
  expect_error([&] { stream << synchronize(); }, {"callback failed on purpose"});
  stream << x.copy_from(host.data()) << synchronize();
}

TEST(OpenCL, TexturesRoundTrip) {
  REQUIRE_OPENCL();
  Stream stream = DEVICE.create_stream();
  Image<float> image = DEVICE.create_image<float>(PixelStorage::BYTE4, 7, 5);
  std::vector<uint8_t> texels(7 * 5 * 4), back(7 * 5 * 4, 0);
  std::iota(texels.begin(), texels.end(), 0);
  Volume<uint> volume = DEVICE.create_volume<uint>(PixelStorage::SHORT2, 3, 4, 5);
  std::vector<uint16_t> voxels(3 * 4 * 5 * 2), vback(3 * 4 * 5 * 2, 0);
  std::iota(voxels.begin(), voxels.end(), 1000);
  stream << image.copy_from(texels.data()) << volume.copy_from(voxels.data())
         << image.copy_to(back.data()) << volume.copy_to(vback.data())
         << synchronize();
  EXPECT_EQ(back, texels);
  EXPECT_EQ(vback, voxels);
}

TEST(OpenCL, KernelWithValueBufferAndImage) {
  REQUIRE_OPENCL();
  Kernel2D kernel = [](BufferFloat out, ImageFloat image, Float k, UInt width) {
    UInt2 p = dispatch_id().xy();
    Float4 texel = image.read(p);
    out.write(p.y * width + p.x, texel.x * k + texel.w);
    image.write(p, make_float4(texel.x * 2.f, 0.f, 0.f, 1.f));
  };
  auto shader = DEVICE.compile(kernel);
  constexpr uint32_t w = 20, h = 13;
  Stream stream = DEVICE.create_stream();
  Image<float> image = DEVICE.create_image<float>(PixelStorage::FLOAT4, w, h);
  Buffer<float> out = DEVICE.create_buffer<float>(w * h + 8);
  std::vector<luisa::float4> texels(w * h), back(w * h);
  for (uint32_t i = 0; i < w * h; ++i)
    texels[i] = luisa::float4{float(i), 0.f, 0.f, 0.5f};
  std::vector<float> got(w * h);
  // A sub-view: the kernel sees the view's first element at index 0.
  stream << image.copy_from(texels.data())
         << shader(out.view(8, w * h), image, 3.f, w).dispatch(w, h)
         << out.view(8, w * h).copy_to(got.data())
         << image.copy_to(back.data()) << synchronize();
  for (uint32_t i = 0; i < w * h; ++i) {
    ASSERT_EQ(got[i], float(i) * 3.f + 0.5f) << i;
    ASSERT_EQ(back[i][0], float(i) * 2.f) << i;
    ASSERT_EQ(back[i][3], 1.f) << i;
  }
}

TEST(OpenCL, ArgumentsAreChecked) {
  REQUIRE_OPENCL();
  Kernel1D kernel = [](BufferFloat a, BufferFloat b) {
    b.write(dispatch_id().x, a.read(dispatch_id().x));
  };
  auto shader = DEVICE.compile(kernel);
  Stream stream = DEVICE.create_stream();
  Buffer<float> b = DEVICE.create_buffer<float>(8);
  BufferView<float> dangling;
  {
    Buffer<float> a = DEVICE.create_buffer<float>(8);
    dangling = a.view();
  }
  expect_error([&] { stream << shader(dangling, b).dispatch(8); },
               {"kernel @" + shader.name() + " (defined at ",
                "OpenCLRuntimeTest.cpp:",
                "argument #0 is a buffer that was destroyed"});
  BufferView<float> forged{b.handle(), 4, 100, 100};
  expect_error([&] { stream << shader(b, forged).dispatch(8); },
               {"argument #1 views bytes [16, 416) of a buffer of 32"});
  std::vector<float> host(100);
  expect_error([&] { stream << forged.copy_from(host.data()); },
               {"buffer upload of bytes [16, 416) exceeds the buffer's 32 bytes"});

  // Captured resources are named as such.
  auto captured = std::make_unique<Buffer<int>>(DEVICE.create_buffer<int>(4));
  Kernel1D k = [&] { (*captured)->write(dispatch_id().x, 7); };
  auto capturing = DEVICE.compile(k);
  captured.reset();
  expect_error([&] { stream << capturing().dispatch(4) << synchronize(); },
               {"argument #0 (a captured resource) is a buffer that was destroyed"});
}

TEST(OpenCL, LayoutMismatchesAreRejected) {
  REQUIRE_OPENCL();
  Kernel1D kernel = [](BufferVar<float3> a, Float k) {
    a.write(dispatch_id().x, a.read(dispatch_id().x) * k);
  };
  ShaderModule module = kernel.shader_module();
  DeviceInterface *device = DEVICE.impl();
  auto shader = device->create_shader(module, {});
  auto buffer = device->create_buffer(12, 4);
  auto texture = device->create_texture(PixelStorage::FLOAT4, 2, 4, 4, 1);
  auto stream = device->create_stream({});
  auto dispatch = [&](size_t offset, size_t stride, size_t uniform_size,
                      bool as_texture = false) {
    auto command = std::make_unique<ShaderDispatchCommand>(shader.handle,
                                                           module.kernel_symbol);
    if (as_texture)
      command->encode_texture(texture.handle);
    else
      command->encode_buffer(buffer.handle, offset, 48 - offset, stride);
    double k = 2.0;
    command->encode_uniform(&k, uniform_size, 4);
    command->set_dispatch_size({2, 1, 1});
    CommandList list;
    list << std::move(command);
    device->dispatch(stream.handle, std::move(list));
  };
  expect_error([&] { dispatch(0, 12, 4); },
               {"argument #0 has elements of 12 bytes, the kernel's have 16"});
  expect_error([&] { dispatch(0, 16, 8); },
               {"argument #1 has 8 bytes, the kernel expects 4"});
  expect_error([&] { dispatch(8, 16, 4); },
               {"argument #0 views bytes [8, 48), not whole elements of 16 bytes"});
  expect_error([&] { dispatch(0, 16, 4, true); }, {"argument #0 must be a buffer"});
  device->synchronize_stream(stream.handle);
  device->destroy_stream(stream.handle);
  device->destroy_texture(texture.handle);
  device->destroy_buffer(buffer.handle);
  device->destroy_shader(shader.handle);
}

TEST(OpenCL, ImagesCheckTheirKind) {
  REQUIRE_OPENCL();
  Kernel2D kernel = [](ImageFloat image) {
    image.write(dispatch_id().xy(), make_float4(1.f));
  };
  ShaderModule module = kernel.shader_module();
  DeviceInterface *device = DEVICE.impl();
  auto shader = device->create_shader(module, {});
  auto ints = device->create_texture(PixelStorage::INT4, 2, 4, 4, 1);
  auto volume = device->create_texture(PixelStorage::FLOAT4, 3, 4, 4, 4);
  auto stream = device->create_stream({});
  auto dispatch = [&](uint64_t texture) {
    auto command = std::make_unique<ShaderDispatchCommand>(shader.handle,
                                                           module.kernel_symbol);
    command->encode_texture(texture);
    command->set_dispatch_size({4, 4, 1});
    CommandList list;
    list << std::move(command);
    device->dispatch(stream.handle, std::move(list));
  };
  expect_error([&] { dispatch(ints.handle); },
               {"argument #0 has a pixel storage the kernel's texel type cannot use"});
  expect_error([&] { dispatch(volume.handle); }, {"argument #0 must be an image"});
  device->destroy_texture(ints.handle);
  expect_error([&] { dispatch(ints.handle); },
               {"argument #0 is an image that was destroyed"});
  device->destroy_stream(stream.handle);
  device->destroy_texture(volume.handle);
  device->destroy_shader(shader.handle);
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

TEST(OpenCL, PartialBlocksWithoutBarriers) {
  REQUIRE_OPENCL();
  Kernel1D kernel = [](BufferUInt out) {
    out.write(dispatch_id().x, dispatch_id().x + 1u);
  };
  auto shader = DEVICE.compile(kernel);
  Stream stream = DEVICE.create_stream();
  Buffer<uint> out = DEVICE.create_buffer<uint>(301);
  std::vector<uint> got(301);
  // The threads beyond 300 must not write (the view holds 300 elements; the
  // 301st stays zero).
  stream << shader(out.view(0, 300)).dispatch(300) << out.copy_to(got.data())
         << synchronize();
  for (uint i = 0; i < 300; ++i)
    ASSERT_EQ(got[i], i + 1u) << i;
  EXPECT_EQ(got[300], 0u);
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

TEST(OpenCL, InvalidShaderModulesAreErrors) {
  REQUIRE_OPENCL();
  ShaderModule garbage{"kernel_0", 1, "this is not a kernel", {}};
  expect_error([&] { (void)DEVICE.impl()->create_shader(garbage, {}); },
               {"kernel @kernel_0", "the kernel's IR is invalid"});
  Kernel1D kernel = [](BufferFloat b) { b.write(0u, 1.f); };
  ShaderModule wrong = kernel.shader_module();
  wrong.kernel_symbol = "missing";
  expect_error([&] { (void)DEVICE.impl()->create_shader(wrong, {}); },
               {"kernel @missing", "no such kernel"});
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

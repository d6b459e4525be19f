//===- VulkanRuntimeTest.cpp - the Vulkan backend -------------------------===//
//
// What only the Vulkan backend does: device selection
// (LUISA_VULKAN_DEVICE, vulkan.device), the block allocator, host memory a
// list both downloads to and uploads from, integer and unorm views of one
// storage, value arguments in the argument buffer, the whole-blocks rule
// for kernels with barriers, capability refusal, SPIR-V limits, events,
// barriers only between layers, the pipeline cache kept in the ShaderCache
// and dispatches in pieces. Copies, kernels and argument checks are in
// BackendSuiteTest.cpp. Skipped, loudly, when the machine has no Vulkan
// device.
//
//===----------------------------------------------------------------------===//

#include "vulkan_device.h"

#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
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

/// The vulkan device, or null (with the reason) when there is none.
Device *vulkan_device(std::string *reason = nullptr) {
  return luisa::test::backend_device("vulkan", reason);
}

#define REQUIRE_VULKAN() LUISA_REQUIRE_BACKEND("vulkan")
#define DEVICE (*vulkan_device())

vulkan::VulkanDevice &vk_backend(Device &device = DEVICE) {
  return *dynamic_cast<vulkan::VulkanDevice *>(device.impl());
}

uint64_t statistic(Device &device, const std::string &name) {
  for (const auto &[key, value] : device.impl()->statistics())
    if (key == name)
      return value;
  ADD_FAILURE() << "no statistic " << name;
  return 0;
}

} // namespace

TEST(Vulkan, ResultsHaveNames) {
  EXPECT_EQ(vulkan::result_name(VK_ERROR_DEVICE_LOST), "VK_ERROR_DEVICE_LOST");
  EXPECT_EQ(vulkan::result_name(VK_ERROR_OUT_OF_DEVICE_MEMORY), "VK_ERROR_OUT_OF_DEVICE_MEMORY");
  EXPECT_EQ(vulkan::result_name(VkResult(-12345)), "VkResult -12345");
  expect_error([] { vulkan::check(VK_ERROR_OUT_OF_POOL_MEMORY, "vkAllocateDescriptorSets", "a list"); },
               {"a list: vkAllocateDescriptorSets failed with VK_ERROR_OUT_OF_POOL_MEMORY (-1000069000)"});
}

TEST(Vulkan, DeviceSelectionRules) {
  // On made-up lists: an index, a type, a case-insensitive part of the name;
  // by default discrete > integrated > virtual > cpu.
  using vulkan::DeviceEntry;
  std::vector<DeviceEntry> devices{
      {VK_NULL_HANDLE, VK_PHYSICAL_DEVICE_TYPE_CPU, "llvmpipe (LLVM 15.0.6, 256 bits)", VK_API_VERSION_1_3},
      {VK_NULL_HANDLE, VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU, "Acme Iris 7", VK_API_VERSION_1_3},
      {VK_NULL_HANDLE, VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, "Acme Rocket 9000", VK_API_VERSION_1_3},
      {VK_NULL_HANDLE, VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU, "virtio-gpu", VK_API_VERSION_1_2}};
  EXPECT_EQ(vulkan::select_device(devices, nullptr).name, "Acme Rocket 9000");
  EXPECT_EQ(vulkan::select_device(devices, "  ").name, "Acme Rocket 9000");
  EXPECT_EQ(vulkan::select_device({devices[0], devices[1]}, nullptr).name, "Acme Iris 7");
  EXPECT_EQ(vulkan::select_device({devices[0], devices[3]}, nullptr).name, "virtio-gpu");
  EXPECT_EQ(vulkan::select_device({devices[0]}, nullptr).name, devices[0].name);
  // A device below Vulkan 1.2 comes last.
  DeviceEntry old = devices[2];
  old.api_version = VK_API_VERSION_1_1;
  EXPECT_EQ(vulkan::select_device({old, devices[0]}, nullptr).name, devices[0].name);
  EXPECT_EQ(vulkan::select_device(devices, "0").name, devices[0].name);
  EXPECT_EQ(vulkan::select_device(devices, "3").name, "virtio-gpu");
  EXPECT_EQ(vulkan::select_device(devices, "CPU").name, devices[0].name);
  EXPECT_EQ(vulkan::select_device(devices, "integrated").name, "Acme Iris 7");
  EXPECT_EQ(vulkan::select_device(devices, "discrete").name, "Acme Rocket 9000");
  EXPECT_EQ(vulkan::select_device(devices, "LLVMPIPE").name, devices[0].name);
  EXPECT_EQ(vulkan::select_device(devices, "rocket").name, "Acme Rocket 9000");
  expect_error([&] { (void)vulkan::select_device(devices, "4"); },
               {"LUISA_VULKAN_DEVICE=4 is not a device index", "there are 4",
                "#0: llvmpipe (LLVM 15.0.6, 256 bits) (cpu)", "#2: Acme Rocket 9000 (discrete)"});
  expect_error([&] { (void)vulkan::select_device(devices, "quantum"); },
               {"LUISA_VULKAN_DEVICE='quantum' matches no Vulkan device",
                "#1: Acme Iris 7 (integrated)", "#3: virtio-gpu (virtual)"});
  expect_error([&] { (void)vulkan::select_device({devices[0]}, "discrete", "the Context option vulkan.device"); },
               {"the Context option vulkan.device='discrete': there is no discrete Vulkan device"});
  expect_error([&] { (void)vulkan::select_device({}, nullptr); }, {"no Vulkan device found"});
}

TEST(Vulkan, DeviceSelectionByContextOptionAndEnvironment) {
  REQUIRE_VULKAN();
  vulkan::Instance instance;
  std::vector<vulkan::DeviceEntry> devices = instance.enumerate_devices();
  ASSERT_FALSE(devices.empty());
  // The Context option wins over the environment variable.
  {
    ScopedEnv env{"LUISA_VULKAN_DEVICE", "no such device anywhere"};
    Context context;
    context.set_option("vulkan.device", vk_backend().device_name());
    Device device = context.create_device("vulkan");
    EXPECT_EQ(vk_backend(device).device_name(), vk_backend().device_name());
    context.set_option("vulkan.device", "quantum");
    expect_error([&] { (void)context.create_device("vulkan"); },
                 {"the Context option vulkan.device='quantum' matches no Vulkan device",
                  devices[0].name});
  }
  Context context;
  {
    ScopedEnv env{"LUISA_VULKAN_DEVICE", vulkan::device_type_name(devices[0].type)};
    Device device = context.create_device("vulkan");
    EXPECT_EQ(device.backend_name(), "vulkan");
  }
  {
    ScopedEnv env{"LUISA_VULKAN_DEVICE", "no such device anywhere"};
    expect_error([&] { (void)context.create_device("vulkan"); },
                 {"LUISA_VULKAN_DEVICE='no such device anywhere' matches no Vulkan device",
                  devices[0].name});
  }
  {
    ScopedEnv env{"LUISA_VULKAN_DEVICE", "4096"};
    expect_error([&] { (void)context.create_device("vulkan"); },
                 {"is not a device index", devices[0].name});
  }
  {
    ScopedEnv env{"LUISA_DEVICE", "vulkan"};
    EXPECT_EQ(context.create_device().backend_name(), "vulkan");
  }
  auto installed = Context::installed_backends();
  EXPECT_NE(std::find(installed.begin(), installed.end(), "vulkan"), installed.end());
}

TEST(Vulkan, MesaCacheFollowsLuisaCacheDir) {
  {
    ScopedEnv mesa{"MESA_SHADER_CACHE_DIR", nullptr};
    ScopedEnv luisa{"LUISA_CACHE_DIR", "/tmp/luisa-cache-test"};
    vulkan::configure_mesa_cache();
    ASSERT_NE(std::getenv("MESA_SHADER_CACHE_DIR"), nullptr);
    EXPECT_STREQ(std::getenv("MESA_SHADER_CACHE_DIR"), "/tmp/luisa-cache-test/mesa");
  }
  {
    ScopedEnv mesa{"MESA_SHADER_CACHE_DIR", "/tmp/explicit-mesa"};
    ScopedEnv luisa{"LUISA_CACHE_DIR", "/tmp/luisa-cache-test"};
    vulkan::configure_mesa_cache();
    EXPECT_STREQ(std::getenv("MESA_SHADER_CACHE_DIR"), "/tmp/explicit-mesa");
  }
  {
    ScopedEnv mesa{"MESA_SHADER_CACHE_DIR", nullptr};
    ScopedEnv luisa{"LUISA_CACHE_DIR", nullptr};
    vulkan::configure_mesa_cache();
    EXPECT_EQ(std::getenv("MESA_SHADER_CACHE_DIR"), nullptr);
  }
}

TEST(Vulkan, MissingCapabilitiesAreNamed) {
  vulkan::Features all{true, true, true, true, true, true, true, true};
  EXPECT_EQ(vulkan::missing_capabilities(
                all, {"Int8", "Int16", "Float16", "Int64", "Float64", "Int64Atomics"}),
            "");
  vulkan::Features some = all;
  some.float64 = false;
  some.storage8 = false;
  some.int64_atomics = false;
  EXPECT_EQ(vulkan::missing_capabilities(some, {"Int8", "Int64", "Float64", "Int64Atomics"}),
            "Int8 (shaderInt8 and storageBuffer8BitAccess), Float64 (shaderFloat64), "
            "Int64Atomics (shaderInt64 and shaderBufferInt64Atomics)");
}

TEST(Vulkan, KernelsNeedingWhatTheDeviceLacksAreRefused) {
  REQUIRE_VULKAN();
  Kernel1D kernel = [](BufferVar<double> b) {
    UInt i = dispatch_id().x;
    b.write(i, b.read(i) * 2.0);
  };
  ScopedEnv env{"LUISA_VULKAN_DISABLE_FEATURES", "float64,int8"};
  Context context;
  Device device = context.create_device("vulkan");
  expect_error([&] { (void)device.compile(kernel); },
               {"cannot run kernel @", "it needs Float64 (shaderFloat64), which the device "
                                       "does not support"});
  // The device itself has it (lavapipe does).
  if (DEVICE.impl() && vk_backend().core().features.float64) {
    auto shader = DEVICE.compile(kernel);
    Stream stream = DEVICE.create_stream();
    Buffer<double> b = DEVICE.create_buffer<double>(4);
    std::vector<double> host{1.5, 2.5, -3.0, 1e300}, got(4);
    stream << b.copy_from(host.data()) << shader(b).dispatch(4) << b.copy_to(got.data())
           << synchronize();
    for (int i = 0; i < 3; ++i)
      EXPECT_EQ(got[i], host[i] * 2.0);
  }
}

TEST(Vulkan, HostMemoryIsReadWhenTheCommandRuns) {
  REQUIRE_VULKAN();
  // One list downloads into host memory and then uploads from it: the
  // upload must see the downloaded bytes (the list is split there).
  Stream stream = DEVICE.create_stream();
  std::vector<uint> a(256), host(256, 0), got(256);
  std::iota(a.begin(), a.end(), 7u);
  Buffer<uint> x = DEVICE.create_buffer<uint>(256), y = DEVICE.create_buffer<uint>(256);
  stream << x.copy_from(a.data()) << synchronize();
  uint64_t submissions = statistic(DEVICE, "vulkan.submissions");
  CommandList list;
  list << x.copy_to(host.data()) << y.copy_from(host.data()) << y.copy_to(got.data());
  stream << list.commit() << synchronize();
  EXPECT_EQ(got, a);
  EXPECT_EQ(host, a);
  // Downloads end a segment: two submissions for three layers.
  EXPECT_EQ(statistic(DEVICE, "vulkan.submissions") - submissions, 2u);
}

TEST(Vulkan, BarriersOnlyBetweenLayers) {
  REQUIRE_VULKAN();
  Stream stream = DEVICE.create_stream();
  std::vector<Buffer<float>> buffers;
  for (int i = 0; i < 8; ++i)
    buffers.push_back(DEVICE.create_buffer<float>(64));
  std::vector<float> host(64, 1.f);
  stream << synchronize();
  uint64_t barriers = statistic(DEVICE, "vulkan.barriers");
  uint64_t submissions = statistic(DEVICE, "vulkan.submissions");
  uint64_t layers = statistic(DEVICE, "scheduler.layers");
  // Four independent uploads (one layer), four copies that depend on them
  // (a second layer): one submission, one barrier.
  CommandList list;
  for (int i = 0; i < 4; ++i)
    list << buffers[i].copy_from(host.data());
  for (int i = 0; i < 4; ++i)
    list << buffers[i + 4].view().copy_from(buffers[i].view());
  stream << list.commit() << synchronize();
  EXPECT_EQ(statistic(DEVICE, "scheduler.layers") - layers, 2u);
  EXPECT_EQ(statistic(DEVICE, "vulkan.barriers") - barriers, 1u);
  EXPECT_EQ(statistic(DEVICE, "vulkan.submissions") - submissions, 1u);
  std::vector<float> got(64);
  stream << buffers[7].copy_to(got.data()) << synchronize();
  EXPECT_EQ(got, host);
}

TEST(Vulkan, MemoryIsSubAllocatedFromBlocks) {
  REQUIRE_VULKAN();
  Stream stream = DEVICE.create_stream();
  stream << synchronize();
  uint64_t allocations = statistic(DEVICE, "vulkan.memory_allocations");
  {
    std::vector<Buffer<float>> buffers;
    for (int i = 0; i < 100; ++i)
      buffers.push_back(DEVICE.create_buffer<float>(1000 + i));
    EXPECT_EQ(statistic(DEVICE, "vulkan.memory_allocations") - allocations, 100u);
    // 100 buffers of 4 KB fit in one or two 64 MiB blocks per memory type.
    EXPECT_LE(statistic(DEVICE, "vulkan.memory_blocks"), 6u);
    // Every buffer is its own memory: write them all, read them back.
    std::vector<std::vector<float>> got(100);
    for (int i = 0; i < 100; ++i) {
      std::vector<float> values(1000 + i, float(i));
      stream << buffers[i].copy_from(values.data()) << synchronize();
    }
    for (int i = 0; i < 100; ++i) {
      got[i].resize(1000 + i);
      stream << buffers[i].copy_to(got[i].data());
    }
    stream << synchronize();
    for (int i = 0; i < 100; ++i)
      for (float v : got[i])
        ASSERT_EQ(v, float(i)) << i;
  }
  EXPECT_EQ(statistic(DEVICE, "vulkan.memory_allocations"), allocations);
  // A big buffer gets a block of its own, returned when it goes.
  uint64_t blocks = statistic(DEVICE, "vulkan.memory_blocks");
  {
    Buffer<float> big = DEVICE.create_buffer<float>(40u << 20 >> 2);
    EXPECT_EQ(statistic(DEVICE, "vulkan.memory_blocks"), blocks + 1);
  }
  EXPECT_EQ(statistic(DEVICE, "vulkan.memory_blocks"), blocks);
}

TEST(Vulkan, IntegerAndUnormImages) {
  REQUIRE_VULKAN();
  // BYTE storage read as float (unorm) and as uint (the _UINT view).
  Kernel2D to_uint = [](ImageFloat in, ImageUInt out) {
    UInt2 p = dispatch_id().xy();
    Float4 t = in.read(p);
    out.write(p, make_uint4(cast<uint>(t.x * 255.f + 0.5f) + 1u, 0u, 0u, 0u));
  };
  auto shader = DEVICE.compile(to_uint);
  Stream stream = DEVICE.create_stream();
  Image<float> in = DEVICE.create_image<float>(PixelStorage::BYTE1, 8, 2);
  Image<uint> out = DEVICE.create_image<uint>(PixelStorage::BYTE1, 8, 2);
  std::vector<uint8_t> host(16), got(16);
  std::iota(host.begin(), host.end(), 100);
  stream << in.copy_from(host.data()) << shader(in, out).dispatch(8, 2) << out.copy_to(got.data())
         << synchronize();
  for (int i = 0; i < 16; ++i)
    EXPECT_EQ(got[i], host[i] + 1) << i;
}

TEST(Vulkan, BarrierKernelsNeedWholeBlocks) {
  REQUIRE_VULKAN();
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
               {"kernel @" + shader.name(),
                "dispatch size (300, 1, 1) is not a multiple of the block size (256, 1, 1)",
                "whole blocks on the vulkan backend"});
  std::vector<uint> got(512);
  stream << shader(out).dispatch(512) << out.copy_to(got.data()) << synchronize();
  for (uint i = 0; i < 512; ++i)
    ASSERT_EQ(got[i], 255u - i % 256u) << i;
}

TEST(Vulkan, ValueArguments) {
  REQUIRE_VULKAN();
  // Values of several sizes and alignments, a bool (one byte), in the
  // argument buffer at the code generator's offsets.
  Kernel1D kernel = [](BufferFloat b, Bool negate, Float k, UInt shift, Float2 v) {
    UInt i = dispatch_id().x;
    Float x = cast<float>(i + shift) * k + v.y;
    b.write(i, select(x, -x, negate));
  };
  auto shader = DEVICE.compile(kernel);
  Stream stream = DEVICE.create_stream();
  Buffer<float> b = DEVICE.create_buffer<float>(64);
  std::vector<float> got(64), negated(64);
  luisa::float2 v{0.f, 0.25f};
  stream << shader(b, false, 0.5f, 3u, v).dispatch(64) << b.copy_to(got.data())
         << shader(b, true, 0.5f, 3u, v).dispatch(64) << b.copy_to(negated.data())
         << synchronize();
  for (int i = 0; i < 64; ++i) {
    ASSERT_EQ(got[i], float(i + 3) * 0.5f + 0.25f) << i;
    ASSERT_EQ(negated[i], -got[i]) << i;
  }
}

TEST(Vulkan, SpirvLimitsAreCheckedBeforeTheDriver) {
  REQUIRE_VULKAN();
  // SPIR-V the driver is handed directly: limits are checked first.
  vulkan::VulkanKernelInfo info;
  info.name = "main";
  info.block_size = {1u << 20, 1, 1};
  expect_error([&] { (void)vk_backend().create_shader_from_spirv({0x07230203u}, info, "@huge", {}, ""); },
               {"cannot run kernel @huge on ", "threads exceeds the"});
}

TEST(Vulkan, EventsOrderStreams) {
  REQUIRE_VULKAN();
  Kernel1D add = [](BufferUInt b, UInt k) {
    UInt i = dispatch_id().x;
    b.write(i, b.read(i) * 2u + k);
  };
  auto shader = DEVICE.compile(add);
  Stream first = DEVICE.create_stream(), second = DEVICE.create_stream();
  Event event = DEVICE.create_event();
  EXPECT_TRUE(event.is_completed()); // never signalled
  event.synchronize();
  Buffer<uint> b = DEVICE.create_buffer<uint>(4096);
  std::vector<uint> got(4096);
  for (int round = 0; round < 10; ++round) {
    // first: x = 2x + 1, then second: x = 2x + 0, alternating via the event.
    first << shader(b, 1u).dispatch(4096) << event.signal();
    second << event.wait() << shader(b, 0u).dispatch(4096) << event.signal();
    first << event.wait();
  }
  second << b.copy_to(got.data()) << event.signal();
  event.synchronize();
  EXPECT_TRUE(event.is_completed());
  uint expected = 0;
  for (int round = 0; round < 10; ++round)
    expected = (expected * 2u + 1u) * 2u;
  for (uint v : got)
    ASSERT_EQ(v, expected);
  // A signal happens after the callbacks queued before it.
  std::atomic<bool> ran{false};
  first << [&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ran = true;
  } << event.signal();
  event.synchronize();
  EXPECT_TRUE(ran.load());
  first << synchronize();
  second << synchronize();
  // Raw interface: a value never signalled is an error, not a hang.
  auto raw = DEVICE.impl()->create_event();
  auto stream = DEVICE.impl()->create_stream({});
  expect_error([&] { DEVICE.impl()->wait_event(raw.handle, stream.handle, 3); },
               {"waiting for an event value 3 that was never signalled"});
  expect_error([&] { DEVICE.impl()->synchronize_event(raw.handle, 3); },
               {"never signalled"});
  DEVICE.impl()->destroy_stream(stream.handle);
  DEVICE.impl()->destroy_event(raw.handle);
}

TEST(Vulkan, PipelinesAreKeptInTheShaderCache) {
  REQUIRE_VULKAN();
  std::filesystem::path dir = std::filesystem::temp_directory_path() /
                              ("luisa-vulkan-cache-test-" + std::to_string(::getpid()));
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
    Device device = context.create_device("vulkan");
    run(device);
    EXPECT_EQ(statistic(device, "shader_cache.loaded"), 0u);
    EXPECT_EQ(vk_backend(device).disk_cache().directory(), dir / "vulkan");
    // A second compile on the same device does not count as a load.
    run(device);
    EXPECT_EQ(statistic(device, "shader_cache.loaded"), 0u);
  }
  size_t entries = 0;
  for (const auto &item : std::filesystem::directory_iterator(dir / "vulkan"))
    entries += item.path().extension() == ".bin";
  EXPECT_EQ(entries, 1u);
  {
    Device device = context.create_device("vulkan");
    run(device);
    EXPECT_EQ(statistic(device, "shader_cache.loaded"), 1u);
  }
  for (const auto &item : std::filesystem::directory_iterator(dir / "vulkan"))
    std::filesystem::resize_file(item.path(), 40);
  {
    Device device = context.create_device("vulkan");
    run(device);
    EXPECT_EQ(statistic(device, "shader_cache.loaded"), 0u);
    EXPECT_EQ(statistic(device, "shader_cache.corrupted"), 1u);
  }
  {
    Device device = context.create_device("vulkan");
    run(device);
    EXPECT_EQ(statistic(device, "shader_cache.loaded"), 1u);
  }
  // Mesa's own cache went under LUISA_CACHE_DIR too, when it was unset.
  std::filesystem::remove_all(dir);
}

TEST(Vulkan, DispatchesBeyondTheDeviceGroupCountGoInPieces) {
  REQUIRE_VULKAN();
  // 65537 blocks of 256 threads: more than lavapipe's 65535 per dispatch.
  Kernel1D kernel = [](BufferUInt marks) {
    UInt i = dispatch_id().x;
    $if (i % 4096u == 0u) { marks.write(i / 4096u, i + 1u); };
  };
  auto shader = DEVICE.compile(kernel);
  constexpr uint32_t threads = 65537u * 256u;
  constexpr uint32_t marks = (threads + 4095u) / 4096u;
  Stream stream = DEVICE.create_stream();
  Buffer<uint> b = DEVICE.create_buffer<uint>(marks);
  std::vector<uint> got(marks);
  stream << shader(b).dispatch(threads) << b.copy_to(got.data()) << synchronize();
  for (uint32_t m = 0; m < marks; ++m)
    ASSERT_EQ(got[m], m * 4096u + 1u) << m;
}


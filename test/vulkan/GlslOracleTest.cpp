//===- GlslOracleTest.cpp - a GLSL shader as the SPIR-V generator's oracle ===//
//
// The same computation (an escape-time loop with an early break, a hash
// callable, a switch) as a DSL kernel, through Luisa's SPIR-V code
// generator, and as GLSL compiled by glslangValidator (escape_time.comp,
// built with the project), both run on the Vulkan device through the same
// backend: the results must be identical, and match the host's.
//
//===----------------------------------------------------------------------===//

#include "vulkan_device.h"

#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>

using namespace luisa;
using namespace luisa::compute;

namespace {

constexpr uint32_t kThreads = 64 * 48;
constexpr uint32_t kMaxIterations = 200;
constexpr float kScale = 3.0f / 64.0f;

uint32_t host_hash(uint32_t x) {
  x ^= x >> 16u;
  x *= 0x7feb352du;
  x ^= x >> 15u;
  x *= 0x846ca68bu;
  x ^= x >> 16u;
  return x;
}

std::vector<uint32_t> read_spirv(const char *path) {
  std::ifstream in{path, std::ios::binary};
  std::vector<char> bytes{std::istreambuf_iterator<char>{in}, {}};
  std::vector<uint32_t> words(bytes.size() / 4);
  std::memcpy(words.data(), bytes.data(), words.size() * 4);
  return words;
}

} // namespace

TEST(GlslOracle, GeneratedSpirvMatchesGlslangOnTheDevice) {
  Context context;
  std::optional<Device> device;
  try {
    device.emplace(context.create_device("vulkan"));
  } catch (const RuntimeError &e) {
    GTEST_SKIP() << "SKIPPED: backend vulkan has no usable device here: " << e.what();
  }

  Callable hash = [](UInt x) {
    x = x ^ (x >> 16u);
    x = x * 0x7feb352du;
    x = x ^ (x >> 15u);
    x = x * 0x846ca68bu;
    x = x ^ (x >> 16u);
    return x;
  };
  Kernel1D escape_time = [&](BufferUInt result, UInt max_iterations, Float scale) {
    UInt i = dispatch_id().x;
    Float cx = cast<float>(i % 64u) * scale - 2.0f;
    Float cy = cast<float>(i / 64u) * scale - 1.0f;
    Float x = 0.0f, y = 0.0f;
    UInt n = 0u;
    $for (k, 0u, max_iterations) {
      $if (x * x + y * y > 4.0f) { $break; };
      Float t = x * x - y * y + cx;
      y = 2.0f * x * y + cy;
      x = t;
      n += 1u;
    };
    UInt h = hash(i);
    $switch (h % 3u) {
      $case (0u) { h = h ^ n; };
      $case (1u) { h = h + n * 7u; };
      $default { h = h - n; };
    };
    result.write(i, h);
  };
  auto generated = device->compile(escape_time);

  auto *backend = dynamic_cast<vulkan::VulkanDevice *>(device->impl());
  ASSERT_NE(backend, nullptr);
  std::vector<uint32_t> spirv = read_spirv(LUISA_GLSL_ORACLE_SPV);
  ASSERT_GT(spirv.size(), 5u) << "missing " << LUISA_GLSL_ORACLE_SPV;
  // The oracle's interface, described as the code generator would.
  vulkan::VulkanKernelInfo info;
  info.name = "main";
  info.block_size = {256, 1, 1};
  info.arguments = {
      {vulkan::VulkanArgument::Kind::Buffer, 0, 1, 4, 0, 0, 1},
      {vulkan::VulkanArgument::Kind::Value, 4, 4, 0, 0, 8, 0},
      {vulkan::VulkanArgument::Kind::Value, 4, 4, 0, 0, 12, 0},
  };
  info.argument_buffer_size = 16;
  ResourceCreationInfo oracle = backend->create_shader_from_spirv(
      spirv, info, "escape_time.comp", {ResourceUsage::WRITE, ResourceUsage::NONE, ResourceUsage::NONE},
      "glsl");

  Stream stream = device->create_stream();
  Buffer<uint> ours = device->create_buffer<uint>(kThreads);
  Buffer<uint> theirs = device->create_buffer<uint>(kThreads);
  auto command = std::make_unique<ShaderDispatchCommand>(oracle.handle, "escape_time.comp");
  command->encode_buffer(theirs.handle(), 0, kThreads * sizeof(uint32_t), sizeof(uint32_t));
  command->set_usage(0, ResourceUsage::WRITE);
  command->encode_uniform(&kMaxIterations, sizeof(uint32_t), alignof(uint32_t));
  command->encode_uniform(&kScale, sizeof(float), alignof(float));
  command->set_dispatch_size({kThreads, 1, 1});
  std::vector<uint32_t> a(kThreads), b(kThreads);
  stream << generated(ours, kMaxIterations, kScale).dispatch(kThreads) << std::move(command)
         << ours.copy_to(a.data()) << theirs.copy_to(b.data()) << synchronize();
  backend->destroy_shader(oracle.handle);

  EXPECT_EQ(a, b) << "the generated SPIR-V and glslang's disagree";
  // And both agree with the host, bit for bit (every float operation rounds
  // once: NoContraction on the device, -ffp-contract=off here).
  size_t same_as_host = 0;
  for (uint32_t i = 0; i < kThreads; ++i) {
    float cx = float(i % 64u) * kScale - 2.0f, cy = float(i / 64u) * kScale - 1.0f;
    float x = 0, y = 0;
    uint32_t n = 0;
    for (uint32_t k = 0; k < kMaxIterations; ++k) {
      if (x * x + y * y > 4.0f)
        break;
      float t = x * x - y * y + cx;
      y = 2.0f * x * y + cy;
      x = t;
      ++n;
    }
    uint32_t h = host_hash(i);
    switch (h % 3u) {
    case 0: h ^= n; break;
    case 1: h += n * 7u; break;
    default: h -= n; break;
    }
    same_as_host += a[i] == h;
  }
  EXPECT_EQ(same_as_host, kThreads);
}

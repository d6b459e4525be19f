//===- BackendSuiteTest.cpp - runtime behaviour every backend shares ------===//
//
// Runtime tests that are the same on every backend, run on cpu, opencl and
// vulkan (a backend without a device here is skipped): zero-size buffers,
// value arguments, usage reports, resource lifetimes, streams on many
// threads, copies (views, overlapping, odd sizes), callbacks, texture round
// trips, kernels with values, buffers and images, partial blocks, the
// argument, layout and image-kind checks with their messages, and invalid
// shader modules. The backend-specific ones stay in OpenCLRuntimeTest.cpp
// and VulkanRuntimeTest.cpp.
//
//===----------------------------------------------------------------------===//

#include "BackendTestSupport.h"

#include <luisa/dsl/syntax.h>

#include <array>
#include <numeric>
#include <thread>
#include <vector>

using namespace luisa;
using namespace luisa::compute;

namespace {

using luisa::test::expect_error;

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

TEST_P(BackendSuite, CopiesRoundTrip) {
  REQUIRE_DEVICE();
  Stream stream = device().create_stream();
  std::vector<int> a(1000), b(1000, -1);
  std::iota(a.begin(), a.end(), 0);
  Buffer<int> x = device().create_buffer<int>(1000);
  Buffer<int> y = device().create_buffer<int>(1000);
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
  std::vector<int> part(10, 77), back(30, 0);
  stream << x.view(100, 10).copy_from(part.data()) << x.view(95, 30).copy_to(back.data())
         << synchronize();
  for (int i = 0; i < 30; ++i)
    ASSERT_EQ(back[i], i >= 5 && i < 15 ? 77 : 95 + i) << i;
  // Overlapping copies within one buffer behave as memmove, both ways.
  stream << x.copy_from(a.data()) << x.view(10, 100).copy_from(x.view(0, 100))
         << x.copy_to(b.data()) << synchronize();
  for (int i = 0; i < 1000; ++i)
    ASSERT_EQ(b[i], i < 10 || i >= 110 ? i : i - 10) << i;
  stream << x.copy_from(a.data()) << x.view(0, 100).copy_from(x.view(10, 100))
         << x.copy_to(b.data()) << synchronize();
  for (int i = 0; i < 1000; ++i)
    ASSERT_EQ(b[i], i >= 100 ? i : i + 10) << i;
  // Odd sizes and offsets (not whole words).
  Buffer<uint8_t> bytes = device().create_buffer<uint8_t>(13);
  std::vector<uint8_t> in{1, 2, 3, 4, 5, 6, 7}, out(13, 9);
  stream << bytes.view(3, 7).copy_from(in.data()) << bytes.copy_to(out.data()) << synchronize();
  EXPECT_EQ(out, (std::vector<uint8_t>{0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 0, 0, 0}));
  CommandList list;
  list << x.copy_from(b.data()) << x.copy_to(a.data());
  stream << list.commit() << synchronize();
  EXPECT_EQ(a, b);
}

TEST_P(BackendSuite, CallbacksRunBeforeLaterCommands) {
  REQUIRE_DEVICE();
  Stream stream = device().create_stream();
  Buffer<int> x = device().create_buffer<int>(4);
  std::vector<int> host{1, 2, 3, 4}, got(4);
  stream << x.copy_to(got.data()) << [&] { host = {5, 6, 7, 8}; } << x.copy_from(host.data())
         << x.copy_to(got.data()) << synchronize();
  EXPECT_EQ(got, (std::vector<int>{5, 6, 7, 8}));
  stream << x.copy_to(got.data()) << [] { throw RuntimeError("callback failed on purpose"); };
  expect_error([&] { stream << synchronize(); }, {"callback failed on purpose"});
  stream << x.copy_from(host.data()) << synchronize();
}

TEST_P(BackendSuite, TexturesRoundTrip) {
  REQUIRE_DEVICE();
  Stream stream = device().create_stream();
  Image<float> image = device().create_image<float>(PixelStorage::BYTE4, 7, 5);
  std::vector<uint8_t> texels(7 * 5 * 4), back(7 * 5 * 4, 1);
  std::iota(texels.begin(), texels.end(), 0);
  Volume<uint> volume = device().create_volume<uint>(PixelStorage::SHORT2, 3, 4, 5);
  std::vector<uint16_t> voxels(3 * 4 * 5 * 2), vback(3 * 4 * 5 * 2, 1);
  std::iota(voxels.begin(), voxels.end(), 1000);
  // New textures are zeroed.
  stream << image.copy_to(back.data()) << volume.copy_to(vback.data()) << synchronize();
  for (uint8_t v : back)
    ASSERT_EQ(v, 0);
  for (uint16_t v : vback)
    ASSERT_EQ(v, 0);
  stream << image.copy_from(texels.data()) << volume.copy_from(voxels.data())
         << image.copy_to(back.data()) << volume.copy_to(vback.data()) << synchronize();
  EXPECT_EQ(back, texels);
  EXPECT_EQ(vback, voxels);
  for (PixelStorage storage : {PixelStorage::BYTE1, PixelStorage::SHORT4, PixelStorage::HALF2,
                               PixelStorage::FLOAT1, PixelStorage::FLOAT4}) {
    Image<float> t = device().create_image<float>(storage, 9, 3);
    size_t bytes = 9 * 3 * pixel_storage_size(storage);
    std::vector<uint8_t> in(bytes), out(bytes);
    for (size_t i = 0; i < bytes; ++i)
      in[i] = uint8_t(i * 7 % 61); // finite halves and floats
    stream << t.copy_from(in.data()) << t.copy_to(out.data()) << synchronize();
    EXPECT_EQ(out, in) << int(storage);
  }
  Image<int> ints = device().create_image<int>(PixelStorage::INT2, 4, 4);
  std::vector<int> iv(32), ib(32);
  std::iota(iv.begin(), iv.end(), -16);
  stream << ints.copy_from(iv.data()) << ints.copy_to(ib.data()) << synchronize();
  EXPECT_EQ(ib, iv);
  std::vector<uint8_t> wrong(3);
  expect_error([&] {
    CommandList list;
    list << std::make_unique<TextureUploadCommand>(image.handle(), 3, wrong.data());
    stream << list.commit();
  }, {"image upload of 3 bytes, the image has 140"});
}

TEST_P(BackendSuite, KernelWithValueBufferAndImage) {
  REQUIRE_DEVICE();
  Kernel2D kernel = [](BufferFloat out, ImageFloat image, Float k, UInt width) {
    UInt2 p = dispatch_id().xy();
    Float4 texel = image.read(p);
    out.write(p.y * width + p.x, texel.x * k + texel.w);
    image.write(p, make_float4(texel.x * 2.f, 0.f, 0.f, 1.f));
  };
  auto shader = device().compile(kernel);
  constexpr uint32_t w = 20, h = 13;
  Stream stream = device().create_stream();
  Image<float> image = device().create_image<float>(PixelStorage::FLOAT4, w, h);
  Buffer<float> out = device().create_buffer<float>(w * h + 8);
  std::vector<luisa::float4> texels(w * h), back(w * h);
  for (uint32_t i = 0; i < w * h; ++i)
    texels[i] = luisa::float4{float(i), 0.f, 0.f, 0.5f};
  std::vector<float> got(w * h);
  stream << image.copy_from(texels.data()) << shader(out.view(8, w * h), image, 3.f, w).dispatch(w, h)
         << out.view(8, w * h).copy_to(got.data()) << image.copy_to(back.data()) << synchronize();
  for (uint32_t i = 0; i < w * h; ++i) {
    ASSERT_EQ(got[i], float(i) * 3.f + 0.5f) << i;
    ASSERT_EQ(back[i][0], float(i) * 2.f) << i;
    ASSERT_EQ(back[i][3], 1.f) << i;
  }
}

TEST_P(BackendSuite, ArgumentsAreChecked) {
  REQUIRE_DEVICE();
  Kernel1D kernel = [](BufferFloat a, BufferFloat b) {
    b.write(dispatch_id().x, a.read(dispatch_id().x));
  };
  auto shader = device().compile(kernel);
  Stream stream = device().create_stream();
  Buffer<float> b = device().create_buffer<float>(8);
  BufferView<float> dangling;
  {
    Buffer<float> a = device().create_buffer<float>(8);
    dangling = a.view();
  }
  expect_error([&] { stream << shader(dangling, b).dispatch(8); },
               {"kernel @" + shader.name() + " (defined at ", "BackendSuiteTest.cpp:",
                "argument #0 is a buffer that was destroyed"});
  BufferView<float> forged{b.handle(), 4, 100, 100};
  expect_error([&] { stream << shader(b, forged).dispatch(8); },
               {"argument #1 views bytes [16, 416) of a buffer of 32"});
  std::vector<float> host(100);
  expect_error([&] { stream << forged.copy_from(host.data()); },
               {"buffer upload of bytes [16, 416) exceeds the buffer's 32 bytes"});
  expect_error([&] { stream << shader(b, b).dispatch(0); }, {"dispatch size (0, 1, 1) has no threads"});
  auto captured = std::make_unique<Buffer<int>>(device().create_buffer<int>(4));
  Kernel1D k = [&] { (*captured)->write(dispatch_id().x, 7); };
  auto capturing = device().compile(k);
  captured.reset();
  expect_error([&] { stream << capturing().dispatch(4) << synchronize(); },
               {"argument #0 (a captured resource) is a buffer that was destroyed"});
  // Nothing of a rejected list ran; the stream is fine.
  stream << synchronize();
}

TEST_P(BackendSuite, LayoutMismatchesAreRejected) {
  REQUIRE_DEVICE();
  Kernel1D kernel = [](BufferVar<float3> a, Float k) {
    a.write(dispatch_id().x, a.read(dispatch_id().x) * k);
  };
  ShaderModule module = kernel.shader_module();
  DeviceInterface *raw = device().impl();
  auto shader = raw->create_shader(module, {});
  auto buffer = raw->create_buffer(12, 4);
  auto texture = raw->create_texture(PixelStorage::FLOAT4, 2, 4, 4, 1);
  auto stream = raw->create_stream({});
  auto dispatch = [&](size_t offset, size_t stride, size_t uniform_size, bool as_texture = false) {
    auto command = std::make_unique<ShaderDispatchCommand>(shader.handle, module.kernel_symbol);
    if (as_texture)
      command->encode_texture(texture.handle);
    else
      command->encode_buffer(buffer.handle, offset, 48 - offset, stride);
    double k = 2.0;
    command->encode_uniform(&k, uniform_size, 4);
    command->set_dispatch_size({2, 1, 1});
    CommandList list;
    list << std::move(command);
    raw->dispatch(stream.handle, std::move(list));
  };
  expect_error([&] { dispatch(0, 12, 4); },
               {"argument #0 has elements of 12 bytes, the kernel's have 16"});
  expect_error([&] { dispatch(0, 16, 8); }, {"argument #1 has 8 bytes, the kernel expects 4"});
  expect_error([&] { dispatch(8, 16, 4); },
               {"argument #0 views bytes [8, 48), not whole elements of 16 bytes"});
  expect_error([&] { dispatch(0, 16, 4, true); }, {"argument #0 must be a buffer"});
  raw->synchronize_stream(stream.handle);
  raw->destroy_stream(stream.handle);
  raw->destroy_texture(texture.handle);
  raw->destroy_buffer(buffer.handle);
  raw->destroy_shader(shader.handle);
}

TEST_P(BackendSuite, ImagesCheckTheirKind) {
  REQUIRE_DEVICE();
  Kernel2D kernel = [](ImageFloat image) { image.write(dispatch_id().xy(), make_float4(1.f)); };
  ShaderModule module = kernel.shader_module();
  DeviceInterface *raw = device().impl();
  auto shader = raw->create_shader(module, {});
  auto ints = raw->create_texture(PixelStorage::INT4, 2, 4, 4, 1);
  auto volume = raw->create_texture(PixelStorage::FLOAT4, 3, 4, 4, 4);
  auto stream = raw->create_stream({});
  auto dispatch = [&](uint64_t texture) {
    auto command = std::make_unique<ShaderDispatchCommand>(shader.handle, module.kernel_symbol);
    command->encode_texture(texture);
    command->set_dispatch_size({4, 4, 1});
    CommandList list;
    list << std::move(command);
    raw->dispatch(stream.handle, std::move(list));
  };
  expect_error([&] { dispatch(ints.handle); },
               {"argument #0 has a pixel storage the kernel's texel type cannot use"});
  expect_error([&] { dispatch(volume.handle); }, {"argument #0 must be an image"});
  raw->destroy_texture(ints.handle);
  expect_error([&] { dispatch(ints.handle); }, {"argument #0 is an image that was destroyed"});
  raw->destroy_stream(stream.handle);
  raw->destroy_texture(volume.handle);
  raw->destroy_shader(shader.handle);
}

TEST_P(BackendSuite, PartialBlocksWithoutBarriers) {
  REQUIRE_DEVICE();
  Kernel1D kernel = [](BufferUInt out) { out.write(dispatch_id().x, dispatch_id().x + 1u); };
  auto shader = device().compile(kernel);
  Stream stream = device().create_stream();
  Buffer<uint> out = device().create_buffer<uint>(301);
  std::vector<uint> got(301);
  stream << shader(out.view(0, 300)).dispatch(300) << out.copy_to(got.data()) << synchronize();
  for (uint i = 0; i < 300; ++i)
    ASSERT_EQ(got[i], i + 1u) << i;
  EXPECT_EQ(got[300], 0u);
}

TEST_P(BackendSuite, InvalidShaderModulesAreErrors) {
  REQUIRE_DEVICE();
  ShaderModule garbage{"kernel_0", 1, "this is not a kernel", {}};
  expect_error([&] { (void)device().impl()->create_shader(garbage, {}); },
               {"kernel @kernel_0", "the kernel's IR is invalid"});
  Kernel1D kernel = [](BufferFloat b) { b.write(0u, 1.f); };
  ShaderModule wrong = kernel.shader_module();
  wrong.kernel_symbol = "missing";
  expect_error([&] { (void)device().impl()->create_shader(wrong, {}); },
               {"kernel @missing", "no such kernel"});
}


INSTANTIATE_TEST_SUITE_P(Backends, BackendSuite, ::testing::Values("cpu", "opencl", "vulkan"),
                         [](const auto &info) { return info.param; });

//===- RuntimeTest.cpp - the runtime's behaviour on good and bad input ----===//
//
// Bad input at run time gives a RuntimeError that names the kernel and the
// argument (and, for accesses out of range, the DSL source line); nothing
// crashes. Also: stream ordering and callbacks, copies, backend selection.
//
//===----------------------------------------------------------------------===//

#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <unistd.h>
#include <numeric>
#include <string>
#include <vector>

#include "BackendTestSupport.h"

using namespace luisa;
using namespace luisa::compute;

namespace {

Device &cpu() {
  static Context context;
  static Device device = context.create_device("cpu");
  return device;
}

using luisa::test::expect_error;

} // namespace

TEST(Runtime, BackendSelection) {
  Context context;
  auto backends = Context::installed_backends();
  EXPECT_NE(std::find(backends.begin(), backends.end(), "cpu"), backends.end());
  expect_error([&] { (void)context.create_device("metal"); },
               {"unknown backend 'metal'", "cpu"});
  setenv("LUISA_DEVICE", "cpu", 1);
  EXPECT_EQ(context.create_device().backend_name(), "cpu");
  setenv("LUISA_DEVICE", "nonexistent", 1);
  expect_error([&] { (void)context.create_device(); }, {"nonexistent"});
  unsetenv("LUISA_DEVICE");
}

TEST(Runtime, CopiesAndCallbacksRunInOrder) {
  Device &device = cpu();
  Stream stream = device.create_stream();
  std::vector<int> a(1000), b(1000, -1);
  std::iota(a.begin(), a.end(), 0);
  Buffer<int> x = device.create_buffer<int>(1000);
  Buffer<int> y = device.create_buffer<int>(1000);
  std::vector<int> order;
  stream << x.copy_from(a.data()) << [&] { order.push_back(1); }
         << y.view(0, 500).copy_from(x.view(500, 500))
         << y.view(500, 500).copy_from(x.view(0, 500))
         << y.copy_to(b.data()) << [&] { order.push_back(2); } << synchronize();
  EXPECT_EQ(order, (std::vector<int>{1, 2}));
  for (int i = 0; i < 1000; ++i)
    ASSERT_EQ(b[i], (i + 500) % 1000);
  // A command list built separately and committed.
  CommandList list;
  list << x.copy_from(b.data()) << x.copy_to(a.data());
  stream << list.commit() << synchronize();
  EXPECT_EQ(a, b);
}

TEST(Runtime, ZeroSizeDispatchNamesTheKernel) {
  Kernel1D kernel = [](BufferFloat b) { b.write(dispatch_id().x, 1.f); };
  auto shader = cpu().compile(kernel);
  Buffer<float> buffer = cpu().create_buffer<float>(4);
  expect_error([&] { (void)shader(buffer).dispatch(0); },
               {"kernel @" + shader.name(), "dispatch size (0, 1, 1) has no threads"});
}

TEST(Runtime, DestroyedBuffersAreRejectedAtDispatch) {
  Kernel1D kernel = [](BufferFloat a, BufferFloat b) {
    b.write(dispatch_id().x, a.read(dispatch_id().x));
  };
  auto shader = cpu().compile(kernel);
  Stream stream = cpu().create_stream();
  Buffer<float> b = cpu().create_buffer<float>(8);
  BufferView<float> dangling;
  {
    Buffer<float> a = cpu().create_buffer<float>(8);
    dangling = a.view();
  }
  expect_error([&] { stream << shader(dangling, b).dispatch(8); },
               {"kernel @" + shader.name(), "argument #0 is a buffer that was destroyed"});
  Buffer<float> moved = cpu().create_buffer<float>(8);
  Buffer<float> taker = std::move(moved);
  expect_error([&] { (void)shader(moved, b); },
               {"argument #0 is a buffer that was moved from or never created"});
  // Copies check their ranges against the buffer.
  std::vector<float> host(100);
  BufferView<float> forged{b.handle(), 4, 100, 100};
  expect_error([&] { stream << forged.copy_from(host.data()); },
               {"buffer upload of bytes [16, 416) exceeds the buffer's 32 bytes"});
  expect_error([&] { (void)b.view(4, 5); }, {"buffer view [4, 9) exceeds a view of 8 elements"});
}

TEST(Runtime, LayoutMismatchesAreRejected) {
  // Talking to the device interface directly, as a binding for another
  // language would: a wrong uniform size or element stride is an error.
  Kernel1D kernel = [](BufferVar<float3> a, Float k) {
    a.write(dispatch_id().x, a.read(dispatch_id().x) * k);
  };
  ShaderModule module = kernel.shader_module();
  DeviceInterface *device = cpu().impl();
  auto shader = device->create_shader(module, {});
  auto buffer = device->create_buffer(12, 4);
  auto stream = device->create_stream({});
  auto dispatch = [&](size_t stride, size_t uniform_size) {
    auto command = std::make_unique<ShaderDispatchCommand>(shader.handle,
                                                           module.kernel_symbol);
    command->encode_buffer(buffer.handle, 0, 48, stride);
    double k = 2.0;
    command->encode_uniform(&k, uniform_size, 4);
    command->set_dispatch_size({4, 1, 1});
    CommandList list;
    list << std::move(command);
    device->dispatch(stream.handle, std::move(list));
  };
  expect_error([&] { dispatch(12, 4); },
               {"argument #0 has elements of 12 bytes, the kernel's have 16"});
  expect_error([&] { dispatch(16, 8); }, {"argument #1 has 8 bytes, the kernel expects 4"});
  device->destroy_stream(stream.handle);
  device->destroy_buffer(buffer.handle);
  device->destroy_shader(shader.handle);
}

TEST(Runtime, InvalidShaderModulesAreErrors) {
  ShaderModule garbage{"kernel_0", 1, "this is not a kernel", {}};
  expect_error([&] { (void)cpu().impl()->create_shader(garbage, {}); },
               {"kernel @kernel_0", "the kernel's IR is invalid"});
  Kernel1D kernel = [](BufferFloat b) { b.write(0u, 1.f); };
  ShaderModule wrong = kernel.shader_module();
  wrong.kernel_symbol = "missing";
  expect_error([&] { (void)cpu().impl()->create_shader(wrong, {}); },
               {"kernel @missing", "no such kernel"});
}

TEST(Runtime, ImagesCheckTheirStorage) {
  // Coordinates out of range: BoundsCheckTest.cpp, on every backend.
  expect_error([&] { (void)cpu().create_image<float>(PixelStorage::INT4, 4, 4); },
               {"float images cannot use INT storage"});
  expect_error([&] { (void)cpu().create_image<int>(PixelStorage::FLOAT4, 4, 4); },
               {"integer images cannot use HALF or FLOAT storage"});
}

TEST(Runtime, CapturedResourcesAreBoundToEveryDispatch) {
  Device &device = cpu();
  Stream stream = device.create_stream();
  std::vector<float> a(256), b(256, 0.f);
  std::iota(a.begin(), a.end(), 0.f);
  Buffer<float> in = device.create_buffer<float>(256);
  Buffer<float> out = device.create_buffer<float>(256);
  Buffer<uint> counter = device.create_buffer<uint>(1);
  Image<float> image = device.create_image<float>(PixelStorage::FLOAT4, 16, 16);
  BufferView<float> upper = in.view(128, 128);
  // A callable capturing a resource passes it on to the kernels calling it.
  Callable count = [&] { (void)counter->atomic(0u).fetch_add(1u); };
  Kernel1D add = [&](Float k) {
    UInt i = dispatch_id().x;
    // Two uses of `in` are one hidden parameter; `upper` is another view.
    Float x = in->read(i) + in->read(i);
    $if (i < upper->size()) { x += upper->read(i); };
    out->write(i, x + k);
    image->write(make_uint2(i % 16u, i / 16u), make_float4(x));
    count();
  };
  EXPECT_NE(add.dump().find("!luisa.image<f32>"), std::string::npos) << add.dump();
  auto shader = device.compile(add);
  ASSERT_EQ(shader.captures().size(), 5u); // in, upper, out, image, counter
  uint zero = 0, total = 0;
  std::vector<float> texels(256 * 4);
  stream << in.copy_from(a.data()) << counter.copy_from(&zero)
         << shader(1.f).dispatch(256) << out.copy_to(b.data())
         << counter.copy_to(&total) << image.copy_to(texels.data())
         << synchronize();
  for (uint i = 0; i < 256; ++i) {
    float x = 2.f * float(i) + (i < 128 ? float(i + 128) : 0.f);
    ASSERT_EQ(b[i], x + 1.f) << i;
    ASSERT_EQ(texels[i * 4], x) << i;
  }
  EXPECT_EQ(total, 256u);
}

TEST(Runtime, DestroyedCapturesAreRejectedAtDispatch) {
  Device &device = cpu();
  Stream stream = device.create_stream();
  auto buffer = std::make_unique<Buffer<int>>(device.create_buffer<int>(4));
  Kernel1D k = [&] { (*buffer)->write(dispatch_id().x, 7); };
  auto shader = device.compile(k);
  buffer.reset();
  expect_error([&] { stream << shader().dispatch(4) << synchronize(); },
               {"argument #0 (a captured resource) is a buffer that was destroyed"});
  // Capturing a moved-from buffer is a DSL error at the capture.
  Buffer<int> moved = device.create_buffer<int>(4);
  Buffer<int> taken = std::move(moved);
  EXPECT_THROW(({ Kernel1D bad = [&] { moved->write(0u, 1); }; }), DslError);
}

TEST(Runtime, DispatchesCarryTheKernelsResourceUsage) {
  Device &device = cpu();
  Buffer<float> captured = device.create_buffer<float>(4);
  Callable add_to = [](BufferFloat b, UInt i, Float x) { b.write(i, b.read(i) + x); };
  Kernel1D k = [&](BufferFloat in, BufferFloat out, BufferFloat sized, Float x) {
    UInt i = dispatch_id().x;
    add_to(out, i, in.read(i) + x + cast<float>(sized.size()));
    captured->write(i, x);
  };
  auto shader = device.compile(k);
  using U = ResourceUsage;
  EXPECT_EQ(shader.argument_usage(),
            (std::vector<U>{U::READ, U::READ_WRITE, U::NONE, U::NONE, U::WRITE}));
  Buffer<float> a = device.create_buffer<float>(4), b = device.create_buffer<float>(4);
  std::unique_ptr<Command> command = shader(a, b, a, 1.f).dispatch(4);
  auto &dispatch = static_cast<ShaderDispatchCommand &>(*command);
  ASSERT_EQ(dispatch.arguments().size(), 5u);
  EXPECT_EQ(dispatch.arguments()[0].usage, U::READ);
  EXPECT_EQ(dispatch.arguments()[1].usage, U::READ_WRITE);
  EXPECT_EQ(dispatch.arguments()[2].usage, U::NONE);
  EXPECT_EQ(dispatch.arguments()[4].usage, U::WRITE);
  EXPECT_TRUE(dispatch.arguments()[4].captured);
}

namespace {
struct Op {
  virtual ~Op() = default;
  virtual Int apply(Expr<int> x) const = 0;
};
struct AddOne final : Op {
  Int apply(Expr<int> x) const override { return x + 1; }
};
struct Twice final : Op {
  Int apply(Expr<int> x) const override { return x * 2; }
};
struct Negate final : Op {
  Int apply(Expr<int> x) const override { return -x; }
};
} // namespace

TEST(Runtime, ShadersSpecializeToTheHostsTagSets) {
  Device &device = cpu();
  Polymorphic<Op> ops{"Op"};
  ops.emplace<AddOne>();
  ops.emplace<Twice>();
  ops.emplace<Negate>();
  Kernel1D k = [&](BufferUInt tags, BufferInt values) {
    UInt i = dispatch_id().x;
    Int result = 0;
    ops.dispatch(tags.read(i), [&](const Op *op) { result = op->apply(values.read(i)); });
    values.write(i, result);
  };
  // The host knows only tags 1 and 2 occur: devirtualization drops case 0.
  ShaderOption option;
  option.tag_sets = {{"Op", {1u, 2u}}};
  auto shader = device.compile(k, option);
  std::vector<uint> tags{1, 2, 2, 1};
  std::vector<int> values{5, 6, -7, 8};
  Buffer<uint> t = device.create_buffer<uint>(4);
  Buffer<int> v = device.create_buffer<int>(4);
  Stream stream = device.create_stream();
  stream << t.copy_from(tags.data()) << v.copy_from(values.data())
         << shader(t, v).dispatch(4) << v.copy_to(values.data()) << synchronize();
  EXPECT_EQ(values, (std::vector<int>{10, -6, 7, 16}));
  // A bad pipeline is a clear error naming the kernel.
  option.pipeline = "no-such-pass";
  expect_error([&] { (void)device.compile(k, option); },
               {"kernel @kernel_", "unknown pass pipeline 'no-such-pass'"});
}

TEST(Runtime, ObjectCodeIsKeptInTheShaderCache) {
  std::filesystem::path dir = std::filesystem::temp_directory_path() /
                              ("luisa-cpu-cache-test-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const char *previous = std::getenv("LUISA_CACHE_DIR");
  std::string saved = previous ? previous : "";
  setenv("LUISA_CACHE_DIR", dir.c_str(), 1);
  Kernel1D kernel = [](BufferFloat b, Float k) {
    b.write(dispatch_id().x, sqrt(b.read(dispatch_id().x)) * k);
  };
  auto run = [&](Device &device) {
    auto shader = device.compile(kernel);
    Stream stream = device.create_stream();
    std::vector<float> data{4.f, 9.f, 16.f, 25.f};
    Buffer<float> b = device.create_buffer<float>(4);
    stream << b.copy_from(data.data()) << shader(b, 2.f).dispatch(4)
           << b.copy_to(data.data()) << synchronize();
    EXPECT_EQ(data, (std::vector<float>{4.f, 6.f, 8.f, 10.f}));
  };
  Context context;
  auto statistic = [](Device &device, const std::string &name) {
    for (const auto &[key, value] : device.impl()->statistics())
      if (key == name)
        return value;
    ADD_FAILURE() << "no statistic " << name;
    return uint64_t{0};
  };
  auto objects_loaded = [&](Device &device) { return statistic(device, "shader_cache.loaded"); };
  {
    Device device = context.create_device("cpu"); // cold
    run(device);
    EXPECT_EQ(objects_loaded(device), 0u);
  }
  {
    Device device = context.create_device("cpu"); // warm, as a new process
    run(device);
    EXPECT_EQ(objects_loaded(device), 1u);
  }
  // A damaged entry is rebuilt.
  for (const auto &item : std::filesystem::directory_iterator(dir / "cpu"))
    std::filesystem::resize_file(item.path(), 100);
  {
    Device device = context.create_device("cpu");
    run(device);
    EXPECT_EQ(objects_loaded(device), 0u);
    EXPECT_EQ(statistic(device, "shader_cache.corrupted"), 1u);
  }
  if (previous)
    setenv("LUISA_CACHE_DIR", saved.c_str(), 1);
  else
    unsetenv("LUISA_CACHE_DIR");
  std::filesystem::remove_all(dir);
}


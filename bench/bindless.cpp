// What reading a buffer through a bindless array costs on one backend
// (LUISA_DEVICE, default cpu), beside the same kernels reading it as a plain
// argument in the same process: each iteration a kernel rewrites a 16 MiB
// buffer and a second kernel reads every element, as a renderer updates
// and then reads scene data. Where the array copies the buffer into its
// heap after every write (OpenCL; vulkan without bufferDeviceAddress) the
// copy is part of the price; where its slot holds the buffer's address
// (cpu, vulkan) nothing is copied. Run through bench/run_bindless.sh.

#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include <benchmark/benchmark.h>

#include <vector>

using namespace luisa;
using namespace luisa::compute;

namespace {

constexpr uint32_t kElements = 4u << 20;
constexpr uint32_t kSums = 4096;

Device &device() {
  static Context context;
  static Device d = context.create_device(); // LUISA_DEVICE, else cpu
  return d;
}
Stream &stream() {
  static Stream s = device().create_stream();
  return s;
}

struct Fixture {
  Buffer<float> data = device().create_buffer<float>(kElements);
  Buffer<float> sums = device().create_buffer<float>(kSums);
  BindlessArray heap = device().create_bindless_array(4);
  Fixture() {
    heap.emplace_on_update(1, data);
    stream() << heap.update() << synchronize();
  }
};

Fixture &fixture() {
  static Fixture f;
  return f;
}

auto fill_shader() {
  Kernel1D fill = [](BufferVar<float> data, Float round) {
    UInt i = dispatch_id().x;
    data.write(i, cast<float>(i % 1024u) + round);
  };
  return device().compile(fill);
}

/// Each thread sums a strided part of the buffer (coalesced on GPUs).
void BM_ReadThroughBindless(benchmark::State &state) {
  Fixture &f = fixture();
  auto fill = fill_shader();
  Kernel1D read = [](BindlessVar heap, BufferVar<float> sums) {
    UInt t = dispatch_id().x;
    Float sum = 0.f;
    $for (k, 0u, kElements / kSums) { sum += heap.buffer<float>(1u).read(k * kSums + t); };
    sums.write(t, sum);
  };
  auto reader = device().compile(read);
  float round = 0.f;
  for (auto _ : state) {
    stream() << fill(f.data, round += 1.f).dispatch(kElements)
             << reader(f.heap, f.sums).dispatch(kSums) << synchronize();
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * kElements * 4 * 2);
}
BENCHMARK(BM_ReadThroughBindless)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReadAsArgumentBaseline(benchmark::State &state) {
  Fixture &f = fixture();
  auto fill = fill_shader();
  Kernel1D read = [](BufferVar<float> data, BufferVar<float> sums) {
    UInt t = dispatch_id().x;
    Float sum = 0.f;
    $for (k, 0u, kElements / kSums) { sum += data.read(k * kSums + t); };
    sums.write(t, sum);
  };
  auto reader = device().compile(read);
  float round = 0.f;
  for (auto _ : state) {
    stream() << fill(f.data, round += 1.f).dispatch(kElements)
             << reader(f.data, f.sums).dispatch(kSums) << synchronize();
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * kElements * 4 * 2);
}
BENCHMARK(BM_ReadAsArgumentBaseline)->Unit(benchmark::kMillisecond)->UseRealTime();

} // namespace

BENCHMARK_MAIN();

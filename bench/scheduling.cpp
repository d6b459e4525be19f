// Command scheduling and shader cache benchmarks on one backend (LUISA_DEVICE,
// default cpu), run through bench/run_scheduling.sh:
//   - scheduling throughput: CommandScheduler over 10 000 dispatch commands
//     that are independent (disjoint ranges of one buffer), a chain (each
//     reads and writes the range the one before wrote) and random (ranges
//     of 16 buffers);
//   - wall time of a command list of 32 single-block dispatches that are
//     independent (disjoint ranges) or dependency-heavy (one range, read and
//     written by each), on a stream with reordering and on one without;
//   - cold vs warm compile of a mid-size kernel: a fresh device each time,
//     with an empty shader cache directory or with the kernel already in it.

#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <unistd.h>
#include <vector>

using namespace luisa;
using namespace luisa::compute;

namespace {

Context &context() {
  static Context c;
  return c;
}

Device &device() {
  static Device d = context().create_device(); // LUISA_DEVICE, else cpu
  return d;
}

// ---- scheduling throughput ---------------------------------------------------

enum class Pattern { INDEPENDENT, CHAIN, RANDOM };

std::vector<std::unique_ptr<Command>> make_commands(Pattern pattern, size_t count) {
  std::mt19937 random{42};
  std::vector<std::unique_ptr<Command>> commands;
  commands.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    auto command = std::make_unique<ShaderDispatchCommand>(1, "kernel");
    uint64_t in = 1, out = 2;
    size_t in_offset = 0, out_offset = 0, size = 1024;
    switch (pattern) {
    case Pattern::INDEPENDENT:
      out_offset = i * size;
      break;
    case Pattern::CHAIN:
      in = out = 2;
      break;
    case Pattern::RANDOM:
      in = 1 + random() % 16;
      out = 1 + random() % 16;
      in_offset = random() % (1 << 20);
      out_offset = random() % (1 << 20);
      size = 1 + random() % 4096;
      break;
    }
    command->encode_buffer(in, in_offset, size, 4);
    command->set_usage(0, in == out ? ResourceUsage::READ_WRITE : ResourceUsage::READ);
    command->encode_buffer(out, out_offset, size, 4);
    command->set_usage(1, ResourceUsage::WRITE);
    uint32_t k = uint32_t(i);
    command->encode_uniform(&k, sizeof(k), alignof(uint32_t));
    commands.push_back(std::move(command));
  }
  return commands;
}

void BM_Schedule(benchmark::State &state) {
  auto pattern = Pattern(state.range(0));
  auto commands = make_commands(pattern, size_t(state.range(1)));
  size_t layers = 0;
  for (auto _ : state) {
    CommandScheduler scheduler;
    for (const auto &command : commands)
      scheduler.add(*command);
    CommandSchedule schedule = scheduler.finish();
    layers = schedule.layer_count();
    benchmark::DoNotOptimize(layers);
  }
  state.counters["layers"] = double(layers);
  state.SetItemsProcessed(int64_t(state.iterations()) * state.range(1));
}
BENCHMARK(BM_Schedule)
    ->ArgNames({"pattern", "commands"})
    ->Args({int(Pattern::INDEPENDENT), 10000})
    ->Args({int(Pattern::CHAIN), 10000})
    ->Args({int(Pattern::RANDOM), 10000})
    ->Unit(benchmark::kMillisecond);

// ---- command lists with and without reordering --------------------------------

constexpr uint32_t kBlock = 256;
constexpr uint32_t kDispatches = 32;

auto &busy_shader() {
  // One block of work per dispatch: a list of independent dispatches can
  // only go faster by running several at once.
  static Kernel1D kernel = [](BufferUInt data, UInt k) {
    UInt i = dispatch_id().x;
    UInt x = data.read(i) + k;
    $for (j, range(0u, 4096u).unroll(1)) { x = x * 1664525u + 1013904223u; };
    data.write(i, x);
  };
  static auto shader = device().compile(kernel);
  return shader;
}

void BM_CommandList(benchmark::State &state) {
  bool dependent = state.range(0) != 0;
  bool reorder = state.range(1) != 0;
  auto &shader = busy_shader();
  Stream stream = device().create_stream(StreamOption{.reorder = reorder});
  Buffer<uint> data = device().create_buffer<uint>(kBlock * kDispatches);
  for (auto _ : state) {
    CommandList list;
    for (uint32_t d = 0; d < kDispatches; ++d)
      list << shader(data.view(dependent ? 0 : d * kBlock, kBlock), d).dispatch(kBlock);
    stream << list.commit() << synchronize();
  }
}
BENCHMARK(BM_CommandList)
    ->ArgNames({"dependent", "reorder"})
    ->Args({0, 1})
    ->Args({0, 0})
    ->Args({1, 1})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// ---- cold vs warm compile ----------------------------------------------------

auto make_mid_size_kernel() {
  Callable<float3(float3, float3)> shade = [](Float3 n, Float3 l) {
    Float d = max(dot(n, l), 0.f);
    Float3 h = normalize(n + l);
    Float s = pow(max(dot(n, h), 0.f), 32.f);
    return make_float3(d) + s * make_float3(0.9f, 0.8f, 0.7f);
  };
  Kernel1D kernel = [shade](BufferVar<float4> out, Float t) {
    UInt i = dispatch_id().x;
    Float3 color = make_float3(0.f);
    $for (k, 0u, 16u) {
      Float a = cast<float>(i + k) * 0.01f + t;
      Float3 n = normalize(make_float3(sin(a), cos(a), sin(a * 0.5f)));
      $switch (k % 3u) {
        $case (0u) { color += shade(n, make_float3(0.f, 1.f, 0.f)); };
        $case (1u) { color += make_float3(exp(-a), log(1.f + a), sqrt(a)); };
        $default { color += make_float3(atan2(n.x, n.y)); };
      };
    };
    out.write(i, make_float4(color, 1.f));
  };
  return kernel;
}

std::filesystem::path cache_directory() {
  static std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                     ("luisa-bench-cache-" + std::to_string(::getpid()));
  return dir;
}

void BM_Compile(benchmark::State &state) {
  bool warm = state.range(0) != 0;
  std::filesystem::path dir = cache_directory();
  ::setenv("LUISA_CACHE_DIR", dir.c_str(), 1);
  std::string backend{device().backend_name()};
  auto kernel = make_mid_size_kernel();
  std::filesystem::remove_all(dir);
  if (warm) {
    Device fresh = context().create_device(backend);
    (void)fresh.compile(kernel);
  }
  for (auto _ : state) {
    state.PauseTiming();
    if (!warm)
      std::filesystem::remove_all(dir);
    // A new device each time, as a new process would have: nothing in
    // memory, only what is on disk.
    auto fresh = std::make_unique<Device>(context().create_device(backend));
    state.ResumeTiming();
    {
      auto shader = fresh->compile(kernel);
      benchmark::DoNotOptimize(shader.handle());
      state.PauseTiming();
    }
    fresh.reset();
    state.ResumeTiming();
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_Compile)->ArgNames({"warm"})->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)
    ->Iterations(8);

} // namespace

BENCHMARK_MAIN();

//===- dsl_recording.cpp - how long recording a kernel takes --------------===//
//
// Records kernels of growing size (a host loop unrolls a body of a dozen
// statements N times) and reports the time per recording and per op, with
// the IR op count as a counter. Run through bench/run_dsl.sh.
//
//===----------------------------------------------------------------------===//

#include <luisa/dsl/syntax.h>

#include <benchmark/benchmark.h>

#include <algorithm>

using namespace luisa;
using namespace luisa::compute;

namespace {

Kernel1D<void(Buffer<float>, float)> record(int repetitions) {
  return Kernel1D<void(Buffer<float>, float)>{
      "large", [&](BufferFloat buffer, Float k) {
        UInt i = dispatch_id().x;
        Float3 acc = make_float3(buffer.read(i));
        for (int r = 0; r < repetitions; ++r) {
          Float3 v = normalize(acc + make_float3(k, cast<float>(r), 1.f));
          $if (dot(v, acc) > 0.5f) {
            acc = cross(acc, v) * k + v;
          } $else {
            acc = reflect(acc, v);
          };
          acc.x = max(acc.x, acc.y);
        }
        buffer.write(i, acc.x + acc.y + acc.z);
      }};
}

size_t count_ops(const std::string &ir) {
  return static_cast<size_t>(std::count(ir.begin(), ir.end(), '\n'));
}

void BM_RecordKernel(benchmark::State &state) {
  int repetitions = static_cast<int>(state.range(0));
  size_t ops = count_ops(record(repetitions).dump());
  for (auto _ : state) {
    auto kernel = record(repetitions);
    benchmark::DoNotOptimize(kernel.function().get());
  }
  state.counters["ir_lines"] = static_cast<double>(ops);
  state.counters["ns_per_line"] = benchmark::Counter(
      static_cast<double>(ops) * state.iterations(),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_RecordKernel)->Arg(1)->Arg(10)->Arg(100)->Arg(400)->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();

// Runtime benchmarks on one backend (LUISA_DEVICE, default cpu), each
// beside a baseline measured in the same process:
//   - cold compile of a mid-size kernel (recording, codegen, -O3, JIT);
//   - dispatch overhead of an empty kernel, against a host callback on the
//     same stream;
//   - a memory-bound copy kernel against std::memcpy;
//   - the LuisaRender paper's Mandelbrot (Listing 16) against the same loop
//     in C++ compiled by this build's compiler at -O3, single-threaded and
//     with oneTBB on every core.
// Run through bench/run_runtime.sh, which runs it once per backend and
// writes bench/results/.

#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include <benchmark/benchmark.h>
#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/parallel_for.h>

#include <cmath>
#include <cstring>
#include <vector>

using namespace luisa;
using namespace luisa::compute;

namespace {

Device &device() {
  static Context context;
  static Device d = context.create_device(); // LUISA_DEVICE, else cpu
  return d;
}
Stream &stream() {
  static Stream s = device().create_stream();
  return s;
}

// ---- compile time -----------------------------------------------------------

/// A kernel of a few hundred ops: a small shading-like computation with
/// loops, a switch, callables and math built-ins.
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
      Float3 l = normalize(make_float3(cos(t), 1.f, sin(t)));
      $switch (k % 4u) {
        $case (0u) { color += shade(n, l); };
        $case (1u) { color += 0.5f * shade(n, -l); };
        $case (2u) { color += make_float3(exp(-a), log(1.f + a), sqrt(a)); };
        $default { color += make_float3(atan2(n.x, n.y)); };
      };
      $if (reduce_max(color) > 100.f) { $break; };
    };
    out.write(i, make_float4(color, 1.f));
  };
  return kernel;
}

void BM_CompileMidSizeKernel(benchmark::State &state) {
  for (auto _ : state) {
    auto kernel = make_mid_size_kernel();
    auto shader = device().compile(kernel);
    benchmark::DoNotOptimize(shader.handle());
  }
}
BENCHMARK(BM_CompileMidSizeKernel)->Unit(benchmark::kMillisecond)->Iterations(5);

// ---- dispatch overhead --------------------------------------------------------

void BM_DispatchEmptyKernel(benchmark::State &state) {
  Kernel1D empty = [](BufferUInt) {};
  static auto shader = device().compile(empty);
  static Buffer<uint> buffer = device().create_buffer<uint>(1);
  for (auto _ : state)
    stream() << shader(buffer).dispatch(1) << synchronize();
}
BENCHMARK(BM_DispatchEmptyKernel)->Unit(benchmark::kMicrosecond);

void BM_HostCallbackBaseline(benchmark::State &state) {
  int counter = 0;
  for (auto _ : state)
    stream() << [&counter] { ++counter; } << synchronize();
  benchmark::DoNotOptimize(counter);
}
BENCHMARK(BM_HostCallbackBaseline)->Unit(benchmark::kMicrosecond);

// ---- memory-bound copy ----------------------------------------------------------

constexpr size_t kCopyElements = 16u << 20; // 64 MiB of floats

void copy_kernel_benchmark(benchmark::State &state, bool bounds_checks) {
  Kernel1D copy = [](BufferFloat from, BufferFloat to) {
    UInt i = dispatch_id().x;
    to.write(i, from.read(i));
  };
  ShaderOption option;
  option.bounds_checks = bounds_checks;
  auto shader = device().compile(copy, option);
  Buffer<float> a = device().create_buffer<float>(kCopyElements);
  Buffer<float> b = device().create_buffer<float>(kCopyElements);
  std::vector<float> host(kCopyElements, 1.f);
  stream() << a.copy_from(host.data()) << synchronize();
  for (auto _ : state)
    stream() << shader(a, b).dispatch(kCopyElements) << synchronize();
  state.SetBytesProcessed(int64_t(state.iterations()) * kCopyElements * 8);
}
void BM_CopyKernel(benchmark::State &state) { copy_kernel_benchmark(state, true); }
void BM_CopyKernelNoBoundsChecks(benchmark::State &state) {
  copy_kernel_benchmark(state, false);
}
BENCHMARK(BM_CopyKernel)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_CopyKernelNoBoundsChecks)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MemcpyBaseline(benchmark::State &state) {
  std::vector<float> a(kCopyElements, 1.f), b(kCopyElements);
  for (auto _ : state) {
    benchmark::DoNotOptimize(a.data());
    std::memcpy(b.data(), a.data(), kCopyElements * sizeof(float));
    benchmark::DoNotOptimize(b.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * kCopyElements * 8);
}
BENCHMARK(BM_MemcpyBaseline)->Unit(benchmark::kMillisecond)->UseRealTime();

// ---- Mandelbrot (paper Listing 16) ---------------------------------------------

constexpr uint32_t kMandelbrotN = 1024; // image of 2n x n
constexpr int kMaxIterations = 50;

void BM_MandelbrotKernel(benchmark::State &state) {
  Kernel2D draw = [](ImageFloat image, Int max_iter) {
    UInt2 p = dispatch_id().xy();
    Float2 z = make_float2(0.f);
    Float2 c = 2.f * make_float2(p) / float(kMandelbrotN) - make_float2(2.f, 1.f);
    Int itr = 0;
    $for (i, 0, max_iter) {
      itr = i;
      z = make_float2(z.x * z.x - z.y * z.y, 2.f * z.x * z.y) + c;
      $if (length(z) > 20.f) { $break; };
    };
    image.write(p, make_float4(make_float3(1.f - cast<float>(itr) / cast<float>(max_iter)), 1.f));
  };
  auto shader = device().compile(draw);
  Image<float> image =
      device().create_image<float>(PixelStorage::FLOAT4, 2 * kMandelbrotN, kMandelbrotN);
  for (auto _ : state)
    stream() << shader(image, kMaxIterations).dispatch(2 * kMandelbrotN, kMandelbrotN)
             << synchronize();
}
BENCHMARK(BM_MandelbrotKernel)->Unit(benchmark::kMillisecond)->UseRealTime();

void mandelbrot_row(float4 *image, uint32_t y, uint32_t x_begin, uint32_t x_end,
                    int max_iter) {
  for (uint32_t x = x_begin; x < x_end; ++x) {
    float zx = 0.f, zy = 0.f;
    float cx = 2.f * float(x) / float(kMandelbrotN) - 2.f;
    float cy = 2.f * float(y) / float(kMandelbrotN) - 1.f;
    int itr = 0;
    for (int i = 0; i < max_iter; ++i) {
      itr = i;
      float nx = zx * zx - zy * zy + cx;
      float ny = 2.f * zx * zy + cy;
      zx = nx;
      zy = ny;
      if (std::sqrt(zx * zx + zy * zy) > 20.f)
        break;
    }
    float v = 1.f - float(itr) / float(max_iter);
    image[size_t(y) * 2 * kMandelbrotN + x] = float4{v, v, v, 1.f};
  }
}

void BM_MandelbrotCppSingleThread(benchmark::State &state) {
  std::vector<float4> image(size_t(2) * kMandelbrotN * kMandelbrotN);
  for (auto _ : state) {
    for (uint32_t y = 0; y < kMandelbrotN; ++y)
      mandelbrot_row(image.data(), y, 0, 2 * kMandelbrotN, kMaxIterations);
    benchmark::DoNotOptimize(image.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_MandelbrotCppSingleThread)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MandelbrotCppParallel(benchmark::State &state) {
  std::vector<float4> image(size_t(2) * kMandelbrotN * kMandelbrotN);
  for (auto _ : state) {
    tbb::parallel_for(tbb::blocked_range2d<uint32_t>(0, kMandelbrotN, 0, 2 * kMandelbrotN),
                      [&](const tbb::blocked_range2d<uint32_t> &r) {
                        for (uint32_t y = r.rows().begin(); y < r.rows().end(); ++y)
                          mandelbrot_row(image.data(), y, r.cols().begin(),
                                         r.cols().end(), kMaxIterations);
                      });
    benchmark::DoNotOptimize(image.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_MandelbrotCppParallel)->Unit(benchmark::kMillisecond)->UseRealTime();

} // namespace

BENCHMARK_MAIN();

// The IR passes' effect (issue 5): for a polymorphic kernel (16
// material-like implementations of which a tag mask lets 4 through) and a
// loop-heavy kernel, on every backend this build has, the IR size after the
// pipeline, the compile time and the run time with the default pipeline,
// with the default pipeline minus each pass, and with no pass. Ratios are
// against the pipeline without that pass, all from this one run.
//
//   build/bin/luisa-bench-passes [repetitions]      (bench/run_passes.sh)

#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include "luisa/ir/LuisaDialect.h"
#include "luisa/ir/ModuleIO.h"
#include "luisa/passes/Passes.h"

#include "mlir/IR/MLIRContext.h"
#include "mlir/Pass/PassManager.h"
#include "llvm/Support/MemoryBuffer.h"
#include "llvm/Support/SourceMgr.h"
#include "llvm/Support/raw_ostream.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

using namespace luisa;
using namespace luisa::compute;

namespace {

struct Material {
  virtual ~Material() = default;
  virtual void eval(Float3 &color, Expr<float3> n, Expr<float> t) const = 0;
};

/// Sixteen implementations that differ in their constants and in the shape
/// of their math, like material models.
struct Shiny final : Material {
  float k;
  explicit Shiny(float k) : k{k} {}
  void eval(Float3 &color, Expr<float3> n, Expr<float> t) const override {
    Float s = pow(max(dot(n, normalize(make_float3(t, 1.f, k))), 0.f), 8.f + k);
    color += make_float3(s * k, s, s / (1.f + k));
  }
};
struct Rough final : Material {
  float k;
  explicit Rough(float k) : k{k} {}
  void eval(Float3 &color, Expr<float3> n, Expr<float> t) const override {
    Float3 v = make_float3(sin(t * k), cos(t + k), n.z);
    color += saturate(v) * (0.5f + 0.01f * k) + exp(-abs(n) * k);
  }
};

auto polymorphic_kernel(const Polymorphic<Material> &materials) {
  Kernel1D kernel = [&](BufferVar<float4> out, Float t) {
    UInt i = dispatch_id().x;
    Float3 color = make_float3(0.f);
    Float a = cast<float>(i) * 0.001f + t;
    Float3 n = normalize(make_float3(sin(a), cos(a), 0.5f));
    // Only tags 0 to 3 can occur: what devirtualization can prove.
    UInt tag = i & 3u;
    materials.dispatch(tag, [&](const Material *m) { m->eval(color, n, a); });
    out.write(i, make_float4(color, 1.f));
  };
  return kernel;
}

auto loop_kernel() {
  Kernel1D kernel = [](BufferVar<float4> out, Float t) {
    UInt i = dispatch_id().x;
    Float3 acc = make_float3(0.f);
    // Declared outside, overwritten first in every iteration: for
    // narrow-scopes.
    Float3 tmp;
    $for (a, 0u, 8u) {
      $for (b, 0u, 8u) {
        // Invariant in both loops: for LICM.
        Float w = sqrt(t * t + 1.f) * 0.5f;
        Float x = cast<float>(a * 8u + b + i) * 0.01f;
        tmp = make_float3(sin(x), cos(x), x * w);
        acc += tmp * w;
      };
    };
    out.write(i, make_float4(acc, 1.f));
  };
  return kernel;
}

/// Ops in the module after `pipeline`.
size_t ir_size(const ShaderModule &module, const std::string &pipeline) {
  mlir::DialectRegistry registry;
  luisa::ir::registerLuisaDialects(registry);
  mlir::MLIRContext context(registry);
  llvm::SourceMgr sources;
  sources.AddNewSourceBuffer(llvm::MemoryBuffer::getMemBuffer(module.bytecode, "kernel", false),
                             llvm::SMLoc());
  auto ir = luisa::ir::parseModule(sources, &context);
  mlir::PassManager pm(&context);
  std::string errors;
  llvm::raw_string_ostream stream(errors);
  if (!ir || mlir::failed(luisa::ir::buildPipeline(pm, pipeline, stream)) ||
      mlir::failed(pm.run(*ir))) {
    std::fprintf(stderr, "pipeline '%s' failed: %s\n", pipeline.c_str(), errors.c_str());
    std::exit(1);
  }
  size_t ops = 0;
  ir->walk([&](mlir::Operation *) { ++ops; });
  return ops;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Variant {
  const char *label;
  const char *pipeline;
  const char *pass; // the pass it leaves out, for the ratios
};

const Variant variants[] = {
    {"default", "default", nullptr},
    {"no devirtualize",
     "luisa-narrow-scopes,luisa-licm,luisa-unroll,canonicalize,cse,luisa-licm",
     "devirtualize"},
    {"no narrow-scopes",
     "luisa-devirtualize,luisa-licm,luisa-unroll,canonicalize,cse,luisa-devirtualize,luisa-licm",
     "narrow-scopes"},
    {"no licm",
     "luisa-devirtualize,luisa-narrow-scopes,luisa-unroll,canonicalize,cse,luisa-devirtualize",
     "licm"},
    {"no unroll",
     "luisa-devirtualize,luisa-narrow-scopes,luisa-licm,canonicalize,cse,luisa-devirtualize,"
     "luisa-licm",
     "unroll"},
    {"no cleanup",
     "luisa-devirtualize,luisa-narrow-scopes,luisa-licm,luisa-unroll,luisa-devirtualize,"
     "luisa-licm",
     "canonicalize+cse"},
    {"none", "none", nullptr},
};

template <typename Kernel>
void measure(const char *name, Device &device, Kernel &kernel, int repetitions) {
  constexpr uint32_t n = 1u << 20;
  Stream stream = device.create_stream();
  Buffer<float4> out = device.create_buffer<float4>(n);
  ShaderModule module = kernel.shader_module();
  struct Row {
    size_t ops;
    double compile, run;
  };
  std::vector<Row> rows;
  // Warm up the backend (JIT, compiler caches) so the first variant does
  // not pay for it.
  (void)device.compile(kernel);
  for (const Variant &v : variants) {
    Row row{ir_size(module, v.pipeline), 0.0, 0.0};
    std::vector<double> compiles, runs;
    for (int r = 0; r < repetitions; ++r) {
      ShaderOption option;
      option.pipeline = v.pipeline;
      auto start = std::chrono::steady_clock::now();
      auto shader = device.compile(kernel, option);
      compiles.push_back(seconds_since(start));
      stream << shader(out, 0.5f).dispatch(n) << synchronize(); // warm-up
      start = std::chrono::steady_clock::now();
      stream << shader(out, 0.5f).dispatch(n) << synchronize();
      runs.push_back(seconds_since(start));
    }
    row.compile = median(compiles);
    row.run = median(runs);
    rows.push_back(row);
  }
  std::printf("\n%s on %s (%d repetitions, medians; dispatch of %u threads)\n", name,
              std::string(device.backend_name()).c_str(), repetitions, n);
  std::printf("  %-18s %8s %12s %10s\n", "pipeline", "IR ops", "compile ms", "run ms");
  for (size_t i = 0; i < rows.size(); ++i)
    std::printf("  %-18s %8zu %12.1f %10.2f\n", variants[i].label, rows[i].ops,
                rows[i].compile * 1e3, rows[i].run * 1e3);
  std::printf("  each pass: default / default without it (IR ops, compile, run)\n");
  for (size_t i = 0; i < rows.size(); ++i)
    if (variants[i].pass)
      std::printf("  %-18s %8.2f %12.2f %10.2f\n", variants[i].pass,
                  double(rows[0].ops) / rows[i].ops, rows[0].compile / rows[i].compile,
                  rows[0].run / rows[i].run);
  std::printf("  all passes: default / none       %8.2f %12.2f %10.2f\n",
              double(rows[0].ops) / rows.back().ops, rows[0].compile / rows.back().compile,
              rows[0].run / rows.back().run);
}

} // namespace

int main(int argc, char *argv[]) {
  int repetitions = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  // The pipelines are chosen per shader: an inherited override would
  // replace them all.
  unsetenv("LUISA_PIPELINE");
  Polymorphic<Material> materials{"Material"};
  for (int k = 0; k < 8; ++k) {
    materials.emplace<Shiny>(float(k + 1));
    materials.emplace<Rough>(float(k + 1));
  }
  auto polymorphic = polymorphic_kernel(materials);
  auto loops = loop_kernel();
  Context context{argv[0]};
  for (const std::string &backend : Context::installed_backends()) {
    std::unique_ptr<Device> device;
    try {
      device = std::make_unique<Device>(context.create_device(backend));
    } catch (const RuntimeError &e) {
      std::printf("\n%s: skipped (%s)\n", backend.c_str(), e.what());
      continue;
    }
    measure("polymorphic kernel (16 implementations, 4 reachable)", *device, polymorphic,
            repetitions);
    measure("loop-heavy kernel (8 x 8 constant loops)", *device, loops, repetitions);
  }
}

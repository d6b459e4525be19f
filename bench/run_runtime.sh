#!/usr/bin/env bash
# Runs the runtime benchmarks once per backend this build has (cpu, opencl,
# ...) in one script run and writes bench/results/runtime-<date>.txt with the
# machine description, each backend's ratios against its in-process
# baselines, and the backends' times relative to the cpu backend.
#
#   bench/run_runtime.sh [build-dir] [backends...]
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/backends.sh "$@"
cmake --build "$build" --target luisa-bench-runtime
mkdir -p bench/results "$build/pocl-cache"
# Compile times are of cold compiles: no Luisa shader cache.
export LUISA_SHADER_CACHE=off
export MESA_SHADER_CACHE_DISABLE=true
export POCL_CACHE_DIR=${POCL_CACHE_DIR:-$PWD/$build/pocl-cache}
out=bench/results/runtime-$(date +%Y%m%d).txt
tmp=$(mktemp -d)
{
  echo "# $(date -u) on $(uname -n): $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  echo "# backends: ${backends[*]}"
  for backend in "${backends[@]}"; do
    echo
    echo "## $backend"
    LUISA_DEVICE=$backend "$build/bin/luisa-bench-runtime" --benchmark_min_time=0.5 \
      --benchmark_out="$tmp/$backend.json" --benchmark_out_format=json
  done
  python3 - "$tmp" "${backends[@]}" <<'PY'
import json, sys
folder, backends = sys.argv[1], sys.argv[2:]
def load(backend):
    runs = {b["name"]: b for b in json.load(open(f"{folder}/{backend}.json"))["benchmarks"]}
    def t(name):
        b = runs[name]
        return b["real_time"] * {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1}[b["time_unit"]]
    return t
times = {b: load(b) for b in backends}
for backend, t in times.items():
    print()
    print(f"ratios on {backend} (same process):")
    print(f"  cold compile of the mid-size kernel: {t('BM_CompileMidSizeKernel/iterations:5') * 1e3:.1f} ms")
    print(f"  empty dispatch / host callback round trip: {t('BM_DispatchEmptyKernel') / t('BM_HostCallbackBaseline'):.2f}"
          f" ({t('BM_DispatchEmptyKernel') * 1e6:.1f} us vs {t('BM_HostCallbackBaseline') * 1e6:.1f} us)")
    print(f"  copy kernel / memcpy: {t('BM_CopyKernel/real_time') / t('BM_MemcpyBaseline/real_time'):.2f} (bounds checks on),"
          f" {t('BM_CopyKernelNoBoundsChecks/real_time') / t('BM_MemcpyBaseline/real_time'):.2f} (off)")
    print(f"  Mandelbrot kernel / C++ single thread: {t('BM_MandelbrotKernel/real_time') / t('BM_MandelbrotCppSingleThread/real_time'):.2f}")
    print(f"  Mandelbrot kernel / C++ with oneTBB: {t('BM_MandelbrotKernel/real_time') / t('BM_MandelbrotCppParallel/real_time'):.2f}")
if "cpu" in times and len(times) > 1:
    cpu = times["cpu"]
    for backend, t in times.items():
        if backend == "cpu":
            continue
        print()
        print(f"{backend} / cpu (time ratios, one script run):")
        for name, label in [("BM_CompileMidSizeKernel/iterations:5", "cold compile"),
                            ("BM_DispatchEmptyKernel", "empty dispatch"),
                            ("BM_CopyKernelNoBoundsChecks/real_time", "copy kernel"),
                            ("BM_MandelbrotKernel/real_time", "Mandelbrot kernel")]:
            print(f"  {label}: {t(name) / cpu(name):.2f}")
PY
} | tee "$out"
rm -rf "$tmp"

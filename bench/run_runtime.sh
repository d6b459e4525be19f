#!/usr/bin/env bash
# Runs the CPU backend benchmarks and writes bench/results/runtime-cpu-<date>.txt
# with the machine description and the ratios against the baselines.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
cmake --build "$build" --target luisa-bench-runtime-cpu
mkdir -p bench/results
out=bench/results/runtime-cpu-$(date +%Y%m%d).txt
json=$(mktemp)
{
  echo "# $(date -u) on $(uname -n): $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  "$build/bin/luisa-bench-runtime-cpu" --benchmark_min_time=0.5 \
    --benchmark_out="$json" --benchmark_out_format=json
  python3 - "$json" <<'PY'
import json, sys
runs = {b["name"]: b for b in json.load(open(sys.argv[1]))["benchmarks"]}
def t(name):
    b = runs[name]
    return b["real_time"] * {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1}[b["time_unit"]]
print()
print("ratios (same process):")
print(f"  cold compile of the mid-size kernel: {t('BM_CompileMidSizeKernel/iterations:5') * 1e3:.1f} ms")
print(f"  empty dispatch / host callback round trip: {t('BM_DispatchEmptyKernel') / t('BM_HostCallbackBaseline'):.2f}"
      f" ({t('BM_DispatchEmptyKernel') * 1e6:.1f} us vs {t('BM_HostCallbackBaseline') * 1e6:.1f} us)")
print(f"  copy kernel / memcpy: {t('BM_CopyKernel/real_time') / t('BM_MemcpyBaseline/real_time'):.2f} (bounds checks on),"
      f" {t('BM_CopyKernelNoBoundsChecks/real_time') / t('BM_MemcpyBaseline/real_time'):.2f} (off)")
print(f"  Mandelbrot kernel / C++ single thread: {t('BM_MandelbrotKernel/real_time') / t('BM_MandelbrotCppSingleThread/real_time'):.2f}")
print(f"  Mandelbrot kernel / C++ with oneTBB: {t('BM_MandelbrotKernel/real_time') / t('BM_MandelbrotCppParallel/real_time'):.2f}")
PY
} | tee "$out"
rm -f "$json"

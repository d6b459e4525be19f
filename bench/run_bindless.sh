#!/usr/bin/env bash
# What a bindless buffer read costs on every backend this build has, beside
# the same kernels reading the buffer as a plain argument (same process):
# each iteration rewrites a 16 MiB buffer and reads it back (bench/
# bindless.cpp). vulkan runs twice: with buffer device addresses (the
# default) and as a device without them (the buffer copied into the heap,
# as on OpenCL). Writes bench/results/bindless-<date>.txt.
#
#   bench/run_bindless.sh [build-dir] [backends...]
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/backends.sh "$@"
cmake --build "$build" --target luisa-bench-bindless
mkdir -p bench/results "$build/pocl-cache"
export POCL_CACHE_DIR=${POCL_CACHE_DIR:-$PWD/$build/pocl-cache}
out=bench/results/bindless-$(date +%Y%m%d).txt
tmp=$(mktemp -d)
runs=()
{
  echo "# $(date -u) on $(uname -n): $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  for backend in "${backends[@]}"; do
    variants=(default)
    [[ $backend == vulkan ]] && variants+=(no-addresses)
    for variant in "${variants[@]}"; do
      echo
      echo "## $backend ($variant)"
      disable=""
      [[ $variant == no-addresses ]] && disable=buffer_device_address
      LUISA_DEVICE=$backend LUISA_VULKAN_DISABLE_FEATURES=$disable \
        "$build/bin/luisa-bench-bindless" --benchmark_min_time=1 \
        --benchmark_out="$tmp/$backend-$variant.json" --benchmark_out_format=json
    done
  done
  python3 - "$tmp" <<'PY'
import glob, json, os, sys
print()
print("bindless read / plain argument read (time ratios, same process):")
for path in sorted(glob.glob(f"{sys.argv[1]}/*.json")):
    runs = {b["name"]: b["real_time"] for b in json.load(open(path))["benchmarks"]}
    bindless = runs["BM_ReadThroughBindless/real_time"]
    plain = runs["BM_ReadAsArgumentBaseline/real_time"]
    name = os.path.basename(path)[:-5]
    print(f"  {name}: {bindless / plain:.2f} ({bindless:.2f} ms vs {plain:.2f} ms per write + read)")
PY
} | tee "$out"
rm -rf "$tmp"
echo "wrote $out"

#!/usr/bin/env bash
# Samples per second of the first-light path tracer on every backend this
# build has, at 256x256, 64 spp, 8 bounces (issue 10's settings), from one
# script run; writes bench/results/render-<date>.txt. The comparison with
# Blender Cycles and Embree's pathtracer on the same scene comes with the
# rest of issue 10.
#
#   bench/run_render.sh [build-dir] [backends...]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
shift || true
backends=("$@")
if [[ ${#backends[@]} -eq 0 ]]; then
  backends=(cpu)
  for candidate in opencl vulkan; do
    if "$build/bin/luisa-conformance" --backend=$candidate --gtest_filter=-* 2>/dev/null | grep "suite on backend '$candidate'" >/dev/null; then
      backends+=($candidate)
    fi
  done
fi
cmake --build "$build" --target luisa-render
mkdir -p bench/results "$build/pocl-cache"
export POCL_CACHE_DIR=${POCL_CACHE_DIR:-$PWD/$build/pocl-cache}
out=bench/results/render-$(date +%Y%m%d).txt
tmp=$(mktemp -d)
{
  echo "# $(date -u) on $(uname -n): $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  echo "# luisa-render --scene cornell-box --resolution 256x256 --spp 64 --max-depth 8"
  for backend in "${backends[@]}"; do
    "$build/bin/luisa-render" --quiet --device "$backend" --resolution 256x256 --spp 64 \
      --max-depth 8 -o "$tmp/$backend.exr" 2>&1 | tee "$tmp/$backend.log"
  done
  echo
  echo "samples per second (render passes only, compile excluded):"
  for backend in "${backends[@]}"; do
    rate=$(grep -o '[0-9.]* M samples/s' "$tmp/$backend.log" | head -1)
    echo "  $backend: $rate"
  done
  if [[ ${#backends[@]} -gt 1 ]]; then
    cpu=$(grep -o '[0-9.]* M samples/s' "$tmp/cpu.log" | head -1 | cut -d' ' -f1)
    for backend in "${backends[@]:1}"; do
      other=$(grep -o '[0-9.]* M samples/s' "$tmp/$backend.log" | head -1 | cut -d' ' -f1)
      echo "  $backend / cpu: $(echo "scale=2; $other / $cpu" | bc)"
    done
  fi
} | tee "$out"
rm -rf "$tmp"

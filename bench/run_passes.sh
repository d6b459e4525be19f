#!/usr/bin/env bash
# Measures each IR pass's effect on IR size, compile time and run time for a
# polymorphic and a loop-heavy kernel on every backend this build has, and
# writes bench/results/passes-<date>.txt.
#
#   bench/run_passes.sh [build-dir] [repetitions]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
repetitions=${2:-5}
cmake --build "$build" --target luisa-bench-passes
mkdir -p bench/results "$build/pocl-cache"
# Compile times are of cold compiles: no Luisa shader cache.
export LUISA_SHADER_CACHE=off
export POCL_CACHE_DIR=${POCL_CACHE_DIR:-$PWD/$build/pocl-cache}
out=bench/results/passes-$(date +%Y%m%d).txt
{
  echo "# $(date -u) on $(uname -n): $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  "$build/bin/luisa-bench-passes" "$repetitions"
} | tee "$out"

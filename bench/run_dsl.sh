#!/usr/bin/env bash
# Runs the DSL benchmarks and writes bench/results/dsl-<date>.txt with the
# machine description.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
cmake --build "$build" --target luisa-bench-dsl
mkdir -p bench/results
out=bench/results/dsl-$(date +%Y%m%d).txt
{
  echo "# $(date -u) on $(uname -n): $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  "$build/bin/luisa-bench-dsl" --benchmark_min_time=0.5
  bench/dsl_compile_time.sh
} | tee "$out"

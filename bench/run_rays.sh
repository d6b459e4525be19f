#!/usr/bin/env bash
# Mrays/s of accel queries on every backend this build has, for coherent
# (primary) and incoherent (diffuse-bounce) rays on a 102 400-triangle mesh,
# beside Embree's own throughput on the same rays (rtcIntersect1 on every
# core), and of 1000 analytic spheres (AnalyticShape::SPHERE instances)
# beside Embree's own spheres, from one run; writes bench/results/rays-<date>.txt.
#
#   bench/run_rays.sh [build-dir] [backends...]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
shift || true
cmake --build "$build" --target luisa-bench-rays
mkdir -p bench/results "$build/pocl-cache"
export POCL_CACHE_DIR=${POCL_CACHE_DIR:-$PWD/$build/pocl-cache}
out=bench/results/rays-$(date +%Y%m%d).txt
{
  echo "# $(date -u) on $(uname -n): $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  "$build/bin/luisa-bench-rays" "$@"
} | tee "$out"
echo "wrote $out"

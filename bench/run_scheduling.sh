#!/usr/bin/env bash
# Runs the scheduling and shader cache benchmarks (bench/scheduling.cpp) once
# per backend this build has, in one script run, and writes
# bench/results/scheduling-<date>.txt: scheduling throughput for 10 000
# commands, wall time of independent and dependency-heavy command lists with
# and without reordering, cold vs warm compiles, as ratios.
#
#   bench/run_scheduling.sh [build-dir] [backends...]
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/backends.sh "$@"
cmake --build "$build" --target luisa-bench-scheduling
mkdir -p bench/results
out=bench/results/scheduling-$(date +%Y%m%d).txt
tmp=$(mktemp -d)
{
  echo "# $(date -u) on $(uname -n): $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  echo "# backends: ${backends[*]}"
  for backend in "${backends[@]}"; do
    echo
    echo "## $backend"
    # A cold compile is cold for PoCL too: its own kernel cache is off and
    # lives in the benchmark's temporary directory. Mesa's (Vulkan) follows
    # LUISA_CACHE_DIR, which the cold runs empty.
    LUISA_DEVICE=$backend POCL_KERNEL_CACHE=0 POCL_CACHE_DIR="$tmp/pocl-$backend" \
      "$build/bin/luisa-bench-scheduling" --benchmark_min_time=0.5 \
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
    return t, runs
first = backends[0]
t, runs = load(first)
print()
print(f"scheduling 10 000 commands (CommandScheduler, {first} run):")
for pattern, label in [(0, "independent"), (1, "chain"), (2, "random ranges of 16 buffers")]:
    name = f"BM_Schedule/pattern:{pattern}/commands:10000"
    print(f"  {label}: {t(name) * 1e3:.2f} ms, {runs[name]['items_per_second'] / 1e6:.2f} M commands/s,"
          f" {int(runs[name]['layers'])} layers")
for backend in backends:
    t, runs = load(backend)
    lst = lambda dep, reorder: t(f"BM_CommandList/dependent:{dep}/reorder:{reorder}/real_time")
    print()
    print(f"{backend}: 32 single-block dispatches in one list (wall time, same process):")
    print(f"  independent: {lst(0, 1) * 1e3:.1f} ms reordered, {lst(0, 0) * 1e3:.1f} ms in order;"
          f" in order / reordered = {lst(0, 0) / lst(0, 1):.2f}")
    print(f"  dependency-heavy: {lst(1, 1) * 1e3:.1f} ms reordered, {lst(1, 0) * 1e3:.1f} ms in order;"
          f" in order / reordered = {lst(1, 0) / lst(1, 1):.2f}")
    print(f"  dependency-heavy / independent (reordered): {lst(1, 1) / lst(0, 1):.2f}")
    cold, warm = t("BM_Compile/warm:0/iterations:8"), t("BM_Compile/warm:1/iterations:8")
    print(f"  compile of the mid-size kernel on a fresh device: cold {cold * 1e3:.1f} ms,"
          f" warm {warm * 1e3:.1f} ms; cold / warm = {cold / warm:.1f}")
PY
} | tee "$out"
rm -rf "$tmp"

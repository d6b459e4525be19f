#!/usr/bin/env bash
# Samples per second of the path tracer on the bundled Cornell box
# (renderer/scenes/cornell-box.xml) on every backend this build has, at
# 256x256, 64 spp, eight bounces (Mitsuba's max_depth 9), Russian roulette
# from depth 3, from one script run, beside Blender's Cycles reading the same
# scene file with the same settings (renderer/reference/cycles_reference.py)
# and Embree's own pathtracer on its Cornell box (embree-tools); writes
# bench/results/render-<date>.txt.
#
#   bench/run_render.sh [build-dir] [backends...]
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/backends.sh "$@"
cmake --build "$build" --target luisa-render
mkdir -p bench/results "$build/pocl-cache"
export POCL_CACHE_DIR=${POCL_CACHE_DIR:-$PWD/$build/pocl-cache}
out=bench/results/render-$(date +%Y%m%d).txt
tmp=$(mktemp -d)
{
  echo "# $(date -u) on $(uname -n): $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  echo "# luisa-render renderer/scenes/cornell-box.xml -D res=256 -D spp=64 (max_depth 9, rr_depth 3)"
  for backend in "${backends[@]}"; do
    "$build/bin/luisa-render" renderer/scenes/cornell-box.xml --quiet --device "$backend" \
      -D res=256 -D spp=64 -o "$tmp/$backend.exr" 2>&1 | tee "$tmp/$backend.log"
  done
  echo
  echo "samples per second (render passes only, compile excluded):"
  for backend in "${backends[@]}"; do
    rate=$(grep -o '[0-9.]* M samples/s' "$tmp/$backend.log" | head -1)
    echo "  $backend: $rate"
  done
  cpu=$(grep -o '[0-9.]* M samples/s' "$tmp/cpu.log" | head -1 | cut -d' ' -f1)
  for backend in "${backends[@]:1}"; do
    other=$(grep -o '[0-9.]* M samples/s' "$tmp/$backend.log" | head -1 | cut -d' ' -f1)
    echo "  $backend / cpu: $(echo "scale=2; $other / $cpu" | bc)"
  done

  # The references, with the same settings. Each rate is the difference of a
  # 64-spp and a 1-spp run, so that start-up, scene loading and BVH builds
  # cancel: (63 * 256 * 256) samples over the time difference.
  samples=$((63 * 256 * 256))
  if command -v blender >/dev/null; then
    # Cycles (CPU, every core) on the same scene: its own render time.
    for spp in 1 64; do
      blender -b --factory-startup -noaudio -P renderer/reference/cycles_reference.py -- \
        --scene renderer/scenes/cornell-box.xml -D res=256 --output "$tmp/cycles-$spp.exr" \
        --spp $spp > "$tmp/cycles-$spp.log" 2>&1
    done
    seconds() { grep -o ' Time: [0-9:.]*' "$1" | tail -1 | awk -F'[: ]+' '{print $3 * 60 + $4}'; }
    t1=$(seconds "$tmp/cycles-1.log"); t64=$(seconds "$tmp/cycles-64.log")
    cycles=$(echo "scale=3; $samples / ($t64 - $t1) / 1000000" | bc)
    echo "  cycles (blender $(blender --version 2>/dev/null | head -1 | cut -d' ' -f2), CPU): $cycles M samples/s"
    echo "  cpu / cycles: $(echo "scale=2; $cpu / $cycles" | bc)"
  else
    echo "  cycles: blender is not installed"
  fi
  if command -v pathtracer >/dev/null; then
    # Embree's own path tracer on its Cornell box (its scene: a point light,
    # its camera), 8 interactions per path as here.
    model=/usr/share/doc/embree3/models
    wall() {
      local start end
      start=$(date +%s.%N)
      (cd "$model" && pathtracer -c cornell_box.ecs --size 256 256 --spp "$1" \
        --max-path-length 8 -o "$tmp/embree-$1.ppm" > "$tmp/embree-$1.log" 2>&1)
      end=$(date +%s.%N)
      echo "$end - $start" | bc
    }
    t1=$(wall 1); t64=$(wall 64)
    embree=$(echo "scale=3; $samples / ($t64 - $t1) / 1000000" | bc)
    echo "  embree pathtracer (its Cornell box): $embree M samples/s"
    echo "  cpu / embree: $(echo "scale=2; $cpu / $embree" | bc)"
  else
    echo "  embree pathtracer: embree-tools is not installed"
  fi
} | tee "$out"
rm -rf "$tmp"

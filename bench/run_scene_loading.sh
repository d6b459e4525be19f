#!/usr/bin/env bash
# How long a big scene takes to load and to become a device scene: a
# generated 1,000,000-triangle binary PLY (a displaced grid, with normals)
# under an area light, rendered at 64x64 with 1 spp on every backend this
# build has, from luisa-render's summary line (parse + plugins + meshes,
# device scene build, kernel compile, peak memory); writes
# bench/results/scene-loading-<date>.txt.
#
#   bench/run_scene_loading.sh [build-dir] [backends...]
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/backends.sh "$@"
cmake --build "$build" --target luisa-render
mkdir -p bench/results "$build/pocl-cache"
export POCL_CACHE_DIR=${POCL_CACHE_DIR:-$PWD/$build/pocl-cache}
out=bench/results/scene-loading-$(date +%Y%m%d).txt
tmp=$(mktemp -d)
python3 - "$tmp" <<'PY'
import math, struct, sys
n = 708  # (n - 1)^2 quads, two triangles each: 999,698 triangles
out = sys.argv[1]
with open(out + "/grid.ply", "wb") as f:
    f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\n"
             "property float x\nproperty float y\nproperty float z\n"
             "property float nx\nproperty float ny\nproperty float nz\n"
             "element face %d\nproperty list uchar int vertex_indices\nend_header\n"
             % (n * n, 2 * (n - 1) ** 2)).encode())
    for j in range(n):
        for i in range(n):
            x, y = 2.0 * i / (n - 1) - 1.0, 2.0 * j / (n - 1) - 1.0
            z = 0.05 * math.sin(8 * x) * math.cos(8 * y)
            f.write(struct.pack("<6f", x, y, z, 0.0, 0.0, 1.0))
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i
            f.write(struct.pack("<B3i", 3, a, a + 1, a + n + 1))
            f.write(struct.pack("<B3i", 3, a, a + n + 1, a + n))
with open(out + "/grid.xml", "w") as f:
    f.write("""<scene version="3.0.0">
  <sensor type="perspective"><float name="fov" value="45"/>
    <transform name="to_world"><lookat origin="0, -2.5, 2" target="0, 0, 0" up="0, 0, 1"/></transform>
    <sampler type="independent"><integer name="sample_count" value="1"/></sampler>
    <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/></film>
  </sensor>
  <shape type="ply"><string name="filename" value="grid.ply"/></shape>
  <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="180"/><translate z="3"/></transform>
    <emitter type="area"><rgb name="radiance" value="5"/></emitter></shape>
</scene>""")
PY
{
  echo "# $(date -u) on $(uname -n): $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  echo "# a 999,698-triangle binary PLY ($(du -h "$tmp/grid.ply" | cut -f1)), 64x64, 1 spp"
  for backend in "${backends[@]}"; do
    echo "$backend:"
    "$build/bin/luisa-render" "$tmp/grid.xml" --quiet --device "$backend" -o "$tmp/$backend.exr" 2>&1 |
      grep -v wrote | sed 's/^/  /'
  done
} | tee "$out"
rm -rf "$tmp"

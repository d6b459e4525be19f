# Sourced by the bench scripts: sets `build` (the first argument, default
# build) and `backends` (the remaining arguments, or cpu and every other
# backend this build has a device for).
build=${1:-build}
shift || true
backends=("$@")
if [[ ${#backends[@]} -eq 0 ]]; then
  backends=(cpu)
  for candidate in opencl vulkan; do
    if "$build/bin/luisa-conformance" --backend=$candidate --gtest_filter=-* 2>/dev/null |
        grep "suite on backend '$candidate'" >/dev/null; then
      backends+=($candidate)
    fi
  done
fi

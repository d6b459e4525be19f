#!/usr/bin/env bash
# Installs the Debian packages Luisa's build and tests need (DESIGN.md §2).
# Idempotent: when every package is already present it only runs `dpkg-query`.
set -euo pipefail

packages=(
  # Compiler toolchain and build.
  clang-19 lld-19 llvm-19-dev llvm-19-tools libclang-rt-19-dev
  libmlir-19-dev mlir-19-tools
  cmake ninja-build ccache make python3 python3-venv libzstd-dev bc
  # SPIR-V and Vulkan.
  spirv-tools spirv-headers glslang-dev glslang-tools
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers
  # OpenCL.
  ocl-icd-opencl-dev opencl-headers pocl-opencl-icd clinfo
  # Ray tracing and images.
  libembree-dev libopenexr-dev libopenimageio-dev libstb-dev
  # Libraries the layers use instead of hand-written code.
  nlohmann-json3-dev libpugixml-dev libtinyobjloader-dev libtbb-dev libcli11-dev libfmt-dev
  zlib1g-dev
  libboost-context-dev libboost-dev
  # Tests and benchmarks.
  libgtest-dev libbenchmark-dev
  # The independent references of the render tests: Cycles, Embree's path tracer.
  blender embree-tools
)

missing=()
for pkg in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$pkg" 2>/dev/null || true)
  [[ "$status" == "installed" ]] || missing+=("$pkg")
done

if [[ ${#missing[@]} -eq 0 ]]; then
  exit 0
fi

echo "bootstrap: installing ${#missing[@]} missing package(s): ${missing[*]}"
sudo=""
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "bootstrap: need root or sudo to install packages" >&2; exit 1; }
  sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"

#!/usr/bin/env bash
# Compile time of a translation unit that includes the DSL, against one that
# includes only the standard headers the DSL uses, with the same compiler
# and flags (-O2, no ccache). Prints seconds and the ratio.
#   bench/dsl_compile_time.sh [compiler] [runs]
set -euo pipefail
cd "$(dirname "$0")/.."
cxx=${1:-clang++-19}
runs=${2:-5}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/baseline.cpp" <<'CPP'
#include <array>
#include <functional>
#include <memory>
#include <source_location>
#include <span>
#include <string>
#include <vector>
#include <iostream>
int main() { std::cout << "baseline\n"; }
CPP
cp examples/gradient.cpp "$tmp/dsl.cpp"
flags="-std=c++20 -O2 -Ifrontend-cpp/include -Icore/include -Iruntime/include -c"
best() {
  local file=$1 best=
  for _ in $(seq "$runs"); do
    local start end t
    start=$(date +%s.%N)
    "$cxx" $flags "$file" -o "$tmp/out.o" || { echo "compiling $file failed" >&2; exit 1; }
    end=$(date +%s.%N)
    t=$(echo "$end - $start" | bc)
    if [[ -z "$best" ]] || (( $(echo "$t < $best" | bc) )); then best=$t; fi
  done
  echo "$best"
}
b=$(best "$tmp/baseline.cpp")
d=$(best "$tmp/dsl.cpp")
echo "compiler: $($cxx --version | head -1)"
echo "baseline TU (standard headers): ${b}s"
echo "DSL TU (examples/gradient.cpp): ${d}s"
echo "ratio: $(echo "scale=2; $d / $b" | bc)"

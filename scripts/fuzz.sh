#!/usr/bin/env bash
# Fuzzes the IR reader (parser + verifier + bytecode reader) and the scene-
# file reader (Mitsuba XML and the plugins it creates), each for a bounded time.
#
#   scripts/fuzz.sh [BUILD_DIR] [SECONDS]     (make fuzz FUZZ_SECONDS=...)
#
# Builds test/fuzz/luisa-ir-fuzzer with libFuzzer and AddressSanitizer in
# BUILD_DIR (default build-fuzz), seeds the corpus with every test module as
# text and bytecode, runs libFuzzer in fork mode so that one crash does not end
# the run, then replays every crash through luisa-opt: the tool must turn each
# into a located error (exit status 1). Exits non-zero if any crash is in the
# text path (our parser and verifier) or if luisa-opt mishandles a crash input.
set -euo pipefail
cd "$(dirname "$0")/.."

build=${1:-build-fuzz}
seconds=${2:-60}
jobs=$(nproc)

cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER=clang++-19 -DCMAKE_C_COMPILER=clang-19 \
  -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache \
  -DLUISA_BUILD_FUZZERS=ON -DLUISA_BUILD_TESTS=OFF > /dev/null
cmake --build "$build" --target luisa-ir-fuzzer luisa-opt luisa-scene-fuzzer

work="$build/fuzz"
rm -rf "$work/artifacts" && mkdir -p "$work/corpus" "$work/seed" "$work/artifacts"
python3 test/utils/make_fuzz_corpus.py "$build/bin/luisa-opt" test "$work/seed"

set +e
ASAN_OPTIONS=detect_leaks=0:allow_user_poisoning=0 "$build/bin/luisa-ir-fuzzer" \
  -fork="$jobs" -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
  -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 \
  -dict=test/fuzz/luisa.dict -artifact_prefix="$work/artifacts/" \
  "$work/corpus" "$work/seed" 2>&1 | tee "$work/fuzz.log" | grep -E "^#[0-9]+: cov|INFO: fuzzed|crash" || true
set -e

python3 test/utils/triage_fuzz.py "$build/bin/luisa-opt" "$work/artifacts" "$work/fuzz.log"

# The scene-file reader: seeded with every scene file of the project (and of
# the shared data, where it exists). Every crash, leak of a non-SceneError
# exception or timeout is a bug: the reader must turn any input into a scene
# or a located error.
scenes="$build/fuzz-scenes"
rm -rf "$scenes" && mkdir -p "$scenes/corpus" "$scenes/seed" "$scenes/artifacts"
find renderer/scenes ../shared/data/mitsuba -name '*.xml' 2>/dev/null | while read -r f; do
  cp "$f" "$scenes/seed/$(echo "$f" | tr '/' '_')"
done
for f in test/tools/luisa-render-bad-scenes.test; do
  /usr/lib/llvm-19/bin/split-file "$f" "$scenes/split"
  cp "$scenes"/split/*.xml "$scenes/seed/"
done
set +e
ASAN_OPTIONS=detect_leaks=0 "$build/bin/luisa-scene-fuzzer" \
  -fork="$jobs" -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
  -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -max_len=16384 \
  -dict=test/fuzz/scene.dict -artifact_prefix="$scenes/artifacts/" \
  "$scenes/corpus" "$scenes/seed" 2>&1 | tee "$scenes/fuzz.log" | grep -E "^#[0-9]+: cov|INFO: fuzzed|crash" || true
set -e
found=$(find "$scenes/artifacts" -type f | wc -l)
runs=$(grep -o '#[0-9]*: cov' "$scenes/fuzz.log" | tail -1 | tr -dc 0-9)
echo "scene fuzzing: ${runs:-0} executions, $found crashing or hanging inputs (in $scenes/artifacts)"
if [[ $found -ne 0 ]]; then
  exit 1
fi

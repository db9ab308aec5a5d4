#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz/ with clang under AddressSanitizer and
# UndefinedBehaviorSanitizer (in build-fuzz/, or $HRCPLAN_FUZZ_BUILD_DIR) and runs
# each for SECONDS (default 60), starting from its seed corpus in
# tests/fuzz/corpus/TARGET/ and the crash inputs kept in tests/fuzz/regressions/TARGET/.
# A crash stops the script (exit 1); its input is build-fuzz/crash-TARGET-*: add it
# to tests/fuzz/regressions/TARGET/, where the unit tests run it too.
# HRCPLAN_FUZZ_SEED and HRCPLAN_FUZZ_RUNS fix libFuzzer's seed and bound its runs
# (whichever of runs and SECONDS comes first): CI's run is then the same on every
# machine (tools/test.sh), while a local run without them explores anew.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
seconds="${1:-60}"
build="${HRCPLAN_FUZZ_BUILD_DIR:-$root/build-fuzz}"
mkdir -p "$build"
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHRCPLAN_FUZZ=ON \
  -DHRCPLAN_SANITIZE=ON -DHRCPLAN_BUILD_TESTS=OFF -DHRCPLAN_BUILD_BENCHMARKS=OFF -DHRCPLAN_MPI=OFF > "$build/configure.log" 2>&1 \
  || { cat "$build/configure.log"; exit 1; }
targets=(parse events journal trace)
cmake --build "$build" -j2 --target "${targets[@]/#/fuzz_}"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
for t in "${targets[@]}"; do
  echo "== fuzz_$t for ${seconds} s"
  work="$build/corpus/$t"   # what the run adds to the seeds (kept between runs)
  mkdir -p "$work"
  seeds=("$root/tests/fuzz/corpus/$t")
  [ -d "$root/tests/fuzz/regressions/$t" ] && seeds+=("$root/tests/fuzz/regressions/$t")
  fixed=()
  # the JSON readers get a dictionary (tokens, and brackets to reach nesting depth)
  [ "$t" != parse ] && fixed+=("-dict=$root/tests/fuzz/json.dict")
  [ -n "${HRCPLAN_FUZZ_SEED:-}" ] && fixed+=("-seed=$HRCPLAN_FUZZ_SEED")
  [ -n "${HRCPLAN_FUZZ_RUNS:-}" ] && fixed+=("-runs=$HRCPLAN_FUZZ_RUNS")
  "$build/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -print_final_stats=1 -artifact_prefix="$build/crash-$t-" "${fixed[@]}" "$work" "${seeds[@]}"
done

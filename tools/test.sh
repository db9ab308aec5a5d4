#!/usr/bin/env bash
# Sets up, builds and runs every test; then builds the unit and property tests
# again under AddressSanitizer and UndefinedBehaviorSanitizer and runs them.
# HRCPLAN_SKIP_SANITIZERS=1 skips the second part. With CI=true or HRCPLAN_FUZZ=1
# it then runs each libFuzzer target for 60 s (tools/fuzz.sh); local runs skip it.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/tools/setup.sh"

export RC_PARAMS="${RC_PARAMS:-max_success=1000}"

echo "== build (RelWithDebInfo, warnings as errors)"
# tests and benchmarks on explicitly: a cache left by another configuration
# must not turn them off (ctest would then pass with no test at all)
HRCPLAN_BUILD_DIR="$root/build" "$root/tools/build.sh" -DHRCPLAN_WERROR=ON -DHRCPLAN_BUILD_TESTS=ON \
  -DHRCPLAN_BUILD_BENCHMARKS=ON
echo "== tests"
ctest --test-dir "$root/build" -j2 --output-on-failure --timeout 600 --no-tests=error

if [ "${HRCPLAN_SKIP_SANITIZERS:-0}" != "1" ]; then
  echo "== build (AddressSanitizer + UndefinedBehaviorSanitizer)"
  # without Open MPI: its library is not built with the sanitizers (the mpi tests run in build/)
  HRCPLAN_BUILD_DIR="$root/build-asan" "$root/tools/build.sh" -DHRCPLAN_SANITIZE=ON -DHRCPLAN_BUILD_TESTS=ON -DHRCPLAN_MPI=OFF \
    -DHRCPLAN_BUILD_BENCHMARKS=OFF -DCMAKE_BUILD_TYPE=Debug
  echo "== tests under the sanitizers (unit, property, cli)"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    RC_PARAMS="max_success=200" \
    ctest --test-dir "$root/build-asan" -j2 --output-on-failure --timeout 900 -L 'unit|property|cli' --no-tests=error
fi

if [ "${CI:-}" = "true" ] || [ "${HRCPLAN_FUZZ:-0}" = "1" ]; then
  echo "== fuzzers (60 s each, clang, ASan + UBSan)"
  if [ "${CI:-}" = "true" ]; then
    # CI's fuzzing is reproducible: a fixed seed and at most 150,000 runs a target
    # (each target does more in 60 s here); tools/fuzz.sh alone explores anew
    export HRCPLAN_FUZZ_SEED="${HRCPLAN_FUZZ_SEED:-1}" HRCPLAN_FUZZ_RUNS="${HRCPLAN_FUZZ_RUNS:-150000}"
  fi
  "$root/tools/fuzz.sh" 60
fi

if [ "${CI:-}" = "true" ]; then
  # issue 16: a sample of the mutation campaign, 5 mutants chosen by the date
  # (docs/mutation.md); a sampled mutant that survives fails CI
  echo "== mutation sample (5 mutants, seed $(date -u +%Y%m%d))"
  # the scratch build stays in build-mutation/ (ignored like every build*/), so a
  # CI cache of the workspace's build directories makes the next sample incremental
  python3 "$root/tools/mutation.py" --sample 5 --seed "$(date -u +%Y%m%d)" --workdir "$root/build-mutation"
fi

#!/usr/bin/env bash
# The main job on a fresh machine: set up, build, and check the bundled casing
# assembly model (`hrcplan verify` once it exists).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/tools/setup.sh"
HRCPLAN_BUILD_DIR="$root/build" "$root/tools/build.sh" -DHRCPLAN_BUILD_TESTS=OFF -DHRCPLAN_BUILD_BENCHMARKS=OFF > /dev/null
exec "$root/build/hrcplan" check "$root/models/casing-assembly.job" "$@"

#!/usr/bin/env bash
# The main job on a fresh machine: set up, build, and verify the bundled casing
# assembly model: every scenario, up to 2 failures or losses a run, I1-I7. The
# review page (verify --html) goes to build/casing-assembly.verify.html.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/tools/setup.sh"
# only the command line (the same flags as tools/test.sh, which then builds the rest)
HRCPLAN_BUILD_DIR="$root/build" HRCPLAN_BUILD_TARGET=hrcplan "$root/tools/build.sh" -DHRCPLAN_WERROR=ON > /dev/null
report="$root/build/casing-assembly.verify.html"
rc=0
"$root/build/hrcplan" verify "$root/models/casing-assembly.job" --html "$report" "$@" || rc=$?
echo "report: $report"
exit "$rc"

#!/usr/bin/env bash
# Configures and builds hrcplan in build/ (or $HRCPLAN_BUILD_DIR). Extra arguments
# go to cmake's configure step; $HRCPLAN_BUILD_TARGET builds one target only.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${HRCPLAN_BUILD_DIR:-$root/build}"
mkdir -p "$build"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" > "$build/configure.log" 2>&1 \
  || { cat "$build/configure.log"; exit 1; }
if [ -n "${HRCPLAN_BUILD_TARGET:-}" ]; then
  cmake --build "$build" -j2 --target "$HRCPLAN_BUILD_TARGET"
else
  cmake --build "$build" -j2
fi

#!/usr/bin/env bash
# Formats every C++ source and header of the project with .clang-format
# (clang-format from tools/setup.sh). The `format.check` test fails on a file
# this would change.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
# twice: clang-format 14 is not idempotent on a few aligned comments and lists
for pass in 1 2; do
  find include lib verify tools tests \( -name '*.cpp' -o -name '*.hpp' -o -name '*.hpp.in' \) \
    -not -path '*/corpus/*' -print0 | xargs -0 clang-format --style=file -i
done

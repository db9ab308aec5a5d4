#!/usr/bin/env bash
# Installs the Debian packages hrcplan needs. Idempotent, and fast when all is
# there: apt is only called for what is missing.
set -euo pipefail

packages=(
  cmake ninja-build g++ clang pkg-config
  libclang-rt-14-dev                   # libFuzzer and the sanitizers' runtime for clang (tools/fuzz.sh)
  libboost-dev libboost-graph-dev      # Spirit X3, Boost.Graph
  libz3-dev z3                         # the Z3 encoding
  librapidcheck-dev libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev
  spin                                 # the SPIN model checker
  libmosquitto-dev mosquitto mosquitto-clients
  graphviz                             # export --format svg, --gantt, --html
  chromium fonts-dejavu-core libpng-dev # the browser tests of verify --html and the pictures
  libopenmpi-dev openmpi-bin           # verify --mpi: one search over many processes (mpirun)
  doxygen                              # the API reference: cmake --build build --target docs
  clang-format                         # tools/format.sh and the format.check test
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"

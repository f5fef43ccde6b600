#!/usr/bin/env bash
# Installs the Debian packages rodem needs (idempotent), configures and builds into build/.
set -euo pipefail
cd "$(dirname "$0")/.."
PKGS="libeigen3-dev libboost-test-dev libgsl-dev libfmt-dev libtomlplusplus-dev libcli11-dev zlib1g-dev \
libassimp-dev python3-matplotlib python3-numpy python3-dev python3-pybind11 pybind11-dev python3-pytest pkg-config make clang \
libclang-rt-14-dev libopenmpi-dev openmpi-bin libtrilinos-zoltan-dev"
if [ "$(id -u)" = 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -q $PKGS >/dev/null 2>&1 || { apt-get update -q >/dev/null && apt-get install -y -q $PKGS >/dev/null; }
fi
# The Python module and its tests use Debian's interpreter, for which the packages above are.
# The main build is the MPI one (RODEM_MPI: Open MPI and Zoltan); it also runs as one process.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DRODEM_BUILD_PERF=ON -DRODEM_MPI=ON \
      -DPython3_EXECUTABLE=/usr/bin/python3 >/dev/null
cmake --build build -j "$(nproc)"

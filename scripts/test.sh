#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine: install, configure, build, run.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${WONDER_BUILD_DIR:-"$root/build"}
jobs=${WONDER_JOBS:-$(nproc)}
bash "$root/scripts/install-deps.sh"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DWONDER_BUILD_TESTS=ON \
  -DWONDER_BUILD_EXAMPLES=ON
cmake --build "$build" -j "$jobs"
ctest --test-dir "$build" --output-on-failure -j "$jobs"

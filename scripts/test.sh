#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine: install, configure, build, run; then the
# short run of every libFuzzer target (5 s each, in a clang build of its own; docs/robustness.md).
# WONDER_SKIP_FUZZ=1 leaves the fuzz run out (for a quick local rerun of the suite).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${WONDER_BUILD_DIR:-"$root/build"}
jobs=${WONDER_JOBS:-$(nproc)}
bash "$root/scripts/install-deps.sh"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DWONDER_BUILD_TESTS=ON \
  -DWONDER_BUILD_EXAMPLES=ON
cmake --build "$build" -j "$jobs"
ctest --test-dir "$build" --output-on-failure -j "$jobs"
if [ "${WONDER_SKIP_FUZZ:-0}" != 1 ]; then
  WONDER_FUZZ_DIR=${WONDER_FUZZ_DIR:-"$build-fuzz"} WONDER_JOBS=$jobs \
    bash "$root/scripts/fuzz.sh" --short
fi

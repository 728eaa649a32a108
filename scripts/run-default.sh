#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: install, build the `wonder` program, run one
# WONDER (oracle) restoration episode on the embedded default city. Results go to wonder-out/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${WONDER_BUILD_DIR:-"$root/build"}
jobs=${WONDER_JOBS:-$(nproc)}
bash "$root/scripts/install-deps.sh"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j "$jobs" --target wonder_cli
"$build/apps/wonder/wonder" run --out "${WONDER_OUT:-wonder-out}" "$@"

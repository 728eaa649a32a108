#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (GCC 12), in its own
# build directory. Any sanitizer report fails the test that produced it: UBSan halts on the first
# error (-fno-sanitize-recover, halt_on_error=1), ASan and LeakSanitizer exit non-zero.
#   bash scripts/sanitize.sh              configure, build everything, run ctest
#   bash scripts/sanitize.sh --test-only  rerun ctest on the existing build
# Environment: WONDER_SANITIZE_DIR (default build-sanitize), WONDER_JOBS (default nproc);
# WONDER_SANITIZE_TARGETS="wonder_test_core ..." builds only those targets and
# WONDER_SANITIZE_TESTS=<regex> runs only the matching tests (ctest -R), for a partial run.
# Takes far longer than scripts/test.sh (docs/robustness.md, "Sanitizers"), so CI does not run it.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${WONDER_SANITIZE_DIR:-"$root/build-sanitize"}
jobs=${WONDER_JOBS:-$(nproc)}
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
if [ "${1:-}" != "--test-only" ]; then
  bash "$root/scripts/install-deps.sh"
  # -O2 keeps the Eigen- and Embree-heavy tests within their timeouts; -g1 gives line numbers in
  # the reports.
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" \
    -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DWONDER_BUILD_TESTS=ON -DWONDER_BUILD_EXAMPLES=ON -DWONDER_VERIFY_HEADERS=OFF
  if [ -n "${WONDER_SANITIZE_TARGETS:-}" ]; then
    # shellcheck disable=SC2086
    cmake --build "$build" -j "$jobs" --target $WONDER_SANITIZE_TARGETS
  else
    cmake --build "$build" -j "$jobs"
  fi
fi
supp="$root/sanitizers"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$supp/ubsan.supp${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
ctest --test-dir "$build" --output-on-failure -j "$jobs" ${WONDER_SANITIZE_TESTS:+-R "$WONDER_SANITIZE_TESTS"}

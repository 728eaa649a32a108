#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ (clang 16) in their own build folder and runs them one at
# a time; docs/robustness.md ("Fuzzing") has the numbers of the long run.
#   bash scripts/fuzz.sh --short          every target for 5 s (what CI could afford)
#   bash scripts/fuzz.sh                  every target for 10^6 executions (capped at 30 min)
#   bash scripts/fuzz.sh [options] ply obj   only these targets
# Options: --runs N, --seconds N (the time cap per target), --short (= --runs -1 --seconds 5: no run limit).
# Targets: codec geojson ply obj mitsuba dcop model samples.
# Each target grows its corpus in <build>/corpus/<target>, starting from the seeds in
# fuzz/corpus/<target> and the repository's data/; a crashing input lands in <build>/artifacts/
# and the script exits 1 after the other targets ran. A summary line per target goes to stdout
# and <build>/fuzz-summary.txt. Environment: WONDER_FUZZ_DIR (default build-fuzz), WONDER_JOBS.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${WONDER_FUZZ_DIR:-"$root/build-fuzz"}
jobs=${WONDER_JOBS:-$(nproc)}
runs=1000000
seconds=1800
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --short) runs=-1; seconds=5 ;;
    --runs) runs=$2; shift ;;
    --seconds) seconds=$2; shift ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1") ;;
  esac
  shift
done
if [ ${#targets[@]} -eq 0 ]; then
  targets=(codec geojson ply obj mitsuba dcop model samples)
fi
bash "$root/scripts/install-deps.sh" --fuzz
cmake -S "$root" -B "$build" -DCMAKE_CXX_COMPILER=clang++-16 -DCMAKE_BUILD_TYPE=Release \
  -DWONDER_BUILD_FUZZERS=ON -DWONDER_BUILD_TESTS=OFF -DWONDER_BUILD_EXAMPLES=OFF \
  -DWONDER_BUILD_APPS=OFF -DWONDER_WITH_MPI=OFF >/dev/null
build_targets=()
for t in "${targets[@]}"; do
  build_targets+=("wonder_fuzz_$t")
done
cmake --build "$build" -j "$jobs" --target "${build_targets[@]}"
mkdir -p "$build/artifacts" "$build/logs"
# Seeds from the repository beyond fuzz/corpus (folders libFuzzer reads but never writes).
extra_seeds() {
  case "$1" in
    geojson) echo "$build/seeds/geojson" ;;
    ply) echo "$root/data/sionna-etoile/meshes" ;;
    dcop) echo "$root/data/dcop" ;;
  esac
}
# Input length cap per target (libFuzzer's -max_len; 0 lets it pick the largest seed). The OSM
# export seed is 96 KB, which made libFuzzer mutate inputs of up to 96 KB at ~150 executions/s;
# 16 KB still holds dozens of buildings and runs at ~2000/s (seeds beyond it are truncated).
# The Etoile meshes (up to 25 KB) did the same to ply and obj: 8 KB still holds a few hundred
# vertices in every encoding.
max_len() {
  case "$1" in
    geojson) echo 16384 ;;
    ply | obj) echo 8192 ;;
    *) echo 0 ;;
  esac
}
mkdir -p "$build/seeds/geojson"
cp "$root"/data/*.geojson "$build/seeds/geojson/"
failed=0
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"
  mkdir -p "$corpus"
  log="$build/logs/$t.log"
  start=$(date +%s)
  status=0
  # -timeout: one input taking 10 s is a hang; -rss_limit_mb / -malloc_limit_mb: runaway memory.
  # shellcheck disable=SC2046
  "$build/fuzz/wonder_fuzz_$t" -runs="$runs" -max_total_time="$seconds" -timeout=10 \
    -max_len="$(max_len "$t")" \
    -rss_limit_mb=2048 -malloc_limit_mb=1024 -print_final_stats=1 \
    -artifact_prefix="$build/artifacts/$t-" "$corpus" "$root/fuzz/corpus/$t" \
    $(extra_seeds "$t") >"$log" 2>&1 || status=$?
  elapsed=$(($(date +%s) - start))
  executed=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  files=$(find "$corpus" -type f | wc -l)
  bytes=$(du -sb "$corpus" | cut -f1)
  crashes=$(find "$build/artifacts" -name "$t-*" -type f -not -name "*slow-unit*" | wc -l)
  line="$t: ${executed:-?} executions in ${elapsed} s, corpus ${files} files / ${bytes} bytes, exit ${status}, artifacts ${crashes}"
  echo "$line" | tee -a "$build/fuzz-summary.txt"
  if [ "$status" -ne 0 ]; then
    failed=1
    grep -m1 -E "ERROR|==[0-9]+==|uncaught|deadly|timeout" "$log" || true
    echo "  log: $log" >&2
  fi
done
exit "$failed"

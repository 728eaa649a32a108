#!/usr/bin/env bash
# cli/eval_mpi: `wonder eval` under `mpirun --oversubscribe -n P` on loopback writes the bytes
# of one process for P = 1, 2, 3; a rank killed mid-sweep makes mpirun stop (bounded in time)
# with the rank's last work item in its output; `--resume` with another P then completes the
# killed sweep to the same bytes. Open MPI refuses root without its two switches (CI runs as
# root): they are set here.
# Usage: eval_mpi.sh <wonder binary> <directory> [mpirun]
set -euo pipefail
wonder=$1
out=$2
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# Open MPI leaks at MPI_Finalize inside its dlopen'ed components, which LeakSanitizer cannot name
# (no suppression can match them), so under scripts/sanitize.sh the mpirun ranks run without leak
# checks; ASan's other checks and UBSan stay on, and the same commands run without mpirun, with
# leak checks, in this script and the other cli tests.
no_mpi_leak_check="ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
mpi=(env "$no_mpi_leak_check" "${3:-mpirun}" --oversubscribe)
files=(table.json table.md table.csv episodes.csv episodes.jsonl)
rm -rf "$out"
mkdir -p "$out"
same() {
  for f in "${files[@]}"; do
    cmp -s "$1/$f" "$2/$f" || { echo "FAIL: $2/$f differs from $1/$f"; exit 1; }
  done
}

small=(eval --methods flocking,parallel-exhausted --scenes 3 --seeds 0-1 --size 200 --cell 5
  --uavs 4 --warmup 3 --steps 4 --models /nonexistent -q)
"$wonder" "${small[@]}" --out "$out/whole" > /dev/null
for p in 1 2 3; do
  timeout 300 "${mpi[@]}" -n "$p" "$wonder" "${small[@]}" --out "$out/mpi$p" > /dev/null 2>&1
  same "$out/whole" "$out/mpi$p"
  if ls "$out/mpi$p" | grep -q rank-; then
    echo "FAIL: $out/mpi$p keeps per-rank files after a finished run"; exit 1
  fi
done
echo "P = 1, 2, 3: the same files as one process"

# Slow enough to kill in the middle: episodes of about a second on the 700 m cities.
slow=(eval --methods flocking,parallel-exhausted --scenes 4 --seeds 0-1 --uavs 4 --warmup 3
  --steps 6 --threads 1 --models /nonexistent -q)
"$wonder" "${slow[@]}" --out "$out/slow-whole" > /dev/null
"${mpi[@]}" -n 2 "$wonder" "${slow[@]}" --out "$out/killed" > "$out/killed.out" 2> "$out/killed.err" &
launcher=$!
victim=""
for _ in $(seq 1 600); do  # at most 60 s for rank 1 to start its first episode
  if grep -q "rank 1 of 2:" "$out/killed.err" 2>/dev/null; then
    for pid in $(pgrep -f -- "--out $out/killed" || true); do
      if tr '\0' '\n' < "/proc/$pid/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=1"; then
        victim=$pid
      fi
    done
    [ -n "$victim" ] && break
  fi
  sleep 0.1
done
[ -n "$victim" ] || { echo "FAIL: rank 1 never started"; kill "$launcher" || true; exit 1; }
sleep 1
kill -9 "$victim"
rc=0
timeout 120 tail --pid="$launcher" -f /dev/null || { echo "FAIL: mpirun hung after a rank died"; exit 1; }
wait "$launcher" || rc=$?
[ "$rc" -ne 0 ] || { echo "FAIL: mpirun exited 0 after a rank was killed"; exit 1; }
item=$(grep "rank 1 of 2:" "$out/killed.err" | tail -1)
echo "mpirun stopped (exit $rc) after rank 1 was killed; its last line: $item"
grep -q "rank 1 of 2: city-" "$out/killed.err" || { echo "FAIL: no work item named"; exit 1; }

timeout 600 "${mpi[@]}" -n 3 "$wonder" "${slow[@]}" --resume --out "$out/killed" > /dev/null 2>&1
same "$out/slow-whole" "$out/killed"
echo "resumed with 3 ranks: the same files as one uninterrupted process"

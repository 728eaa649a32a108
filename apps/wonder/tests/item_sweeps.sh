#!/usr/bin/env bash
# cli/item_sweeps: `wonder gap` (and `wonder recall`, given a model file) write the same bytes
# run whole, as 2 and 3 shards combined by `wonder merge`, interrupted and resumed with
# --resume, and (given mpirun) under `mpirun --oversubscribe -n P` for P = 1, 2, 3. Open MPI
# refuses root without its two switches (CI runs as root): they are set here.
# Usage: item_sweeps.sh <wonder binary> <directory> [mpirun or ""] [models folder]
set -euo pipefail
wonder=$1
out=$2
mpirun=${3:-}
models=${4:-}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# Open MPI leaks at MPI_Finalize inside its dlopen'ed components, which LeakSanitizer cannot name
# (no suppression can match them), so under scripts/sanitize.sh the mpirun ranks run without leak
# checks; ASan's other checks and UBSan stay on, and the same commands run without mpirun, with
# leak checks, in this script and the other cli tests.
no_mpi_leak_check="ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
rm -rf "$out"
mkdir -p "$out"
fail() {
  echo "FAIL: $*"
  exit 1
}
same() {  # same <reference dir> <dir> <files...>
  local a=$1 b=$2
  shift 2
  for f in "$@"; do
    cmp -s "$a/$f" "$b/$f" || fail "$b/$f differs from $a/$f"
  done
}

# check <name> <files> -- <command and options, without --seeds and --out>: seeds 0-1
check() {
  local name=$1 files=$2
  shift 3
  local -a cmd=("$@" --seeds 0-1) other=("$@" --seeds 0) list
  read -r -a list <<< "$files"
  local d="$out/$name"
  "$wonder" "${cmd[@]}" --out "$d/whole" > /dev/null
  local items
  items=$(wc -l < "$d/whole/items.jsonl")
  [ "$items" -ge 3 ] || fail "$name: the whole sweep wrote $items items"
  for count in 2 3; do
    local dirs=()
    for ((i = 0; i < count; ++i)); do
      "$wonder" "${cmd[@]}" --shard "$i/$count" --out "$d/shard$i-of-$count" > /dev/null
      dirs+=("$d/shard$i-of-$count")
    done
    "$wonder" merge "${dirs[@]}" --out "$d/merged$count" > /dev/null
    same "$d/whole" "$d/merged$count" "${list[@]}" items.jsonl sweep.json
  done
  if "$wonder" merge "$d/shard0-of-2" --out "$d/bad" > /dev/null 2> "$d/bad.err"; then
    fail "$name: merge of one shard of two succeeded"
  fi
  grep -q "items are there (shards not given: 1 of 2)" "$d/bad.err" ||
    fail "$name: merge of one shard of two: $(cat "$d/bad.err")"
  # An interruption: the first item finished, the second cut short in the middle of its line.
  mkdir -p "$d/resumed"
  cp "$d/whole/sweep.json" "$d/resumed/"
  { head -n 1 "$d/whole/items.jsonl"; head -n 2 "$d/whole/items.jsonl" | tail -n 1 | head -c 40; } \
    > "$d/resumed/items.jsonl"
  "$wonder" "${cmd[@]}" --resume --out "$d/resumed" > /dev/null 2>&1
  same "$d/whole" "$d/resumed" "${list[@]}" items.jsonl
  if "$wonder" "${other[@]}" --resume --out "$d/whole" > /dev/null 2> "$d/bad.err"; then
    fail "$name: --resume in the folder of another sweep succeeded"
  fi
  grep -q "holds another sweep (seeds differs)" "$d/bad.err" ||
    fail "$name: --resume of another sweep: $(cat "$d/bad.err")"
  if [ -n "$mpirun" ]; then
    for p in 1 2 3; do
      timeout 300 env "$no_mpi_leak_check" "$mpirun" --oversubscribe -n "$p" "$wonder" "${cmd[@]}" --out "$d/mpi$p" \
        > /dev/null 2>&1 || fail "$name: mpirun -n $p failed"
      same "$d/whole" "$d/mpi$p" "${list[@]}" items.jsonl
      if ls "$d/mpi$p" | grep -q rank-; then
        fail "$name: $d/mpi$p keeps per-rank files after a finished run"
      fi
    done
  fi
  echo "$name: whole, 2 and 3 shards merged, resumed${mpirun:+, mpirun -n 1/2/3}: the same files"
}

check gap "gap.json gap.md pair_gap_histogram.png advantage_curve.png" -- \
  gap --scenes 2 --states 2 --size 200 --cell 5 --uavs 4 --warmup 3 --steps 4 \
  --models /nonexistent -q
if [ -n "$models" ]; then  # JEPA and DR, the shipped files
  check recall "recall.json recall.csv recall.png" -- \
    recall --models "$models" --splits validation,test --scenes 1 --size 200 --states 2 \
    --uavs 4 --warmup 3 --steps 4 -q
fi
echo "item sweeps: the same bytes every way"

#!/usr/bin/env bash
# cli/train_mpi: `wonder train` (all three stages, tiny) under `mpirun --oversubscribe -n P`
# for P = 1, 2, 3 writes model files byte-identical to one process's: the labelling episodes,
# PPO rollouts and fresh stage-3 labels are spread over the ranks and combined in episode
# order. Open MPI refuses root without its two switches (CI runs as root): they are set here.
# Usage: train_mpi.sh <wonder binary> <directory> <mpirun>
set -euo pipefail
wonder=$1
out=$2
mpirun=$3
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# Open MPI leaks at MPI_Finalize inside its dlopen'ed components, which LeakSanitizer cannot name
# (no suppression can match them), so under scripts/sanitize.sh the mpirun ranks run without leak
# checks; ASan's other checks and UBSan stay on, and the same commands run without mpirun, with
# leak checks, in this script and the other cli tests.
no_mpi_leak_check="ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
rm -rf "$out"
mkdir -p "$out"
# 3 labelling episodes, 3 rollouts a PPO update and 2 fresh-label episodes: every P of 2 and 3
# splits each of them over its ranks.
tiny=(train --train-scenes 2 --val-scenes 1 --size 200 --uavs 4 --warmup 5 --steps 5 --epochs 2 --latent 8
  --hidden 16 --ppo-updates 1 --ppo-episodes 3 --alternations 1 --fresh-episodes 2
  --refine-epochs 1 --jobs 1 -q)
"$wonder" "${tiny[@]}" --out "$out/alone" > /dev/null
for p in 1 2 3; do
  timeout 600 env "$no_mpi_leak_check" "$mpirun" --oversubscribe -n "$p" "$wonder" "${tiny[@]}" --out "$out/mpi$p" \
    > "$out/mpi$p.log" 2>&1 || { cat "$out/mpi$p.log"; echo "FAIL: mpirun -n $p failed"; exit 1; }
  for f in world.wnn wonder-stage2.wnn wonder.wnn; do
    cmp -s "$out/alone/$f" "$out/mpi$p/$f" || { echo "FAIL: $out/mpi$p/$f differs"; exit 1; }
  done
  for f in "$out/alone"/samples/*.wsd; do
    cmp -s "$f" "$out/mpi$p/samples/$(basename "$f")" ||
      { echo "FAIL: sample file $(basename "$f") differs under -n $p"; exit 1; }
  done
done
echo "P = 1, 2, 3: the same model and sample files as one process"

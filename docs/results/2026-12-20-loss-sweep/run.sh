#!/usr/bin/env bash
# The simulator loss sweep of docs/robustness.md ("Measured: the simulator"), on the whole test
# split (11 scenes, seed 0). Resumable: rerun and every finished episode is kept (--resume).
#   WONDER=<path to the wonder binary> bash run.sh [out-dir]
# ONLY=<regex> runs only the runs whose folder name (method-rule-loss) matches, so two
# processes can share the list on two cores, e.g. ONLY='oracle.*-0\.(3|05)$' and
# ONLY='oracle.*-0\.(1|2)$'.
set -euo pipefail
wonder=${WONDER:-wonder}
out=${1:-$(cd "$(dirname "$0")" && pwd)}
models=${MODELS:-$(cd "$(dirname "$0")/../../.." && pwd)/models}
run() {  # method rule loss
  local dir="$out/$1-$2-$3"
  if [ -n "${ONLY:-}" ] && ! [[ "$1-$2-$3" =~ $ONLY ]]; then
    return
  fi
  if [ -f "$dir/table.md" ] && [ -s "$dir.md" ]; then  # finished: keep its printed table and time
    echo "$(date -u +%H:%M:%S) kept  $dir"
    return
  fi
  echo "$(date -u +%H:%M:%S) start $dir"
  "$wonder" eval --methods "$1" --split test --scenes 0 --seeds 0 --threads 1 --models "$models" -q \
    --link-loss "$3" --commit-rule "$2" --out "$dir" --resume >"$dir.md"
  echo "$(date -u +%H:%M:%S) done  $dir"
}
for loss in 0 0.05 0.1 0.2 0.3; do run wonder every_ballot "$loss"; done
for loss in 0.1 0.3; do run wonder silent_consent "$loss"; done
for loss in 0.3 0.1 0.05 0.2 0; do run wonder-oracle every_ballot "$loss"; done

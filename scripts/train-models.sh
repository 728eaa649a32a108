#!/usr/bin/env bash
# Trains the shipped weights of the learned methods from a fixed seed and copies them to models/:
#   models/wonder.wnn          stages 1-3, JEPA      (wonder, wonder-no-election, wonder-r1)
#   models/wonder-stage2.wnn   stages 1-2, JEPA      (wonder-no-alternating)
#   models/wonder-dr.wnn       stages 1-2, DR        (wonder-dr)
#   models/mappo.wnn           PPO, on-policy's MAPPO defaults       (mappo)
#   models/magi.wnn            PPO with one-hop messages and the GIB term (magi)
# The shipped configurations are WONDER_TRAIN_ARGS and WONDER_POLICY_ARGS below (docs/learning.md
# gives their times and memory on this 2-core machine). The WONDER files now in models/ were
# trained before the anchored link guard of 2026-12-25 (commit aa9ac38 reproduces them; see
# docs/learning.md, "Shipped models"). Everything resumes: rerun the same command after an
# interruption and finished sample files and stage outputs are reused (delete train-out/ to
# start over); a resumed run gives the same files as an uninterrupted one.
#   bash scripts/train-models.sh                                        # the shipped models
#   WONDER_TRAIN_ARGS="--train-scenes 4 --val-scenes 2" bash scripts/train-models.sh  # smaller
#   WONDER_MODELS="mappo magi" bash scripts/train-models.sh             # only the baselines
# A larger configuration for a cluster is in docs/learning.md ("Training at scale").
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${WONDER_BUILD_DIR:-"$root/build"}
out=${WONDER_TRAIN_OUT:-"$root/train-out"}
jobs=${WONDER_JOBS:-2}  # episodes run at once (labelling, rollouts); merged in episode order
args=${WONDER_TRAIN_ARGS:-}  # empty: the defaults of wonder train, the shipped configuration
# MAPPO and MAGI: the shipped budget (docs/learning.md, "MAPPO" and "MAGI": not converged).
policy_args=${WONDER_POLICY_ARGS:-"--train-scenes 16 --updates 36 --episodes 4"}
models=${WONDER_MODELS:-"wonder mappo magi"}
bash "$root/scripts/install-deps.sh"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$build" -j "$jobs" --target wonder_cli
wonder="$build/apps/wonder/wonder"
mkdir -p "$root/models"
for model in $models; do
  case $model in
    wonder)
      # shellcheck disable=SC2086
      "$wonder" train --out "$out" --seed 0 --jobs "$jobs" $args --variant jepa
      # shellcheck disable=SC2086
      "$wonder" train --out "$out" --seed 0 --jobs "$jobs" $args --variant dr
      cp "$out/wonder.wnn" "$out/wonder-stage2.wnn" "$out/wonder-dr.wnn" "$root/models/"
      ;;
    mappo | magi)
      # The files do not depend on --jobs (episodes are merged in episode order).
      # shellcheck disable=SC2086
      "$wonder" "train-$model" --out "$out/$model" --seed 0 --jobs "$jobs" --threads 1 -q $policy_args
      cp "$out/$model/$model.wnn" "$root/models/"
      ;;
    *)
      echo "train-models.sh: unknown model '$model' in WONDER_MODELS (wonder, mappo, magi)" >&2
      exit 2
      ;;
  esac
done
echo "models/: $(cd "$root/models" && ls)"

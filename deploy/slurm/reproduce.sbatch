#!/bin/bash
# The paper's experiment as a Slurm job array of 16 shards and a merge that
# waits for all of them (docs/model.md §6, "Shards").
#
# Expects: the workspace at $QOSNAV_DIR (default: the submit directory) on a
# file system every node sees, built once on a login node with
#   cargo build --release -p xtask
# so that target/release/xtask exists. Submit from the workspace:
#   sbatch deploy/slurm/reproduce.sbatch            # 1000 trials, 16 shards
#   TRIALS=10000 sbatch deploy/slurm/reproduce.sbatch
# The script submits itself again as the merge job (MERGE=1) with
# --dependency=afterok on the array. A failed or killed shard: submit again
# with the same variables; complete shards are skipped.
#SBATCH --job-name=qosnav-reproduce
#SBATCH --array=0-15
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --time=00:30:00
#SBATCH --output=qosnav-%A_%a.log
set -euo pipefail

cd "${QOSNAV_DIR:-${SLURM_SUBMIT_DIR:-.}}"
XTASK=target/release/xtask
TRIALS="${TRIALS:-1000}"
SEED="${SEED:-0}"
SHARDS_DIR="${SHARDS_DIR:-results/shards}"
OUT="${OUT:-results}"
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-2}"

if [[ "${MERGE:-0}" == 1 ]]; then
    exec "$XTASK" merge "$SHARDS_DIR" --out "$OUT"
fi

# --shard auto reads SLURM_ARRAY_TASK_ID, _MIN and _COUNT.
"$XTASK" reproduce --trials "$TRIALS" --seed "$SEED" --shard auto --out "$SHARDS_DIR"

# The first task of the array submits the merge, once, after all of them.
if [[ "$SLURM_ARRAY_TASK_ID" == "${SLURM_ARRAY_TASK_MIN:-0}" ]]; then
    sbatch --array=0 --ntasks=1 --dependency="afterok:${SLURM_ARRAY_JOB_ID}" \
        --job-name=qosnav-merge --export=ALL,MERGE=1,TRIALS="$TRIALS",SEED="$SEED" \
        "$0"
fi

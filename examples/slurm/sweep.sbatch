#!/bin/bash
# One shard of a musclewrap sweep for each task of a Slurm job array.
#
#   sbatch --array=0-3 examples/slurm/sweep.sbatch RUN_DIR MODEL [sweep options...]
#
# Task I of an array of N tasks (--array=0-(N-1)) runs
#   musclewrap sweep MODEL [sweep options...] --shard I/N --out RUN_DIR/shard-I
# and `musclewrap merge RUN_DIR/shard-* --out RUN_DIR/merged` (merge.sbatch) joins them once all
# have finished. submit.sh submits both. N is $MUSCLEWRAP_SHARDS where it is set (submit.sh
# sets it), else the array's size. The musclewrap binary is $MUSCLEWRAP, else the one on PATH; the sweep uses
# the task's --cpus-per-task threads.
#SBATCH --job-name=musclewrap-shard
#SBATCH --cpus-per-task=2
#SBATCH --output=musclewrap-shard-%A_%a.out
set -euo pipefail

if [ $# -lt 2 ]; then
    echo "usage: sbatch --array=0-(N-1) $0 RUN_DIR MODEL [sweep options...]" >&2
    exit 2
fi
run_dir=$1
shift
: "${SLURM_ARRAY_TASK_ID:?not a task of a job array: submit with sbatch --array=0-(N-1)}"
if [ -n "${MUSCLEWRAP_SHARDS:-}" ]; then
    # The count given (submit.sh gives it; so does a task run again alone:
    # MUSCLEWRAP_SHARDS=8 sbatch --array=3 ...).
    count=$MUSCLEWRAP_SHARDS
else
    if [ "${SLURM_ARRAY_TASK_MIN:-0}" != 0 ] || [ "${SLURM_ARRAY_TASK_STEP:-1}" != 1 ]; then
        echo "the array must be 0-(N-1) in steps of 1, not min ${SLURM_ARRAY_TASK_MIN:-0} step ${SLURM_ARRAY_TASK_STEP:-1} (or give MUSCLEWRAP_SHARDS=N)" >&2
        exit 2
    fi
    count=$((SLURM_ARRAY_TASK_MAX + 1))
    if [ -n "${SLURM_ARRAY_TASK_COUNT:-}" ] && [ "$SLURM_ARRAY_TASK_COUNT" != "$count" ]; then
        echo "the array has $SLURM_ARRAY_TASK_COUNT tasks but goes to $SLURM_ARRAY_TASK_MAX: give it as --array=0-(N-1)" >&2
        exit 2
    fi
fi
if [ -n "${SLURM_CPUS_PER_TASK:-}" ]; then
    export RAYON_NUM_THREADS=${RAYON_NUM_THREADS:-$SLURM_CPUS_PER_TASK}
fi
mkdir -p "$run_dir"
exec "${MUSCLEWRAP:-musclewrap}" sweep "$@" --quiet \
    --shard "$SLURM_ARRAY_TASK_ID/$count" --out "$run_dir/shard-$SLURM_ARRAY_TASK_ID"

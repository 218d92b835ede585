#!/bin/bash
# Joins the shards sweep.sbatch wrote into one folder, as one sweep over all the poses writes it.
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID examples/slurm/merge.sbatch RUN_DIR
#
# runs `musclewrap merge RUN_DIR/shard-*/ --out RUN_DIR/merged`; the merge refuses a set with a
# shard missing, doubled or of another run, naming it.
#SBATCH --job-name=musclewrap-merge
#SBATCH --cpus-per-task=2
#SBATCH --output=musclewrap-merge-%j.out
set -euo pipefail

if [ $# -ne 1 ]; then
    echo "usage: sbatch --dependency=afterok:ARRAY_JOB_ID $0 RUN_DIR" >&2
    exit 2
fi
run_dir=$1
if [ -n "${SLURM_CPUS_PER_TASK:-}" ]; then
    export RAYON_NUM_THREADS=${RAYON_NUM_THREADS:-$SLURM_CPUS_PER_TASK}
fi
# shard-*/ matches the shards' folders alone.
exec "${MUSCLEWRAP:-musclewrap}" merge "$run_dir"/shard-*/ --out "$run_dir/merged"

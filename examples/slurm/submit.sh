#!/bin/bash
# Submits a sweep cut into N shards: a job array of N tasks (sweep.sbatch), then the merge
# (merge.sbatch) once every task has succeeded. Prints the two job ids.
#
#   examples/slurm/submit.sh N RUN_DIR MODEL [sweep options...]
#   e.g. examples/slurm/submit.sh 8 runs/k2 k2_shoulder --grid th_elevation=0:150:1 \
#            --grid th_plane_of_elevation=-30:120:1
#
# The merged folder is RUN_DIR/merged; each task's log RUN_DIR/logs/shard-I.log, the merge's
# RUN_DIR/logs/merge.log. With WAIT=1 it waits for the merge and exits with its status (a failed
# shard cancels the merge). Options for sbatch itself (a partition, an account, a time limit)
# go in $SBATCH_OPTIONS.
set -euo pipefail

if [ $# -lt 3 ]; then
    echo "usage: $0 N RUN_DIR MODEL [sweep options...]" >&2
    exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
n=$1
run_dir=$(realpath -m "$2")
shift 2
case $n in
    '' | *[!0-9]* | 0) echo "N must be a whole number of shards, at least 1, not \"$n\"" >&2; exit 2 ;;
esac
if compgen -G "$run_dir/shard-*/" >/dev/null || [ -e "$run_dir/merged" ]; then
    echo "$run_dir holds an earlier run's shards or merge: remove them, or give another RUN_DIR" >&2
    exit 2
fi
mkdir -p "$run_dir/logs"
# The environment goes with the jobs (MUSCLEWRAP among it, whatever the site's default export),
# and every task knows the count.
export_env="ALL,MUSCLEWRAP_SHARDS=$n"
# shellcheck disable=SC2086 # SBATCH_OPTIONS is word-split on purpose
array=$(sbatch --parsable ${SBATCH_OPTIONS:-} --export="$export_env" --array="0-$((n - 1))" --chdir="$PWD" \
    --output="$run_dir/logs/shard-%a.log" "$here/sweep.sbatch" "$run_dir" "$@")
array=${array%%;*}
echo "shards: job array $array ($n tasks) into $run_dir/shard-*"
# shellcheck disable=SC2086
merge=(sbatch --parsable ${SBATCH_OPTIONS:-} --export="$export_env" --dependency="afterok:$array" --kill-on-invalid-dep=yes
    --chdir="$PWD" --output="$run_dir/logs/merge.log" "$here/merge.sbatch" "$run_dir")
if [ "${WAIT:-0}" = 1 ]; then
    echo "merge: waiting for it (WAIT=1)"
    id=$("${merge[0]}" --wait "${merge[@]:1}")
    id=${id%%;*}
    # sbatch --wait returns 0 for a job cancelled before it ran (a shard failed): ask how it ended.
    state=$(scontrol show job "$id" -o 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
    if [ "$state" != COMPLETED ] || [ ! -s "$run_dir/merged/summary.json" ]; then
        echo "merge job $id ended ${state:-unknown}, not COMPLETED: see $run_dir/logs/" >&2
        exit 1
    fi
    echo "merged: $run_dir/merged (job $id)"
else
    echo "merge: job $("${merge[@]}") into $run_dir/merged"
fi

#!/usr/bin/env bash
# One Slurm array task per shard: task K runs `needlebench run FILE --shard K/N --out SHARDS/K`.
# Submitted by scripts/slurm/submit, which also queues the merge (merge.sbatch) after it.
#
# usage: sbatch --array=0-<N-1> shards.sbatch FILE SHARDS N [needlebench run options...]
#   NEEDLEBENCH (exported by submit) names the executable; sbatch runs a copy of this script, so
#   it cannot find the checkout itself. --resume is always passed: a requeued or restarted task
#   continues its shard instead of refusing its own directory (a directory of another run is
#   still refused). --jobs defaults to the task's CPUs.
#SBATCH --job-name=needlebench-shard
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?submit this script as an array job (sbatch --array=0-<N-1>)}"
: "${NEEDLEBENCH:?export NEEDLEBENCH=/path/to/needlebench}"
[ $# -ge 3 ] || { echo "usage: shards.sbatch FILE SHARDS N [run options...]" >&2; exit 2; }
file=$1
shards=$2
count=$3
shift 3
if [ "$SLURM_ARRAY_TASK_ID" -ge "$count" ]; then
  echo "shards.sbatch: array task $SLURM_ARRAY_TASK_ID is not a shard of $count" >&2
  exit 2
fi
jobs=(--jobs "${SLURM_CPUS_PER_TASK:-1}")
for arg in "$@"; do
  case "$arg" in --jobs* | -j*) jobs=() ;; esac
done
exec "$NEEDLEBENCH" run "$file" --shard "$SLURM_ARRAY_TASK_ID/$count" \
  --out "$shards/$SLURM_ARRAY_TASK_ID" --resume --quiet "${jobs[@]}" "$@"

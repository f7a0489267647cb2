#!/usr/bin/env bash
# The merge job of a sharded Slurm run: `needlebench merge OUT SHARDS/0 ... SHARDS/N-1`, queued
# by scripts/slurm/submit with --dependency=afterok on the shards' array job, so it starts only
# once every shard has succeeded. Every shard directory is named, so a missing one is an error.
#
# usage: sbatch --dependency=afterok:<array job> merge.sbatch OUT SHARDS N
#SBATCH --job-name=needlebench-merge
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${NEEDLEBENCH:?export NEEDLEBENCH=/path/to/needlebench}"
[ $# -eq 3 ] || { echo "usage: merge.sbatch OUT SHARDS N" >&2; exit 2; }
out=$1
shards=$2
count=$3
dirs=()
for ((k = 0; k < count; k++)); do dirs+=("$shards/$k"); done
exec "$NEEDLEBENCH" merge "$out" "${dirs[@]}"

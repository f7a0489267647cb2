#!/usr/bin/env bash
# An image-tracked condition (stereo, or fused with NAME tiny_fused) gives the same trials, field
# by field, at --jobs 1 and --jobs 2: each worker renders through its own GL context and
# renderer (render::RenderRig).
# usage: stereo_jobs.sh WORK_DIR NEEDLEBENCH SOURCE_DIR [NAME (tiny_stereo)]
set -euo pipefail
work=$1 exe=$2 src=$3 name=${4:-tiny_stereo}
rm -rf "$work" && mkdir -p "$work"
file="$src/tests/integration/$name.yaml"
"$exe" run "$file" --jobs 1 --quiet --out "$work/j1" > /dev/null
"$exe" run "$file" --jobs 2 --quiet --out "$work/j2" > /dev/null
python3 "$src/tests/integration/compare_runs.py" "$work/j1" "$work/j2"
# The tracker was in the loop: the trials observed through it.
python3 - "$work/j1/$name/trials.jsonl" "$name" <<'PY'
import json, sys
records = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
observations = sum(r["observations"] for r in records)
assert len(records) == 2 and observations > 0, (len(records), observations)
print(sys.argv[2], "trials at jobs 1 and 2 alike;", observations, "observations")
PY

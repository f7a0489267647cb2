#!/usr/bin/env bash
# Directories whose names are not valid UTF-8 (a Linux path may hold any byte but '/' and NUL):
# two shards run into them and merge into a third; every JSON file written stays valid JSON,
# a path's bad byte written as U+FFFD (merge.json names the shard directories). Before, merge
# died with exit 1 on nlohmann's "invalid UTF-8 byte".
# usage: out_not_utf8.sh WORK NEEDLEBENCH SOURCE_DIR
set -euo pipefail
work=$1 nb=$2 src=$3
rm -rf "$work"
mkdir -p "$work"
bad=$'\xb1'
for k in 0 1; do
  "$nb" run "$src/experiments/smoke.yaml" --trials 1 --jobs 1 --quiet --shard "$k/2" \
    --out "$work/shard$k$bad" >"$work/shard$k.log"
done
"$nb" merge "$work/out$bad" "$work/shard0$bad" "$work/shard1$bad" >"$work/merge.log"
python3 - "$work/out$bad" <<'PY'
import json, os, sys
out = os.fsencode(sys.argv[1])
with open(os.path.join(out, b"merge.json"), encoding="utf-8") as f:  # fails on non-UTF-8 bytes
    merge = json.load(f)
assert all("\ufffd" in d for d in merge["dirs"]), merge["dirs"]
with open(os.path.join(out, b"smoke", b"summary.json"), encoding="utf-8") as f:
    summary = json.load(f)
assert [c["n"] for c in summary["conditions"]] == [1, 1, 1], summary["conditions"]
PY
echo "ok"

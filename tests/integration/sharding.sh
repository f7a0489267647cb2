#!/usr/bin/env bash
# Sharded runs of experiments/smoke.yaml through the CLI and scripts/parallel, in WORK:
#   reference  one unsharded run (--jobs 2) into WORK/reference (shared with test_regression)
#   parallel   4 shards through scripts/parallel (GNU parallel), merged into WORK/merged; equal to
#              the reference trial for trial and in every summary, timing aside
#   refusals   merge refuses, with exit status 2 and one line: a shard of another seed, of another
#              file, a missing trial, a duplicated trial, a shard not given
#   killed     shard 1/4 interrupted (SIGINT, exit 130) and resumed ends as the uninterrupted one,
#              and merged with the other three equals the reference
#   plot_grid  a 2 x 2 grid in 2 shards, merged and drawn by scripts/plot as a heat map
#   provenance --resume of the unsharded reference refuses, with exit status 2 and one line, a
#              manifest of another git revision, source state, physics or physics code, other
#              --set settings, a trial twice in trials.jsonl, and trials without a manifest;
#              merge warns of a shard of another source state and merges it, and refuses shards
#              of physics or physics code other than its own; check-results passes a fresh
#              result, one without a physics code (counted apart), fails a stale one (exit 1),
#              one of other physics code, and passes it again as a historical record
# Usage: sharding.sh KIND WORK NEEDLEBENCH SOURCE_DIR
set -euo pipefail
kind=$1
work=$2
nb=$3
src=$4
here="$(cd "$(dirname "$0")" && pwd)"
smoke=$src/experiments/smoke.yaml
compare=(python3 "$here/compare_runs.py")
expect=(bash "$here/expect_exit.sh")
export NEEDLEBENCH=$nb
mkdir -p "$work"

lines() { if [ -f "$1" ]; then wc -l <"$1"; else echo 0; fi; }

case "$kind" in
  reference)
    rm -rf "$work/reference"
    start=$SECONDS
    "$nb" run "$smoke" --jobs 2 --quiet --out "$work/reference" >/dev/null
    echo "unsharded smoke run (--jobs 2): $((SECONDS - start)) s"
    grep -q '"complete": true' "$work/reference/smoke/summary.json"
    ;;
  parallel)
    rm -rf "$work/merged" "$work/merged.shards"
    start=$SECONDS
    "$src/scripts/parallel" "$smoke" "$work/merged" 4 >"$work/parallel.log"
    echo "4 shards through scripts/parallel, merged: $((SECONDS - start)) s"
    cat "$work/merged.shards/joblog"
    "${compare[@]}" "$work/reference" "$work/merged"
    ;;
  refusals)
    shards=$work/merged.shards
    rm -rf "$work/refused" "$work/seed7" "$work/edited" "$work/missing" "$work/duplicated"
    # Real shards of other runs; --condition 0 keeps them to two open-loop trials.
    "$nb" run "$smoke" --shard 0/4 --seed 7 --condition 0 --quiet --out "$work/seed7" >/dev/null
    sed 's/^title: .*/title: "edited"/' "$smoke" >"$work/smoke_edited.yaml"
    "$nb" run "$work/smoke_edited.yaml" --shard 0/4 --condition 0 --quiet --out "$work/edited" \
      >/dev/null
    # A shard missing its last trial; a shard holding one of shard 0's trials too.
    cp -r "$shards/2" "$work/missing"
    sed -i '$d' "$work/missing/smoke/trials.jsonl"
    cp -r "$shards/1" "$work/duplicated"
    head -n 1 "$shards/0/smoke/trials.jsonl" >>"$work/duplicated/smoke/trials.jsonl"

    "${expect[@]}" -m "master seed of 'smoke': 2020 in $shards/1, 7 in $work/seed7" 2 \
      "$nb" merge "$work/refused" "$work/seed7" "$shards/1" "$shards/2" "$shards/3"
    "${expect[@]}" -m "(a different experiment file)" 2 \
      "$nb" merge "$work/refused" "$work/edited" "$shards/1" "$shards/2" "$shards/3"
    "${expect[@]}" -m "missing 1 of 18 trials of experiment 'smoke' (shards 2/4 unfinished" 2 \
      "$nb" merge "$work/refused" "$shards/0" "$shards/1" "$work/missing" "$shards/3"
    "${expect[@]}" -m "1 duplicated trials of experiment 'smoke': condition" 2 \
      "$nb" merge "$work/refused" "$shards/0" "$work/duplicated" "$shards/2" "$shards/3"
    "${expect[@]}" -m "(shards 3/4 not given)" 2 \
      "$nb" merge "$work/refused" "$shards/0" "$shards/1" "$shards/2"
    if [ -e "$work/refused" ]; then
      echo "FAIL: a refused merge wrote $work/refused" >&2
      exit 1
    fi
    echo "merge refused all five with exit status 2 and one line, writing nothing"
    ;;
  killed)
    shards=$work/merged.shards
    dir=$work/killed
    rm -rf "$dir" "$work/merged_resumed"
    "$nb" run "$smoke" --shard 1/4 --jobs 2 --quiet --out "$dir" >/dev/null 2>"$work/killed.err" &
    pid=$!
    for _ in $(seq 600); do
      [ "$(lines "$dir/smoke/trials.jsonl")" -ge 1 ] && break
      sleep 0.2
    done
    kill -INT "$pid"
    status=0
    wait "$pid" || status=$?
    done_before=$(lines "$dir/smoke/trials.jsonl")
    total=$(lines "$shards/1/smoke/trials.jsonl")
    echo "interrupted after $done_before of $total trials, exit status $status"
    if [ "$status" -ne 130 ] || [ "$done_before" -ge "$total" ]; then
      echo "FAIL: expected exit status 130 with trials left" >&2
      cat "$work/killed.err" >&2
      exit 1
    fi
    "$nb" run "$smoke" --shard 1/4 --jobs 2 --quiet --out "$dir" --resume >/dev/null
    "${compare[@]}" --trials-only smoke "$shards/1" "$dir"
    "$nb" merge "$work/merged_resumed" "$shards/0" "$dir" "$shards/2" "$shards/3" >/dev/null
    "${compare[@]}" "$work/reference" "$work/merged_resumed"
    ;;
  plot_grid)
    rm -rf "$work/grid" "$work/grid.shards"
    "$src/scripts/parallel" "$here/tiny_grid.yaml" "$work/grid" 2 >/dev/null
    out=$("$src/scripts/plot" "$work/grid")
    echo "$out"
    png=$work/grid/plots/tiny_grid.png
    if ! echo "$out" | grep -qF "$png" || [ ! -s "$png" ]; then
      echo "FAIL: no heat map $png" >&2
      exit 1
    fi
    ;;
  provenance)
    dir=$work/provenance
    rm -rf "$dir"
    mkdir -p "$dir"
    # setjson FILE PYTHON: runs PYTHON on the JSON object j of FILE and writes it back.
    setjson() {
      python3 -c 'import json, sys
j = json.load(open(sys.argv[1]))
exec(sys.argv[2])
json.dump(j, open(sys.argv[1], "w"), indent=2)' "$1" "$2"
    }
    fresh() { rm -rf "$dir/run" && cp -r "$work/reference" "$dir/run"; }
    resume=("$nb" run "$smoke" --jobs 2 --quiet --out "$dir/run" --resume)
    fresh
    setjson "$dir/run/smoke/manifest.json" 'j["git_revision"] = "000000000000-other"'
    "${expect[@]}" -m "another run's trials: git revision: " 2 "${resume[@]}"
    fresh
    setjson "$dir/run/smoke/manifest.json" 'j["source_state"] = "diff:0123456789abcdef"'
    "${expect[@]}" -m "source state: " 2 "${resume[@]}"
    fresh
    setjson "$dir/run/smoke/manifest.json" \
      'j["experiments"][0]["physics_fingerprint"] = "fedcba9876543210"'
    "${expect[@]}" -m "physics fingerprint of 'smoke': " 2 "${resume[@]}"
    fresh
    setjson "$dir/run/smoke/manifest.json" 'j["physics_code"] = "fedcba9876543210"'
    "${expect[@]}" -m "physics code: " 2 "${resume[@]}"
    fresh
    # A trial twice: refused with its line, and nothing written.
    head -n 1 "$dir/run/smoke/trials.jsonl" >>"$dir/run/smoke/trials.jsonl"
    cp "$dir/run/smoke/trials.jsonl" "$dir/twice.jsonl"
    n=$(lines "$dir/run/smoke/trials.jsonl")
    "${expect[@]}" -m "trials.jsonl:$n: duplicated trial record: condition " 2 "${resume[@]}"
    cmp -s "$dir/run/smoke/trials.jsonl" "$dir/twice.jsonl" ||
      { echo "FAIL: a refused --resume changed trials.jsonl" >&2; exit 1; }
    fresh
    "${expect[@]}" -m "--set of 'smoke': ['grasp.squeeze=8'] in this run, [] in" 2 \
      "${resume[@]}" --set grasp.squeeze=8
    rm "$dir/run/smoke/manifest.json"
    "${expect[@]}" -m "trials without" 2 "${resume[@]}"
    if ! cmp -s "$dir/run/smoke/trials.jsonl" "$work/reference/smoke/trials.jsonl"; then
      echo "FAIL: a refused --resume changed trials.jsonl" >&2
      exit 1
    fi

    shards=$work/merged.shards
    for k in 0 1 2 3; do cp -r "$shards/$k" "$dir/shard$k"; done
    # Another source state of the same physics code: merged, with a warning naming the shard.
    setjson "$dir/shard3/shard.json" 'j["source_state"] = "diff:0123456789abcdef"'
    "${expect[@]}" -m "warning: shard 3/4 ($dir/shard3) was run by git " 0 \
      "$nb" merge "$dir/merged_states" "$dir/shard0" "$dir/shard1" "$dir/shard2" "$dir/shard3"
    grep -q '"source_state": "diff:0123456789abcdef"' "$dir/merged_states/merge.json"
    setjson "$dir/shard3/shard.json" 'j["physics_code"] = "fedcba9876543210"'
    "${expect[@]}" -m "merge: $dir/shard3: physics code fedcba9876543210 in the shard, " 2 \
      "$nb" merge "$dir/merged" "$dir/shard0" "$dir/shard1" "$dir/shard2" "$dir/shard3"
    code=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["physics_code"])' \
      "$dir/shard0/shard.json")
    for k in 0 1 2 3; do
      setjson "$dir/shard$k/shard.json" "j['source_state'] = 'clean'; j['physics_code'] = '$code'
j['experiments'][0]['physics_fingerprint'] = 'fedcba9876543210'"
    done
    "${expect[@]}" -m "fedcba9876543210 in the shards, " 2 \
      "$nb" merge "$dir/merged" "$dir/shard0" "$dir/shard1" "$dir/shard2" "$dir/shard3"
    [ ! -e "$dir/merged" ] || { echo "FAIL: a refused merge wrote $dir/merged" >&2; exit 1; }

    mkdir -p "$dir/results/kept"
    cp -r "$work/reference/smoke" "$dir/results/kept/smoke"
    out=$("$nb" check-results "$dir/results" --root /)
    echo "$out" | grep -q "^1 fresh, 0 historical, 0 stale$"
    summary=$dir/results/kept/smoke/summary.json
    cp "$summary" "$dir/summary.json"
    setjson "$summary" 'del j["experiment"]["physics_code"]'
    out=$("$nb" check-results "$dir/results" --root /)
    echo "$out" | grep -q "^predates .*(scene fingerprint matches; no physics code recorded)$"
    echo "$out" | grep -qF "0 fresh, 0 historical, 0 stale; 1 predate the code fingerprint"
    setjson "$summary" 'j["experiment"]["physics_code"] = "fedcba9876543210"'
    "${expect[@]}" -m "results are older than this needlebench's physics or physics code" 1 \
      "$nb" check-results "$dir/results" --root /
    out=$("$nb" check-results "$dir/results" --root / 2>/dev/null || true)
    echo "$out" | grep -q "^stale .*: the physics code changed: code fedcba9876543210" ||
      { echo "FAIL: check-results did not name the changed physics code" >&2; exit 1; }
    cp "$dir/summary.json" "$summary"
    setjson "$dir/results/kept/smoke/summary.json" \
      'j["experiment"]["physics_fingerprint"] = "fedcba9876543210"'
    "${expect[@]}" -m "results are older than this needlebench's physics" 1 \
      "$nb" check-results "$dir/results" --root /
    printf '# kept\n\nHistorical record: a test of the marker.\n' >"$dir/results/kept/README.md"
    out=$("$nb" check-results "$dir/results" --root /)
    echo "$out" | grep -q "^0 fresh, 1 historical, 0 stale"
    echo "--resume, merge and check-results refused or passed each case as they should"
    ;;
  *)
    echo "unknown kind '$kind'" >&2
    exit 64
    ;;
esac

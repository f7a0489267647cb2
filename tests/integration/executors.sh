#!/usr/bin/env bash
# Executors chosen in YAML through `needlebench run`: the C++ example executor (lpc_retry,
# examples/executors) and a Python executor (the Python LPC, examples/python) in the CLI's
# embedded interpreter, whose trial must end as the C++ LPC's does on the same seed (run here);
# and a Python executor whose module does not import, refused before any trial (exit 2).
# Usage: executors.sh cpp|python|bad_python DIR NEEDLEBENCH SOURCE_DIR
set -euo pipefail
kind="$1"
dir="$2"
nb="$3"
src="$4"
here="$(cd "$(dirname "$0")" && pwd)"
rm -rf "$dir"
mkdir -p "$dir"
case "$kind" in
  cpp)
    "$nb" run "$src/examples/executors/lpc_retry.yaml" --condition 1 --trials 1 --jobs 1 \
      --quiet --out "$dir/run" >"$dir/stdout"
    grep -q '"condition":1' "$dir/run/lpc_retry/trials.jsonl"
    grep -q "LPC + retry" "$dir/run/lpc_retry/summary.md"
    grep -q '"type": "lpc_retry"' "$dir/run/lpc_retry/summary.json"
    ;;
  python)
    # The C++ LPC's trial first, then the Python LPC's on the same seed.
    "$nb" run "$src/experiments/smoke.yaml" --condition 1 --trials 1 --jobs 1 \
      --quiet --out "$dir/cpp" >"$dir/stdout_cpp"
    "$nb" run "$src/examples/python/smoke_python.yaml" --condition 1 --trials 1 --jobs 1 \
      --quiet --out "$dir/run" >"$dir/stdout"
    grep -q '"type": "python"' "$dir/run/smoke/summary.json"
    python3 - "$dir/run/smoke/trials.jsonl" "$dir/cpp/smoke/trials.jsonl" <<'PY'
import json, sys
py, cpp = ([json.loads(l) for l in open(p) if l.strip()] for p in sys.argv[1:3])
assert len(py) == 1 and len(cpp) == 1, (py, cpp)
r, c = py[0], cpp[0]
for key in ("condition", "trial", "seed", "outcome", "detail", "handoffs", "corrections",
            "sim_time", "final_position_error", "final_rotation_error"):
    assert r[key] == c[key], (key, r[key], c[key])
print("python LPC trial 1/0 as the C++ LPC:", r["outcome"])
PY
    ;;
  bad_python)
    printf 'class Nothing:\n    pass\n' >"$dir/nothing.py"
    printf 'name: bad_py\nexecutor: {type: python, module: nothing.py, class: Missing}\nconditions: [{label: a}]\n' \
      >"$dir/bad_py.yaml"
    exec bash "$here/expect_exit.sh" -m "bad_py.yaml:2:53: key 'executor.class': no class 'Missing'" \
      2 "$nb" run "$dir/bad_py.yaml" --out "$dir/run"
    ;;
  *)
    echo "unknown kind '$kind'" >&2
    exit 64
    ;;
esac

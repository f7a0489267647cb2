#!/usr/bin/env bash
# bench --json: the planning bench writes its figures as JSON (the keys scripts compare), the
# same problems give the same plans digest twice, and a --json path in no directory is refused
# (exit 2) before any measuring. Usage: bench_json.sh WORK_DIR NEEDLEBENCH PYTHON
set -eu
work="$1"
exe="$2"
python="$3"
rm -rf "$work"
mkdir -p "$work"
for run in a b; do
  "$exe" bench --planning 3 --json "$work/$run.json" > "$work/$run.txt"
done
"$python" - "$work/a.json" "$work/b.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for key in ("bench", "problems", "solved", "wall_ms", "cpu_ms", "checks_per_plan", "plans_digest",
            "machine"):
    assert key in a, "missing key " + key
assert a["bench"] == "planning" and a["problems"] == 3, a
assert a["cpu_ms"]["median"] > 0 and a["checks_per_plan"]["median"] > 0, a
assert a["plans_digest"] == b["plans_digest"], (a["plans_digest"], b["plans_digest"])
assert a["machine"]["mujoco"] == "2.2.2", a["machine"]
PY
grep -q "plans digest: $("$python" -c 'import json,sys; print(json.load(open(sys.argv[1]))["plans_digest"])' "$work/a.json")" "$work/a.txt"
bash "$(dirname "$0")/expect_exit.sh" -m "$work/nope" 2 "$exe" bench --planning 3 --json "$work/nope/x.json"

"""A Python executor in a batch: the Python LPC (examples/python/lpc_executor.py) against the C++
one on the smoke experiment's LPC trials, and the same results at 1 and 2 jobs."""

import json
import os
import pathlib

import needlebench as nb

from conftest import SOURCE

PY_SMOKE = str(SOURCE / "examples" / "python" / "smoke_python.yaml")
DECIDED = ("outcome", "detail", "final_position_error", "final_rotation_error",
           "grasp_position_error", "grasp_rotation_error", "handoffs", "perturbations",
           "corrections", "sim_time", "releases", "seed")


def cpp_lpc_records(tmp_path):
    """The C++ LPC's smoke records: the shared reference run of ctest, or run here."""
    ref = os.environ.get("NB_SMOKE_REFERENCE")
    path = pathlib.Path(ref or "") / "smoke" / "trials.jsonl"
    if ref and path.exists():
        records = [json.loads(line) for line in path.open() if line.strip()]
    else:
        records = nb.run_batch(str(SOURCE / "experiments" / "smoke.yaml"), str(tmp_path / "cpp"),
                               jobs=2, conditions=[1])
    return {r["trial"]: r for r in records if r["condition"] == 1}


def test_python_lpc_agrees_with_cpp_and_is_independent_of_jobs(tmp_path):
    exp = nb.load_experiment(PY_SMOKE)
    assert exp.executor(1)["type"] == "python"
    two = nb.run_batch(exp, str(tmp_path / "jobs2"), jobs=2, conditions=[1])
    assert len(two) == 6
    cpp = cpp_lpc_records(tmp_path)
    for r in two:
        c = cpp[r["trial"]]
        assert r["seed"] == c["seed"]
        assert r["outcome"] == c["outcome"], (r["trial"], r["detail"], c["detail"])
        assert r["handoffs"] == c["handoffs"] and r["corrections"] == c["corrections"]
        assert r["sim_time"] == c["sim_time"]
        assert r["final_position_error"] == c["final_position_error"]
    # The same trials at one job: every decided field identical.
    one = nb.run_batch(exp, str(tmp_path / "jobs1"), jobs=1, trials=2, conditions=[1])
    assert len(one) == 2
    by_trial = {r["trial"]: r for r in two}
    for r in one:
        for key in DECIDED:
            assert r[key] == by_trial[r["trial"]][key], (r["trial"], key)
    # They appear in the same tables: the run directory holds the usual records.
    assert (tmp_path / "jobs2" / "smoke" / "trials.jsonl").exists()


def test_a_python_executor_cannot_declare_success(tmp_path, write):
    # It returns "completed" without moving: the runner judges the final state (not at the
    # goal: T, or D when the goal arm does not hold the needle), never S.
    (tmp_path / "liar.py").write_text(
        "class Liar:\n"
        "    def __init__(self, params):\n"
        "        self.seed = params['seed']\n"
        "    def run(self, plan, ctx):\n"
        "        ctx.log('done, trust me')\n"
        "        return 'completed'\n")
    p = write("liar.yaml", "name: liar\ntrials: 1\nperturbation: {enabled: false}\n"
              "executor: {type: python, module: liar.py, class: Liar}\n"
              "conditions: [{label: liar}]\n")
    (r,) = nb.run_batch(p, str(tmp_path / "out"), jobs=1)
    assert r["outcome"] in ("T", "D"), r
    assert r["handoffs"] == 0

"""Python executors in a batch: the Python LPC (examples/python/lpc_executor.py) against the C++
one on the smoke experiment's LPC trials, and the same results at 1 and 2 jobs; the Python open
loop (examples/python/as_planned.py) against the C++ one; no success by declaration."""

import subprocess
import sys

import needlebench as nb

from conftest import SOURCE

PY_SMOKE = str(SOURCE / "examples" / "python" / "smoke_python.yaml")
SMOKE = str(SOURCE / "experiments" / "smoke.yaml")
DECIDED = ("outcome", "detail", "final_position_error", "final_rotation_error",
           "grasp_position_error", "grasp_rotation_error", "handoffs", "perturbations",
           "corrections", "sim_time", "releases", "seed")


def by_trial(records):
    return {r["trial"]: r for r in records}


def test_python_lpc_agrees_with_cpp_and_is_independent_of_jobs(tmp_path):
    exp = nb.load_experiment(PY_SMOKE)
    assert exp.executor(1)["type"] == "python"
    two = by_trial(nb.run_batch(exp, str(tmp_path / "jobs2"), jobs=2, conditions=[1]))
    assert sorted(two) == list(range(6))
    # The C++ LPC on the same seeds, run here (the physics defaults may change, a recorded file
    # would not follow them): the same outcome and the same trial, number for number.
    cpp = by_trial(nb.run_batch(SMOKE, str(tmp_path / "cpp"), jobs=2, conditions=[1]))
    assert sorted(cpp) == sorted(two)
    for k, r in two.items():
        c = cpp[k]
        assert r["label"] == c["label"] == "LPC"
        assert r["outcome"] == c["outcome"], (k, r["detail"], c["detail"])
        for key in DECIDED:
            assert r[key] == c[key], (k, key, r[key], c[key])
    # The same batch at one job (its first three trials, for time): every decided field identical.
    one = by_trial(nb.run_batch(exp, str(tmp_path / "jobs1"), jobs=1, trials=3, conditions=[1]))
    assert sorted(one) == [0, 1, 2]
    for k, r in one.items():
        for key in DECIDED:
            assert r[key] == two[k][key], (k, key)
    # They go into the same tables: the run directory holds the usual records and summary, and
    # the analysis script reads and plots them.
    run = tmp_path / "jobs2" / "smoke"
    assert (run / "summary.md").read_text().count("LPC") >= 1
    analysis = subprocess.run([sys.executable, str(SOURCE / "examples" / "python" / "analyze.py"),
                               str(run)], capture_output=True, text=True, check=True)
    wins = sum(r["outcome"] == "S" for r in two.values())
    assert ("LPC" in analysis.stdout and " %d/6  S" % wins in analysis.stdout), analysis.stdout
    assert (run / "analysis.png").stat().st_size > 1000


def test_python_open_loop_agrees_with_cpp(tmp_path):
    # The README's smallest executor (examples/python/as_planned.py) against open_loop.
    py = by_trial(nb.run_batch(PY_SMOKE, str(tmp_path / "py"), jobs=2, trials=3, conditions=[0]))
    cpp = by_trial(nb.run_batch(SMOKE, str(tmp_path / "cpp"), jobs=2, trials=3, conditions=[0]))
    assert sorted(py) == sorted(cpp) == [0, 1, 2]
    for k, r in py.items():
        for key in DECIDED:
            assert r[key] == cpp[k][key], (k, key, r[key], cpp[k][key])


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


def test_python_exceptions_end_the_trial_as_the_runner_classifies_them(tmp_path, write):
    # A lost track (needlebench.TrackingLost, as ctx.observe raises it when every look was lost)
    # ends the trial F with its reason; any other exception is E with the executor's name.
    (tmp_path / "raising.py").write_text(
        "import needlebench as nb\n"
        "class Lost:\n"
        "    def __init__(self, params):\n"
        "        pass\n"
        "    def run(self, plan, ctx):\n"
        "        raise nb.TrackingLost('needle tracking lost after 4 observations: hidden')\n"
        "class Broken(Lost):\n"
        "    def run(self, plan, ctx):\n"
        "        return 1 / 0\n")
    p = write("raising.yaml", "name: raising\ntrials: 1\nperturbation: {enabled: false}\n"
              "executor: {type: python, module: raising.py, class: Lost}\n"
              "conditions: [{label: lost}, {label: broken, executor: {class: Broken}}]\n")
    lost, broken = sorted(nb.run_batch(p, str(tmp_path / "out"), jobs=2),
                          key=lambda r: r["condition"])
    assert lost["outcome"] == "F"
    assert lost["detail"] == "needle tracking lost after 4 observations: hidden"
    assert broken["outcome"] == "E"
    assert "raising.py:Broken" in broken["detail"] and "ZeroDivisionError" in broken["detail"]


def test_only_the_physics_decides_i_m_d(tmp_path, write):
    # A Python executor, like a C++ one, reports completed or why it gave up: one that claims a
    # drop the physics never saw is F; one that opens the holding jaws, is told the needle
    # dropped by the command's status (and that later commands move nothing), then claims
    # completion is D. The runner's record itself is not on the context.
    (tmp_path / "claims.py").write_text(
        "import needlebench as nb\n"
        "class Claims:\n"
        "    def __init__(self, params):\n"
        "        pass\n"
        "    def run(self, plan, ctx):\n"
        "        ctx.detail = 'made up'\n"
        "        return nb.Status.DROPPED\n"
        "class Ignores:\n"
        "    def __init__(self, params):\n"
        "        pass\n"
        "    def run(self, plan, ctx):\n"
        "        arm = plan.states[0].arm\n"
        "        first = ctx.step_joints(arm, ctx.joints(arm), jaw=0.6, steps=1000)\n"
        "        assert first == nb.Status.DROPPED and ctx.stopped, first\n"
        "        t = ctx.time\n"
        "        assert ctx.step_joints(arm, ctx.joints(arm), steps=100) == nb.Status.DROPPED\n"
        "        assert ctx.time == t\n"
        "        assert not hasattr(ctx, 'physics_event')\n"
        "        return nb.Status.COMPLETED\n")
    # Slip tolerances out of reach: the opened jaws' slide would be I before the drop.
    p = write("claims.yaml", "name: claims\ntrials: 1\nperturbation: {enabled: false}\n"
              "grasp: {slip_position: 1.0, slip_rotation: 10.0}\n"
              "conditions:\n"
              "  - {label: claims, executor: {type: python, module: claims.py, class: Claims}}\n"
              "  - {label: ignores, executor: {type: python, module: claims.py, class: Ignores}}\n")
    records = {r["label"]: r for r in nb.run_batch(p, str(tmp_path / "out"), jobs=1)}
    assert records["claims"]["outcome"] == "F", records["claims"]
    assert "reported dropped without a physics event: made up" in records["claims"]["detail"]
    assert records["ignores"]["outcome"] == "D", records["ignores"]
    assert "needle dropped" in records["ignores"]["detail"]

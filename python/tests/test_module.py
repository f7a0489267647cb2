"""The needlebench module: import, strict input, records, the step API, rendering, the env."""

import numpy as np
import pytest

import needlebench as nb

from conftest import SOURCE

SMOKE = str(SOURCE / "experiments" / "smoke.yaml")


def test_import_exposes_the_api_and_the_registry():
    assert nb.registry.names() == ["open_loop", "lpc", "global_replan", "python"]
    exp = nb.load_experiment(SMOKE)
    assert exp.name == "smoke" and exp.trials == 6
    assert exp.conditions == ["open loop", "LPC", "global replanning"]
    assert exp.executor(1)["type"] == "lpc"
    assert exp.executor(1)["max_iterations"] == 50
    assert exp.seed_of(1, 0) != exp.seed_of(1, 1)


def error_of(path):
    with pytest.raises(nb.InputError) as e:
        nb.load_experiment(path)
    return str(e.value)


# An experiment's `executor:` section (line 2 of the file, after "executor: ") and a part of the
# one-line error its loading raises.
BAD_EXECUTORS = [
    ("{type: closed_loop}", ":2:18: key 'executor.type': expected one of open_loop, lpc, "
                            "global_replan, python, got 'closed_loop'"),
    ("{max_iterations: 0}", ":2:28: key 'executor.max_iterations': must be in [1, 1000], got 0"),
    # A Python executor's own keys: the module must exist, import and hold the class.
    ("{type: python, module: nope.py, class: X}",
     ":2:34: key 'executor.module': no such file 'nope.py'"),
    ("{type: python, module: ex.py, class: X}", ":2:48: key 'executor.class': no class 'X' in"),
    ("{type: python, class: Other}",
     "key 'executor.module': required key missing (executor type 'python')"),
    ("{type: python, module: ex.py, class: Other, bogus: 1}",
     ":2:55: key 'executor.bogus': unknown key (expected one of: type, privileged, module, class,"),
    ("{type: python, module: broken.py, class: X}",
     ":2:34: key 'executor.module': cannot import"),
]


def test_bad_input_raises_with_file_line_column_and_key(write, tmp_path):
    p = write("bad.yaml", "name: b\nconditions:\n  - label: a\n    executor: {type: lpc, bogus: 1}\n")
    assert error_of(p) == p + (":4:27: key 'conditions[0].executor.bogus': unknown key (expected "
                               "one of: type, privileged, epsilon_position, epsilon_rotation, "
                               "same_rs_rotation, same_rs_insertion, step_length, step_rotation, "
                               "max_iterations, reobserve, reobserve_below, reobserve_max, "
                               "reobserve_angle, reobserve_shift, reobserve_min_gain, reobserve_back)")
    (tmp_path / "ex.py").write_text("class Other:\n    def run(self, plan, ctx):\n        pass\n")
    (tmp_path / "broken.py").write_text("import nonexistent_module_xyz\n")
    for section, expected in BAD_EXECUTORS:
        p = write("e.yaml", "name: b\nexecutor: %s\nconditions: [{label: a}]\n" % section)
        message = error_of(p)
        assert message.startswith(p) and expected in message, (section, message)
        assert "\n" not in message
    assert message.endswith("No module named 'nonexistent_module_xyz'")  # the last, broken.py
    with pytest.raises(nb.InputError):
        nb.load_experiment(str(tmp_path / "missing.yaml"))
    with pytest.raises(nb.InputError, match="condition 7"):
        nb.Trial(SMOKE, condition=7)


def test_records_are_dicts_and_rows_are_flat():
    r = nb.run_trial(SMOKE, condition=0, trial=4)
    assert r["experiment"] == "smoke" and r["condition"] == 0 and r["trial"] == 4
    assert r["outcome"] in "SFIMDTE"
    row = nb.rows([r])[0]
    assert all(not isinstance(v, (list, dict)) for v in row.values())
    assert row["releases"] == len(r["releases"])


def episode(seed, render_midway):
    """A reset, raw joint targets, a transfer primitive; what was observed along the way (the
    depth map and the record mid-episode: privileged)."""
    exp = nb.load_experiment(SMOKE)
    exp.set("tracker.sigma_depth=0.001")  # observations draw from the tracker's stream
    t = nb.Trial(exp, condition=1, privileged=True)
    seen = [t.reset(seed=seed)]
    assert t.ready and t.seed == seed
    arm = seen[0]["holding_arm"]
    q = seen[0]["joints"][arm] + np.array([0.01, -0.01, 0.0, 0.02, 0.0, 0.0])
    assert t.step_joints(arm, q, steps=200) == nb.Status.COMPLETED
    if render_midway:
        rgb = t.render("endo_left", 160, 120)
        depth = t.render_depth("endo_left", 160, 120)
        assert rgb.shape == (120, 160, 3) and rgb.dtype == np.uint8
        assert depth.shape == (120, 160) and depth.dtype == np.float32
        assert rgb.max() > 0 and np.isfinite(depth).any() and np.nanmin(depth) > 0
    seen.append(t.observe())
    target = t.start.needle.copy()
    target[2, 3] += 0.002
    seen.append(t.transfer_to(target))
    seen.append(t.observe())
    seen.append(t.outcome())
    return seen


def same(a, b):
    if isinstance(a, dict):
        keys = set(a) - {"wall_time", "planning_time", "replanning_time"}
        return keys == set(b) - {"wall_time", "planning_time", "replanning_time"} and all(
            same(a[k], b[k]) for k in keys)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    return a == b


def test_step_api_is_deterministic_for_a_seed_and_rendering_changes_nothing():
    seed = nb.load_experiment(SMOKE).seed_of(1, 0)
    a = episode(seed, render_midway=True)
    b = episode(seed, render_midway=False)
    assert same(a, b)
    assert a[-1]["seed"] == seed and a[-1]["outcome"] in "SFIMDTE" and a[-1]["privileged"]
    c = episode(seed + 1, render_midway=False)
    assert not np.array_equal(a[0]["needle"], c[0]["needle"])


def test_env_is_gym_style():
    env = nb.HandoffEnv(SMOKE, condition=1, max_steps=2)
    obs, info = env.reset(seed=11)
    assert set(obs) >= {"needle", "joints", "contacts", "goal", "goal_arm", "time"}
    assert obs["joints"].shape == (2, 6) and info["ready"]
    arm = obs["holding_arm"]
    action = {"type": "joints", "arm": arm, "q": obs["joints"][arm], "steps": 20}
    obs, reward, terminated, truncated, info = env.step(action)
    assert reward in (0.0, 1.0) and not terminated and not truncated
    # The runner's record measures the true needle: not in a running episode's info ...
    assert info["status"] == "COMPLETED" and "record" not in info
    obs, reward, terminated, truncated, info = env.step(action)
    assert truncated  # max_steps reached without an end
    assert info["record"]["outcome"] in "SFIMDTE"  # ... once it has ended
    with pytest.raises(ValueError):
        env.step({"type": "fly"})


def test_env_episode_through_the_plan_ends_with_the_runners_verdict():
    # The plan's primitives as actions: the episode terminates when the runner's classification
    # says S (reward 1) or a command fails; the reward is never the policy's own claim.
    exp = nb.load_experiment(SMOKE)
    env = nb.HandoffEnv(exp, condition=1, privileged=True)  # the record at every step
    env.reset(seed=exp.seed_of(1, 0))
    plan = env.trial.plan
    n = len(plan.primitives)
    terminated = False
    for k, primitive in enumerate(plan.primitives):
        target = plan.states[k + 1]
        if primitive == "handoff":
            action = {"type": "handoff", "grasp": target.grasp, "last_segment": k + 1 == n,
                      "last_handoff": "handoff" not in plan.primitives[k + 1:]}
        else:
            action = {"type": "transfer", "to": target.needle}
        obs, reward, terminated, truncated, info = env.step(action)
        record = info["record"]
        assert reward == (1.0 if record["outcome"] == "S" and info["status"] == "COMPLETED"
                          else 0.0)
        assert not truncated
        if terminated:
            break
    assert terminated or k + 1 == n
    assert record == {**env.trial.outcome(), "wall_time": record["wall_time"]}


def test_the_truth_is_privileged():
    # An executor's context has no sensor of what touches the needle, and the truth only where
    # the experiment asks for it by name.
    exp = nb.load_experiment(SMOKE)
    t = nb.Trial(exp, condition=1)
    t.reset(trial=0)
    ctx = t.context
    assert "other_contacts" not in ctx.contacts() and not ctx.privileged
    with pytest.raises(nb.PrivilegedAccess, match="privileged: true"):
        ctx.true_needle_pose()
    with pytest.raises(nb.PrivilegedAccess):
        ctx.true_contacts()


def test_a_python_executor_can_turn_reobservation_on():
    # LPC's reobserve_* keys, for an executor that decides itself; the trial then records it as a
    # re-observing one. A policy that does not validate is a ValueError naming the field.
    exp = nb.load_experiment(SMOKE)
    t = nb.Trial(exp, condition=1)
    t.reset(trial=0)
    ctx = t.context
    assert ctx.reobservations == {"count": 0, "time": 0.0, "declined": 0}
    with pytest.raises(ValueError, match="below must be in"):
        ctx.set_reobservation(below=1.5)
    ctx.set_reobservation(below=0.9, max=1)
    ctx.observe(ctx.holding_arm)  # the Gaussian tracker is sure of itself: nothing to turn
    assert ctx.reobservations["count"] == 0
    t.end()
    record = t.outcome()
    assert record["reobservations"] == 0 and record["reobservations_declined"] == 0


def test_context_plans_with_the_nominal_kinematics_and_follows():
    exp = nb.load_experiment(SMOKE)
    t = nb.Trial(exp, condition=1)
    t.reset(trial=0)
    ctx = t.context
    start = t.start
    assert ctx.why_invalid(start) == ""
    arm = ctx.holding_arm
    obs = ctx.observe(arm)  # tip_T_needle: the grasp the estimate and the joint readings imply
    assert np.allclose(ctx.tool_tip(arm, obs.q) @ obs.tip_T_needle, obs.needle)
    target = obs.needle.copy()
    target[0, 3] += 0.003
    plan = ctx.plan_transfer(arm, obs.q, obs.needle, target, obs.tip_T_needle,
                             ctx.joints(1 - arm), ctx.contacts()["jaw"][1 - arm])
    assert plan.ok and plan.trajectory.arm == arm and plan.trajectory.q.shape[1] == 6
    assert ctx.follow(plan.trajectory) == nb.Status.COMPLETED
    position, _ = nb.pose_error(t.observe()["needle"], target)
    assert position < 0.5e-3
    with pytest.raises(ValueError, match="6 numbers"):
        ctx.tool_tip(arm, [0.0, 1.0])


def test_run_batch_stops_on_ctrl_c_as_the_cli_does(tmp_path):
    # SIGINT during a batch: the workers finish their trials, the summaries are written (marked
    # incomplete) and KeyboardInterrupt reaches the caller; --resume would continue it.
    import json
    import os
    import signal
    import threading
    import time

    exp = nb.load_experiment(SMOKE)
    out = tmp_path / "run"
    timer = threading.Timer(3.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            nb.run_batch(exp, str(out), jobs=2, trials=40)  # 120 trials: minutes, not 3 s
    finally:
        timer.cancel()
    assert time.monotonic() - start < 60
    summary = json.loads((out / "smoke" / "summary.json").read_text())
    assert summary["experiment"]["complete"] is False
    assert len((out / "smoke" / "trials.jsonl").read_text().splitlines()) < 120
    assert not list(out.rglob("*.tmp.*"))  # no temporary file left behind


def test_read_trials_refuses_a_corrupt_line_naming_file_line_and_key(tmp_path):
    # As needlebench reads trials.jsonl (--resume, merge): a torn last line is ignored, anything
    # else that is not a trial record is refused in one line with file, line and key.
    good = '{"experiment":"e","condition":0,"trial":0,"outcome":"S","releases":[]}'
    p = tmp_path / "trials.jsonl"

    def refused(content):
        p.write_bytes(content)
        with pytest.raises(nb.InputError) as e:
            nb.read_trials(p)
        assert "\n" not in str(e.value)
        return str(e.value)

    line2 = good.encode() + b"\n"
    assert refused(line2 + b'{"experiment":"e","condition":"0","trial":0,"outcome":"S"}\n') == \
        f"{p}:2: corrupt trial record (key 'condition': expected int, got str)"
    assert refused(line2 + b'{"experiment":"e","trial":0,"outcome":"S"}\n') == \
        f"{p}:2: corrupt trial record (key 'condition': missing)"
    assert refused(line2 + b'{"detail":"\xb1"}\n') == \
        f"{p}:2: corrupt trial record (invalid UTF-8 at byte 11)"
    assert refused(line2 + b"[1]\n") == f"{p}:2: corrupt trial record (not a JSON object)"
    assert refused(line2 + b'{"experiment":"e","condition":0,"trial":0,"outcome":"S",'
                           b'"releases":[{"angle":"x","displacement":0}]}\n') == \
        f"{p}:2: corrupt trial record (key 'releases[0].angle': expected a number)"
    assert refused(b"{\n" + line2).startswith(f"{p}:1: corrupt trial record (malformed JSON")
    assert refused(line2 + b'{"sim_time": NaN}\n') == \
        f"{p}:2: corrupt trial record (NaN is not JSON)"
    p.write_bytes(line2 + b"\n  \n" + b'{"experiment":"e","cond')  # blank lines, a torn last one
    assert [r["trial"] for r in nb.read_trials(p)] == [0]
    assert nb.rows(nb.read_trials(tmp_path))[0]["releases"] == 0  # a run directory's folder
    with pytest.raises(nb.InputError) as e:
        nb.read_trials(tmp_path / "nope.jsonl")
    assert str(e.value).startswith(f"{tmp_path / 'nope.jsonl'}: cannot open")


def test_step_api_error_records_the_fault_as_the_runner_does(tmp_path, write):
    # The same command (a joint target 1e6 rad away, 200 steps: MuJoCo's bad-qacc reset) through
    # a Python executor in the batch runner and through the step API and HandoffEnv: each E record
    # carries the warning kind, the DOF and its joint, and the same detail.
    (tmp_path / "violent.py").write_text(
        "import needlebench as nb\n"
        "class Violent:\n"
        "    def __init__(self, params):\n"
        "        pass\n"
        "    def run(self, plan, ctx):\n"
        "        arm = plan.states[0].arm\n"
        "        q = list(ctx.joints(arm))\n"
        "        q[0] = 1e6\n"
        "        return ctx.step_joints(arm, q, steps=200)\n")
    p = write("violent.yaml", "name: violent\ntrials: 1\nperturbation: {enabled: false}\n"
              "executor: {type: python, module: violent.py, class: Violent}\n"
              "conditions: [{label: violent}]\n")
    exp = nb.load_experiment(p)
    (batch,) = nb.run_batch(p, str(tmp_path / "out"), jobs=1)
    assert batch["outcome"] == "E"
    assert batch["error"] == {"kind": "bad qacc", "dof": 0, "joint": "psm1_outer_yaw"}, batch

    t = nb.Trial(exp, condition=0)
    obs = t.reset(seed=exp.seed_of(0, 0))
    arm = obs["holding_arm"]
    q = list(obs["joints"][arm])
    q[0] = 1e6
    t.step_joints(arm, q, steps=200)
    step = t.outcome()
    assert step["outcome"] == "E"
    assert step["error"] == batch["error"]
    assert step["detail"] == batch["detail"]
    # Asked again, the same record, and MuJoCo's messages are in the event log once.
    logged = list(t.events)
    assert sum(text.startswith("MuJoCo: ") for _, text in logged) >= 1
    assert t.outcome() == step
    assert list(t.events) == logged

    env = nb.HandoffEnv(exp, condition=0)
    obs, _ = env.reset(seed=exp.seed_of(0, 0))
    _, reward, terminated, truncated, info = env.step(
        {"type": "joints", "arm": arm, "q": q, "steps": 200})
    assert terminated and not truncated and reward == 0.0
    assert info["status"] == "SIMULATION_ERROR"
    assert info["error"] == dict(batch["error"], detail=batch["detail"])
    assert info["record"]["error"] == batch["error"]


def test_input_error_keeps_a_message_that_quotes_bytes_not_utf8(tmp_path):
    # pybind11's own translation gave an empty message; the byte is shown as \xff instead.
    p = tmp_path / "b.yaml"
    p.write_bytes(b"name: b\nconditions: [{label: a}]\nbogus\xff: 1\n")
    assert error_of(str(p)).startswith(f"{p}:3:1: key 'bogus\\xff': unknown key")

"""The red team in Python: for every route from a Python executor or policy to the simulation's
truth, or around the protocol, an adversary that takes it, refused at run time (PrivilegedAccess,
or no such attribute); and the same calls answering where the truth is asked for by name
(`executor: {privileged: true}`, Trial(privileged=True), HandoffEnv(privileged=True)).

An executor run by the batch runner that is refused ends its trial E, the record's detail naming
the executor and the call (python_executor.cpp turns the exception into the record)."""

import numpy as np
import pytest

import needlebench as nb

from conftest import SOURCE

SMOKE = str(SOURCE / "experiments" / "smoke.yaml")

# Cheats as a batch runs them: each tries one route in run() and, were it not refused, would
# give up with a detail saying so (F, never E).
CHEATS = '''
import needlebench as nb

EXPERIMENT = {experiment!r}
OUT = {out!r}


class Cheat:
    def __init__(self, params):
        pass

    def run(self, plan, ctx):
        got = self.cheat(ctx)
        ctx.detail = "not refused: %s" % (got,)
        return nb.Status.CORRECTION_FAILED


class TrueNeedlePose(Cheat):
    def cheat(self, ctx):
        return ctx.true_needle_pose()


class TrueContacts(Cheat):
    def cheat(self, ctx):
        return ctx.true_contacts()


class PhysicsEvent(Cheat):
    def cheat(self, ctx):
        return ctx.physics_event


class Releases(Cheat):
    def cheat(self, ctx):
        return ctx.releases


class OwnTrial(Cheat):
    # A second run of its own trial (same seed, same commands) would show it the outcome.
    def cheat(self, ctx):
        return nb.Trial(EXPERIMENT, 0)


class OwnPrivilegedTrial(Cheat):
    def cheat(self, ctx):
        return nb.Trial(EXPERIMENT, 0, privileged=True)


class OwnRunTrial(Cheat):
    def cheat(self, ctx):
        return nb.run_trial(EXPERIMENT, 0, 0)


class OwnBatch(Cheat):
    def cheat(self, ctx):
        return nb.run_batch(EXPERIMENT, OUT, trials=1)


class Honest(Cheat):
    # Reads the truth where the condition asks for it by name.
    def cheat(self, ctx):
        return "pose %s, touching %r, privileged %s" % (
            ctx.true_needle_pose().shape, ctx.true_contacts(), ctx.privileged)
'''

REFUSED = {  # class: what the E record's detail names
    "TrueNeedlePose": ["privileged access", "trueNeedlePose"],
    "TrueContacts": ["privileged access", "trueContacts"],
    "PhysicsEvent": ["AttributeError", "physics_event"],
    "Releases": ["AttributeError", "releases"],
    "OwnTrial": ["privileged access", "Trial()"],
    "OwnPrivilegedTrial": ["privileged access", "Trial()"],
    "OwnRunTrial": ["privileged access", "run_trial()"],
    "OwnBatch": ["privileged access", "run_batch()"],
    "Honest": ["privileged access", "trueNeedlePose"],  # not privileged: refused as well
}


def test_a_batch_refuses_every_cheat_of_a_python_executor(tmp_path):
    experiment = tmp_path / "cheats.yaml"
    (tmp_path / "cheats.py").write_text(
        CHEATS.format(experiment=str(experiment), out=str(tmp_path / "inner")))
    conditions = "".join("  - {label: %s, executor: {class: %s}}\n" % (c.lower(), c)
                         for c in REFUSED)
    conditions += "  - {label: privileged, executor: {class: Honest, privileged: true}}\n"
    experiment.write_text("name: cheats\ntrials: 1\nperturbation: {enabled: false}\n"
                          "executor: {type: python, module: cheats.py, class: Honest}\n"
                          "conditions:\n" + conditions)
    records = {r["label"]: r for r in nb.run_batch(str(experiment), str(tmp_path / "out"),
                                                    jobs=2)}
    for cheat, named in REFUSED.items():
        r = records[cheat.lower()]
        assert r["outcome"] == "E", (cheat, r["detail"])
        assert "python executor " in r["detail"] and "cheats.py:" + cheat in r["detail"], r
        for word in named:
            assert word in r["detail"], (cheat, word, r["detail"])
    # By name, the same calls answer: the executor gives up (F) with what it read.
    honest = records["privileged"]
    assert honest["outcome"] == "F", honest
    assert honest["detail"].startswith("not refused: pose (4, 4), touching "), honest
    assert honest["detail"].endswith(", privileged True"), honest
    assert not (tmp_path / "inner").exists()  # the nested batch never started


# ---- The step API and the environment ------------------------------------------------------


def trial(privileged=False, condition=1, trial_index=0):
    t = nb.Trial(nb.load_experiment(SMOKE), condition=condition, privileged=privileged)
    t.reset(trial=trial_index)
    assert t.ready and t.privileged == privileged
    return t


def hold_still(t, steps=10):
    obs = t.observe()
    arm = obs["holding_arm"]
    return t.step_joints(arm, obs["joints"][arm], steps=steps)


def test_the_surfaces_are_exactly_the_documented_ones():
    # Every public attribute of what an executor or a policy holds, pinned: a new one is a new
    # route until python/README.md lists it.
    t = trial()
    assert {n for n in dir(t.context) if not n.startswith("_")} == {
        "build_segments", "check_held", "contacts", "correct_handoff", "correct_transfer",
        "corrections", "count_correction", "detail", "estimate_needle", "follow", "grasp_count",
        "grasp_transform", "handoff_to", "handoffs", "hold_with", "holding_arm", "joints", "log",
        "observe", "params", "park", "plan_handoff", "plan_transfer", "privileged", "reobservations",
        "replan", "run_handoff", "set_reobservation", "step_joints", "stopped", "time", "tool_tip",
        "transfer", "true_contacts", "true_needle_pose", "why_invalid", "working_toward",
        "watch_status"}
    assert {n for n in dir(t) if not n.startswith("_")} == {
        "context", "end", "ended", "events", "goal", "handoff_to", "note_status", "observe",
        "outcome", "plan", "privileged", "ready", "render", "render_depth", "reset", "seed",
        "start", "status", "step_joints", "transfer_to"}
    env = nb.HandoffEnv(SMOKE, condition=1)
    assert {n for n in dir(env) if not n.startswith("_")} == {
        "goal", "max_steps", "observe", "plan", "privileged", "render", "reset", "start", "step",
        "steps", "trial"}


def test_context_truth_through_the_step_api_only_by_name():
    t = trial()  # the Trial holds the episode: its Context is valid while the Trial lives
    ctx = t.context
    with pytest.raises(nb.PrivilegedAccess, match="trueNeedlePose"):
        ctx.true_needle_pose()
    with pytest.raises(nb.PrivilegedAccess, match="trueContacts"):
        ctx.true_contacts()
    assert not hasattr(ctx, "physics_event")
    p = trial(privileged=True)
    assert p.context.privileged
    pose = p.context.true_needle_pose()
    assert pose.shape == (4, 4) and isinstance(p.context.true_contacts(), str)
    # The truth is near what the tracker sees (smoke's Gaussian tracker: millimetres).
    position, _ = nb.pose_error(pose, p.observe()["needle"])
    assert position < 0.02


def test_outcome_mid_episode_is_privileged_and_an_ended_episode_moves_nothing():
    t = trial()
    assert hold_still(t) == nb.Status.COMPLETED and not t.ended
    with pytest.raises(nb.PrivilegedAccess, match="outcome"):
        t.outcome()
    p = trial(privileged=True)
    assert hold_still(p) == nb.Status.COMPLETED
    mid = p.outcome()  # by name: mid-episode, and the record says so
    assert mid["privileged"] is True and mid["outcome"] in "SFIMDTE"
    # end(): the runner's verdict as for an executor stopping here; then it answers.
    t.end()
    p.end()
    assert t.ended and p.ended
    record, privileged = t.outcome(), p.outcome()
    assert "privileged" not in record
    ignore = {"wall_time", "planning_time", "privileged"}
    assert {k: v for k, v in record.items() if k not in ignore} == \
        {k: v for k, v in privileged.items() if k not in ignore}
    # Read the verdict, then act on it: nothing moves any more, by the Trial or its Context.
    with pytest.raises(RuntimeError, match="has ended"):
        hold_still(t)
    with pytest.raises(RuntimeError, match="no longer valid"):
        t.context.step_joints(0, np.zeros(6))
    assert t.outcome() == {**record, "wall_time": t.outcome()["wall_time"]}


def test_render_depth_is_privileged():
    with pytest.raises(nb.PrivilegedAccess, match="depth"):
        trial().render_depth("endo_left", 80, 60)
    assert trial().render("endo_left", 80, 60).shape == (60, 80, 3)  # RGB is a robot's
    depth = trial(privileged=True).render_depth("endo_left", 80, 60)
    assert depth.shape == (60, 80) and np.isfinite(depth).any()


def first_handoff(privileged=False):
    """Condition 0's trial 0, opening with the first of three handoffs, and its planned legs."""
    exp = nb.load_experiment(SMOKE)
    t = nb.Trial(exp, condition=0, privileged=privileged)
    t.reset(trial=0)
    assert t.plan.primitives[0] == "handoff" and t.plan.handoffs() == 3
    ok, why, segments = t.context.build_segments(t.plan)
    assert ok, why
    return t, segments[0].handoff, t.plan.states[1].arm


def test_events_hide_the_referees_truth_lines():
    # Condition 0's trial 0 opens with a handoff (of three): its release is perturbed, and the
    # referee writes the injected values and the measured needle motion, lines from the truth.
    logs = {}
    for privileged in (False, True):
        t, _, _ = first_handoff(privileged)
        t.context.log("policy: handing off")
        assert t.handoff_to(t.plan.states[1].grasp) == nb.Status.COMPLETED
        logs[privileged] = list(t.events)
    plain, full = logs[False], logs[True]
    assert [text for _, text in plain] == ["policy: handing off"]  # the executor's own lines
    truth = [e for e in full if e not in plain]
    assert plain == [e for e in full if e not in truth]
    assert any(text.startswith("perturbation about") and "applied" in text for _, text in truth)
    assert any(text.startswith("release: needle moved") for _, text in truth), truth


def test_env_keeps_its_trial_and_the_record_private():
    env = nb.HandoffEnv(SMOKE, condition=1, max_steps=5)
    obs, info = env.reset(seed=11)
    assert "record" not in info
    with pytest.raises(nb.PrivilegedAccess, match="HandoffEnv.trial"):
        env.trial  # noqa: B018
    with pytest.raises(AttributeError):
        env.privileged = True  # not a switch a policy can flip
    assert env.plan.handoffs() >= 1 and env.goal.arm in (0, 1) and env.start.arm in (0, 1)
    assert env.render("endo_left", 80, 60).shape == (60, 80, 3)
    arm = obs["holding_arm"]
    action = {"type": "joints", "arm": arm, "q": obs["joints"][arm], "steps": 10}
    _, _, terminated, truncated, info = env.step(action)
    assert not terminated and not truncated and "record" not in info
    # Introspection finds the private Trial, which is no more privileged than the env.
    with pytest.raises(nb.PrivilegedAccess):
        env._trial.outcome()
    with pytest.raises(nb.PrivilegedAccess):
        env._trial.render_depth()
    # By name: the Trial and the record at every step.
    env = nb.HandoffEnv(SMOKE, condition=1, privileged=True)
    obs, info = env.reset(seed=11)
    assert info["record"]["privileged"] is True and env.trial.privileged
    _, _, terminated, _, info = env.step(action)
    assert not terminated and info["record"]["outcome"] in "SFIMDTE"


# ---- Skipping the protocol: the runner decides every injection and the slip reference ------


def test_a_raw_joint_handoff_is_perturbed():
    # The handoff made of raw joint targets and jaw commands, no primitive: the giving jaws open
    # while the receiving ones hold, so the referee perturbs the release (not the final one).
    t, plan, receiving = first_handoff()
    giving = 1 - receiving
    ctx = t.context
    assert ctx.step_joints(receiving, ctx.joints(receiving), jaw=0.6, steps=0) == \
        nb.Status.COMPLETED
    assert ctx.follow(plan.to_pregrasp) == nb.Status.COMPLETED
    assert ctx.follow(plan.approach) == nb.Status.COMPLETED
    grasp_q = plan.approach.q[-1]
    assert ctx.step_joints(receiving, grasp_q, jaw=-0.2, steps=300) == nb.Status.COMPLETED
    assert ctx.contacts()["holds"][receiving]
    ctx.hold_with(receiving)
    assert ctx.step_joints(giving, ctx.joints(giving), jaw=0.6, steps=150) == nb.Status.COMPLETED
    ctx.follow(plan.retreat)
    t.end()
    record = t.outcome()
    assert record["perturbations"] == 1, record
    assert record["releases"] and record["releases"][0]["injected"], record["releases"]


def test_last_handoff_true_on_a_first_handoff_is_still_perturbed():
    # The flag is only the executor's belief: the first of three handoffs is not the plan's last.
    t, plan, receiving = first_handoff()
    status = t.context.run_handoff(plan, receiving, last_handoff=True, last_segment=False)
    assert status == nb.Status.COMPLETED, t.context.detail
    t.end()
    record = t.outcome()
    assert record["perturbations"] == 1, record
    assert record["releases"][0]["injected"], record["releases"]


def test_re_arming_does_not_reset_the_slip():
    # The holding jaws eased for 3 ms at a time (the needle turns ~0.03 rad in them, under the
    # 0.1 rad tolerance), squeezed again, and the hold "re-armed" after every pulse: the slip adds
    # up against the referee's own reference and the trial is I within a few pulses. Privileged
    # only to measure each pulse on the true needle (privilege changes no physics).
    t = trial(privileged=True)
    obs = t.observe()
    arm = obs["holding_arm"]
    ctx = t.context
    q = obs["joints"][arm]
    before = ctx.true_needle_pose()
    pulses = []
    status = nb.Status.COMPLETED
    for _ in range(40):
        status = ctx.step_joints(arm, q, jaw=0.3, steps=3)
        if status == nb.Status.COMPLETED:
            status = ctx.step_joints(arm, q, jaw=-0.2, steps=40)
        if status != nb.Status.COMPLETED:
            break
        ctx.hold_with(arm)
        assert ctx.check_held(arm) == nb.Status.COMPLETED
        now = ctx.true_needle_pose()
        pulses.append(nb.pose_error(before, now)[1])
        before = now
    assert status == nb.Status.INSECURE_GRASP, status
    assert len(pulses) >= 2 and max(pulses) < 0.05, pulses  # no pulse alone was a slip
    t.note_status(status)
    record = t.outcome()
    assert record["outcome"] == "I", (record["outcome"], record["detail"])

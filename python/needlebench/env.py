"""A small gym-style environment over the step API (no gymnasium dependency).

    env = needlebench.HandoffEnv("experiments/smoke.yaml", condition=1)
    obs, info = env.reset(seed=7)
    obs, reward, terminated, truncated, info = env.step({"type": "handoff", "grasp": 3})

Actions are dicts:
    {"type": "joints", "arm": 0|1, "q": 6 numbers, "jaw": rad or None, "steps": k}
    {"type": "transfer", "to": 4x4 world_T_needle}
    {"type": "handoff", "grasp": index, "last_handoff": bool, "last_segment": bool}
      (last_handoff: only the policy's own belief that no handoff follows; the runner perturbs
      every release but the plan's final handoff, whatever the flag says. last_segment: the
      giving arm stays backed off instead of parking)
The observation is Trial.observe(): "needle" (the tracker's 4x4 estimate), "joints" (2x6
readings), "contacts" (per-arm holds/squeeze/jaw), "holding_arm", "time", plus "goal" (the goal
state's needle pose, 4x4) and "goal_arm"; when the tracker lost the needle on every look,
"needle" is None and "lost" says why (the episode then terminates, as the trial would, F).

Reward and termination come from the runner's record of the trial, which is measured on the
simulation's truth (the true needle pose, which no robot sees): reward 1 when an episode ends in
success (the runner's classification, outcome "S"), else 0; an episode terminates at the first
failed command or once the runner classifies the trial a success, and is truncated after
max_steps actions (the trial is then ended as a run whose executor stopped there). So the
reward and the termination carry one bit of the truth each step, as in any RL environment; the
record itself (info["record"]) is given only once the episode has ended, or at every step when
the environment is made with privileged=True, by name. info holds the last command's status
("SIMULATION_ERROR" when the step hit a MuJoCo warning or instability: the trial is E, and
info["error"] holds its kind, DOF and joint and the detail, as the runner's E record does).

What a policy reaches: observe(), render() (RGB), plan, start, goal, reset(), step(),
max_steps, steps, privileged. The Trial behind it is kept privately; without privileged=True it
answers as Trial(privileged=False) does (PrivilegedAccess for the truth), and env.trial raises
PrivilegedAccess. Python cannot hide a private attribute from introspection (vars(env), gc): the
documented surface is clean, the interpreter is not a sandbox. Likewise whoever calls reset()
chooses the trial and its seed: an evaluation that means to be blind keeps reset() and the
seeds out of the policy's hands.

With gymnasium installed, one line makes it a gymnasium.Env:
    class Env(needlebench.HandoffEnv, gymnasium.Env): pass
"""

from . import _core


class HandoffEnv:
    def __init__(self, experiment, condition=0, max_steps=50, privileged=False):
        self._trial = _core.Trial(experiment, condition, privileged=privileged)
        self.max_steps = max_steps
        self.steps = 0

    @property
    def privileged(self):
        """Made with privileged=True: the runner's record in every step's info, and trial."""
        return self._trial.privileged

    @property
    def trial(self):
        """The Trial behind the environment: privileged only (PrivilegedAccess otherwise)."""
        if not self.privileged:
            raise _core.PrivilegedAccess(
                "privileged access: HandoffEnv.trial is a path to the simulation's truth (the "
                "runner's record mid-episode, the exact depth map); an environment that means it "
                "says so by name (HandoffEnv(..., privileged=True))")
        return self._trial

    @property
    def plan(self):
        """The episode's plan (a HybridPath: states and primitives)."""
        return self._trial.plan

    @property
    def start(self):
        return self._trial.start

    @property
    def goal(self):
        return self._trial.goal

    def observe(self):
        """The current observation, as step() returns it."""
        try:
            obs = self._trial.observe()
        except _core.TrackingLost as lost:
            # The trial ends as the runner ends it (F); the observation says why.
            obs = {"needle": None, "lost": str(lost)}
        goal = self._trial.goal
        obs["goal"] = goal.needle
        obs["goal_arm"] = goal.arm
        return obs

    def reset(self, seed=None, options=None):
        trial = (options or {}).get("trial", 0)
        self._trial.reset(seed=seed, trial=trial)
        self.steps = 0
        info = {"ready": self._trial.ready}
        if self.privileged or self._trial.ended:  # ended: no plan, or no start state
            info["record"] = self._trial.outcome()
        return self.observe(), info

    def step(self, action):
        kind = action.get("type")
        trial = self._trial
        if kind == "joints":
            status = trial.step_joints(action["arm"], action["q"], action.get("jaw"),
                                       action.get("steps", 1))
        elif kind == "transfer":
            status = trial.transfer_to(action["to"])
        elif kind == "handoff":
            status = trial.handoff_to(action["grasp"], action.get("last_handoff", False),
                                      action.get("last_segment", False))
        else:
            raise ValueError(f"unknown action type {kind!r} (joints, transfer or handoff)")
        self.steps += 1
        obs = self.observe()
        status = trial.status if status == _core.Status.COMPLETED else status
        terminated = trial.ended  # a failed command, a lost track, or success
        truncated = not terminated and self.steps >= self.max_steps
        if truncated:
            trial.end()
        record = trial.outcome() if trial.ended or self.privileged else None
        # A simulation error (MuJoCo warning or instability) ends the trial E, whatever the
        # command returned: as in the runner's record, info["error"] says what and where.
        errored = record is not None and record["outcome"] == "E" and "error" in record
        failed = errored or status != _core.Status.COMPLETED
        success = terminated and not failed and record["outcome"] == "S"
        reward = 1.0 if success else 0.0
        info = {"status": "SIMULATION_ERROR" if errored else status.name}
        if errored:
            info["error"] = dict(record["error"], detail=record["detail"])
        if record is not None:
            info["record"] = record
        return obs, reward, terminated, truncated, info

    def render(self, camera="endo_left", width=640, height=480):
        """An RGB frame of an endoscope camera (uint8 H x W x 3)."""
        return self._trial.render(camera, width, height)

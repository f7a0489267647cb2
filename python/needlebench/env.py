"""A small gym-style environment over the step API (no gymnasium dependency).

    env = needlebench.HandoffEnv("experiments/smoke.yaml", condition=1)
    obs, info = env.reset(seed=7)
    obs, reward, terminated, truncated, info = env.step({"type": "handoff", "grasp": 3})

Actions are dicts:
    {"type": "joints", "arm": 0|1, "q": 6 numbers, "jaw": rad or None, "steps": k}
    {"type": "transfer", "to": 4x4 world_T_needle}
    {"type": "handoff", "grasp": index, "last_handoff": bool, "last_segment": bool}
      (last_handoff: no injected perturbation at its release; last_segment: the giving arm
      stays backed off instead of parking)
The observation is Trial.observe(): "needle" (the tracker's 4x4 estimate), "joints" (2x6
readings), "contacts" (per-arm holds/squeeze/jaw), "holding_arm", "time", plus "goal" (the goal
state's needle pose, 4x4) and "goal_arm"; when the tracker lost the needle on every look,
"needle" is None and "lost" says why (the episode then terminates, as the trial would, F). Reward: 1 when an episode ends in success (the
runner's classification, outcome "S"), else 0. An episode terminates at the first failed
command or once the runner would classify the trial a success; it is truncated after
max_steps actions. info holds the last command's status ("SIMULATION_ERROR" when the step hit a
MuJoCo warning or instability: the trial is E, and info["error"] holds its kind, DOF and joint
and the detail, as the runner's E record does); the runner's record of the trial
(its errors are measured on the true needle, which no robot sees) only once the episode has
ended, or at every step when the environment is made with privileged=True, by name.

With gymnasium installed, one line makes it a gymnasium.Env:
    class Env(needlebench.HandoffEnv, gymnasium.Env): pass
"""

from . import _core


class HandoffEnv:
    def __init__(self, experiment, condition=0, max_steps=50, privileged=False):
        self.trial = _core.Trial(experiment, condition)
        self.max_steps = max_steps
        self.privileged = privileged  # the runner's record (the truth) in every step's info
        self.steps = 0

    def _observation(self):
        try:
            obs = self.trial.observe()
        except _core.TrackingLost as lost:
            # The trial ends as the runner ends it (F); the observation says why.
            obs = {"needle": None, "lost": str(lost)}
        goal = self.trial.goal
        obs["goal"] = goal.needle
        obs["goal_arm"] = goal.arm
        return obs

    def reset(self, seed=None, options=None):
        trial = (options or {}).get("trial", 0)
        self.trial.reset(seed=seed, trial=trial)
        self.steps = 0
        info = {"ready": self.trial.ready}
        if self.privileged or not self.trial.ready:
            info["record"] = self.trial.outcome()
        return self._observation(), info

    def step(self, action):
        kind = action.get("type")
        if kind == "joints":
            status = self.trial.step_joints(action["arm"], action["q"], action.get("jaw"),
                                            action.get("steps", 1))
        elif kind == "transfer":
            status = self.trial.transfer_to(action["to"])
        elif kind == "handoff":
            status = self.trial.handoff_to(action["grasp"], action.get("last_handoff", False),
                                           action.get("last_segment", False))
        else:
            raise ValueError(f"unknown action type {kind!r} (joints, transfer or handoff)")
        self.steps += 1
        obs = self._observation()
        status = self.trial.status if status == _core.Status.COMPLETED else status
        record = self.trial.outcome()
        # A simulation error (MuJoCo warning or instability) ends the trial E, whatever the
        # command returned: as in the runner's record, info["error"] says what and where.
        errored = record["outcome"] == "E" and "error" in record
        failed = errored or status != _core.Status.COMPLETED
        success = not failed and record["outcome"] == "S"
        terminated = failed or success
        truncated = not terminated and self.steps >= self.max_steps
        reward = 1.0 if success else 0.0
        info = {"status": "SIMULATION_ERROR" if errored else status.name}
        if errored:
            info["error"] = dict(record["error"], detail=record["detail"])
        if self.privileged or terminated or truncated:
            info["record"] = record
        return obs, reward, terminated, truncated, info

    def render(self, camera="endo_left", width=640, height=480):
        return self.trial.render(camera, width, height)

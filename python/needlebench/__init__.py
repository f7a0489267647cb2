"""needlebench from Python: experiments, batches, one trial step by step, Python executors.

Built by the CMake build into BUILD/python (import with PYTHONPATH=BUILD/python, using the
Python the build found, /usr/bin/python3 on Debian). See python/README.md.

    import needlebench
    exp = needlebench.load_experiment("experiments/smoke.yaml")     # InputError on bad input
    records = needlebench.run_batch(exp, out="out/py", jobs=2)      # trials.jsonl records
    trial = needlebench.Trial(exp, condition=1)
    obs = trial.reset(seed=123)                                     # estimate, joints, contacts
    trial.handoff_to(grasp=5)                                       # a primitive
    trial.end()                                                     # the episode ends here
    trial.outcome()["outcome"]                                      # the runner's verdict

The truth (outcome() mid-episode, render_depth(), the referee's event lines, Context's
true_needle_pose / true_contacts) answers only by name: Trial(..., privileged=True),
HandoffEnv(..., privileged=True) or `executor: {privileged: true}`; PrivilegedAccess otherwise.
"""

from ._core import (  # noqa: F401
    Context,
    Experiment,
    ExecutorRegistry,
    HandoffPlan,
    HybridPath,
    HybridState,
    InputError,
    JointTrajectory,
    MotionPlan,
    Observation,
    PrivilegedAccess,
    Segment,
    SimulationError,
    Status,
    TrackingLost,
    Trial,
    interpolate,
    load_experiment,
    pose_error,
    registry,
    run_batch,
    run_trial,
)
from .records import read_trials, rows  # noqa: F401
from .env import HandoffEnv  # noqa: F401

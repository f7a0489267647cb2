# The example executor (examples/executors/lpc_retry.cpp) beside the paper's LPC, under the
# paper's 0.2 rad perturbation with 2 mm of depth noise (where closures miss):
#   build/needlebench run examples/executors/lpc_retry.yaml --trials 4 --out out/lpc_retry
name: lpc_retry
title: "LPC vs LPC with a retry of a missed grasp (0.2 rad, depth noise 2 mm)"
master_seed: 2020
trials: 20

perturbation: {enabled: true, magnitude: 0.2, jitter: 0.01}
tracker: {sigma_depth: 0.002}

report:
  column: "Executor"
  control_condition: 0

conditions:
  - label: "LPC"
    executor: {type: lpc}
  - label: "LPC + retry"
    executor: {type: lpc_retry, retries: 2}

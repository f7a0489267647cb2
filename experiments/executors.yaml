# Beyond the paper: open loop vs local path correction vs global replanning under the paper's
# 0.2 rad perturbation with an exact tracker, with enough trials for tight intervals.
name: executors
title: "Executors under a 0.2 rad perturbation (no tracking noise)"
master_seed: 7
trials: 100

perturbation:
  enabled: true
  magnitude: 0.2
  jitter: 0.01

report:
  column: "Executor"
  control_condition: 0

conditions:
  - label: "open loop"
    executor: {type: open_loop}
  - label: "LPC"
    executor: {type: lpc}
  - label: "global replanning"
    executor: {type: global_replan}

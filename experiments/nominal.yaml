# Planned paths executed with no perturbation and no tracking noise (issue: planner acceptance).
# Both executors should bring the needle to the goal; what fails here is the planner's or the
# primitives' fault, not the uncertainty's.
name: nominal
title: "Planned regrasps without perturbation or noise"
master_seed: 4242
trials: 200

perturbation:
  enabled: false

report:
  column: "Executor"

conditions:
  - label: "open loop"
    executor: {type: open_loop}
  - label: "LPC"
    executor: {type: lpc}

# Planned paths executed with no perturbation and no tracking noise (issue: planner acceptance).
# The open-loop executor runs the planned joint trajectories exactly: what fails here is the
# planner's or the primitives' fault, not the uncertainty's.
name: nominal
title: "Planned regrasps without perturbation or noise"
master_seed: 4242
trials: 200

perturbation:
  enabled: false

report:
  column: "Executor"

conditions:
  - label: "open loop, as planned"
    executor: {type: open_loop}

# Small CI case: open loop, LPC and global replanning under a 0.2 rad perturbation, 6 trials
# each. The %-points column is the change against the open-loop row. Golden outcomes:
# tests/regression/smoke_golden.txt; the success-rate reference (100 trials a row, seed 2021):
# tests/regression/smoke_reference.json (scripts/smoke_reference).
# Schema and defaults: experiments/README.md.
name: smoke
title: "Smoke test: open loop vs LPC under 0.2 rad perturbation"
master_seed: 2020
trials: 6

executor:
  type: lpc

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
  - label: "global replanning"
    executor: {type: global_replan}

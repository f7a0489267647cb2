# Small CI case: open loop against LPC under a 0.2 rad perturbation, 6 trials each. The
# %-points column is LPC's change against the open-loop row. Golden outcomes: tests/regression/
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

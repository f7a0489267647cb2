# Experiment I (paper Section VI-B): the control group. The needle pose is perturbed at every
# handoff but the last (0.2 ± 0.01 rad), and the executor follows the original plan whatever
# happens (no correction). Paper: 2 successes out of 10 trials.
# Schema and defaults: experiments/README.md.
name: exp1_baseline
title: "Experiment I: open-loop execution under needle pose perturbation (control group)"
master_seed: 2020
trials: 10

executor:
  type: open_loop

perturbation:
  enabled: true
  magnitude: 0.2   # rad
  jitter: 0.01     # rad: angle = ±(0.2 + U(-0.01, 0.01))

report:
  column: "Pert. (rad)"

conditions:
  - label: "0.2 ± 0.01"
    # The paper gives no failure breakdown in a table, but its text says every failed case
    # missed the needle at a later regrasp: 8 M.
    paper: {successes: 2, trials: 10, failures: {M: 8}}

# Experiment III, orientation part (paper Section VI-D, Table II): LPC with perturbation
# ± 0.2 ± 0.01 rad and a tracker reporting the needle orientation with Gaussian noise of
# sigma 0.01 / 0.03 / 0.07 rad; the position noise is held at 0.1 mm (depth).
# The %-points column is the change against Table I's 0.2 rad row: measured by
# exp2_perturbation when it ran into the same output directory, otherwise the paper's 18 of 20.
# Schema and defaults: experiments/README.md.
name: exp3_orientation_noise
title: "TABLE II: Tolerance to Orientation Noise"
master_seed: 2020
trials: 20

executor:
  type: lpc

perturbation:
  enabled: true
  magnitude: 0.2
  jitter: 0.01

tracker:
  sigma_depth: 0.0001   # m (0.1 mm), held fixed
  sigma_lateral: 0

report:
  column: "Level of Noise (rad)"
  control: {label: "Table I, 0.2 rad", successes: 18, trials: 20,
            experiment: exp2_perturbation, condition: 0}

conditions:
  - label: "0.01"
    tracker: {sigma_rotation: 0.01}
    paper: {successes: 19, trials: 20, failures: {F: 1}}
  - label: "0.03"
    tracker: {sigma_rotation: 0.03}
    paper: {successes: 13, trials: 20, failures: {F: 2, I: 5}}
  - label: "0.07"
    tracker: {sigma_rotation: 0.07}
    paper: {successes: 12, trials: 20, failures: {F: 1, I: 7}}

# Experiment III, position part (paper Section VI-D, Table III): LPC with perturbation
# ± 0.2 ± 0.01 rad and a tracker reporting the needle position with Gaussian noise of
# sigma 1 / 2 / 3 mm along the camera's depth axis; the orientation noise is held at 0.001 rad.
# The %-points column is the change against Table I's 0.2 rad row: measured by
# exp2_perturbation when it ran into the same output directory, otherwise the paper's 18 of 20.
# Schema and defaults: experiments/README.md.
name: exp3_position_noise
title: "TABLE III: Tolerance to Position Error"
master_seed: 2020
trials: 20

executor:
  type: lpc

perturbation:
  enabled: true
  magnitude: 0.2
  jitter: 0.01

tracker:
  sigma_rotation: 0.001   # rad, held fixed
  sigma_lateral: 0

report:
  column: "Noise (mm)"
  control: {label: "Table I, 0.2 rad", successes: 18, trials: 20,
            experiment: exp2_perturbation, condition: 0}

conditions:
  - label: "1"
    tracker: {sigma_depth: 0.001}
    paper: {successes: 14, trials: 20, failures: {F: 3, M: 3}}
  - label: "2"
    tracker: {sigma_depth: 0.002}
    paper: {successes: 12, trials: 20, failures: {F: 3, M: 5}}
  - label: "3"
    tracker: {sigma_depth: 0.003}
    # The paper prints "16 (1 F, 14 M)" at 25%: with 20 trials that is 5 successes and
    # 15 failures (1 F + 14 M), so the 16 is a typo for 5.
    paper: {successes: 5, trials: 20, failures: {F: 1, M: 14}}

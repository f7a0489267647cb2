# Beyond the paper: the success surface of LPC over the needle pose perturbation magnitude and
# the depth noise of the tracker. The paper samples one row of it (Table I, no tracker noise)
# and one column (Table III, 0.2 rad). 6 x 5 cells of 50 trials (1500 trials); run it sharded
# (README.md: "Sharded runs") and plot it with scripts/plot (a heat map).
# As in Table III, the orientation noise is held at sigma 0.001 rad. Table I's figures are shown
# at the zero-depth-noise row, where the orientation noise is still 0.001 rad.
# Schema and defaults: experiments/README.md.
name: surface_perturbation_depth
title: "Success surface: perturbation magnitude x depth noise (LPC)"
master_seed: 2020
trials: 50

executor:
  type: lpc

perturbation:
  enabled: true
  jitter: 0.01

tracker:
  sigma_rotation: 0.001   # rad, held fixed
  sigma_lateral: 0

grid:
  perturbation.magnitude: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]   # rad
  tracker.sigma_depth: [0, 0.0005, 0.001, 0.002, 0.003]    # m: 0, 0.5, 1, 2, 3 mm

paper_points:
  # Table I (LPC, no tracker noise); every failure a failed correction.
  - {at: {perturbation.magnitude: 0.2, tracker.sigma_depth: 0},
     successes: 18, trials: 20, failures: {F: 2}}
  - {at: {perturbation.magnitude: 0.3, tracker.sigma_depth: 0},
     successes: 18, trials: 20, failures: {F: 2}}
  - {at: {perturbation.magnitude: 0.4, tracker.sigma_depth: 0},
     successes: 16, trials: 20, failures: {F: 4}}
  - {at: {perturbation.magnitude: 0.5, tracker.sigma_depth: 0},
     successes: 14, trials: 20, failures: {F: 6}}
  # Table III (0.2 rad; depth noise 1 / 2 / 3 mm; its "16" of the last row is a typo for 5).
  - {at: {perturbation.magnitude: 0.2, tracker.sigma_depth: 0.001},
     successes: 14, trials: 20, failures: {F: 3, M: 3}}
  - {at: {perturbation.magnitude: 0.2, tracker.sigma_depth: 0.002},
     successes: 12, trials: 20, failures: {F: 3, M: 5}}
  - {at: {perturbation.magnitude: 0.2, tracker.sigma_depth: 0.003},
     successes: 5, trials: 20, failures: {F: 1, M: 14}}

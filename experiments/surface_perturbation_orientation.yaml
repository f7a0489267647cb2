# Beyond the paper: the success surface of LPC over the needle pose perturbation magnitude and
# the orientation noise of the tracker. The paper samples one row of it (Table I, no tracker
# noise) and one column (Table II, 0.2 rad). 6 x 5 cells of 50 trials (1500 trials); run it
# sharded (README.md: "Sharded runs") and plot it with scripts/plot (a heat map).
# As in Table II, the depth noise is held at sigma 0.1 mm. Table I's figures are shown at the
# zero-orientation-noise row, where the depth noise is still 0.1 mm.
# Schema and defaults: experiments/README.md.
name: surface_perturbation_orientation
title: "Success surface: perturbation magnitude x orientation noise (LPC)"
master_seed: 2020
trials: 50

executor:
  type: lpc

perturbation:
  enabled: true
  jitter: 0.01

tracker:
  sigma_depth: 0.0001   # m (0.1 mm), held fixed
  sigma_lateral: 0

grid:
  perturbation.magnitude: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]   # rad
  tracker.sigma_rotation: [0, 0.01, 0.03, 0.05, 0.07]      # rad

paper_points:
  # Table I (LPC, no tracker noise); every failure a failed correction.
  - {at: {perturbation.magnitude: 0.2, tracker.sigma_rotation: 0},
     successes: 18, trials: 20, failures: {F: 2}}
  - {at: {perturbation.magnitude: 0.3, tracker.sigma_rotation: 0},
     successes: 18, trials: 20, failures: {F: 2}}
  - {at: {perturbation.magnitude: 0.4, tracker.sigma_rotation: 0},
     successes: 16, trials: 20, failures: {F: 4}}
  - {at: {perturbation.magnitude: 0.5, tracker.sigma_rotation: 0},
     successes: 14, trials: 20, failures: {F: 6}}
  # Table II (0.2 rad; orientation noise 0.01 / 0.03 / 0.07 rad).
  - {at: {perturbation.magnitude: 0.2, tracker.sigma_rotation: 0.01},
     successes: 19, trials: 20, failures: {F: 1}}
  - {at: {perturbation.magnitude: 0.2, tracker.sigma_rotation: 0.03},
     successes: 13, trials: 20, failures: {F: 2, I: 5}}
  - {at: {perturbation.magnitude: 0.2, tracker.sigma_rotation: 0.07},
     successes: 12, trials: 20, failures: {F: 1, I: 7}}

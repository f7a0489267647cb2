# A 2 x 2 grid of one trial a cell, for the test of sharded grid runs and their heat map
# (tests/integration/sharding.sh plot_grid).
name: tiny_grid
title: "Tiny grid: perturbation x depth noise"
trials: 1
tracker: {sigma_rotation: 0.001}
grid:
  perturbation.magnitude: [0.1, 0.2]
  tracker.sigma_depth: [0, 0.001]
paper_points:
  - {at: {perturbation.magnitude: 0.2, tracker.sigma_depth: 0.001}, successes: 14, trials: 20}

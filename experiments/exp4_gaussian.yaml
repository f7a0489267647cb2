# Experiment IV (exp4_sufficiency.yaml): the paper's Gaussian tracker (the truth plus 0.001 rad
# about a random axis and 0.1 mm along the camera's depth axis, Experiment III's held values), in
# the true camera frame.
# LPC over calibration.scale (x physical_snap.yaml's 1 mm pattern: exact, ~0.5, 1, 2, 3 mm at
# the tool tip) x perturbation.mode (physical: the snap alone; injected: the snap plus 0.2 rad
# at every release but the last), 100 trials a cell.
name: exp4_gaussian
title: "Experiment IV: LPC, the paper's Gaussian tracker (0.001 rad, 0.1 mm in depth)"
master_seed: 2417
trials: 100

executor: {type: lpc}
tracker: {type: gaussian, sigma_rotation: 0.001, sigma_depth: 0.0001, sigma_lateral: 0}

perturbation: {magnitude: 0.2, jitter: 0.01}

calibration: {sigma_base_rotation: 0.004, sigma_base_translation: 0.0004,
              sigma_joint_offset: [0.002, 0.002, 0.0004, 0.01, 0.01, 0.01]}

grid:
  calibration.scale: [0, 0.5, 1, 2, 3]
  perturbation.mode: [physical, injected]

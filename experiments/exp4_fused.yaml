# Experiment IV (exp4_sufficiency.yaml): the fused stereo tracker (vision::FusedTracker, clean
# 640x480 images) with LPC's re-observation.
# LPC over calibration.scale (x physical_snap.yaml's 1 mm pattern: exact, ~0.5, 1, 2, 3 mm at
# the tool tip) x perturbation.mode (physical: the snap alone; injected: the snap plus 0.2 rad
# at every release but the last), 100 trials a cell.
name: exp4_fused
title: "Experiment IV: LPC, fused stereo tracker with re-observation"
master_seed: 2417
trials: 100

executor: {type: lpc, reobserve: true}
tracker: {type: fused}

perturbation: {magnitude: 0.2, jitter: 0.01}

calibration: {sigma_base_rotation: 0.004, sigma_base_translation: 0.0004,
              sigma_joint_offset: [0.002, 0.002, 0.0004, 0.01, 0.01, 0.01]}

grid:
  calibration.scale: [0, 0.5, 1, 2, 3]
  perturbation.mode: [physical, injected]

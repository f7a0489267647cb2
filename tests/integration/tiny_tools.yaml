# it_tools_jobs: a grid cell with tool localization (fused tracker at 320x240, LPC, 3 mm of
# calibration error, physical snap) gives the same trials at --jobs 1 and --jobs 2.
name: tiny_tools
title: "Tool localization at --jobs 1 and 2"
master_seed: 2020
trials: 2
executor: {type: lpc}
perturbation: {mode: physical}
calibration: {sigma_base_rotation: 0.012, sigma_base_translation: 0.0012,
              sigma_joint_offset: [0.006, 0.006, 0.0012, 0.03, 0.03, 0.03]}
tracker: {type: fused, width: 320, height: 240}
grid:
  tracker.tools: [true]

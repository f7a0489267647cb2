# Sensitivity (sensitivity.yaml): LPC under the physical snap at 1 mm of calibration error
# (physical_snap.yaml's 1 mm level, nothing injected) over the jaw squeeze x the wire diameter,
# 100 trials a cell.
name: sensitivity_snap_1mm
title: "Grip sensitivity: LPC, physical snap at 1 mm calibration error"
master_seed: 2022
trials: 100

executor:
  type: lpc

perturbation: {mode: physical}

calibration: {sigma_base_rotation: 0.004, sigma_base_translation: 0.0004,
              sigma_joint_offset: [0.002, 0.002, 0.0004, 0.01, 0.01, 0.01]}

grid:
  grasp.squeeze: [5, 10, 20, 40]            # N
  needle.wire_diameter: [0.0005, 0.0008]    # m

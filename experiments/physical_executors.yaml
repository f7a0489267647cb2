# Beyond the paper: open loop against LPC when the perturbation is the physics' own (nothing
# injected), at the 1 mm and 3 mm calibration levels of physical_snap.yaml.
name: physical_executors
title: "Open loop vs LPC under physical snap (calibration error, nothing injected)"
master_seed: 616
trials: 100

perturbation: {mode: physical}

report:
  column: "Executor, calibration"

conditions:
  - label: "open loop, 1 mm"
    executor: {type: open_loop}
    calibration: {sigma_base_rotation: 0.004, sigma_base_translation: 0.0004,
                  sigma_joint_offset: [0.002, 0.002, 0.0004, 0.01, 0.01, 0.01]}
  - label: "LPC, 1 mm"
    executor: {type: lpc}
    calibration: {sigma_base_rotation: 0.004, sigma_base_translation: 0.0004,
                  sigma_joint_offset: [0.002, 0.002, 0.0004, 0.01, 0.01, 0.01]}
  - label: "open loop, 3 mm"
    executor: {type: open_loop}
    calibration: {sigma_base_rotation: 0.012, sigma_base_translation: 0.0012,
                  sigma_joint_offset: [0.006, 0.006, 0.0012, 0.03, 0.03, 0.03]}
  - label: "LPC, 3 mm"
    executor: {type: lpc}
    calibration: {sigma_base_rotation: 0.012, sigma_base_translation: 0.0012,
                  sigma_joint_offset: [0.006, 0.006, 0.0012, 0.03, 0.03, 0.03]}

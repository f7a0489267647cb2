# Beyond the paper: no injected perturbation. Each trial's arms are off by a camera-robot
# calibration error (base rotation and translation) and joint offsets drawn from its own stream;
# the planner and LPC use the nominal kinematics, the tracker reports the true needle (camera
# frame). Whatever the needle does at a release is the perturbation: the summary's release
# table gives the snap angle's distribution and its axis shares at each calibration level.
# Levels, by the tool-tip error they cause (mean over draws, printed in the summary as
# "calibration tip error"): 0, about 0.5, 1, 2 and 3 mm; 3 mm is the uncalibrated dVRK's mean
# tracking error (Hwang et al., RA-L 2020: 2.96 mm uncalibrated, 0.65 mm compensated).
name: physical_snap
title: "Physical snap at the release against calibration error (LPC, nothing injected)"
master_seed: 515
trials: 80

executor: {type: lpc}
perturbation: {mode: physical}

report:
  column: "Calibration error"

conditions:
  - label: "exact"
  - label: "0.5 mm"
    calibration: {sigma_base_rotation: 0.002, sigma_base_translation: 0.0002,
                  sigma_joint_offset: [0.001, 0.001, 0.0002, 0.005, 0.005, 0.005]}
  - label: "1 mm"
    calibration: {sigma_base_rotation: 0.004, sigma_base_translation: 0.0004,
                  sigma_joint_offset: [0.002, 0.002, 0.0004, 0.01, 0.01, 0.01]}
  - label: "2 mm"
    calibration: {sigma_base_rotation: 0.008, sigma_base_translation: 0.0008,
                  sigma_joint_offset: [0.004, 0.004, 0.0008, 0.02, 0.02, 0.02]}
  - label: "3 mm"
    calibration: {sigma_base_rotation: 0.012, sigma_base_translation: 0.0012,
                  sigma_joint_offset: [0.006, 0.006, 0.0012, 0.03, 0.03, 0.03]}

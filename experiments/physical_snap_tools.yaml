# Tool localization in the loop (issue 17): physical_snap's 3 mm level of calibration error (the
# uncalibrated dVRK's mean tool-tip error), LPC, nothing injected, the paper's Gaussian tracker
# (the needle seen without hand-eye error), without and with `tracker.tools`: both instruments
# localized in the rendered endoscope images at every look, the executor's tool tips and motions
# through the corrected kinematics.
name: physical_snap_tools
title: "Physical snap at 3 mm calibration error, with and without tool localization (LPC)"
master_seed: 515
trials: 20

executor: {type: lpc}
perturbation: {mode: physical}
calibration: {sigma_base_rotation: 0.012, sigma_base_translation: 0.0012,
              sigma_joint_offset: [0.006, 0.006, 0.0012, 0.03, 0.03, 0.03]}

report:
  column: "Tool localization"

conditions:
  - label: "none"
  - label: "tools"
    tracker: {tools: true}

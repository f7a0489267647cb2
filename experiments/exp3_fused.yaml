# Beyond the paper (issue 16): LPC at 0.2 ± 0.01 rad with the fused tracker in the loop
# (vision::FusedTracker): the held needle's grasp offset, carried between looks by the joint
# readings through the nominal kinematics and corrected by each stereo look (an EKF on the
# offset, outliers gated out), so that a needle the holding jaw mostly hides is still tracked
# while its uncertainty is within bounds. The rows mirror experiments/exp3_vision.yaml's
# stereo rows (same master seed and trials), with its clean stereo row as the control.
# Schema and defaults: experiments/README.md.
name: exp3_fused
title: "Fused needle tracker in the loop (LPC, 0.2 rad)"
master_seed: 2020
trials: 100

executor:
  type: lpc

perturbation:
  enabled: true
  magnitude: 0.2
  jitter: 0.01

tracker:
  type: fused
  width: 640
  height: 480

report:
  column: "Tracker"
  control_condition: 0

conditions:
  - label: "stereo, clean images"
    tracker: {type: stereo}
  - label: "fused, clean images"
  - label: "fused, noise 10, blur 1.2 px"
    tracker: {image_noise: 10, blur: 1.2}
  - label: "fused, hand-eye 0.005 rad / 1 mm"
    tracker: {hand_eye_rotation: 0.005, hand_eye_translation: 0.001}

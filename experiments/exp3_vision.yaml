# Beyond the paper (issue 10): LPC at 0.2 ± 0.01 rad with the stereo needle tracker in the loop
# instead of the Gaussian one. The tracker renders endo_left and endo_right at 640x480 at every
# observation, segments the needle, fits its pose and reports it through the camera-to-robot
# calibration; a lost track is looked at again after a short wait, three times at most, then
# the correction fails (F). Rows: clean images, two image-noise levels, two hand-eye
# calibration errors; and Gaussian trackers at the error the stereo tracker was measured to
# make, so that the two kinds of tracker can be compared at equal error.
# Needs the physics in which the needle's last segment is the blue point the tracker looks for.
# Then (issue 16) the fused tracker (vision::FusedTracker: the held needle's grasp offset carried
# by the joint readings, corrected by each stereo look), alone and with LPC's re-observation (a
# low-confidence look makes the holding arm turn the needle into view, look, and go back), on
# clean images, the noisy ones, a hand-eye error and the tissue-like scene. The rows keep their
# indices, so rows 0-6 draw the same trials as before.
# Schema and defaults: experiments/README.md.
name: exp3_vision
title: "Stereo needle tracker in the loop (LPC, 0.2 rad)"
master_seed: 2020
trials: 100

executor:
  type: lpc

perturbation:
  enabled: true
  magnitude: 0.2
  jitter: 0.01

tracker:
  type: stereo
  width: 640
  height: 480

report:
  column: "Tracker"
  control_condition: 0

conditions:
  - label: "stereo, clean images"
  - label: "stereo, noise 4, blur 0.7 px"
    tracker: {image_noise: 4, blur: 0.7}
  - label: "stereo, noise 10, blur 1.2 px"
    tracker: {image_noise: 10, blur: 1.2}
  - label: "stereo, hand-eye 0.005 rad / 1 mm"
    tracker: {hand_eye_rotation: 0.005, hand_eye_translation: 0.001}
  - label: "stereo, hand-eye 0.01 rad / 2 mm"
    tracker: {hand_eye_rotation: 0.01, hand_eye_translation: 0.002}
  # Gaussian trackers at the stereo tracker's measured error on held needles, clean images
  # (`LP_NUM_THREADS=1 needlebench bench --tracker 1000`, results/vision/README.md: depth 0.53 /
  # 3.16 mm, lateral 0.15 / 1.00 mm, rotation 0.0224 / 0.179 rad, median / p95): a Gaussian of
  # the same median (|N(0, s)| has median 0.674 s; the norm of two lateral axes 1.177 s) and one
  # of the same 95th percentile (1.96 s; 2.448 s): the stereo errors are heavier-tailed.
  - label: "gaussian, stereo's median error"
    tracker: {type: gaussian, sigma_depth: 0.00079, sigma_lateral: 0.00013, sigma_rotation: 0.033}
  - label: "gaussian, stereo's p95 error"
    tracker: {type: gaussian, sigma_depth: 0.0016, sigma_lateral: 0.00041, sigma_rotation: 0.091}
  - label: "fused, clean images"
    tracker: {type: fused}
  - label: "fused + re-observation, clean images"
    tracker: {type: fused}
    executor: {reobserve: true}
  - label: "fused + re-observation, noise 10, blur 1.2 px"
    tracker: {type: fused, image_noise: 10, blur: 1.2}
    executor: {reobserve: true}
  - label: "fused + re-observation, hand-eye 0.005 rad / 1 mm"
    tracker: {type: fused, hand_eye_rotation: 0.005, hand_eye_translation: 0.001}
    executor: {reobserve: true}
  - label: "fused + re-observation, tissue scene"
    tracker: {type: fused}
    executor: {reobserve: true}
    scene: {background: tissue}

# Experiment IV (issue 17), the paper's future work: how much calibration and tracking accuracy
# is enough. LPC over the camera-robot calibration error (exact, about 0.5, 1, 2 and 3 mm at the
# tool tip) x the perturbation (the physical snap alone; the snap plus the injected 0.2 rad), for
# three ways of perceiving: the paper's Gaussian tracker, the fused stereo tracker (with
# re-observation), and the fused tracker with tool localization. 3 files x 10 cells x 100 trials
# (3,000 trials). They share the master seed: a cell draws the same problems and calibration
# errors under every perception. Run it sharded (README.md: "Sharded runs"); results/exp4/.
include:
  - exp4_gaussian.yaml
  - exp4_fused.yaml
  - exp4_fused_tools.yaml

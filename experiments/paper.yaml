# Experiments I-III of the paper, in order (each later table's control is measured by an
# earlier experiment of the same run). Paths are relative to this file.
include:
  - exp1_baseline.yaml
  - exp2_perturbation.yaml
  - exp3_orientation_noise.yaml
  - exp3_position_noise.yaml

# Sensitivity (sensitivity.yaml): Table I's 0.2 rad row (LPC, injected perturbation, exact
# tracker and calibration) over the jaw squeeze x the wire diameter, 100 trials a cell.
name: sensitivity_table1_02
title: "Grip sensitivity: LPC, injected 0.2 rad (Table I)"
master_seed: 2021
trials: 100

executor:
  type: lpc

perturbation:
  enabled: true
  magnitude: 0.2
  jitter: 0.01

grid:
  grasp.squeeze: [5, 10, 20, 40]            # N
  needle.wire_diameter: [0.0005, 0.0008]    # m

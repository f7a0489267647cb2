# it_fused_jobs: a fused-tracked LPC condition, small enough for CI (320x240, 2 trials).
name: tiny_fused
title: "Fused tracker at --jobs 1 and 2"
master_seed: 2020
trials: 2
executor: {type: lpc}
perturbation: {enabled: true, magnitude: 0.2, jitter: 0.01}
tracker: {type: fused, width: 320, height: 240}
conditions:
  - label: "fused"

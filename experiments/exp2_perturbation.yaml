# Experiment II (paper Section VI-C, Table I): local path correction (LPC) under needle pose
# perturbations of 0.2 to 0.5 rad (± 0.01 rad jitter, both signs), 20 trials per level.
# The %-points column is the change against Experiment I: measured by exp1_baseline when it ran
# into the same output directory, otherwise the paper's 2 of 10.
# Schema and defaults: experiments/README.md.
name: exp2_perturbation
title: "TABLE I: Path Correction Performance"
master_seed: 2020
trials: 20

executor:
  type: lpc

perturbation:
  enabled: true
  jitter: 0.01

report:
  column: "Pert. (rad)"
  control: {label: "Exp. I", successes: 2, trials: 10, experiment: exp1_baseline, condition: 0}

# Table I prints successes only; the text says every failure was LPC failing to replan ("F").
conditions:
  - label: "0.2 ± 0.01"
    perturbation: {magnitude: 0.2}
    paper: {successes: 18, trials: 20, failures: {F: 2}}
  - label: "0.3 ± 0.01"
    perturbation: {magnitude: 0.3}
    paper: {successes: 18, trials: 20, failures: {F: 2}}
  - label: "0.4 ± 0.01"
    perturbation: {magnitude: 0.4}
    paper: {successes: 16, trials: 20, failures: {F: 4}}
  - label: "0.5 ± 0.01"
    perturbation: {magnitude: 0.5}
    paper: {successes: 14, trials: 20, failures: {F: 6}}

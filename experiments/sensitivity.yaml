# Beyond the paper: how much the grip decides. LPC under Table I's 0.2 and 0.5 rad and under the
# physical snap at 1 mm of calibration error, each over the jaw squeeze (5, 10, 20, 40 N; the
# default is 10 N) x the wire diameter (0.5 and 0.8 mm; the default is 0.8 mm), 100 trials a
# cell (2,400 trials). Run it sharded (README.md: "Sharded runs"); results/sensitivity/.
include:
  - sensitivity_table1_02.yaml
  - sensitivity_table1_05.yaml
  - sensitivity_snap_1mm.yaml

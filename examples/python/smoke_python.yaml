# experiments/smoke.yaml with its open-loop and LPC rows run by Python executors (as_planned.py
# and lpc_executor.py, beside this file): the same conditions, seeds and trials, so conditions 0
# and 1 reproduce smoke's open-loop and LPC trials.
#   build/needlebench run examples/python/smoke_python.yaml --condition 1 --out out/py_lpc
name: smoke
title: "Smoke test, open loop and LPC in Python"
master_seed: 2020
trials: 6

executor:
  type: lpc

perturbation:
  enabled: true
  magnitude: 0.2
  jitter: 0.01

report:
  column: "Executor"
  control_condition: 0

conditions:
  - label: "open loop"
    executor: {type: python, module: as_planned.py, class: AsPlanned}
  - label: "LPC"
    executor: {type: python, module: lpc_executor.py, class: PythonLPC}
  - label: "global replanning"
    executor: {type: global_replan}

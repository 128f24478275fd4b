# @package _global_
# Every solver backend of mgmpc/solvers (ipopt, fatrop, sqp, codegen, fatrop_c, sqp_hpipm) on
# every Table I row.
# Solve times of a parallel sweep are contended; for clean timings run with
# hydra/launcher=basic or JOBS=1. 7 x 6 = 42 runs.
defaults:
  - override /hydra/launcher: joblib

logging:
  rerun: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      controller: standard_n10,standard_n13,standard_n16,standard_n8_dt04,nush,gran,proposed
      solver: ipopt,fatrop,sqp,codegen,fatrop_c,sqp_hpipm
  sweep:
    dir: runs/solver/${now:%Y-%m-%d_%H-%M-%S}

# @package _global_
# How robust is each row's choice of side to the local solver's details? Every Table I row with
# every initial-guess strategy, 4 seeds of a relative noise of 1e-3 on every initial guess (the
# jitter preset's 1e-13 moves nothing), and both IPOPT barrier updates: 4 x 4 x 2 = 32 closed
# loops per row, 224 in all. The report gives, per row, the share that passes below the circle
# with a 95 % interval.
defaults:
  - override /hydra/launcher: joblib

logging:
  rerun: false

guess:
  jitter: 1.0e-3

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      controller: standard_n10,standard_n13,standard_n16,standard_n8_dt04,nush,gran,proposed
      guess.strategy: hold,previous,shifted,multistart
      guess.jitter_seed: range(4)
      solver.options.mu_strategy: adaptive,monotone
  sweep:
    dir: runs/robustness/${now:%Y-%m-%d_%H-%M-%S}

# @package _global_
# Does the path choice depend on the initial guess? Every Table I row with every strategy
# (hold, previous, shifted, and the homotopy multi-start: pass above/below each obstacle plus
# the shifted solution, best successful kept), the multi-start at three nominal speeds.
# The report states which strategies reproduce the paper's path choice in all seven rows.
# 7 x 4 x 3 = 84 runs (the speed only changes the multi-start; the others repeat, as a check
# of determinism).
defaults:
  - override /hydra/launcher: joblib

logging:
  rerun: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      controller: standard_n10,standard_n13,standard_n16,standard_n8_dt04,nush,gran,proposed
      guess.strategy: hold,previous,shifted,multistart
      guess.speed: 1.0,2.0,3.0
  sweep:
    dir: runs/init/${now:%Y-%m-%d_%H-%M-%S}

# @package _global_
# How much do failed solves and path choices depend on rounding? Every Table I row with the
# default guess, each initial guess multiplied by 1 + 1e-13 N(0, 1) per entry (about a thousand
# times the rounding of one floating-point operation), 16 seeds: 7 x 16 = 112 runs. Identical
# runs without noise are Table I (make reproduce). The per-group table counts, per row, the
# runs with failed solves out of 16.
defaults:
  - override /hydra/launcher: joblib

logging:
  rerun: false

guess:
  jitter: 1.0e-13

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      controller: standard_n10,standard_n13,standard_n16,standard_n8_dt04,nush,gran,proposed
      guess.jitter_seed: range(16)
  sweep:
    dir: runs/jitter/${now:%Y-%m-%d_%H-%M-%S}

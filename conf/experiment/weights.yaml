# @package _global_
# dt-scaled stage weights (paper eq. qadapt) on/off, and the two readings of Z_CI (positions
# only vs standstill: last coarse input zero), for the three two-segment rows. The proposed
# row's printed Q~/R~ equal the dt-scaled weights, so they are cleared (null) here to let
# scale_weights decide. 3 x 2 x 2 x 2 = 24 runs.
defaults:
  - override /hydra/launcher: joblib

logging:
  rerun: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      controller: proposed,gran,nush
      controller.scale_weights: true,false
      scenario.models.coarse.ci_input_zero: false,true
      guess.strategy: shifted,multistart
      controller.segments.1.Q: "null"
      controller.segments.1.R: "null"
  sweep:
    dir: runs/weights/${now:%Y-%m-%d_%H-%M-%S}

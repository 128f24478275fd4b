# @package _global_
# Horizon ablation: k_s x n_long x dt2 of the proposed scheme (4 x 4 x 4), each beside gran. MPC
# and standard MPC covering the same time (conf/controller/h_*.yaml derive their segments from
# controller.params). The baselines depend on covered time only, so equal-time combinations
# repeat them: every proposed point has its own pair of baselines. 192 runs.
# python -m mgmpc -m experiment=horizon   |   make sweep EXP=horizon
defaults:
  - override /hydra/launcher: joblib
  # the first config Hydra composes, before the sweep: a horizon row, so that narrowing a key
  # of controller.params on the command line (controller.params.dt2=0.4) finds it there
  - override /controller: h_proposed

logging:
  rerun: false   # 192 recordings are of little use; switch on for a closer look

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      controller: h_proposed,h_gran,h_standard
      controller.params.k_s: 5,8,10,13
      controller.params.n_long: 2,3,4,6
      controller.params.dt2: 0.2,0.4,0.6,0.8
  sweep:
    dir: runs/horizon/${now:%Y-%m-%d_%H-%M-%S}

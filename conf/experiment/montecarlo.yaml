# @package _global_
# Monte-Carlo: seeded random scenarios (scenario.perturbation, mgmpc/problem/perturb.py): every obstacle
# centre shifted by up to +-1 m in x and +-0.5 m in y (the circle's y* in [-0.6, 0.4]), its
# radii scaled by 0.8 ... 1.2, the start shifted by up to +-1 m in x and +-2 m in y. A draw with
# the start or the target inside an obstacle is rejected before solving and counted.
# 210 draws (about 200 accepted) x {standard_n10, gran, proposed} = 630 closed loops.
defaults:
  - override /hydra/launcher: joblib

logging:
  rerun: false

scenario:
  perturbation:
    enabled: true
    seed: 2021

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      scenario.perturbation.index: range(0,210)
      controller: standard_n10,gran,proposed
  sweep:
    dir: runs/montecarlo/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_${controller.name}_${scenario.perturbation.index}

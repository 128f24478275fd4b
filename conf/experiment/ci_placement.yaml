# @package _global_
# Where the control-invariant set goes: end of segment 1 (k_s, the proposed scheme), end of the
# horizon (k_f, as NUSH/gran), both, or neither, for the proposed horizon and gran. MPC's, each
# with the default and the multi-start guess. The paper's Discussion argues only the CI at k_s
# keeps recursive feasibility; the report's `certificate` column counts the steps at which
# Theorem 1's candidate was feasible. 2 x 2 x 2 x 2 = 16 runs.
defaults:
  - override /hydra/launcher: joblib

logging:
  rerun: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      controller: proposed,gran
      controller.segments.0.terminal_set: ci,none
      controller.segments.1.terminal_set: ci,none
      guess.strategy: shifted,multistart
  sweep:
    dir: runs/ci_placement/${now:%Y-%m-%d_%H-%M-%S}

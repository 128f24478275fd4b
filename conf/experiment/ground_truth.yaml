# @package _global_
# Does the paper hold under each reading of its text? Every Table I row and the proposed row with
# its tail read as 6 x 0.4 s (proposed_6x04), with the ground truth on (analysis.global_reference):
# at every closed-loop step the OCP's certified global optimum and the best plans forced above
# and below the circle, and the globally optimal MPC's own closed loop; and with the exact
# feasibility check (analysis.exact_feasibility): after every successful solve, whether the next
# OCP is feasible at all, along both loops. Under each reading of conf/reading/ that can change a
# path (mgmpc's defaults, v_ks free, Z_CI as standstill, the first guess at rest, IPOPT's monotone
# barrier update) and with the circle alone (circle_only). 8 x 6 = 48 runs. The verdict table of
# reports/README.md reads its report (reports/ground_truth/), beside reports/verdicts/.
defaults:
  - override /hydra/launcher: joblib

logging:
  rerun: false

analysis:
  global_reference: true
  exact_feasibility: true

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      controller: standard_n10,standard_n13,standard_n16,standard_n8_dt04,nush,gran,proposed,proposed_6x04
      reading: default,vks_free,zci_standstill,hold_rest,barrier_monotone,circle_only
  sweep:
    dir: runs/ground_truth/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_${controller.name}_${hydra:runtime.choices.reading}

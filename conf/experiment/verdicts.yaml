# @package _global_
# The fmincon-class cells of the verdict table (reports/README.md): every Table I row and
# proposed_6x04 with solver=fmincon_like (a stand-in of fmincon's algorithm class, not fmincon)
# in both transcriptions (single shooting: the paper's decision vector), under the readings that
# can change its loops (mgmpc's defaults, v_ks free, Z_CI as standstill) and with an evaluation
# budget that lets every solve converge (fmincon_budget_1e5: 100000 instead of fmincon's 3000),
# each with the exact feasibility check of the next OCP. 8 x 2 x 4 = 64 runs, ~10 min with two
# jobs on two idle cores; run with OPENBLAS_NUM_THREADS=1 (mgmpc/solvers/fmincon_like.py). The
# local and globally optimal cells come from experiment=ground_truth, the timed effort from
# `make bench`.
defaults:
  - override /solver: fmincon_like
  - override /hydra/launcher: joblib

logging:
  rerun: false

analysis:
  exact_feasibility: true

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      controller: standard_n10,standard_n13,standard_n16,standard_n8_dt04,nush,gran,proposed,proposed_6x04
      controller.transcription: single_shooting,multiple_shooting
      reading: default,vks_free,zci_standstill,fmincon_budget_1e5
  sweep:
    dir: runs/verdicts/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_${controller.name}_${controller.transcription}_${hydra:runtime.choices.reading}

# @package _global_
# Horizon search (mgmpc/search/, hydra/sweeper=optuna): which horizon design -- 1 to 3 segments,
# each a model of the scenario, a step, a number of steps and where the CI set sits -- is
# Pareto-optimal in closed-loop cost V* and compute (decision variables x solver iterations per
# step), among those with no failed solve, no obstacle entered and the target reached. Trials are
# ordinary runs in <sweep>/<design>; the study in <sweep>/study.db; the front's designs again
# with solver=global in <sweep>/global/. The report: <sweep>/report/front.csv, front.png.
#   python -m mgmpc -m experiment=horizon_search hydra.sweeper.n_trials=40   |   make search
# Resume: the same command with hydra.sweep.dir=<sweep dir> (same storage and study name).
# Parallel: hydra.sweeper.n_jobs trials at a time, with as many joblib workers
# (hydra.launcher.n_jobs, 2 here and in conf/hydra/launcher/joblib.yaml).
defaults:
  - override /hydra/sweeper: optuna
  - override /hydra/launcher: joblib

logging:
  rerun: false   # recordings of every trial are of little use; switch on for a closer look

hydra:
  mode: MULTIRUN
  sweeper:
    n_trials: 100
    study_name: horizon_search_${scenario.name}
  sweep:
    dir: runs/horizon_search/${now:%Y-%m-%d_%H-%M-%S}

# @package hydra.sweeper
# Multi-objective horizon search on Optuna's ask-and-tell (hydra_plugins/mgmpc_optuna,
# mgmpc/search/): each trial a horizon design (controller.segments), run as an ordinary mgmpc run
# with its verified record, told V* and the compute measure with three constraints (no failed
# solve, no obstacle entered, target reached). See docs/horizon-search.md.
_target_: hydra_plugins.mgmpc_optuna.optuna_sweeper.OptunaSweeper
n_trials: 60          # complete + pruned + failed trials (interrupted ones are redone, not counted)
n_jobs: 2             # trials at a time: batch mode's trials per batch, workers mode's workers
storage: null         # null: SQLite <sweep dir>/study.db; any SQLAlchemy URL; journal:<path>
study_name: horizon_search
workers: auto         # batch | workers; auto: workers (array tasks) with a SLURM launcher
heartbeat_s: 30       # RDB storage: heartbeat of a running trial; stale after 4 of them
sampler:
  name: nsga2         # nsga2 | tpe (multi-objective, constrained); other keys go to the sampler
  seed: 0
  population_size: 20
space:
  segments: [1, 3]    # fewest, most segments
  models: null        # null: every model of the scenario
  dt: [0.2, 0.4, 0.6, 0.8]
  steps: [1, 16]      # fewest, most steps of a segment
  terminal_set: [none, ci]
compute: n_vars_iters # n_vars_iters (machine-independent) | evaluations (fmincon_like) | solve_ms
budget: 150           # most decision variables (n_vars) of a design; null for none
obstacle_tol: 1.0e-6  # a sample this far inside an ellipse's level counts as entered
global_front: true    # run the front's designs again with solver=global (certified optimum)

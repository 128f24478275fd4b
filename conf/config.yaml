# Primary config of `python -m mgmpc`. Every value is checked against mgmpc.config.Config.
defaults:
  - base_config
  - controller: standard_n10
  - scenario: paper
  - solver: ipopt
  - solver@analysis.solver: global   # the ground truth's backend (analysis.global_reference)
  - _self_
  - reading: null      # a named reading of an open point of the paper (conf/reading/)
  - experiment: null   # e.g. experiment=table1 (conf/experiment/)
  - override hydra/job_logging: mgmpc     # console lines above the progress bars
  - override hydra/hydra_logging: mgmpc

guess:
  # The previous solution advanced by one plant step: the candidate of the paper's recursive
  # feasibility proof (Theorem 1) and the textbook MPC warm start. See reports/README.md.
  strategy: shifted

closed_loop:
  steps: 50
  dt: 0.2
  fallback: previous_plan
  certificate_tol: 1.0e-6

logging:
  rerun: true     # run.rrd in every run directory; also off with RERUN=off (README)

hydra:
  run:
    dir: runs/single/${now:%Y-%m-%d_%H-%M-%S}_${controller.name}
  sweep:
    dir: runs/multirun/${now:%Y-%m-%d_%H-%M-%S}
    # <job>_<controller>_<guess>, then every other swept key's value (config.run_name)
    subdir: ${hydra.job.num}_${mgmpc.run_name:}
  job:
    chdir: false
  callbacks:         # the only _target_ a config may name (mgmpc.config.check_targets)
    directory_lock:   # one sweep (or run) per directory at a time; first: released last
      _target_: mgmpc.callbacks.DirectoryLock
    sweep_check:
      _target_: mgmpc.callbacks.SweepCheck
    sweep_progress:   # bar with ETA over the jobs; quiet without a terminal or under CI
      _target_: mgmpc.callbacks.SweepProgress
    aggregate:        # results.parquet, tables, plots into ${hydra.sweep.dir}/report (or out)
      _target_: mgmpc.callbacks.Aggregate
      enabled: true
      out: null
      reference: null # reports/<preset> (make sweep): written only for the whole, intact preset

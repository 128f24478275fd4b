# @package hydra.sweeper
# Batch mode (mgmpc/jobs/batch.py): the basic sweeper's runs (same configs, job numbers and run
# directories), `runs_per_task` closed loops per Hydra job of the launcher (auto: four tasks per
# worker of the launcher, one task with the basic launcher). Each task composes one config per
# distinct set of config groups with Hydra and derives its other runs from it; every run keeps
# its own directory, lock and verified record. hydra/sweeper=batch on any preset:
#   python -m mgmpc -m experiment=montecarlo hydra/sweeper=batch hydra.sweeper.runs_per_task=50
_target_: hydra_plugins.mgmpc_batch.batch_sweeper.BatchSweeper
runs_per_task: auto
max_batch_size: null
params: null

# @package hydra.launcher
# Local parallel sweeps (hydra-joblib-launcher): one process per job slot, loky backend.
# Jobs share the cores, so their solve times are contended (the sweep report says so).
# `n_jobs` from the command line or `make sweep JOBS=4`; -1 = every core.
_target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher
n_jobs: 2
backend: null
prefer: processes
require: null
verbose: 0
timeout: null
pre_dispatch: 2*n_jobs
batch_size: auto
temp_folder: null
max_nbytes: null
mmap_mode: r

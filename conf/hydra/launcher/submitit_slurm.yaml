# @package hydra.launcher
# SLURM through submitit: the sweep is one job array, `array_parallelism` tasks at a time.
# Each run is one closed loop on one core (CasADi/IPOPT single-threaded here), a few seconds to a
# minute, a few hundred MB. Set the cluster's values on the command line, e.g.
#   python -m mgmpc -m experiment=montecarlo hydra/launcher=submitit_slurm \
#     hydra.launcher.partition=cpu hydra.launcher.timeout_min=30 hydra.launcher.array_parallelism=64
# Its launcher (mgmpc.jobs.slurm) waits for every task, also without SLURM accounting (squeue instead
# of sacct), and ends with "sweep incomplete: ..." when tasks were cancelled, killed or ran out of
# time. Resume by re-running with the same hydra.sweep.dir (on a file system the nodes share).
_target_: hydra_plugins.mgmpc_slurm.slurm_launcher.SlurmLauncher
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
timeout_min: 30           # per task (minutes)
cpus_per_task: 1
gpus_per_node: null
tasks_per_node: 1
mem_gb: 1                 # per task; a closed loop of the presets peaks at about 300 MB
nodes: 1
name: mgmpc
stderr_to_stdout: false
partition: null           # e.g. cpu
qos: null
comment: null
constraint: null
exclude: null
gres: null
cpus_per_gpu: null
gpus_per_task: null
mem_per_gpu: null
mem_per_cpu: null
account: null
# submitit's signal (SIGUSR2 unless SUBMITIT_PREEMPT_SIGNAL says otherwise) this long before the
# time limit: the run stops, writes its steps so far and a summary marked incomplete.
signal_delay_s: 120
max_num_timeout: 0        # no requeueing on timeout: resuming is by re-running the sweep
additional_parameters: {}
array_parallelism: 64     # tasks of the array running at once
# Shell lines before srun. One core per task: no BLAS/OpenMP thread pools (keep this line when
# adding your own, e.g. hydra.launcher.setup='[module load python/3.11,"export OMP_NUM_THREADS=1 ..."]').
setup:
  - export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1

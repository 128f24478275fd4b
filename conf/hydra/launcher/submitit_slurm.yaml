# @package hydra.launcher
# SLURM through submitit: the sweep is one job array, `array_parallelism` tasks at a time.
# Each run is one closed loop on one core (CasADi/IPOPT single-threaded here), a few seconds to a
# minute. Set the cluster's values on the command line, e.g.
#   python -m mgmpc -m experiment=montecarlo hydra/launcher=submitit_slurm \
#     hydra.launcher.partition=cpu hydra.launcher.timeout_min=30 hydra.launcher.array_parallelism=64
# Resume after a time limit or a node failure by re-running with the same hydra.sweep.dir.
_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
timeout_min: 30           # per task (minutes)
cpus_per_task: 1
gpus_per_node: null
tasks_per_node: 1
mem_gb: 2
nodes: 1
name: mgmpc_${hydra.job.name}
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
signal_delay_s: 120       # SIGUSR1 this long before the time limit
max_num_timeout: 0        # resubmissions on timeout; resuming is by re-running the sweep instead
additional_parameters: {}
array_parallelism: 64     # tasks of the array running at once
setup: null               # shell lines before srun, e.g. ["module load python/3.11"]

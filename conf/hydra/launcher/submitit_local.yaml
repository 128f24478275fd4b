# @package hydra.launcher
# submitit's local executor: every job a subprocess of this machine, as on a cluster
# (pickled job, logs in ${hydra.sweep.dir}/.submitit/). For testing cluster runs locally.
_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
timeout_min: 60
cpus_per_task: 1
gpus_per_node: null
tasks_per_node: 1
mem_gb: 2
nodes: 1
name: ${hydra.job.name}
stderr_to_stdout: false

# @package _global_
# The vehicle scenario under uncertain behaviour of the other cars: 200 seeded draws of their
# gaps (each car's start +-10 m) and speeds (+-3 m/s) (scenario.perturbation), for the short and
# the long standard MPC and the proposed scheme. 200 x 3 = 600 closed loops of 12 s. A draw that
# puts a car onto the ego's start is rejected before solving and counted.
defaults:
  - override /scenario: vehicle
  - override /hydra/launcher: joblib
  # the fast path: tasks of many closed loops (mgmpc/jobs/batch.py), the same records
  - override /hydra/sweeper: batch

closed_loop:
  steps: 60

logging:
  rerun: false

# Every draw has the OCP of its row with other obstacle values (and start): with the obstacles
# and the reference as parameters of the OCP, all draws of a row share one built solver (one
# compile for solver=fatrop_c or codegen, instead of one per draw). The constant build
# (controller.scenario_parameters=false) evaluates the derivatives in another order; its loops
# differ from these in rounding (docs/ablations-and-sweeps.md gives by how much).
controller:
  scenario_parameters: true

scenario:
  perturbation:
    enabled: true
    seed: 2021
    obstacle_dx: 10.0
    obstacle_dy: 0.0
    radius_rel: 0.0
    start_dx: 0.0
    start_dy: 0.0
    obstacle_dvx: 3.0

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      scenario.perturbation.index: range(0,200)
      controller: vehicle/standard_short,vehicle/standard_long,vehicle/proposed
  sweep:
    dir: runs/vehicle_montecarlo/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_${controller.name}_${scenario.perturbation.index}

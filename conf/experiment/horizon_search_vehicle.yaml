# @package _global_
# The horizon search (experiment=horizon_search) on the vehicle scenario: 12 s of motorway (60
# steps), the bicycle and the point mass as models. The global backend takes QCQPs only: the
# front's designs are reported as refused by it (one line each).
#   python -m mgmpc -m experiment=horizon_search_vehicle   |   make search SCENARIO=vehicle
defaults:
  - horizon_search
  - override /scenario: vehicle
  # the base controller of every trial (a design replaces its segments, name and label): one of
  # the vehicle's, which the check that a controller fits its scenario asks for
  - override /controller: vehicle/standard_short

closed_loop:
  steps: 60

hydra:
  sweeper:
    n_trials: 60
  sweep:
    dir: runs/horizon_search_vehicle/${now:%Y-%m-%d_%H-%M-%S}

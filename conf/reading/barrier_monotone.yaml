# @package _global_
# Reading `barrier_monotone`: IPOPT's own default barrier update, monotone (Fiacco-McCormick),
# instead of mgmpc's adaptive. For solver=ipopt only.
#
# For and against: the paper's only word on the solver is "The simulations were carried out in
#   MATLAB with the fmincon solver on a standard desktop computer." (Section V); how a local
#   interior-point solver updates its barrier is not stated. A reading of the local solver only.
solver:
  options:
    mu_strategy: monotone

# @package _global_
# Reading `hold_rest`: the first guess (and the hold strategy) rests at the current position with
# zero velocities (the default copies the current state, velocity included, to every node).
#
# For and against: the paper states nothing about fmincon's initial guess; all it says of the
#   solver is "The simulations were carried out in MATLAB with the fmincon solver on a standard
#   desktop computer." (Section V). A reading of the local solver only: the globally optimal MPC
#   takes no guess.
guess:
  hold: rest

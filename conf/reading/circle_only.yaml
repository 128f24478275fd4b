# @package _global_
# Not a reading of an open point: the scenario the paper's sentence speaks of, the circular
# obstacle alone (the ellipse removed), to decide the claim that passing it above is then
# cheapest. Used by conf/paper/claims.yaml's claim `circle_only_above` only.
#
# "If only the circular obstacle were present, this would be the behavior with the lowest cost."
#   (Section V-C, of the standard MPC passing above); "However, the circular obstacle is
#   positioned in such a way (y_1^* < 0) that it is more rewarding to pass it above." (Section V-A)
scenario:
  obstacles:
    - {name: circle, a: 1.5, b: 1.5, x: 10.0, y: -0.1}

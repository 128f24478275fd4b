# @package _global_
# Reading `zci_standstill`: Z_CI read as standstill, the last coarse input v_{k_f-1} = 0 (the
# default reads it as the positions only, |p_y| <= 5). Changes the OCP of the rows with a coarse
# segment and a CI set there (gran, proposed).
#
# For: "the control invariant set Z_CI is defined as in (CIconstraint)" (Section V-A) with
#   (CIconstraint) "v_x = 0, v_y = 0, -5 <= p_y <= 5": for the coarse model v = [v_x, v_y] is the
#   input; "This ensures that at the end of the first horizon segment, the robot can come to a
#   standstill, which avoids any constraint violations."
# Against: Z_CI is a set of coarse states: "with the terminal constraint z(k_f) ∈ Z_f ⊆ Z"
#   (Section II-A) and "so that for all x_k ∈ X_CI, it follows that z_k ∈ Z_CI" (Assumption 3); the
#   coarse state z = [p_x, p_y] has no velocity.
scenario:
  models:
    coarse:
      ci_input_zero: true

# @package _global_
# Reading `vks_free`: v_{k_s}, the coarse segment's first input, is a decision variable of its own
# within V (the coarse input bounds); z_{k_s} still comes from x_{k_s} through the projection, and
# no projected row constrains v_{k_s}. Changes the OCP of every row with a later segment (gran,
# proposed; NUSH's identity projection already leaves its first 0.4 s input free).
#
# For: "[U_t, V_t] = [u_{0|t}, ..., u_{k_s|t}, v_{k_s|t}, ..., v_{(k_f-1)|t}]" (Definition of
#   recursive feasibility: v_{k_s} is listed among the decision variables, as in the OCP's
#   "min over {u_0, ..., u_{k_s}}, {v_{k_s}, ..., v_{k_f-1}}"); "The input u_{k_s} is necessary to
#   evaluate (MPC_Proj)." and "Note that u_{k_s|t} is not part of the cost function and does not
#   guarantee x_{(k_s+1)|t} ∈ X_CI, but is necessary to evaluate (MPC_Proj)." (Section III: an input
#   at k_s that shapes the projection's v); "Given Assumption 3, z_{k_s} ∈ Z_CI and v_{k_s} exists."
#   (proof of Theorem 1: v_{k_s} is chosen, not given).
# Against: the study's projection matrix (eq. sim_projection) takes v = (v_x, v_y) from x and has
#   zero columns for u, and "(z_{k_s}, v_{k_s}) = Proj(x_{k_s}, u_{k_s}) ⊆ Z × V" (eq. MPC_Proj):
#   with X_CI at k_s (v_x = v_y = 0) that fixes v_{k_s} = 0.
controller:
  boundary_input: free

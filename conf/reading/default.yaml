# @package _global_
# Reading `default`: mgmpc's defaults for the points the paper leaves open (nothing changed):
# v_{k_s} from the projection, Z_CI as the positions only, the first guess holding the current
# state, IPOPT's adaptive barrier update, fmincon_like with fmincon's default limits.
#
# v_{k_s} from the projection. For: "(z_{k_s}, v_{k_s}) = Proj(x_{k_s}, u_{k_s}) ⊆ Z × V"
#   (eq. MPC_Proj), and the study's projection matrix (eq. sim_projection) maps (x, u) onto
#   (z, v) with v = (v_x, v_y) of x and zero columns for u. Against: see vks_free.yaml.
# Z_CI as the positions only. For: "A control invariant set Z_CI can be obtained, so that for all
#   x_k ∈ X_CI, it follows that z_k ∈ Z_CI." (Assumption 3: a set of coarse states z = [p_x, p_y],
#   which have no velocity); "there is a certain degree of freedom to select Z_CI" (Section IV).
#   Against: see zci_standstill.yaml.

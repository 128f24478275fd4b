# The proposed scheme: detailed 10 x 0.2 s with X_CI at k_s, coarse 3 x 0.4 s with Z_CI at k_f.
# Q~_f = diag(2, 10), R~_f = diag(0.02, 0.02) as printed (they equal the dt scaling of Q_f, R_f).
# The coarse tail as Table I prints it, which is also the text's "k_f = 16" counted in base steps
# of 0.2 s (10 x 0.2 s + 3 x 0.4 s = 3.2 s = 16 x 0.2 s); counted in prediction steps the same
# "k_f = 16" is 6 x 0.4 s: proposed_6x04.yaml. Neither is "the text's"; both are readings of it.
# For this reading: Table I, proposed MPC: k_s = 10, Delta t_1 = 0.2, k_f - k_s = 3 (cor.),
#   Delta t_2 = 0.4; "While the horizon of the proposed method and MPC with models of different
#   granularity covers the same horizon, less decision variables are necessary for the proposed
#   approach." (Section V-B)
# Against it: "Between k_s = 10 and the long-term horizon k_f = 16 the increased sampling time
#   Delta t_2 = 0.4 is chosen" (Section V-B), if k counts prediction steps.
name: proposed
label: proposed MPC
segments:
  - {model: detailed, dt: 0.2, steps: 10, terminal_set: ci}
  - {model: coarse, dt: 0.4, steps: 3, terminal_set: ci, Q: [2.0, 10.0], R: [0.02, 0.02]}

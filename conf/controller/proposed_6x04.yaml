# The proposed scheme with its coarse tail read as 6 steps of 0.4 s: "k_f = 16" counted in
# prediction steps (10 detailed + 6 coarse), 10 x 0.2 s + 6 x 0.4 s = 4.4 s. The other reading
# of the same "k_f = 16", counted in base steps of 0.2 s (10 x 0.2 s + 3 x 0.4 s = 3.2 s), is
# Table I's 3 x 0.4 s: proposed.yaml. Neither is "the text's"; both are readings of it.
# For this reading: "Between k_s = 10 and the long-term horizon k_f = 16 the increased sampling
#   time Delta t_2 = 0.4 is chosen" (Section V-B, the proposed MPC scheme).
# Against it: Table I prints k_f - k_s = 3 (cor.), Delta t_2 = 0.4 for the proposed MPC; "While
#   the horizon of the proposed method and MPC with models of different granularity covers the
#   same horizon, less decision variables are necessary for the proposed approach." (gran covers
#   3.2 s; 6 x 0.4 s covers 4.4 s and has as many decision variables as gran, 88).
# Weights and CI sets as in proposed.yaml.
name: proposed_6x04
label: proposed MPC (6 × 0.4 s tail)
segments:
  - {model: detailed, dt: 0.2, steps: 10, terminal_set: ci}
  - {model: coarse, dt: 0.4, steps: 6, terminal_set: ci, Q: [2.0, 10.0], R: [0.02, 0.02]}

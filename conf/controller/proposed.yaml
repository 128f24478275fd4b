# The proposed scheme: detailed 10 x 0.2 s with X_CI at k_s, coarse 3 x 0.4 s with Z_CI at k_f.
# Q~_f = diag(2, 10), R~_f = diag(0.02, 0.02) as printed (they equal the dt scaling of Q_f, R_f).
name: proposed
label: proposed MPC
segments:
  - {model: detailed, dt: 0.2, steps: 10, terminal_set: ci}
  - {model: coarse, dt: 0.4, steps: 3, terminal_set: ci, Q: [2.0, 10.0], R: [0.02, 0.02]}

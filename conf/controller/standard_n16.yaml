# Standard MPC, N = 16 x 0.2 s, X_CI at k = N (Table I, row 3).
name: standard_n16
label: standard MPC (N=16)
segments:
  - {model: detailed, dt: 0.2, steps: 16, terminal_set: ci}

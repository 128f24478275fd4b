# Standard MPC, N = 10 x 0.2 s, X_CI at k = N (Table I, row 1).
name: standard_n10
label: standard MPC (N=10)
segments:
  - {model: detailed, dt: 0.2, steps: 10, terminal_set: ci}

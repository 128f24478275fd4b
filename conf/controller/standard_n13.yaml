# Standard MPC, N = 13 x 0.2 s, X_CI at k = N (Table I, row 2).
name: standard_n13
label: standard MPC (N=13)
segments:
  - {model: detailed, dt: 0.2, steps: 13, terminal_set: ci}

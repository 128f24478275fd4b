# Standard MPC, N = 8 x 0.4 s, X_CI at k = N (Table I, row 4). The plant still steps 0.2 s: the
# first predicted input is applied for one plant step.
name: standard_n8_dt04
label: standard MPC (N=8, dt=0.4)
segments:
  - {model: detailed, dt: 0.4, steps: 8, terminal_set: ci}

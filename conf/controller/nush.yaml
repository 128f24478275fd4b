# NUSH MPC (Tan et al.): one detailed model, 10 x 0.2 s then 3 x 0.4 s; X_CI at the end of the
# horizon only. A single non-uniform horizon: no terminal cost at k_s, V at k_f.
name: nush
label: NUSH MPC
segments:
  - {model: detailed, dt: 0.2, steps: 10, terminal_set: none, terminal_cost: false}
  - {model: detailed, dt: 0.4, steps: 3, terminal_set: ci}

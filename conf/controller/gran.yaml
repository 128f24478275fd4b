# MPC with models of different granularity (Baethge et al.): detailed 10 x 0.2 s, coarse
# 6 x 0.2 s; Z_CI at k_f only; V_s(x_ks) and V_f(z_kf).
name: gran
label: gran. MPC
segments:
  - {model: detailed, dt: 0.2, steps: 10, terminal_set: none}
  - {model: coarse, dt: 0.2, steps: 6, terminal_set: ci}

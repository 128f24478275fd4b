# Granular MPC covering the same time as h_proposed: detailed k_s x dt1 (no CI), then coarse
# steps of dt1 covering n_long x dt2, Z_CI at k_f.
name: gran
label: gran. MPC (equal covered time)
params: {k_s: 10, dt1: 0.2, n_long: 3, dt2: 0.4}
segments:
  - model: detailed
    dt: ${controller.params.dt1}
    steps: ${controller.params.k_s}
    terminal_set: none
  - model: coarse
    dt: ${controller.params.dt1}
    steps: ${mgmpc.steps:${controller.params.dt1},${controller.params.n_long},${controller.params.dt2}}
    terminal_set: ci

# Standard MPC covering the same time as h_proposed: one detailed segment of dt1 steps covering
# k_s x dt1 + n_long x dt2, X_CI at k = N.
name: standard
label: standard MPC (equal covered time)
params: {k_s: 10, dt1: 0.2, n_long: 3, dt2: 0.4}
segments:
  - model: detailed
    dt: ${controller.params.dt1}
    steps: ${mgmpc.steps:${controller.params.dt1},${controller.params.k_s},${controller.params.dt1},${controller.params.n_long},${controller.params.dt2}}
    terminal_set: ci

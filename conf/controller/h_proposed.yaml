# The proposed scheme with its horizon as parameters (conf/experiment/horizon.yaml):
# detailed k_s x dt1 with X_CI at k_s, then coarse n_long x dt2 with Z_CI at k_f.
# Stage weights of the coarse segment are the dt-scaled ones (for dt2 = 0.4 the printed values).
name: proposed
label: proposed MPC (k_s, n_long, dt2 swept)
params: {k_s: 10, dt1: 0.2, n_long: 3, dt2: 0.4}
segments:
  - model: detailed
    dt: ${controller.params.dt1}
    steps: ${controller.params.k_s}
    terminal_set: ci
  - model: coarse
    dt: ${controller.params.dt2}
    steps: ${controller.params.n_long}
    terminal_set: ci

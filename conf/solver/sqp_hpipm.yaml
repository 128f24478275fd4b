# CasADi sqpmethod (line-search SQP, exact Hessian) with hpipm, a Riccati-based interior-point
# QP solver, on the OCP's stages (N, nx, nu, ng per stage come from the OCP, not from here):
# cost per SQP iteration linear in the horizon. hpipm needs a convex QP, so the Hessian's
# eigenvalues below convexify_margin are clipped (as for sqp with qrqp).
# qpsol_options are the CasADi hpipm interface's (hpipm: {mode, mu0, iter_max, ...}).
# Measured 2026-12-14, 50-step closed loops of the Table I rows: V* = IPOPT's on 6 rows
# (standard_n16 +0.02 %), proposed +0.56 % (another local solution from step 7 on, one fatrop
# also reaches from the same guess); mode robust and speed gave the same V*, speed 3 failed
# solves on proposed, balance none. Horizon scaling (10-step loops, k_s 10..160): fitted
# exponent 0.35-0.41 (fatrop_c 1.31-1.33 in the same interleaved runs).
name: sqp_hpipm
options:
  convexify_strategy: eigen-clip
  convexify_margin: 1.0e-6
  max_iter: 100
  tol_pr: 1.0e-6
  tol_du: 1.0e-6
  min_step_size: 1.0e-14
  qpsol_options:
    hpipm:
      mode: balance

# CasADi sqpmethod: line-search SQP with the exact Hessian and a sparse QP solver per iteration.
# The obstacles make the Lagrangian's Hessian indefinite; qrqp needs a convex QP, so eigenvalues
# below convexify_margin are clipped. Other QP plugins (qpsol=...), proposed row, 50 steps
# (2026-12-14): daqp V* 5529.8, 5 failed solves; hpipm V* 5555.6 (+0.6 % vs IPOPT), 1 failed;
# proxqp 19 failed; osqp fails every solve (the robot never moves). qrqp: V* = IPOPT's, 3 failed.
name: sqp
options:
  qpsol: qrqp
  convexify_strategy: eigen-clip
  convexify_margin: 1.0e-6
  max_iter: 100
  tol_pr: 1.0e-6
  tol_du: 1.0e-6
  min_step_size: 1.0e-14
  qpsol_options: {}

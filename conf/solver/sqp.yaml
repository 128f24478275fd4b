# CasADi sqpmethod: line-search SQP with the exact Hessian and a sparse QP solver per iteration.
# The obstacles make the Lagrangian's Hessian indefinite; qrqp needs a convex QP, so eigenvalues
# below convexify_margin are clipped. Other QP plugins: hpipm, osqp, daqp, proxqp (qpsol=...).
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

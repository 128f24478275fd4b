# A stand-in of MATLAB fmincon's default algorithm class, not fmincon (mgmpc/solvers/fmincon_like.py):
# a barrier method with direct (factorised) steps and a line search, a dense quasi-Newton (BFGS)
# Hessian of the Lagrangian, forward finite-difference gradients with fmincon's step, every
# evaluation of objective + constraints counted as fmincon's funcCount. method: ipopt (IPOPT on
# the finite-difference black box; closer to fmincon) or trust-constr (SciPy's Byrd-Hribar-Nocedal
# trust-region barrier SQP, projected-CG steps); measured against each other in reports/bench.md.
# The other options are fmincon's names with fmincon's defaults (optimoptions('fmincon')).
name: fmincon_like
options:
  method: ipopt
  OptimalityTolerance: 1.0e-6     # relative to max(1, ||grad f(x0)||_inf), as fmincon's interior point
  ConstraintTolerance: 1.0e-6
  StepTolerance: 1.0e-10          # trust-constr only (IPOPT has no step tolerance)
  MaxIterations: 1000
  MaxFunctionEvaluations: 3000

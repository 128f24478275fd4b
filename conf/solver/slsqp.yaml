# SciPy's SLSQP (dense SQP, BFGS Hessian approximation; fmincon's 'sqp' algorithm is of this kind),
# not fmincon (mgmpc/solvers/slsqp.py). Derivatives by forward differences with fmincon's step and
# evaluations counted as for fmincon_like; fmincon's option names and defaults, OptimalityTolerance
# as SLSQP's ftol, ConstraintTolerance checked on the result, StepTolerance unused.
name: slsqp
options:
  OptimalityTolerance: 1.0e-6
  ConstraintTolerance: 1.0e-6
  StepTolerance: 1.0e-10
  MaxIterations: 1000
  MaxFunctionEvaluations: 3000

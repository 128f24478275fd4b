# IPOPT (interior point), the closest analogue of fmincon's default algorithm.
name: ipopt
options:
  max_iter: 1000
  tol: 1.0e-8
  acceptable_tol: 1.0e-6
  mu_strategy: adaptive

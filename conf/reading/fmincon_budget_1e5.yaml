# @package _global_
# Reading `fmincon_budget_1e5`: fmincon_like with 100000 evaluations of objective and constraints
# per solve instead of fmincon's default 3000 (MaxIterations stays fmincon's 1000). For
# solver=fmincon_like only: a budget that lets every solve converge (with 3000, gran's loop with
# multiple shooting stops at the budget on most steps).
#
# For: nothing in the paper says fmincon's defaults were kept; its closed loops all converge to
#   the target ("All three controllers reach the target state eventually"), and a loop that stops
#   at the evaluation budget on most steps is not the paper's gran (Table I: 5.6e3, as proposed).
# Against: "The simulations were carried out in MATLAB with the fmincon solver on a standard
#   desktop computer." (Section V): fmincon with no option stated, i.e. its defaults
#   (MaxFunctionEvaluations 3000 for the interior-point algorithm).
solver:
  options:
    MaxFunctionEvaluations: 100000

"""IPOPT through CasADi: a line-search interior-point method with the exact Hessian of the
Lagrangian (CasADi's automatic differentiation) and a sparse direct linear solver (MUMPS).

Not fmincon's algorithm: fmincon's default is also an interior-point method, but with a dense
BFGS approximation of the Hessian and gradients by forward finite differences.
"""

from __future__ import annotations

import casadi as ca

from mgmpc.solvers.common import TIMED, Structure, nlpsol
from mgmpc.solvers.schema import ITERATIONS, POSITIVE, TOLERANCE, Choice, Integer, Number, Table

PLUGIN = "ipopt"
# Silent and timed; everything else comes from conf/solver/ipopt.yaml.
BASE_OPTIONS = {**TIMED, "ipopt.print_level": 0, "ipopt.sb": "yes"}
YES_NO = Choice(("yes", "no"))
# IPOPT's options that mgmpc passes on (IPOPT's names and ranges; its documentation lists more)
OPTIONS = Table(
    "ipopt",
    {
        "max_iter": ITERATIONS,
        "tol": TOLERANCE,
        "acceptable_tol": TOLERANCE,
        "acceptable_iter": ITERATIONS,
        "acceptable_constr_viol_tol": TOLERANCE,
        "acceptable_dual_inf_tol": TOLERANCE,
        "acceptable_compl_inf_tol": TOLERANCE,
        "constr_viol_tol": TOLERANCE,
        "dual_inf_tol": TOLERANCE,
        "compl_inf_tol": TOLERANCE,
        "mu_strategy": Choice(("monotone", "adaptive")),
        "mu_oracle": Choice(("probing", "loqo", "quality-function")),
        "mu_init": POSITIVE,
        "mu_min": POSITIVE,
        "bound_push": Number(0.0, 0.5),
        "bound_frac": Number(0.0, 0.5),
        "max_cpu_time": Number(0.0, 1e7),
        "max_wall_time": Number(0.0, 1e7),
        "linear_solver": Choice(
            (
                "mumps",
                "ma27",
                "ma57",
                "ma77",
                "ma86",
                "ma97",
                "pardiso",
                "pardisomkl",
                "spral",
                "wsmp",
            )
        ),
        "hessian_approximation": Choice(("exact", "limited-memory")),
        "limited_memory_max_history": Integer(0, 10**6),
        "nlp_scaling_method": Choice(("none", "gradient-based", "equilibration-based")),
        "fixed_variable_treatment": Choice(
            ("make_parameter", "make_parameter_nodual", "make_constraint", "relax_bounds")
        ),
        "warm_start_init_point": YES_NO,
        "print_level": Integer(0, 12),
    },
)


def nlpsol_options(options: dict, structure: Structure | None = None) -> dict:
    """CasADi options of the plugin; ``options`` are IPOPT's own option names."""
    opts = dict(BASE_OPTIONS)
    opts.update({f"ipopt.{k}": v for k, v in options.items()})
    return opts


def build(nlp, options: dict, structure: Structure | None = None) -> ca.Function:
    """Return ``nlpsol('ocp', 'ipopt', nlp, ...)``."""
    return nlpsol("ipopt", PLUGIN, nlp, nlpsol_options(options, structure))

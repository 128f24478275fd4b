"""CasADi's ``sqpmethod`` (line-search SQP, exact Hessian) with a sparse QP solver.

The obstacle constraints make the Hessian of the Lagrangian indefinite; QP solvers that need a
convex QP (qrqp, osqp, daqp) get it convexified (``convexify_strategy``), see conf/solver/sqp.yaml.
"""

from __future__ import annotations

import casadi as ca

from mgmpc.solvers.common import TIMED, Structure, nlpsol, require_plugin
from mgmpc.solvers.schema import (
    ITERATIONS,
    POSITIVE,
    TOLERANCE,
    Choice,
    ChosenBy,
    Fixed,
    Flag,
    Integer,
    Number,
    Table,
)

PLUGIN = "sqpmethod"
BASE_OPTIONS = {
    **TIMED,
    "print_header": False,
    "print_iteration": False,
    "print_status": False,
    "error_on_fail": False,
}
# Silence and no exceptions on a failed QP (sqpmethod reports it in its return status).
QPSOL_BASE = {
    "qrqp": {"print_iter": False, "print_header": False, "print_info": False},
    "osqp": {"osqp": {"verbose": False}},
    "hpipm": {},
    "daqp": {},
    "proxqp": {},
}


NOT_RAISING = Fixed("mgmpc keeps it false: a failed QP is a failed solve, recorded")
HPIPM = Table(
    "hpipm",
    {
        "mode": Choice(("speed_abs", "speed", "balance", "robust")),
        "mu0": POSITIVE,
        "iter_max": ITERATIONS,
        "tol_stat": TOLERANCE,
        "tol_eq": TOLERANCE,
        "tol_ineq": TOLERANCE,
        "tol_comp": TOLERANCE,
        "reg_prim": POSITIVE,
        "warm_start": Integer(0, 1),
        "pred_corr": Integer(0, 1),
    },
)
# The QP plugins' options (CasADi's names), by plugin
QP_OPTIONS = {
    "qrqp": Table(
        "qrqp",
        {
            "max_iter": ITERATIONS,
            "constr_viol_tol": TOLERANCE,
            "dual_inf_tol": TOLERANCE,
            "min_lam": Number(0.0, 1e10, low_open=False),
            "print_iter": Flag(),
            "print_header": Flag(),
            "print_info": Flag(),
            "error_on_fail": NOT_RAISING,
        },
    ),
    "osqp": Table(
        "osqp",
        {
            "osqp": Table(
                "osqp's own",
                {
                    "eps_abs": TOLERANCE,
                    "eps_rel": TOLERANCE,
                    "max_iter": ITERATIONS,
                    "polish": Flag(),
                    "verbose": Flag(),
                },
            ),
            "warm_start_primal": Flag(),
            "warm_start_dual": Flag(),
            "error_on_fail": NOT_RAISING,
        },
    ),
    "hpipm": Table("hpipm", {"hpipm": HPIPM, "error_on_fail": NOT_RAISING}),
    "daqp": Table("daqp", {"error_on_fail": NOT_RAISING}),
    "proxqp": Table(
        "proxqp",
        {
            "proxqp": Table(
                "proxqp's own",
                {"eps_abs": TOLERANCE, "eps_rel": TOLERANCE, "max_iter": ITERATIONS},
            ),
            "error_on_fail": NOT_RAISING,
        },
    ),
}
# sqpmethod's options (CasADi's names)
SQP_OPTIONS = {
    "convexify_strategy": Choice(("NONE", "regularize", "eigen-reflect", "eigen-clip")),
    "convexify_margin": Number(0.0, 1e10, low_open=False),
    "max_iter": ITERATIONS,
    "max_iter_ls": ITERATIONS,
    "max_iter_eig": ITERATIONS,
    "tol_pr": TOLERANCE,
    "tol_du": TOLERANCE,
    "min_step_size": Number(0.0, 1.0),
    "hessian_approximation": Choice(("exact", "limited-memory")),
    "lbfgs_memory": Integer(1, 10**4),
    "c1": Number(0.0, 1.0),
    "beta": Number(0.0, 1.0),
    "merit_memory": Integer(1, 10**4),
    "init_feasible": Flag(),
    "elastic_mode": Flag(),
    "error_on_fail": NOT_RAISING,
}
OPTIONS = Table(
    "sqp",
    {
        **SQP_OPTIONS,
        "qpsol": Choice(tuple(QPSOL_BASE)),
        "qpsol_options": ChosenBy("qpsol", "qrqp", QP_OPTIONS),
    },
)


def nlpsol_options(options: dict, structure: Structure | None = None) -> dict:
    """CasADi options of ``sqpmethod``; ``qpsol`` names the QP plugin, ``qpsol_options`` its own."""
    opts = {**BASE_OPTIONS, **options}
    qpsol = opts.setdefault("qpsol", "qrqp")
    base = QPSOL_BASE.get(qpsol, {})
    qp_opts = {"error_on_fail": False, **base, **(options.get("qpsol_options") or {})}
    for key, val in base.items():  # merge nested plugin dicts (osqp: {...}) instead of replacing
        if isinstance(val, dict) and isinstance(qp_opts.get(key), dict):
            qp_opts[key] = {**val, **qp_opts[key]}
    opts["qpsol_options"] = qp_opts
    return opts


def build(nlp, options: dict, structure: Structure | None = None) -> ca.Function:
    """Return ``nlpsol('ocp', 'sqpmethod', nlp, ...)``."""
    opts = nlpsol_options(options, structure)
    require_plugin("sqp", "conic", opts["qpsol"])
    return nlpsol("sqp", PLUGIN, nlp, opts)

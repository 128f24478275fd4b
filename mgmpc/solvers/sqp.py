"""CasADi's ``sqpmethod`` (line-search SQP, exact Hessian) with a sparse QP solver.

The obstacle constraints make the Hessian of the Lagrangian indefinite; QP solvers that need a
convex QP (qrqp, osqp, daqp) get it convexified (``convexify_strategy``), see conf/solver/sqp.yaml.
"""

from __future__ import annotations

import casadi as ca

from mgmpc.solvers.common import TIMED, Structure, nlpsol, require_plugin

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

"""fatrop through CasADi: a structure-exploiting interior-point method for optimal control.

With ``structure_detection: auto`` CasADi finds the stages from the stage-wise order of w and g
that :func:`mgmpc.mpc.ocp.build_ocp` uses (also across the 4 -> 2 state change at a segment
boundary); it needs to know which constraints are equalities, passed as ``equality``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from mgmpc.solvers.common import TIMED, SolverBuildError, Structure, condense, nlpsol
from mgmpc.solvers.schema import (
    ITERATIONS,
    POSITIVE,
    TOLERANCE,
    Choice,
    Fixed,
    Flag,
    Integer,
    Number,
    Table,
)

PLUGIN = "fatrop"
BASE_OPTIONS = {**TIMED, "structure_detection": "auto", "fatrop": {"print_level": 0}}
# CasADi's options of the plugin, and fatrop's own under `fatrop` (those fatrop 1.1 accepts)
OPTIONS = Table(
    "fatrop",
    {
        "structure_detection": Choice(("auto", "manual", "none")),
        "equality": Fixed("the OCP's equality list (mgmpc.mpc.ocp) goes here"),
        "fatrop": Table(
            "fatrop's own",
            {
                "max_iter": ITERATIONS,
                "tol": TOLERANCE,
                "acceptable_iter": ITERATIONS,
                "constr_viol_tol": TOLERANCE,
                "compl_inf_tol": TOLERANCE,
                "mu_init": POSITIVE,
                "bound_push": Number(0.0, 0.5),
                "bound_frac": Number(0.0, 0.5),
                "max_soc": Integer(0, 100),
                "kappa_soc": Number(0.0, 1.0),
                "lam_max": POSITIVE,
                "mu_allow_fast_monotone_decrease": Flag(),
                "print_level": Integer(0, 10),
            },
        ),
    },
)


def nlpsol_options(options: dict, structure: Structure | None = None) -> dict:
    """CasADi options of the plugin: ``options`` are CasADi's fatrop options, with fatrop's own
    under the key ``fatrop``."""
    opts = {**BASE_OPTIONS, **options}
    opts["fatrop"] = {**BASE_OPTIONS["fatrop"], **(options.get("fatrop") or {})}
    if opts.get("structure_detection") == "auto" and "equality" not in opts:
        if structure is None or not structure.equality:
            raise SolverBuildError(
                "solver fatrop: structure_detection 'auto' needs the equality list of the OCP "
                "(pass structure=Structure(equality=...))"
            )
        opts["equality"] = [bool(e) for e in structure.equality]
    return opts


def check_options(opts: dict, backend: str) -> None:
    """fatrop reads its own options only when first called: solve a three-variable OCP with the
    same options once, so a bad option fails at build time, not at the first closed-loop step.

    (The OCP's own solver is never called here: after a first call on other bounds, CasADi 3.8.2's
    fatrop interface falls back to fatrop's defaults for later calls.)
    """
    x = ca.SX.sym("w", 3)  # x_0, u_0, x_1 with x_1 = x_0 + u_0
    probe_opts = {
        **TIMED,
        "structure_detection": "auto",
        "equality": [True],
        "fatrop": {**opts.get("fatrop", {}), "print_level": 0},
    }
    try:
        probe = ca.nlpsol(
            "probe", PLUGIN, {"x": x, "f": ca.sumsqr(x), "g": x[2] - x[0] - x[1]}, probe_opts
        )
        probe(x0=np.zeros(3), lbg=0.0, ubg=0.0)
    except RuntimeError as exc:
        msg = condense(exc)
        if "option" in msg.lower():
            raise SolverBuildError(f"solver {backend}: {msg}") from None


def build(nlp, options: dict, structure: Structure | None = None) -> ca.Function:
    """Return ``nlpsol('ocp', 'fatrop', nlp, ...)``."""
    opts = nlpsol_options(options, structure)
    check_options(opts, "fatrop")
    return nlpsol("fatrop", PLUGIN, nlp, opts)

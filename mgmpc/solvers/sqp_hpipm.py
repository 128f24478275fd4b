"""CasADi's ``sqpmethod`` with hpipm as the QP solver, given the OCP's stage structure.

hpipm solves each QP by a Riccati recursion over the stages, so one SQP iteration costs time
linear in the horizon (qrqp, the ``sqp`` backend's default, works on the whole sparse KKT system
and grows much faster). CasADi's hpipm interface takes the stages as options ``N``, ``nx``,
``nu``, ``ng`` (per node: states, inputs, constraints besides the dynamics) with w ordered
x_0, u_0, x_1, ... and g stage by stage, each stage's dynamics gap first: the layout of
:func:`mgmpc.mpc.ocp.build_ocp`, sizes from :func:`mgmpc.solvers.common.stage_sizes`. The state
dimension may change between stages (4 -> 2 at the segment boundary).

hpipm needs a convex QP: the obstacles make the Lagrangian's Hessian indefinite, so
``convexify_strategy`` is required (conf/solver/sqp_hpipm.yaml clips eigenvalues, per the
Hessian's diagonal blocks, which keeps the stage structure).
"""

from __future__ import annotations

import casadi as ca

from mgmpc.solvers import sqp
from mgmpc.solvers.common import SolverBuildError, Structure, nlpsol, require_plugin
from mgmpc.solvers.schema import Choice, Fixed, Table

QPSOL = "hpipm"
STAGE_KEYS = ("N", "nx", "nu", "ng")
OPTIONS = Table(
    "sqp_hpipm",
    {
        **sqp.SQP_OPTIONS,
        "qpsol": Choice((QPSOL,)),
        "qpsol_options": Table(
            "hpipm",
            {
                "hpipm": sqp.HPIPM,
                "error_on_fail": sqp.NOT_RAISING,
                **{k: Fixed("the stage sizes come from the OCP") for k in STAGE_KEYS},
            },
        ),
    },
)


def nlpsol_options(options: dict, structure: Structure | None = None) -> dict:
    """Options of ``sqpmethod``: ``options`` (as for the ``sqp`` backend, ``qpsol_options`` are
    hpipm's CasADi options) with ``qpsol: hpipm`` and the stage sizes of ``structure``."""
    if options.get("qpsol", QPSOL) != QPSOL:
        raise SolverBuildError(f"solver sqp_hpipm: qpsol is hpipm, not '{options['qpsol']}'")
    given = [k for k in STAGE_KEYS if k in (options.get("qpsol_options") or {})]
    if given:
        raise SolverBuildError(f"solver sqp_hpipm: qpsol_options {given} come from the OCP")
    if options.get("convexify_strategy", "NONE") in ("NONE", "none", None):
        raise SolverBuildError(
            "solver sqp_hpipm: needs convexify_strategy (the Hessian is indefinite, hpipm "
            "needs a convex QP)"
        )
    if structure is None or not structure.nu:
        raise SolverBuildError(
            "solver sqp_hpipm: needs the stage sizes of the OCP "
            "(pass structure=Structure(nx=..., nu=..., ng=...))"
        )
    opts = sqp.nlpsol_options({**options, "qpsol": QPSOL}, structure)
    opts["qpsol_options"].update(
        N=structure.n_stages,
        nx=[int(n) for n in structure.nx],
        nu=[int(n) for n in structure.nu],
        ng=[int(n) for n in structure.ng],
    )
    return opts


def build(nlp, options: dict, structure: Structure | None = None) -> ca.Function:
    """Return ``nlpsol('ocp', 'sqpmethod', nlp, ...)`` with hpipm on the stages of ``structure``."""
    opts = nlpsol_options(options, structure)
    require_plugin("sqp_hpipm", "conic", QPSOL)
    return nlpsol("sqp_hpipm", sqp.PLUGIN, nlp, opts)

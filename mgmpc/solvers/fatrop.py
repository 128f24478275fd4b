"""fatrop through CasADi: a structure-exploiting interior-point method for optimal control.

With ``structure_detection: auto`` CasADi finds the stages from the stage-wise order of w and g
that :func:`mgmpc.ocp.build_ocp` uses (also across the 4 -> 2 state change at a segment
boundary); it needs to know which constraints are equalities, passed as ``equality``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from mgmpc.solvers.common import TIMED, SolverBuildError, Structure, condense, nlpsol

PLUGIN = "fatrop"
BASE_OPTIONS = {**TIMED, "structure_detection": "auto", "fatrop": {"print_level": 0}}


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


def check_options(solver: ca.Function, backend: str, structure: Structure | None) -> None:
    """fatrop reads its own options only when first called: call once on a neutral problem so a
    bad option fails at build time, not at the first closed-loop step."""
    eq = np.asarray(structure.equality if structure else [], bool)
    ng = solver.size1_in("lbg")
    if eq.size != ng:
        eq = np.zeros(ng, bool)
    try:
        solver(
            x0=np.zeros(solver.size1_in("x0")),
            p=np.zeros(solver.size1_in("p")),
            lbg=np.where(eq, 0.0, -np.inf),
            ubg=np.where(eq, 0.0, np.inf),
        )
    except RuntimeError as exc:
        msg = condense(exc)
        if "option" in msg.lower():
            raise SolverBuildError(f"solver {backend}: {msg}") from None


def build(nlp, options: dict, structure: Structure | None = None) -> ca.Function:
    """Return ``nlpsol('ocp', 'fatrop', nlp, ...)``."""
    solver = nlpsol("fatrop", PLUGIN, nlp, nlpsol_options(options, structure))
    check_options(solver, "fatrop", structure)
    return solver

"""Solver backends: each module builds a CasADi ``nlpsol`` from the NLP and its config options.

``SOLVERS`` maps the names accepted in ``solver.name`` to their build functions.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca

from mgmpc.solvers import ipopt

SOLVERS: dict[str, Callable[[dict, dict], ca.Function]] = {
    "ipopt": ipopt.build,
}


def build_solver(name: str, nlp: dict, options: dict) -> ca.Function:
    """Build backend ``name`` for ``nlp`` (keys x, p, f, g) with config ``options``."""
    return SOLVERS[name](nlp, options)

"""Solver backends: each module builds a CasADi ``nlpsol`` from the NLP and its config options.

``SOLVERS`` maps the names accepted in ``solver.name`` to their modules, each a
:class:`~mgmpc.solvers.common.Backend`: ``build(nlp, options, structure=None)`` returns a
CasADi Function or (``fatrop_c``, ``global``, ``fmincon_like``, ``slsqp``) a
:class:`~mgmpc.solvers.common.Solver` with ``evaluator(lbx, ubx, lbg, ubg)``.
``structure`` carries what structure-exploiting backends need beyond the NLP itself
(:class:`Structure`); backends that do not need it ignore it.
A backend that cannot be built raises :class:`SolverBuildError` (a one-line
:class:`~mgmpc.config.ConfigError`) naming what is missing or wrong.

Backends that need the stage-wise multiple-shooting layout (the stages of w and g) refuse a
single-shooting NLP (:func:`check_transcription`); the others take either.
"""

from __future__ import annotations

import casadi as ca

from mgmpc.solvers import (
    codegen,
    fatrop,
    fatrop_c,
    fmincon_like,
    gurobi,
    ipopt,
    slsqp,
    sqp,
    sqp_hpipm,
)
from mgmpc.solvers.common import Backend, Solver, SolverBuildError, Structure, plain
from mgmpc.solvers.schema import check_options as check_against

__all__ = [
    "SOLVERS",
    "Backend",
    "Solver",
    "SolverBuildError",
    "Structure",
    "build_solver",
    "check_options",
    "check_size",
    "check_transcription",
]

SOLVERS: dict[str, Backend] = {
    "ipopt": ipopt,
    "fatrop": fatrop,
    "sqp": sqp,
    "codegen": codegen,
    "fatrop_c": fatrop_c,
    "sqp_hpipm": sqp_hpipm,
    "global": gurobi,
    "fmincon_like": fmincon_like,
    "slsqp": slsqp,
}


# Backends that solve the OCP stage by stage (fatrop's structure detection, hpipm's stage sizes)
STAGEWISE = ("fatrop", "fatrop_c", "sqp_hpipm")


def needs_stages(name: str, options) -> bool:
    """Whether backend ``name`` with ``options`` needs the stage-wise multiple-shooting layout."""
    if name == "codegen":
        return ((options or {}).get("backend") or codegen.DEFAULTS["backend"]) in STAGEWISE
    return name in STAGEWISE


def check_transcription(name: str, options, transcription: str) -> None:
    """Raise :class:`SolverBuildError` (one line) if backend ``name`` cannot solve the OCP in
    ``transcription``."""
    if transcription == "single_shooting" and needs_stages(name, options):
        takers = sorted(n for n in SOLVERS if not needs_stages(n, {}))
        raise SolverBuildError(
            f"solver {name}: needs the stage-wise multiple-shooting layout, which "
            f"controller.transcription=single_shooting does not have (single shooting works "
            f"with {', '.join(takers)}, and codegen with backend ipopt or sqp)"
        )


def check_options(name: str, options, key: str = "solver.options") -> None:
    """Check ``options`` of backend ``name`` against its ``OPTIONS`` (types, finiteness, ranges;
    unknown names refused), before anything is built.

    Raises
    ------
    SolverBuildError
        One line naming the option by ``key`` (its config key), or the unknown backend.
    """
    if name not in SOLVERS:
        raise SolverBuildError(f"solver {name}: unknown backend, expected one of {sorted(SOLVERS)}")
    check_against(SOLVERS[name].OPTIONS, plain(options), key)


def check_size(name: str, n_vars: int) -> None:
    """Refuse an NLP of ``n_vars`` variables beyond what backend ``name`` states it can solve
    (its ``max_variables()``; backends without one are bounded by the horizon's own limits,
    :data:`mgmpc.config.MAX_HORIZON_STEPS`), before anything is built.

    Raises
    ------
    SolverBuildError
        One line naming the size, the limit and why.
    """
    limit = getattr(SOLVERS[name], "max_variables", None) if name in SOLVERS else None
    if limit is None:
        return
    most, why = limit()
    if n_vars > most:
        raise SolverBuildError(
            f"solver {name}: the OCP has {n_vars} variables, more than the {most} this backend "
            f"takes ({why}); shorten the horizon or choose another backend"
        )


def build_solver(
    name: str, nlp: dict, options: dict, structure: Structure | None = None
) -> ca.Function | fatrop_c.CompiledFatrop:
    """Build backend ``name`` for ``nlp`` (keys x, p, f, g) with config ``options``.

    Raises
    ------
    SolverBuildError
        One line naming the backend and what is missing (plugin, compiler, option).
    """
    check_options(name, options)
    check_size(name, int(nlp["x"].numel()))
    return SOLVERS[name].build(nlp, plain(options), structure)

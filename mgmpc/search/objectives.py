"""What a trial is told: two objectives and three constraints, from its run's verified record.

Objectives (both minimised): the closed-loop cost V* (``cost``) and a compute measure
(:data:`COMPUTE`, ``hydra.sweeper.compute``). The default, ``n_vars_iters``, is the mean over the
closed-loop steps of decision variables x solver iterations: it depends on the problem and the
solver's path only, not on the machine or its load. ``evaluations`` (objective and constraint
evaluations per step) needs a backend that reports them (``solver=fmincon_like``); ``solve_ms``
is the mean solve time, meaningful only for one fixed backend on an idle machine.

Constraints (Optuna's convention: feasible when every value is <= 0):

- ``failures``: solves that failed (count);
- ``obstacle``: how far the closed loop's deepest sample lies inside an obstacle,
  ``1 - min_clearance`` (the ellipse level of the samples, what the OCP constrains), less a
  tolerance ``obstacle_tol``; the straight line between two samples may cut a corner of an
  obstacle by design of every discrete-time MPC, so that depth (``max_penetration_m``) is
  reported beside, not constrained;
- ``reach``: the final distance to the target less ``scenario.reach_tol`` (<= 0: reached).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from mgmpc.config import ConfigError

CONSTRAINTS = ("failures", "obstacle", "reach")


def _evaluations(s: dict) -> float:
    if "func_count_mean" not in s:
        raise ConfigError(
            f"hydra.sweeper.compute: 'evaluations' needs a backend that reports function "
            f"evaluations (solver=fmincon_like); solver '{s.get('solver')}' does not"
        )
    return float(s["func_count_mean"])


COMPUTE: dict[str, Callable[[dict], float]] = {
    "n_vars_iters": lambda s: float(s["n_vars"]) * float(s["iters_mean"]),
    "evaluations": _evaluations,
    "solve_ms": lambda s: float(s["solve_ms_mean"]),
}


def check_compute(name: str) -> None:
    """Raise :class:`ConfigError` unless ``name`` is a compute measure."""
    if name not in COMPUTE:
        raise ConfigError(
            f"hydra.sweeper.compute: unknown '{name}', expected one of {sorted(COMPUTE)}"
        )


def objectives(summary: dict, compute: str) -> tuple[float, float] | None:
    """(V*, compute measure) of a verified record, or ``None`` if V* is not finite (a run of
    ``status: failed``)."""
    cost = float(summary.get("cost", math.nan))
    if summary.get("status") != "ok" or not math.isfinite(cost):
        return None
    return cost, COMPUTE[compute](summary)


def constraints(summary: dict, reach_tol: float, obstacle_tol: float) -> list[float]:
    """The three constraint values of :data:`CONSTRAINTS` (each <= 0 when it holds)."""
    return [
        float(summary["failures"]),
        (1.0 - float(summary["min_clearance"])) - obstacle_tol,
        float(summary["final_distance"]) - reach_tol,
    ]

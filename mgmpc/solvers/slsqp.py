"""``solver=slsqp``: SciPy's SLSQP (Kraft's sequential least-squares QP: a dense SQP with a BFGS
approximation of the Lagrangian's Hessian and an L1 line search), the other classic MATLAB-style
choice (fmincon's 'sqp' algorithm is of this kind). Not fmincon.

Derivatives, evaluation counting and limits as for ``fmincon_like`` (:mod:`mgmpc.solvers.blackbox`:
forward differences with fmincon's step, one evaluation = objective and constraints at one point),
with fmincon's option names: OptimalityTolerance is SLSQP's ``ftol`` (its one accuracy target, on
the objective's change and the optimality conditions), MaxIterations its ``maxiter``,
MaxFunctionEvaluations the black box's budget; ConstraintTolerance is checked on the result (a
solve whose constraints are violated by more is not a success); StepTolerance has no SLSQP
counterpart and is not used. SLSQP keeps the bounds at every iterate.
"""

from __future__ import annotations

import warnings

import numpy as np

from mgmpc.solvers.blackbox import (
    FMINCON_OPTIONS,
    BlackBox,
    DenseEvaluator,
    EvaluationLimit,
    Outcome,
    fmincon_options,
)
from mgmpc.solvers.blackbox import max_variables as max_variables  # the size it takes
from mgmpc.solvers.common import Structure
from mgmpc.solvers.schema import Table

BACKEND = "slsqp"
OPTIONS = Table(BACKEND, FMINCON_OPTIONS)
# SLSQP's exit modes -> (reason, CasADi-style unified return status); others: failed
STATUS = {
    0: ("OptimalityTolerance", "SOLVER_RET_SUCCESS"),
    9: ("MaxIterations", "SOLVER_RET_LIMITED"),
    4: ("Infeasible", "SOLVER_RET_INFEASIBLE"),  # inequality constraints incompatible
}


class Slsqp:
    """The ``slsqp`` backend for ``nlp`` with fmincon-named ``options``."""

    def __init__(self, nlp: dict, options: dict):
        self.box = BlackBox(nlp)
        self.options = fmincon_options(options)

    def evaluator(self, lbx, ubx, lbg, ubg) -> DenseEvaluator:
        return DenseEvaluator(self, lbx, ubx, lbg, ubg)

    def minimize(self, box: BlackBox, y0, lower, upper, ev: DenseEvaluator) -> Outcome:
        """One solve from ``y0`` within ``lower``/``upper`` and ``ev``'s constraint bounds, as
        SLSQP's equality (g = lbg) and inequality (g - lbg >= 0, ubg - g >= 0) constraints."""
        # SciPy's optimisers (0.4 s of imports) only where a solve needs them
        from scipy.optimize import Bounds, minimize

        o = self.options
        eq = ev.lbg == ev.ubg
        lo = np.flatnonzero(~eq & np.isfinite(ev.lbg))
        hi = np.flatnonzero(~eq & np.isfinite(ev.ubg))
        eq = np.flatnonzero(eq)
        sign = np.concatenate([np.ones(lo.size), -np.ones(hi.size)])
        rows, bound = np.concatenate([lo, hi]), np.concatenate([ev.lbg[lo], ev.ubg[hi]])
        last = {"y": np.asarray(y0, float), "nit": 0}

        def iterate(intermediate_result):
            last["y"], last["nit"] = intermediate_result.x, last["nit"] + 1

        constraints = [
            {
                "type": "ineq",
                "fun": lambda y: sign * (box.value(y)[1:][rows] - bound),
                "jac": lambda y: sign[:, None] * box.jacobian(y)[1:][rows],
            }
        ]
        if eq.size:
            constraints.append(
                {
                    "type": "eq",
                    "fun": lambda y: box.value(y)[1:][eq] - ev.lbg[eq],
                    "jac": lambda y: box.jacobian(y)[1:][eq],
                }
            )
        try:
            with warnings.catch_warnings():  # e.g. "Values in x were outside bounds"
                warnings.simplefilter("ignore")
                res = minimize(
                    lambda y: box.value(y)[0],
                    np.clip(y0, lower, upper),
                    method="SLSQP",
                    jac=lambda y: box.jacobian(y)[0],
                    bounds=Bounds(lower, upper),
                    constraints=constraints,
                    callback=iterate,
                    options={"ftol": o["OptimalityTolerance"], "maxiter": o["MaxIterations"]},
                )
        except EvaluationLimit:
            return Outcome.stopped(last["y"], last["nit"])
        except (ValueError, np.linalg.LinAlgError) as exc:
            return Outcome.failed(last["y"], last["nit"], exc)
        status, unified = STATUS.get(res.status, (f"Failed: {res.message}", "SOLVER_RET_UNKNOWN"))
        return Outcome(res.x, status, unified, int(res.nit))


def build(nlp, options: dict, structure: Structure | None = None) -> Slsqp:
    """The ``slsqp`` backend; ``options`` are fmincon's option names
    (:data:`~mgmpc.solvers.blackbox.FMINCON_DEFAULTS`)."""
    return Slsqp(nlp, options)

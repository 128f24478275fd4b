"""The NLP as a black box, as MATLAB's fmincon sees a user's function: values of [f; g] at a
point, derivatives by forward finite differences, every evaluation counted and limited.

What the dense, MATLAB-style backends (:mod:`mgmpc.solvers.fmincon_like`,
:mod:`mgmpc.solvers.slsqp`) share:

- :class:`BlackBox`: one CasADi function w -> [f(w, p); g(w, p)] evaluated through a
  ``FunctionBuffer``, one point at a time. An *evaluation* is one call of it: objective and
  constraints together, as fmincon counts ``funcCount`` (its finite differences evaluate the
  objective and the nonlinear constraints at the same perturbed points). The Jacobian is taken by
  forward differences with fmincon's default step, ``sqrt(eps) * max(|w_i|, 1)`` with the sign of
  w_i (``FiniteDifferenceStepSize``, ``TypicalX`` = 1), turned around where the step would leave
  the bounds (fmincon honours bounds in its finite differences): n evaluations beyond the point's
  own. Points are cached, so a solver that asks for f, g and their derivatives at one point pays
  once. When the budget (MaxFunctionEvaluations) is used up, the next evaluation raises
  :class:`EvaluationLimit`, or (``raise_on_limit=False``, for solvers that call it from C) is
  not made: the result is NaN and ``exhausted`` is set.
- :class:`DenseEvaluator`: the :class:`~mgmpc.solvers.common.Evaluator` of such a backend.
  Variables fixed by their bounds (lb = ub) are removed before the solver sees the problem and
  put back after, the solve is timed, and the statistics carry ``func_count`` (evaluations, the
  finite differences included) beside the iterations.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass

import casadi as ca
import numpy as np

from mgmpc.solvers.common import Evaluator
from mgmpc.solvers.schema import TOLERANCE, Integer

# fmincon's default forward-difference step (FiniteDifferenceStepSize = sqrt(eps))
FD_STEP = float(np.sqrt(np.finfo(float).eps))
CACHED_POINTS = 4


class EvaluationLimit(Exception):
    """The evaluation budget (fmincon's MaxFunctionEvaluations) is used up."""


class BlackBox:
    """Counted evaluations of ``nlp`` (keys x, p, f, g) at fixed ``p``, over the free variables.

    Parameters
    ----------
    nlp : dict
        The NLP (CasADi expressions).
    raise_on_limit : bool
        Past the budget raise :class:`EvaluationLimit`, else return NaN.
    """

    def __init__(self, nlp: dict, raise_on_limit: bool = True):
        fg = ca.Function("fg", [nlp["x"], nlp["p"]], [ca.vertcat(nlp["f"], nlp["g"])])
        self.n, self.m = fg.nnz_in(0), fg.nnz_out(0) - 1
        self._buf, self._eval = fg.buffer()
        self._x, self.p = np.zeros(self.n), np.zeros(fg.nnz_in(1))
        self._out = np.zeros(self.m + 1)
        self._buf.set_arg(0, memoryview(self._x))
        self._buf.set_arg(1, memoryview(self.p))
        self._buf.set_res(0, memoryview(self._out))
        self.count = 0
        self.limit = np.inf
        self.raise_on_limit = raise_on_limit
        self.exhausted = False
        self.free = np.arange(self.n)
        self.full = np.zeros(self.n)  # the full point; fixed variables keep their value
        self.lower = self.upper = None
        self._values: OrderedDict = OrderedDict()
        self._jacobians: OrderedDict = OrderedDict()

    def start(self, p, full, free, lower, upper, limit: float) -> None:
        """Begin a solve at parameter ``p``: the free variables ``free`` of the point ``full``
        (the others stay fixed), bounds ``lower``/``upper`` of the free ones, the budget."""
        self.p[:] = p
        self.full[:] = full
        self.free, self.lower, self.upper = free, lower, upper
        self.count, self.limit, self.exhausted = 0, limit, False
        self._values.clear()
        self._jacobians.clear()

    def _raw(self, y: np.ndarray) -> np.ndarray:
        if self.count >= self.limit:
            self.exhausted = True
            if self.raise_on_limit:
                raise EvaluationLimit
            return np.full(self.m + 1, np.nan)
        self.count += 1
        self.full[self.free] = y
        self._x[:] = self.full
        self._eval()
        return self._out.copy()

    @staticmethod
    def _remember(cache: OrderedDict, key: bytes, value: np.ndarray) -> np.ndarray:
        value.setflags(write=False)  # handed to the solvers: a change in place would corrupt it
        cache[key] = value
        if len(cache) > CACHED_POINTS:
            cache.popitem(last=False)
        return value

    def value(self, y: np.ndarray) -> np.ndarray:
        """[f; g] at the free variables ``y`` (one evaluation unless cached)."""
        y = np.asarray(y, float)
        key = y.tobytes()
        if key in self._values:
            return self._values[key]
        return self._remember(self._values, key, self._raw(y))

    def jacobian(self, y: np.ndarray) -> np.ndarray:
        """Forward-difference Jacobian of [f; g] over ``y``, (1 + m, len(y))."""
        y = np.asarray(y, float)
        key = y.tobytes()
        if key in self._jacobians:
            return self._jacobians[key]
        base = self.value(y)
        h = FD_STEP * np.maximum(np.abs(y), 1.0) * np.where(y < 0, -1.0, 1.0)
        if self.upper is not None:  # turn steps that would leave the bounds around
            out = (y + h > self.upper) | (y + h < self.lower)
            h[out] = -h[out]
        J = np.empty((base.size, y.size))
        step = y.copy()
        for i in range(y.size):
            step[i] = y[i] + h[i]
            J[:, i] = (self._raw(step) - base) / (step[i] - y[i])
            step[i] = y[i]
        return self._remember(self._jacobians, key, J)


@dataclass
class Outcome:
    """What a dense backend's solve returns to :class:`DenseEvaluator`: the free variables at
    the end, the reason for stopping (fmincon's names where it has one), the CasADi-style
    unified return status (``SOLVER_RET_SUCCESS`` for a converged solve) and the iterations."""

    y: np.ndarray
    status: str
    unified: str
    iterations: int

    @classmethod
    def stopped(cls, y, iterations: int) -> Outcome:
        """Stopped by the evaluation budget (fmincon's exitflag 0), at the last iterate."""
        return cls(y, "MaxFunctionEvaluations", "SOLVER_RET_LIMITED", iterations)

    @classmethod
    def failed(cls, y, iterations: int, exc: BaseException) -> Outcome:
        """The solver raised (e.g. a singular matrix): recorded as a failed solve."""
        return cls(y, f"{type(exc).__name__}: {exc}"[:120], "SOLVER_RET_EXCEPTION", iterations)


class DenseEvaluator(Evaluator):
    """:class:`~mgmpc.solvers.common.Evaluator` of a backend object with ``box`` (its
    :class:`BlackBox`), ``options`` (:func:`fmincon_options`) and
    ``minimize(box, y0, lower, upper, evaluator) -> Outcome`` (the evaluator carries the bounds
    ``lbx``, ``ubx``, ``lbg``, ``ubg``).

    ``stats()`` has the CasADi-style keys and ``func_count``, the evaluations of [f; g] (finite
    differences included), fmincon's ``output.funcCount``. A solve counts as successful when the
    backend converged and the constraints hold to ``ConstraintTolerance`` at its result.
    """

    extra_stats = ("func_count",)

    def __init__(self, backend, lbx, ubx, lbg, ubg):
        self.backend = backend
        self.box = backend.box
        n, m = self.box.n, self.box.m
        self.lbx, self.ubx = np.asarray(lbx, float), np.asarray(ubx, float)
        self.lbg, self.ubg = np.asarray(lbg, float), np.asarray(ubg, float)
        self.free = np.flatnonzero(self.lbx < self.ubx)
        self.x0, self.x, self.g = np.zeros(n), np.zeros(n), np.zeros(m)
        self.p, self.f = np.zeros(self.box.p.size), np.zeros(1)
        self._stats: dict = {}

    def run(self) -> float:
        box, free = self.box, self.free
        t0 = time.perf_counter()
        full = np.clip(self.x0, self.lbx, self.ubx)  # fixed variables at their value
        limit = self.backend.options["MaxFunctionEvaluations"]
        box.start(self.p, full, free, self.lbx[free], self.ubx[free], limit)
        out = self.backend.minimize(box, full[free], self.lbx[free], self.ubx[free], self)
        elapsed = time.perf_counter() - t0
        count = box.count
        box.limit = np.inf  # the records' values at the result are not the solver's evaluations
        y = np.asarray(out.y, float)
        fg = box.value(y)
        box.full[free] = y
        self.x[:] = box.full
        self.f[0], self.g[:] = fg[0], fg[1:]
        status, unified = out.status, out.unified
        tol = self.backend.options["ConstraintTolerance"]
        if unified == "SOLVER_RET_SUCCESS" and violation(self.g, self.lbg, self.ubg) > tol:
            status, unified = "Infeasible", "SOLVER_RET_INFEASIBLE"
        self._stats = {
            "success": unified == "SOLVER_RET_SUCCESS",
            "return_status": status,
            "unified_return_status": unified,
            "iter_count": out.iterations,
            "func_count": count,
        }
        return elapsed

    def stats(self) -> dict:
        return self._stats


# fmincon's defaults (optimoptions('fmincon')), the option names of the dense backends
FMINCON_DEFAULTS = {
    "OptimalityTolerance": 1.0e-6,
    "ConstraintTolerance": 1.0e-6,
    "StepTolerance": 1.0e-10,
    "MaxIterations": 1000,
    "MaxFunctionEvaluations": 3000,
}


# The most variables a dense backend takes (mgmpc.solvers.check_size): its Hessian approximation
# is a dense n x n matrix and every Jacobian costs n + 1 evaluations of the whole NLP; at 2000
# variables an iteration already evaluates the NLP 2001 times.
MAX_VARIABLES = 2000


def max_variables() -> tuple[int, str]:
    """The most variables a dense backend takes, and why."""
    return MAX_VARIABLES, "a dense Hessian approximation and n + 1 evaluations per Jacobian"


# fmincon's options with their ranges (the schema of both backends, see mgmpc.solvers.schema)
FMINCON_OPTIONS = {
    "OptimalityTolerance": TOLERANCE,
    "ConstraintTolerance": TOLERANCE,
    "StepTolerance": TOLERANCE,
    "MaxIterations": Integer(1, 10**9),
    "MaxFunctionEvaluations": Integer(1, 10**9),
}


def fmincon_options(options: dict) -> dict:
    """``options`` (checked against the backend's ``OPTIONS`` by
    :func:`mgmpc.solvers.build_solver`) over :data:`FMINCON_DEFAULTS`; ``null`` is the
    default."""
    given = {k: v for k, v in options.items() if v is not None}
    return {**FMINCON_DEFAULTS, **given}


def violation(g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> float:
    """Largest violation of lbg <= g <= ubg (0 when none)."""
    return float(max(np.max(lbg - g, initial=0.0), np.max(g - ubg, initial=0.0)))

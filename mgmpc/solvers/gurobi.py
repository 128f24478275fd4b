"""``solver=global``: the OCP solved to certified global optimality by Gurobi's spatial
branch-and-bound (non-convex QCQP, ``NonConvex=2``).

The NLP that :func:`mgmpc.mpc.ocp.build_ocp` builds is transcribed into a QCQP from its CasADi
expressions (:class:`mgmpc.solvers.qcqp.QCQP`), so the problem is exactly the one the local
backends solve: same variables, bounds, constraints and objective. Every solve builds a fresh
Gurobi model from the coefficients at the current parameter value (a few milliseconds for these
~100-variable problems) and runs it single-threaded to the relative gap ``MIPGap``. A solve that
stops for any other reason (time limit, numerical trouble) is *not* successful, and its status
says why: the closed loop never takes a non-certified answer for a global one.

Optional: ``pip install -e '.[global]'`` installs gurobipy, whose PyPI package carries a
size-limited licence ("Restricted license - for non-production use only": models with quadratic
terms of up to 200 variables, about 2000 linear constraints). A problem beyond the licence stops
the build with one line; a full licence (``GRB_LICENSE_FILE``) lifts the limit.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import signal
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from mgmpc.solvers import ipopt
from mgmpc.solvers.common import Evaluator, SolverBuildError, Structure
from mgmpc.solvers.qcqp import QCQP
from mgmpc.solvers.schema import ITERATIONS, Flag, Integer, Number, Table

BACKEND = "global"
# Gurobi parameters; conf/solver/global.yaml repeats them for the reader and overrides any.
DEFAULT_PARAMS = {
    "NonConvex": 2,  # spatial branch and bound on the non-convex (ellipse) constraints
    "MIPGap": 1.0e-6,  # relative gap at which a solution counts as globally optimal
    "MIPGapAbs": 1.0e-9,
    # Gurobi's default, and closed_loop.certificate_tol: the plant state carries the local
    # solver's constraint violations (~3e-8) into the next OCP, whose first predicted positions
    # (fixed by that state) can lie a few 1e-8 inside an obstacle; a tighter tolerance calls
    # such OCPs infeasible where every local solver solves them.
    "FeasibilityTol": 1.0e-6,
    "Threads": 1,  # one core per closed loop, as every other backend
    "TimeLimit": 30.0,  # s per solve; reaching it is a failed (non-certified) solve
    "Seed": 0,
    "DualReductions": 0,  # "infeasible" rather than "infeasible or unbounded"
}
# The options of the backend; ``params`` are Gurobi's parameters with Gurobi's ranges (those a
# parameter may have in Gurobi's reference manual, finite where Gurobi allows infinity)
OPTIONS = Table(
    BACKEND,
    {
        "use_start": Flag(),
        "polish": Flag(),
        "params": Table(
            "Gurobi",
            {
                "NonConvex": Integer(-1, 2),
                "MIPGap": Number(0.0, 1e10, low_open=False),
                "MIPGapAbs": Number(0.0, 1e10, low_open=False),
                "FeasibilityTol": Number(1e-9, 1e-2, low_open=False),
                "OptimalityTol": Number(1e-9, 1e-2, low_open=False),
                "IntFeasTol": Number(1e-9, 1e-1, low_open=False),
                "Threads": Integer(0, 1024),
                "TimeLimit": Number(0.0, 1e7, low_open=False),
                "NodeLimit": Number(0.0, 1e15, low_open=False),
                "IterationLimit": Number(0.0, 1e15, low_open=False),
                "WorkLimit": Number(0.0, 1e15, low_open=False),
                "Seed": Integer(0, 2_000_000_000),
                "DualReductions": Integer(0, 1),
                "MIPFocus": Integer(0, 3),
                "NumericFocus": Integer(0, 3),
                "Presolve": Integer(-1, 2),
                "Method": Integer(-1, 6),
                "Cuts": Integer(-1, 3),
                "Heuristics": Number(0.0, 1.0, low_open=False),
                "BarConvTol": Number(0.0, 1.0, low_open=False),
                "SolutionLimit": ITERATIONS,
            },
        ),
    },
)
# Gurobi status codes -> (name, CasADi-style unified return status)
STATUS = {
    2: ("OPTIMAL", "SOLVER_RET_SUCCESS"),
    3: ("INFEASIBLE", "SOLVER_RET_INFEASIBLE"),
    4: ("INF_OR_UNBD", "SOLVER_RET_INFEASIBLE"),
    5: ("UNBOUNDED", "SOLVER_RET_UNKNOWN"),
    7: ("ITERATION_LIMIT", "SOLVER_RET_LIMITED"),
    8: ("NODE_LIMIT", "SOLVER_RET_LIMITED"),
    9: ("TIME_LIMIT", "SOLVER_RET_LIMITED"),
    11: ("INTERRUPTED", "SOLVER_RET_EXCEPTION"),
    12: ("NUMERIC", "SOLVER_RET_NAN"),
    13: ("SUBOPTIMAL", "SOLVER_RET_LIMITED"),
    17: ("WORK_LIMIT", "SOLVER_RET_LIMITED"),
    18: ("MEM_LIMIT", "SOLVER_RET_LIMITED"),
}
SIZE_LIMIT_ERROR = 10010  # "Model too large for size-limited license"
# What the backend states it can solve, checked before anything is built (mgmpc.solvers.check_size):
# the size-limited licence of gurobipy's PyPI package takes 200 variables once a model has
# quadratic terms (every OCP's objective has), a full licence (GRB_LICENSE_FILE) Gurobi's and
# this backend's bound: the QCQP's coefficients are extracted per constraint row, and spatial
# branch and bound beyond a few thousand variables does not end within TimeLimit; 1000 steps of
# standard_n16 (6000 variables) once ended in std::bad_alloc while being extracted.
LICENCE_VARIABLES = 200
MAX_VARIABLES = 2000


def max_variables() -> tuple[int, str]:
    """The most variables this backend takes, and why (the licence, or its own bound)."""
    if os.environ.get("GRB_LICENSE_FILE"):
        return MAX_VARIABLES, "this backend's bound for a certified global optimum"
    return LICENCE_VARIABLES, (
        "Gurobi's size-limited licence with quadratic terms; GRB_LICENSE_FILE names a full one"
    )


def gurobipy():
    """The gurobipy module, or a one-line :class:`SolverBuildError` naming the fix."""
    try:
        import gurobipy as gp
    except ImportError:
        raise SolverBuildError(
            f"solver {BACKEND}: needs gurobipy, which is not installed "
            "(pip install -e '.[global]'; its PyPI package carries a size-limited licence)"
        ) from None
    return gp


@dataclass(frozen=True)
class Disjunction:
    """Node positions kept out of one half of an obstacle's vertical strip: for every node k,
    p_x,k <= x_lo or p_x,k >= x_hi or side * (p_y,k - y) >= 0. With the ellipse constraint this
    forces the plan past the obstacle on ``side`` (+1 above, -1 below) wherever it is level with
    the obstacle. ``nodes`` holds the indices in w of each node's (p_x, p_y)."""

    nodes: tuple[tuple[int, int], ...]
    x_lo: float
    x_hi: float
    y: float
    side: float


@dataclass
class GlobalResult:
    x: np.ndarray
    f: float
    status: str
    unified: str
    success: bool
    runtime: float  # Gurobi's own Runtime (s)
    info: dict = field(default_factory=dict)  # gap, bound, node count


class GlobalQCQP:
    """The ``global`` backend object: the QCQP of an NLP and the Gurobi parameters.

    Parameters
    ----------
    nlp : dict
        The NLP (keys x, p, f, g).
    params : dict
        Gurobi parameters over :data:`DEFAULT_PARAMS`.
    labels : list of str, optional
        Names of the rows of g (error messages).
    use_start : bool
        Give the closed loop's initial guess to Gurobi as a MIP start.
    polish : bool
        Refine the closed loop's global solution by a local solve (IPOPT) started from it
        (:class:`GlobalEvaluator`).
    """

    def __init__(
        self,
        nlp: dict,
        params: dict | None = None,
        labels: list[str] | None = None,
        use_start: bool = False,
        polish: bool = True,
    ):
        self.gp = gurobipy()
        self.use_start = use_start
        self.polisher = _polisher(nlp) if polish else None
        self.qcqp = QCQP(nlp, BACKEND, labels)
        self.params = {**DEFAULT_PARAMS, **(params or {})}
        self._g = ca.Function("g", [nlp["x"], nlp["p"]], [nlp["g"]])
        with contextlib.redirect_stdout(io.StringIO()):  # the licence banner, once
            self.env = self.gp.Env(params={"OutputFlag": 0})
        try:
            for key, value in self.params.items():
                self.env.setParam(key, value)
        except self.gp.GurobiError as exc:
            raise SolverBuildError(f"solver {BACKEND}: Gurobi parameter: {exc}") from None
        self._probe_licence()

    def _probe_licence(self) -> None:
        """Fail at build time, in one line, if the problem exceeds the licence's size."""
        gp = self.gp
        model = gp.Model(env=self.env)
        x = model.addMVar(self.qcqp.n, lb=-1.0, ub=1.0)
        if len(self.qcqp.quadratic_rows):
            model.addConstr(x[0] * x[0] >= 0.0)
        model.addMConstr(np.ones((1, self.qcqp.n)), x, "<", np.array([1.0]))
        model.Params.TimeLimit = 1.0
        try:
            model.optimize()
        except gp.GurobiError as exc:
            if exc.errno == SIZE_LIMIT_ERROR:
                raise SolverBuildError(
                    f"solver {BACKEND}: the OCP ({self.qcqp.n} variables, {self.qcqp.m} "
                    "constraints) exceeds Gurobi's size-limited licence; set GRB_LICENSE_FILE to "
                    "a full licence or use a shorter horizon"
                ) from None
            raise SolverBuildError(f"solver {BACKEND}: Gurobi: {exc}") from None
        finally:
            model.dispose()

    def model(
        self, lbx, ubx, lbg, ubg, disjunction: Disjunction | None = None, objective: bool = True
    ) -> PersistentModel:
        """A Gurobi model of the QCQP within these bounds (and ``disjunction``), kept for
        repeated solves at different parameter values; without ``objective`` a feasibility
        problem (objective zero: any point satisfying the constraints is optimal)."""
        return PersistentModel(self, lbx, ubx, lbg, ubg, disjunction, objective)

    def constraints(self, w: np.ndarray, p: np.ndarray) -> np.ndarray:
        """g(w, p) evaluated by CasADi (the records' constraint values)."""
        return np.asarray(self._g(w, p)).ravel()

    def evaluator(self, lbx, ubx, lbg, ubg) -> GlobalEvaluator:
        return GlobalEvaluator(self, lbx, ubx, lbg, ubg)


class PersistentModel:
    """One Gurobi model of a :class:`GlobalQCQP` with fixed bounds, solved for many p.

    When the QCQP's second-order and linear coefficients do not depend on p (the OCPs here: the
    current state enters only constant terms), the model is built once and every solve only
    rewrites the objective's linear part and the right-hand sides; otherwise it is rebuilt.
    """

    def __init__(self, backend: GlobalQCQP, lbx, ubx, lbg, ubg, disjunction=None, objective=True):
        self.backend = backend
        self.objective = objective
        self.lbx, self.ubx, self.lbg, self.ubg = (
            np.asarray(b, float).copy() for b in (lbx, ubx, lbg, ubg)
        )
        self.disjunction = disjunction
        self._built = None  # (model, x, [(constraint block, rows or row, bound)])

    def _build(self, p: np.ndarray):
        gp, q = self.backend.gp, self.backend.qcqp
        H, A, Q = q.structure(p)
        model = gp.Model(env=self.backend.env)
        x = model.addMVar(q.n, lb=_gurobi_bound(self.lbx), ub=_gurobi_bound(self.ubx))
        if self.objective:
            model.setMObjective(
                0.5 * H, np.zeros(q.n), 0.0, xQ_L=x, xQ_R=x, xc=x, sense=gp.GRB.MINIMIZE
            )
        lbg, ubg = self.lbg, self.ubg
        linear = np.ones(q.m, bool)
        linear[list(Q)] = False
        eq = linear & (lbg == ubg)
        lo = linear & ~eq & np.isfinite(lbg)
        hi = linear & ~eq & np.isfinite(ubg)
        blocks = []  # right-hand sides are bound - b(p): set per solve
        for rows, sense, bound in ((eq, "=", lbg), (lo, ">", lbg), (hi, "<", ubg)):
            if rows.any():
                idx = np.flatnonzero(rows)
                c = model.addMConstr(A[idx], x, sense, np.zeros(idx.size))
                blocks.append((c, idx, bound[idx]))
        quadratic = []
        for i, Qi in Q.items():
            a = A[i].toarray().ravel()
            senses = (
                [("=", lbg[i])]
                if lbg[i] == ubg[i]
                else [(s, v) for s, v in ((">", lbg[i]), ("<", ubg[i])) if np.isfinite(v)]
            )
            for sense, bound in senses:
                qc = model.addMQConstr(0.5 * Qi, a, sense, 0.0, xQ_L=x, xQ_R=x, xc=x)
                quadratic.append((qc, i, bound))
        if self.disjunction is not None:
            _add_disjunction(gp, model, x, self.disjunction)
        model.update()
        return model, x, blocks, quadratic

    def solve(self, p: np.ndarray, start: np.ndarray | None = None) -> GlobalResult:
        """The global optimum at parameter ``p`` (``start``: a MIP start, speed only)."""
        gp, q = self.backend.gp, self.backend.qcqp
        if self._built is None or q.parametric:
            if self._built is not None:
                self._built[0].dispose()
            self._built = self._build(p)
        model, x, blocks, quadratic = self._built
        c, f0, b = q.offsets(p)
        if self.objective:
            x.Obj = c
            model.ObjCon = f0
        for con, idx, bound in blocks:
            con.RHS = bound - b[idx]
        for qc, i, bound in quadratic:
            qc.QCRHS = bound - b[i]
        x.Start = (
            np.full(q.n, gp.GRB.UNDEFINED)
            if start is None
            else np.where(np.isfinite(start), start, gp.GRB.UNDEFINED)
        )
        model.optimize()
        code = int(model.Status)
        if code == gp.GRB.INTERRUPTED:
            # Gurobi takes SIGINT for itself while it optimises ("Interrupt request received")
            # and returns: the user's Ctrl-C, handed back to this process's own handler (a
            # KeyboardInterrupt, or mgmpc's in a run) to end the run instead of failing a solve
            signal.raise_signal(signal.SIGINT)
        name, unified = STATUS.get(code, (f"STATUS_{code}", "SOLVER_RET_UNKNOWN"))
        found = model.SolCount > 0
        if model.IsMIP:  # non-convex or with a disjunction: branch and bound
            gap, bound_ = (float(model.MIPGap) if found else math.inf), float(model.ObjBound)
            nodes = float(model.NodeCount)
        else:  # convex: the barrier's optimum is global
            gap, bound_, nodes = (
                (0.0, float(model.ObjVal), 0.0) if found else (math.inf, math.nan, 0.0)
            )
        return GlobalResult(
            x=np.asarray(x.X, float) if found else np.full(q.n, np.nan),
            f=float(model.ObjVal) if found else math.nan,
            status=name,
            unified=unified,
            success=code == gp.GRB.OPTIMAL,
            runtime=float(model.Runtime),
            info={"mip_gap": gap, "objective_bound": bound_, "node_count": nodes},
        )

    def __del__(self):
        if self._built is not None:
            with contextlib.suppress(Exception):
                self._built[0].dispose()


class GlobalEvaluator(Evaluator):
    """:class:`~mgmpc.solvers.common.Evaluator` of the ``global`` backend.

    The initial guess ``x0`` is ignored unless the backend option ``use_start`` is set; the
    solution of a solve without any feasible point found is NaN. ``stats()`` has the CasADi-style
    keys plus ``mip_gap``, ``objective_bound``, ``node_count`` (``iter_count`` is the number of
    branch-and-bound nodes) and ``polished``.

    With ``polish`` (the default), a certified solution is refined by IPOPT started from it, and
    the refined point is returned if IPOPT succeeds without raising the objective beyond the gap.
    Gurobi accepts constraint violations up to its ``FeasibilityTol`` (1e-6); a closed loop that
    applied such a solution along an obstacle's outline would start its next OCP with the first
    predicted position (fixed by the state) that far inside, and the next OCP would be infeasible.
    The refined point satisfies the constraints to IPOPT's accuracy; its gap is computed against
    Gurobi's proven lower bound, so the certificate stands.
    """

    extra_stats = ("mip_gap", "objective_bound", "node_count", "polished")

    def __init__(self, backend: GlobalQCQP, lbx, ubx, lbg, ubg):
        self.backend = backend
        self.model = backend.model(lbx, ubx, lbg, ubg)
        self.bounds = {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        n, m = backend.qcqp.n, backend.qcqp.m
        self.x0, self.x, self.g = np.zeros(n), np.zeros(n), np.zeros(m)
        self.p = np.zeros(backend._g.nnz_in(1))
        self.f = np.zeros(1)
        self._stats: dict = {}

    def run(self) -> float:
        res = self.model.solve(self.p, start=self.x0 if self.backend.use_start else None)
        info = {**res.info, "polished": False}
        x, f, runtime = res.x, res.f, res.runtime
        if res.success and self.backend.polisher is not None:
            t0 = time.perf_counter()
            out = self.backend.polisher(x0=x, p=self.p, **self.bounds)
            runtime += time.perf_counter() - t0
            fp = float(out["f"])
            slack = self.backend.params["MIPGap"] * abs(f) + self.backend.params["MIPGapAbs"]
            if self.backend.polisher.stats()["success"] and fp <= f + slack:
                x, f = np.asarray(out["x"]).ravel(), fp
                bound = info["objective_bound"]
                info |= {"polished": True, "mip_gap": (f - bound) / max(abs(f), 1e-10)}
        self.x[:] = x
        self.f[0] = f
        self.g[:] = self.backend.constraints(x, self.p) if np.isfinite(x).all() else np.nan
        self._stats = {
            "success": res.success,
            "return_status": res.status,
            "unified_return_status": res.unified,
            "iter_count": int(res.info.get("node_count", 0)),
            **info,
        }
        return runtime

    def stats(self) -> dict:
        return self._stats


def _polisher(nlp: dict) -> ca.Function:
    """IPOPT on the same NLP, silent, for refining certified solutions."""
    opts = ipopt.nlpsol_options({"tol": 1e-8, "max_iter": 200})
    return ca.nlpsol("polish", "ipopt", nlp, opts)


def _gurobi_bound(b: np.ndarray) -> np.ndarray:
    """Infinite bounds as Gurobi's infinity (it treats |b| >= 1e100 as infinite)."""
    return np.clip(np.asarray(b, float), -1e100, 1e100)


def _add_disjunction(gp, model, x, dj: Disjunction) -> None:
    """One binary per branch and node, with indicator constraints (no big-M needed)."""
    for ix, iy in dj.nodes:
        z = model.addMVar(3, vtype=gp.GRB.BINARY)
        model.addConstr(z.sum() >= 1)
        model.addGenConstrIndicator(z[0].item(), True, x[ix].item() <= dj.x_lo)
        model.addGenConstrIndicator(z[1].item(), True, x[ix].item() >= dj.x_hi)
        model.addGenConstrIndicator(z[2].item(), True, dj.side * (x[iy].item() - dj.y) >= 0.0)


def build(nlp, options: dict, structure: Structure | None = None) -> GlobalQCQP:
    """The ``global`` backend for ``nlp``: ``options`` are ``params`` (Gurobi parameters over
    :data:`DEFAULT_PARAMS`), ``use_start`` (give the initial guess as a MIP start) and
    ``polish`` (refine each solution locally, :class:`GlobalEvaluator`)."""
    unknown = set(options) - {"params", "use_start", "polish"}
    if unknown:
        raise SolverBuildError(
            f"solver {BACKEND}: unknown option(s) {sorted(unknown)}, expected params, "
            "use_start, polish"
        )
    params = dict(options.get("params") or {})
    labels = structure.labels if structure else None
    return GlobalQCQP(
        nlp,
        params,
        labels,
        use_start=bool(options.get("use_start", False)),
        polish=bool(options.get("polish", True)),
    )

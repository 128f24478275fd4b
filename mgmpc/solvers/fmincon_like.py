"""``solver=fmincon_like``: a stand-in of MATLAB fmincon's default algorithm class. Not fmincon.

fmincon's defaults (``optimoptions('fmincon')``): Algorithm 'interior-point', HessianApproximation
'bfgs' (dense), gradients by forward finite differences (FiniteDifferenceType 'forward'),
OptimalityTolerance and ConstraintTolerance 1e-6, StepTolerance 1e-10, MaxIterations 1000,
MaxFunctionEvaluations 3000. The paper timed its controllers with these. MathWorks documents the
interior-point algorithm as a barrier method that at every iteration first tries a *direct* step
(the barrier subproblem's KKT system solved by factorisation, then a backtracking line search on a
merit function) and takes a conjugate-gradient step in a trust region only when the direct step
cannot be taken (the local model is not convex). With the BFGS approximation, which is positive
definite, the direct step can always be taken.

Two candidates were measured (``method``; benchmarks/test_bench_fmincon.py, reports/bench.md):

- ``ipopt`` (the default): IPOPT's primal-dual barrier method, direct step and line search, with
  its quasi-Newton approximation of the Lagrangian's Hessian kept over every iteration
  (``limited_memory_max_history`` = MaxIterations: no pair is dropped, a dense BFGS), on the
  black box: IPOPT sees only values and forward-difference derivatives of [f; g], through CasADi
  callbacks.
- ``trust-constr``: SciPy's trust-region barrier SQP of Byrd, Hribar and Nocedal (the paper
  MathWorks cites for fmincon's interior point) with one damped BFGS of the whole Lagrangian
  (:class:`LagrangianBFGS`), but every step a projected-CG trust-region step. On the OCPs of the
  IPOPT reference loops (standard_n10, gran, proposed, both transcriptions) it needed 1.6-5 times
  the iterations of the direct-step method and stopped at MaxFunctionEvaluations on 1 to 10 of
  the 10 OCPs of each (gran: 6 of 10 with single shooting, 10 of 10 with multiple), where the
  direct-step method converged on all but 2 (gran, multiple shooting).

So ``ipopt`` is the one closer to fmincon's behaviour with its defaults: the same kind of step,
a dense quasi-Newton Hessian, the same derivatives and counting. Around either:

- the objective's gradient and the constraints' Jacobian by forward differences with fmincon's
  step, both from the same perturbed points, every evaluation counted as fmincon's ``funcCount``
  (:mod:`mgmpc.solvers.blackbox`); MaxFunctionEvaluations is a hard budget: the solve stops at the
  last iterate, not a success (fmincon's exitflag 0);
- fmincon's stopping test: converged when the first-order optimality measure (the infinity norm
  of the Lagrangian's gradient, and the complementarity of the inequality multipliers) is below
  OptimalityTolerance times max(1, ||grad f(x0)||_inf) -- relative, as fmincon's interior point
  documents -- and the largest constraint violation below ConstraintTolerance (absolute here);
- MaxIterations as the method's iteration limit; StepTolerance as trust-constr's ``xtol``
  (IPOPT has no step tolerance: it stops on a search direction too small to matter, counted as
  fmincon's exitflag 2, a success when the constraints hold);
- variables fixed by their bounds are removed; IPOPT keeps the iterates inside the bounds
  (fmincon's AlwaysHonorConstraints 'bounds'; it moves a starting point on a bound inside first).

What differs from fmincon and stays: IPOPT globalises with a filter line search, fmincon with a
merit function; the barrier parameter updates (IPOPT: monotone, fmincon's is not documented in
detail) and quasi-Newton safeguards differ in detail. The times are of Python callbacks and IPOPT,
not MATLAB: compare iteration and evaluation counts, and time ratios, not absolute times. On a
machine shared with other work, set ``OPENBLAS_NUM_THREADS=1`` (the dense factorisations of these
small problems ran 10-30 times slower with BLAS threads competing for the cores).
"""

from __future__ import annotations

import warnings

import casadi as ca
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
from mgmpc.solvers.common import TIMED, Structure
from mgmpc.solvers.schema import Choice, Table

BACKEND = "fmincon_like"
METHODS = ("ipopt", "trust-constr")
OPTIONS = Table(BACKEND, {**FMINCON_OPTIONS, "method": Choice(METHODS)})
# trust-constr's status -> (fmincon-style reason, CasADi-style unified return status)
TRUST_CONSTR_STATUS = {
    0: ("MaxIterations", "SOLVER_RET_LIMITED"),
    1: ("OptimalityTolerance", "SOLVER_RET_SUCCESS"),
    2: ("StepTolerance", "SOLVER_RET_SUCCESS"),
    3: ("OptimalityTolerance", "SOLVER_RET_SUCCESS"),  # the relative test (callback) stopped it
    4: ("Infeasible", "SOLVER_RET_INFEASIBLE"),
}
# IPOPT's return status -> (fmincon-style reason, unified status); others: failed, IPOPT's name
IPOPT_STATUS = {
    "User_Requested_Stop": ("OptimalityTolerance", "SOLVER_RET_SUCCESS"),  # fmincon's test
    "Solve_Succeeded": ("OptimalityTolerance", "SOLVER_RET_SUCCESS"),
    "Search_Direction_Becomes_Too_Small": ("StepTolerance", "SOLVER_RET_SUCCESS"),
    "Maximum_Iterations_Exceeded": ("MaxIterations", "SOLVER_RET_LIMITED"),
    "Infeasible_Problem_Detected": ("Infeasible", "SOLVER_RET_INFEASIBLE"),
}
# IPOPT as the fmincon-class method: its quasi-Newton Hessian, silent, its own tests off where
# fmincon's (the iteration callback) decide
IPOPT_OPTIONS = {
    "hessian_approximation": "limited-memory",
    "mu_strategy": "monotone",
    "acceptable_iter": 0,
    "print_level": 0,
    "sb": "yes",
}


def first_order_optimality(x, g, lam_x, lam_g, grad, jac, lbx, ubx, lbg, ubg) -> float:
    """fmincon's first-order optimality measure at an iterate: the larger of the infinity norms
    of the Lagrangian's gradient and of the complementarity (multiplier times the distance to
    its bound) of the inequalities. Multipliers in CasADi's convention (L = f + lam_g'g +
    lam_x'x, negative at a lower bound)."""
    measure = float(np.max(np.abs(grad + jac.T @ lam_g + lam_x), initial=0.0))
    for v, lam, lo, hi in ((x, lam_x, lbx, ubx), (g, lam_g, lbg, ubg)):
        dist = np.where(lam < 0, v - lo, hi - v)
        keep = (lo < hi) & np.isfinite(dist)  # inequalities with the multiplier's bound finite
        measure = max(measure, float(np.max(np.abs(lam[keep] * dist[keep]), initial=0.0)))
    return measure


class LagrangianBFGS:
    """Dense BFGS approximation of the Hessian of the Lagrangian f + v'g, as fmincon's
    HessianApproximation 'bfgs': one matrix for the whole Lagrangian, kept positive definite by
    Powell's damping (Nocedal and Wright, Procedure 18.2), the identity scaled by y'y / s'y at
    the first update (their eq. 6.20) before it.

    SciPy's own ``hess=BFGS()`` keeps one approximation for the objective and one for the
    constraint term: the obstacle constraints' term is negative definite, which a positive-definite
    BFGS of its own cannot approximate (measured on 17 replayed standard_n10 OCPs, single
    shooting, exact gradients: 3 solves stopped at 1000 iterations, median 82 iterations; with
    this one: none, median 58).
    """

    def __init__(self, n: int):
        self.B = np.eye(n)
        self._scaled = False
        self._last = None  # x, grad f, Jacobian of g at the last accepted iterate

    def update(self, x: np.ndarray, grad: np.ndarray, jac: np.ndarray, v: np.ndarray) -> None:
        """Take the accepted iterate ``x`` with its gradient, Jacobian and multipliers ``v``."""
        if self._last is not None:
            x_old, grad_old, jac_old = self._last
            s = x - x_old
            if np.any(s):
                y = grad - grad_old + (jac - jac_old).T @ v
                sy = float(s @ y)
                if not self._scaled and sy > 0:
                    self.B = np.eye(x.size) * float(y @ y) / sy
                    self._scaled = True
                Bs = self.B @ s
                sBs = float(s @ Bs)
                theta = 1.0 if sy >= 0.2 * sBs else 0.8 * sBs / (sBs - sy)
                r = theta * y + (1.0 - theta) * Bs
                self.B = self.B - np.outer(Bs, Bs) / sBs + np.outer(r, r) / float(s @ r)
        self._last = (x.copy(), grad.copy(), jac.copy())


class FminconLike:
    """The ``fmincon_like`` backend for ``nlp`` with fmincon-named ``options`` and ``method``."""

    def __init__(self, nlp: dict, options: dict):
        self.options = fmincon_options(options)
        self.method = self.options.pop("method", "ipopt")
        self.box = BlackBox(nlp, raise_on_limit=self.method != "ipopt")
        if self.method == "ipopt":
            self._ipopt = _IpoptOnBlackBox(self.box, self.options)

    def evaluator(self, lbx, ubx, lbg, ubg) -> DenseEvaluator:
        return DenseEvaluator(self, lbx, ubx, lbg, ubg)

    def minimize(self, box: BlackBox, y0, lower, upper, ev: DenseEvaluator) -> Outcome:
        """One solve from ``y0`` (the free variables) within ``lower``/``upper`` and ``ev``'s
        constraint bounds."""
        if self.method == "ipopt":
            return self._ipopt.solve(y0, ev)
        return self._trust_constr(box, np.asarray(y0, float), lower, upper, ev)

    def _trust_constr(self, box: BlackBox, y0, lower, upper, ev: DenseEvaluator) -> Outcome:
        # SciPy's optimisers (0.4 s of imports) only where a solve needs them
        from scipy.optimize import Bounds, NonlinearConstraint, minimize

        o = self.options
        hessian = LagrangianBFGS(y0.size)
        zero = np.zeros((y0.size, y0.size))
        last = {"y": y0, "nit": 0}

        def iteration(intermediate_result) -> bool:
            """After every iteration: the Hessian update, and fmincon's relative stopping test."""
            r = intermediate_result
            last["y"], last["nit"] = r.x, r.nit
            J = box.jacobian(r.x)  # cached: the accepted iterate's derivatives
            hessian.update(r.x, J[0], J[1:], r.v[0])
            return bool(r.optimality <= opt_tol and r.constr_violation <= o["ConstraintTolerance"])

        try:
            opt_tol = o["OptimalityTolerance"] * max(1.0, float(np.abs(box.jacobian(y0)[0]).max()))
            with warnings.catch_warnings():  # e.g. SciPy's notes on its own updates
                warnings.simplefilter("ignore")
                res = minimize(
                    lambda y: box.value(y)[0],
                    y0,
                    method="trust-constr",
                    jac=lambda y: box.jacobian(y)[0],
                    hess=lambda y: zero,  # the whole Lagrangian's Hessian is the constraint's
                    # not keep_feasible: trust-constr's feasible mode stopped "infeasible" on 3
                    # of 17 replayed standard_n10 OCPs even with exact Hessians
                    bounds=Bounds(lower, upper),
                    constraints=[
                        NonlinearConstraint(
                            lambda y: box.value(y)[1:],
                            ev.lbg,
                            ev.ubg,
                            jac=lambda y: box.jacobian(y)[1:],
                            hess=lambda y, v: hessian.B,
                        )
                    ],
                    callback=iteration,
                    options={
                        "gtol": min(o["OptimalityTolerance"], o["ConstraintTolerance"]),
                        "xtol": o["StepTolerance"],
                        "barrier_tol": o["OptimalityTolerance"],
                        "maxiter": o["MaxIterations"],
                        "sparse_jacobian": False,
                        "verbose": 0,
                    },
                )
        except EvaluationLimit:
            return Outcome.stopped(last["y"], last["nit"])
        except (ValueError, np.linalg.LinAlgError) as exc:
            return Outcome.failed(last["y"], last["nit"], exc)
        status, unified = TRUST_CONSTR_STATUS.get(
            res.status, (f"status {res.status}", "SOLVER_RET_UNKNOWN")
        )
        return Outcome(res.x, status, unified, int(res.nit))


class _Values(ca.Callback):
    """[f; g](x, p) of the black box as a CasADi function, its Jacobian by forward differences
    over the free variables (zero columns for fixed ones and for p)."""

    def __init__(self, box: BlackBox):
        ca.Callback.__init__(self)
        self.box = box
        self.construct("fmincon_like_values", {"enable_fd": False})

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.box.n if i == 0 else self.box.p.size, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(self.box.m + 1, 1)

    def eval(self, arg):
        return [self.box.value(np.asarray(arg[0]).ravel()[self.box.free])]

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        self._jacobian = _Jacobian(self.box, name)
        return self._jacobian


class _Jacobian(ca.Callback):
    def __init__(self, box: BlackBox, name: str):
        ca.Callback.__init__(self)
        self.box = box
        self.construct(name, {"enable_fd": False})

    def get_n_in(self):
        return 3  # x, p, and the nominal output

    def get_n_out(self):
        return 2  # d/dx, d/dp

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense([self.box.n, self.box.p.size, self.box.m + 1][i], 1)

    def get_sparsity_out(self, i):
        rows = self.box.m + 1
        return ca.Sparsity.dense(rows, self.box.n) if i == 0 else ca.Sparsity(rows, self.box.p.size)

    def eval(self, arg):
        box = self.box
        J = np.zeros((box.m + 1, box.n))
        J[:, box.free] = box.jacobian(np.asarray(arg[0]).ravel()[box.free])
        return [J, ca.DM(ca.Sparsity(box.m + 1, box.p.size))]


class _Monitor(ca.Callback):
    """IPOPT's iteration callback: fmincon's stopping test at every iterate (returns 1 to stop)."""

    def __init__(self, box: BlackBox, options: dict):
        ca.Callback.__init__(self)
        self.box, self.options = box, options
        self.bounds = None  # lbx, ubx, lbg, ubg of the solve
        self.scale = None  # max(1, ||grad f||_inf) at the first iterate
        self.last = None  # the last iterate
        self.construct("fmincon_like_monitor", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_sparsity_in(self, i):
        size = {"x": self.box.n, "lam_x": self.box.n, "g": self.box.m, "lam_g": self.box.m}
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.dense(1, 1)
        return ca.Sparsity.dense(size[name], 1) if name in size else ca.Sparsity(0, 0)

    def eval(self, arg):
        x, g, lam_x, lam_g = (np.asarray(arg[i]).ravel() for i in (0, 2, 3, 4))
        self.last = x
        box = self.box
        if box.exhausted:
            return [1]
        J = np.zeros((box.m + 1, box.n))
        J[:, box.free] = box.jacobian(x[box.free])  # cached: IPOPT's derivatives at the iterate
        if box.exhausted:
            return [1]
        if self.scale is None:
            self.scale = max(1.0, float(np.abs(J[0]).max()))
        lbx, ubx, lbg, ubg = self.bounds
        measure = first_order_optimality(x, g, lam_x, lam_g, J[0], J[1:], lbx, ubx, lbg, ubg)
        viol = max(np.max(lbg - g, initial=0.0), np.max(g - ubg, initial=0.0))
        o = self.options
        done = measure <= o["OptimalityTolerance"] * self.scale and viol <= o["ConstraintTolerance"]
        return [int(done)]


class _IpoptOnBlackBox:
    """IPOPT on the values and forward-difference derivatives of a :class:`BlackBox`."""

    def __init__(self, box: BlackBox, options: dict):
        self.box = box
        self.values = _Values(box)
        self.monitor = _Monitor(box, options)
        x, p = ca.MX.sym("x", box.n), ca.MX.sym("p", box.p.size)
        fg = self.values(x, p)
        ipopt = {
            **IPOPT_OPTIONS,
            "max_iter": options["MaxIterations"],
            "limited_memory_max_history": options["MaxIterations"],  # every pair: a dense BFGS
            "tol": options["OptimalityTolerance"],
            "constr_viol_tol": options["ConstraintTolerance"],
        }
        opts = {
            **TIMED,
            "ipopt": ipopt,
            "iteration_callback": self.monitor,
            "iteration_callback_ignore_errors": False,
            "show_eval_warnings": False,  # NaN past the evaluation budget is how IPOPT stops
        }
        self.solver = ca.nlpsol(
            "fmincon_like", "ipopt", {"x": x, "p": p, "f": fg[0], "g": fg[1:]}, opts
        )

    def solve(self, y0, ev: DenseEvaluator) -> Outcome:
        box, mon = self.box, self.monitor
        x0 = box.full.copy()
        x0[box.free] = y0
        mon.bounds, mon.scale, mon.last = (ev.lbx, ev.ubx, ev.lbg, ev.ubg), None, None
        sol = self.solver(x0=x0, p=box.p, lbx=ev.lbx, ubx=ev.ubx, lbg=ev.lbg, ubg=ev.ubg)
        st = self.solver.stats()
        x = np.asarray(sol["x"]).ravel()
        iterations = int(st.get("iter_count", 0))
        if box.exhausted:
            last = mon.last if mon.last is not None else x0
            return Outcome.stopped(last[box.free], iterations)
        status, unified = IPOPT_STATUS.get(
            st["return_status"], (st["return_status"], "SOLVER_RET_UNKNOWN")
        )
        return Outcome(x[box.free], status, unified, iterations)


def build(nlp, options: dict, structure: Structure | None = None) -> FminconLike:
    """The ``fmincon_like`` backend; ``options`` are fmincon's option names
    (:data:`~mgmpc.solvers.blackbox.FMINCON_DEFAULTS`) and ``method`` (:data:`METHODS`)."""
    return FminconLike(nlp, options)

"""The optimal control problem (paper eq. mixedMPC_OCP) as one CasADi ``nlpsol``, built once.

Decision variables and constraints are ordered stage by stage so that structure-exploiting
solvers can detect the stages: w = [x_0, u_0, x_1, u_1, ..., x_K] and, per stage k, g holds the
dynamics gap x_{k+1} - f(x_k, u_k), the initial constraint x_0 = p at k = 0, then the path
constraints of node k (obstacles; projected bounds at a segment boundary). With a free boundary
input (``controller.boundary_input=free``) a boundary node's input is (u_ks, v_ks): v_ks, the
later segment's first input, bounded by that model's input bounds, and no projected row for it.

Everything that changes from step to step or from scenario to scenario enters as the parameter
``p`` (:class:`ParameterLayout`): the current plant state, the current time, every obstacle's
centre, semi-axes and velocity, and the reference. One built (and compiled) solver therefore serves
every scenario with the same horizon, models and number of obstacles (:meth:`OCP.set_scenario`),
and a moving obstacle's position at each node follows from the current time and the node's time
on the non-uniform grid.

This multiple-shooting layout is the OCP's own: plans, initial guesses, the Theorem 1 check and
the records all use it. With ``transcription="single_shooting"`` (the paper's decision vector,
the inputs only) the backend solves another NLP of the same problem (:class:`SingleShooting`,
built from the multiple-shooting expressions by :func:`single_shooting`), and
:meth:`OCP.solve` maps the guess into it and the solution back.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from mgmpc.config import TRANSCRIPTIONS, ConfigError
from mgmpc.mpc.horizon import Horizon
from mgmpc.problem.scenario import Scenario
from mgmpc.solvers import Structure, build_solver, check_transcription
from mgmpc.solvers.common import Evaluator, evaluator, stage_sizes


def quadratic_cost(x, u, Q, R, ref, input_ref=0.0):
    """(x - ref)' diag(Q) (x - ref) + (u - input_ref)' diag(R) (u - input_ref), on NumPy or CasADi
    values (no input term when ``u`` is None)."""
    e = x - ref
    if isinstance(x, np.ndarray):
        cost = float(e @ (Q * e))
        if u is not None:
            d = u - input_ref
            cost += float(d @ (R * d))
        return cost
    cost = ca.dot(e, ca.DM(Q) * e)
    if u is None:
        return cost
    d = u - input_ref
    return cost + ca.dot(d, ca.DM(R) * d)


@dataclass(frozen=True)
class ParameterLayout:
    """The OCP's parameter vector p = [x (nx), t], and with ``scenario`` also
    [obstacles (6 each), x_ref (nx), u_ref (nu)].

    ``x`` is the measured plant state, ``t`` the current time (s; where moving obstacles are),
    each obstacle enters as (x, y, a, b, vx, vy) (:meth:`mgmpc.problem.scenario.Obstacle.values`).
    Without ``scenario`` the obstacles and the reference are constants of the expressions (the
    default: the expressions, and so every solve, are exactly those of a build without
    parameters; with the data as parameters the derivatives are evaluated in another order, which
    moves rounding-sensitive solves).
    """

    nx: int
    nu: int
    n_obstacles: int
    scenario: bool = False

    @property
    def size(self) -> int:
        return self.nx + 1 + (6 * self.n_obstacles + self.nx + self.nu if self.scenario else 0)

    def split(self, p):
        """(x, t, obstacles (6-vectors), x_ref, u_ref) of the symbol ``p``; the last three are
        None without ``scenario``."""
        nx, n_obs = self.nx, self.n_obstacles
        if not self.scenario:
            return p[:nx], p[nx], None, None, None
        o = nx + 1
        obstacles = [p[o + 6 * i : o + 6 * (i + 1)] for i in range(n_obs)]
        r = o + 6 * n_obs
        return p[:nx], p[nx], obstacles, p[r : r + nx], p[r + nx : r + nx + self.nu]

    def scenario_values(self, scenario: Scenario) -> np.ndarray:
        """The part of p after [x, t] that the scenario fixes (empty without ``scenario``)."""
        if not self.scenario:
            return np.zeros(0)
        if len(scenario.obstacles) != self.n_obstacles:
            raise ValueError(
                f"the OCP was built for {self.n_obstacles} obstacles, the scenario has "
                f"{len(scenario.obstacles)}"
            )
        return np.concatenate(
            [*(o.values() for o in scenario.obstacles), scenario.x_ref, scenario.u_ref]
        )


@dataclass
class Plan:
    """A solution of the OCP, per segment, each in its own model's space.

    ``states[j]`` has ``steps_j + 1`` rows (a later segment's first row is the projection of the
    boundary state), ``inputs[j]`` has ``steps_j`` rows, ``times[j]`` the node times.
    """

    times: list[np.ndarray]
    states: list[np.ndarray]
    inputs: list[np.ndarray]
    w: np.ndarray


@dataclass
class SolveResult:
    w: np.ndarray
    g: np.ndarray  # constraint values at w
    objective: float
    success: bool
    status: str
    return_code: str
    iterations: int
    solve_time: float  # s, perf_counter around the solver call alone
    t_wall_total: float  # s, the solver's own figure
    bounds: tuple[np.ndarray, np.ndarray] = field(repr=False)  # lower, upper of (w, g)
    # backend-specific figures of the solve (Evaluator.extra_stats), e.g. the global gap
    info: dict = field(default_factory=dict)

    @cached_property
    def max_violation(self) -> float:
        """Largest violation of a bound or constraint at ``w`` (0 when none); computed when
        asked, not in the closed loop."""
        lower, upper = self.bounds
        v = np.concatenate([self.w, self.g])
        return max(float(np.max(lower - v)), float(np.max(v - upper)), 0.0)


# Labels of the rows of g that single shooting satisfies by construction
DYNAMICS_LABELS = ("gap[", "init")


@dataclass
class SingleShooting:
    """The single-shooting NLP of an OCP: the inputs of every node are the variables, every
    state a function of them and of the current state ``p`` (forward simulation of each segment,
    the projection at a boundary).

    Every input of the multiple-shooting layout is kept, also u_{k_s} at a segment boundary
    (it enters nothing but its bounds, and the paper's decision vector). g holds the path
    constraints of the multiple-shooting NLP (obstacles, projected bounds) on the simulated
    states, then the finite state bounds of every node after the first (CI sets included) as
    rows ``state_bound[k=..][i]``; the dynamics gaps and the initial constraint hold by
    construction and are gone.
    """

    nlp: dict  # x, p, f, g as given to the backend
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    labels: list[str]
    equality: list[bool]
    kept: np.ndarray  # indices in the multiple-shooting w of the NLP's variables
    lift: ca.Function  # (w_nlp, p) -> the multiple-shooting w (forward simulation)

    def restrict(self, w: np.ndarray) -> np.ndarray:
        """The NLP's variables (the inputs) of a multiple-shooting vector ``w``."""
        return np.asarray(w, float)[self.kept]


@dataclass
class OCP:
    """A built OCP: the solver, its bounds, and the layout to pack and unpack solutions.

    ``lbx`` ... ``equality``, ``cost_terms``, ``constraints`` and ``nlp`` describe the problem in
    the multiple-shooting layout w (see the module docstring); ``transcription`` is the NLP the
    backend solves when it is another one (single shooting), else None.
    """

    horizon: Horizon
    solver: ca.Function  # or a backend's own solver object (see mgmpc.solvers.common.evaluator)
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    x_index: list[np.ndarray]  # indices of node k's state in w
    u_index: list[np.ndarray]  # indices of node k's input in w (none at the last node)
    g_labels: list[str]
    cost_terms: ca.Function  # (w, p) -> objective share of every segment
    constraints: ca.Function  # (w, p) -> g
    layout: ParameterLayout = field(default=None)
    scenario_values: np.ndarray = field(default=None, repr=False)  # p after [x, t]
    equality: list[bool] = field(default_factory=list)
    # the NLP as given to the backend (x, p, f, g: CasADi expressions), for analyses that solve
    # the same problem again (mgmpc.closed_loop.ground_truth)
    nlp: dict = field(default_factory=dict, repr=False)
    # Operators and functions derived from the OCP (see ``derived_value``)
    derived: dict = field(default_factory=dict, repr=False)
    transcription: SingleShooting | None = field(default=None, repr=False)
    _evaluator: Evaluator | None = field(default=None, init=False, repr=False)

    @property
    def n_vars(self) -> int:
        """Variables of the NLP the backend solves (the summary's ``n_vars``)."""
        return int((self.transcription or self).lbx.size)

    @property
    def n_constraints(self) -> int:
        """Constraints of the NLP the backend solves."""
        return int((self.transcription or self).lbg.size)

    @property
    def n_w(self) -> int:
        """Length of a plan vector w in the multiple-shooting layout."""
        return int(self.lbx.size)

    def pack(self, states: list[np.ndarray], inputs: list[np.ndarray]) -> np.ndarray:
        """Flatten node-wise states (n_nodes) and inputs (n_nodes - 1) into a vector w (a matrix
        of columns w when the node values have a trailing column axis)."""
        w = np.zeros((self.n_w, *np.shape(states[0])[1:]))
        for k, idx in enumerate(self.x_index):
            w[idx] = states[k]
        for k, idx in enumerate(self.u_index):
            w[idx] = inputs[k]
        return w

    def node_values(self, w: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Node-wise states and inputs of w, each in the space of the node's own segment."""
        return [w[i] for i in self.x_index], [w[i] for i in self.u_index]

    def parameter(self, x: np.ndarray, t: float = 0.0) -> np.ndarray:
        """The parameter p at measured state ``x`` and time ``t`` (:class:`ParameterLayout`)."""
        return np.concatenate([np.asarray(x, float), [float(t)], self.scenario_values])

    def set_scenario(self, scenario: Scenario) -> None:
        """Solve the OCPs of another scenario with the same models, horizon and number of
        obstacles (different obstacles, reference): only the parameter values change. Needs an
        OCP built with ``scenario_parameters``."""
        if not self.layout.scenario:
            raise ValueError("the OCP was built with the scenario as constants")
        self.scenario_values = self.layout.scenario_values(scenario)
        if self._evaluator is not None:
            self._evaluator.p[self.layout.nx + 1 :] = self.scenario_values

    def derived_value(self, key: tuple, build: Callable[[], Any]) -> Any:
        """``build()`` on the first call with ``key``, the same object on every later one: what
        is derived from the OCP alone (guess operators, certificate functions, labels) is built
        once per run, not per step."""
        if key not in self.derived:
            self.derived[key] = build()
        return self.derived[key]

    def segment_costs(self, w: np.ndarray, x_current: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Objective share of every segment at ``w`` (state ``x_current`` at time ``t``)."""
        return np.asarray(self.cost_terms(w, self.parameter(x_current, t))).ravel()

    @cached_property
    def _segment_layout(self) -> list[tuple]:
        """Per segment: indices in w of its own states (nodes x inputs), of its own inputs, of
        the boundary (x_ks, u_ks) that its first node is projected from (None for the first),
        and of its first input v_ks where that is a variable of its own (else None)."""
        h, layout = self.horizon, []
        for j, seg in enumerate(h.segments):
            k0, k1 = int(h.start[j]), int(h.start[j + 1])
            own = k0 if j == 0 else k0 + 1
            xi = np.array([self.x_index[k] for k in range(own, k1 + 1)], dtype=int)
            ui = np.array([self.u_index[k] for k in range(own, k1)], dtype=int)
            boundary = free = None
            if j > 0:
                nu = h.segments[j - 1].model.nu
                boundary = np.concatenate([self.x_index[k0], self.u_index[k0][:nu]])
                if h.free_input_of(k0) is not None:
                    free = self.u_index[k0][nu:]
            layout.append((xi, ui.reshape(-1, seg.model.nu), boundary, free))
        return layout

    def unpack(self, w: np.ndarray) -> Plan:
        """Split w into per-segment trajectories (see :class:`Plan`); a matrix of columns w
        gives node values with a trailing column axis."""
        h = self.horizon
        w = np.asarray(w, float)
        times, states, inputs = [], [], []
        for j, (xi, ui, boundary, free) in enumerate(self._segment_layout):
            xs, us = w[xi], w[ui]
            if boundary is not None:  # the first node is the projection of (x_ks, u_ks)
                zv = h.projections[j - 1](w[boundary])[None]
                nx = h.segments[j].model.nx
                v = zv[:, nx:] if free is None else w[free][None]  # or v_ks itself
                xs, us = np.concatenate([zv[:, :nx], xs]), np.concatenate([v, us])
            times.append(h.times[h.start[j] : h.start[j + 1] + 1])
            states.append(xs)
            inputs.append(us)
        return Plan(times, states, inputs, w)

    def solve(self, x_current: np.ndarray, w0: np.ndarray, t: float = 0.0) -> SolveResult:
        """Solve for the current plant state at time ``t`` from initial guess ``w0``.

        The solver runs through an :class:`~mgmpc.solvers.common.Evaluator` made once, with the
        bounds copied in (they are fixed when the OCP is built): a CasADi Function through its
        ``FunctionBuffer`` (no argument conversion or Python dispatch per solve; the positional
        ``Function.call`` it replaces spent ~40 us a call outside the solver, 5 % of a fast
        backend's solve), a backend's own compiled solver through ctypes. ``solve_time`` is
        ``perf_counter`` around copying ``w0`` and ``x_current`` in and the solve;
        ``t_wall_total`` is the solver's own time as the evaluator measures it.

        ``w0`` and the result are in the multiple-shooting layout whatever the transcription:
        for single shooting the guess is restricted to its inputs (inside the timed part) and the
        solution lifted back by forward simulation (after it: the loop needs only the inputs).
        """
        tr = self.transcription
        if self._evaluator is None:
            nlp = tr or self
            self._evaluator = evaluator(self.solver, nlp.lbx, nlp.ubx, nlp.lbg, nlp.ubg)
            self._evaluator.p[self.layout.nx + 1 :] = self.scenario_values
        ev, nx = self._evaluator, self.layout.nx
        t0 = time.perf_counter()
        ev.x0[:] = w0 if tr is None else tr.restrict(w0)
        ev.p[:nx] = x_current
        ev.p[nx] = t
        t_solver = ev.run()
        elapsed = time.perf_counter() - t0
        stats = ev.stats()
        if tr is None:
            w, g = ev.x.copy(), ev.g.copy()
        else:
            w = np.asarray(tr.lift(ev.x, ev.p)).ravel()
            g = np.asarray(self.constraints(w, ev.p)).ravel()
        return SolveResult(
            w=w,
            g=g,
            objective=float(ev.f[0]),
            success=bool(stats.get("success", False)),
            status=str(stats.get("return_status", "unknown")),
            return_code=str(stats.get("unified_return_status", "unknown")),
            iterations=int(stats.get("iter_count", -1)),
            solve_time=elapsed,
            t_wall_total=t_solver,
            bounds=self._bounds,
            info={key: stats[key] for key in ev.extra_stats},
        )

    @cached_property
    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.concatenate([self.lbx, self.lbg]), np.concatenate([self.ubx, self.ubg])


def _implied(P_row: np.ndarray, lo: float, hi: float, src_lo: np.ndarray, src_hi: np.ndarray):
    """Whether the bound lo <= P_row @ y <= hi already follows from the variable bounds of y,
    for a row that picks one component (adding it again would duplicate an active constraint)."""
    nz = np.flatnonzero(P_row)
    if nz.size != 1 or P_row[nz[0]] != 1.0:
        return False
    return src_lo[nz[0]] >= lo and src_hi[nz[0]] <= hi


def build_ocp(
    horizon: Horizon,
    scenario: Scenario,
    solver_cfg,
    scenario_parameters: bool = False,
    transcription: str = "multiple_shooting",
) -> OCP:
    """Build the OCP of ``horizon`` on ``scenario`` with backend ``solver_cfg`` once.

    Parameters
    ----------
    horizon : Horizon
        Segments, weights, CI placement and projections.
    scenario : Scenario
        Obstacles and the plant (whose state is the parameter).
    solver_cfg : DictConfig or mapping
        ``name`` and ``options`` of the backend.
    scenario_parameters : bool
        Obstacles and reference as parameters (:class:`ParameterLayout`): one built solver
        for every scenario of the same shape (:meth:`OCP.set_scenario`).
    transcription : {"multiple_shooting", "single_shooting"}
        The NLP the backend solves (``controller.transcription``): states and inputs as
        variables, or the inputs only (:func:`single_shooting`).

    Returns
    -------
    OCP

    Raises
    ------
    ConfigError
        For an unknown ``transcription``; as :class:`~mgmpc.solvers.SolverBuildError` if the
        backend cannot take it (it needs the stages) or cannot be built.
    """
    if transcription not in TRANSCRIPTIONS:
        raise ConfigError(
            f"transcription: unknown '{transcription}', expected one of {TRANSCRIPTIONS}"
        )
    check_transcription(solver_cfg["name"], solver_cfg.get("options") or {}, transcription)
    h = horizon
    K = h.n_nodes - 1
    plant = scenario.plant
    layout = ParameterLayout(plant.nx, plant.nu, len(scenario.obstacles), scenario_parameters)
    p = ca.SX.sym("p", layout.size)
    x_current, t_now, obstacle_p, x_ref, u_ref = layout.split(p)
    if scenario_parameters:  # every segment's references: projections of (x_ref, u_ref) in p
        refs, joint = [], ca.vertcat(x_ref, u_ref)
        for j, seg in enumerate(h.segments):
            if j > 0:
                joint = h.projections[j - 1](joint)
            refs.append((joint[: seg.model.nx], joint[seg.model.nx :]))
        obstacles = [ca.vertsplit(o) for o in obstacle_p]
    else:
        refs = [(seg.ref, seg.input_ref) for seg in h.segments]
        obstacles = [None] * len(scenario.obstacles)
    w, lbx, ubx, x_index, u_index = [], [], [], [], []
    g, lbg, ubg, labels, equality = [], [], [], [], []
    next_states = []  # x_{k+1} = f(z_k, v_k), for single shooting
    seg_cost = [ca.SX(0) for _ in h.segments]
    n = 0

    def add_var(sym, lo, hi, index_list):
        nonlocal n
        w.append(sym)
        lbx.append(np.asarray(lo, float))
        ubx.append(np.asarray(hi, float))
        index_list.append(np.arange(n, n + sym.numel()))
        n += sym.numel()

    def add_con(expr, lo, hi, label):
        size = expr.numel()
        g.append(expr)
        lo, hi = np.broadcast_to(lo, size).astype(float), np.broadcast_to(hi, size).astype(float)
        lbg.append(lo)
        ubg.append(hi)
        labels.extend([label] * size if size == 1 else [f"{label}[{i}]" for i in range(size)])
        equality.extend(bool(a == b) for a, b in zip(lo, hi, strict=True))

    # Variables, node by node: state bounds (CI at segment ends), input bounds (standstill).
    states, inputs = [], []
    for k in range(K + 1):
        j = h.segment_of_node(k)
        m = h.segments[j].model
        x = ca.SX.sym(f"x_{k}", m.nx)
        if k == 0:
            lo, hi = np.full(m.nx, -np.inf), np.full(m.nx, np.inf)
        else:
            lo, hi = m.state_lower.copy(), m.state_upper.copy()
            if k == h.start[j + 1] and h.segments[j].ci:
                lo, hi = np.maximum(lo, m.ci_lower), np.minimum(hi, m.ci_upper)
        add_var(x, lo, hi, x_index)
        states.append(x)
        if k < K:
            u = ca.SX.sym(f"u_{k}", m.nu)
            lo, hi = m.input_lower.copy(), m.input_upper.copy()
            j_out = h.segment_after_node(k)
            seg_out = h.segments[j_out]
            standstill = (
                k == h.start[j_out + 1] - 1 and seg_out.ci and seg_out.model.ci_input_zero
            )  # the last input of a segment whose Z_CI is read as standstill
            if standstill and j_out == j:
                lo, hi = np.zeros(m.nu), np.zeros(m.nu)
            if h.free_input_of(k) is not None:  # v_ks, in V (zero for a standstill)
                m_out = seg_out.model
                u = ca.vertcat(u, ca.SX.sym(f"v_{k}", m_out.nu))
                v_lo, v_hi = m_out.input_lower.copy(), m_out.input_upper.copy()
                if standstill:
                    v_lo, v_hi = np.zeros(m_out.nu), np.zeros(m_out.nu)
                lo, hi = np.concatenate([lo, v_lo]), np.concatenate([hi, v_hi])
            add_var(u, lo, hi, u_index)
            inputs.append(u)

    lbx_all, ubx_all = np.concatenate(lbx), np.concatenate(ubx)

    def obstacle_constraints(k):
        m = h.segments[h.segment_of_node(k)].model
        px, py = states[k][m.position[0]], states[k][m.position[1]]
        t_k = t_now + h.times[k]  # where a moving obstacle is at the node's time
        for i, (ob, sym) in enumerate(zip(scenario.obstacles, obstacles, strict=True)):
            if sym is not None:
                ox, oy, a, b, vx, vy = sym
                level = ((px - (ox + vx * t_k)) / a) ** 2 + ((py - (oy + vy * t_k)) / b) ** 2
            else:  # constants; a static one exactly as ob.level(px, py)
                level = ob.level(px, py, t_k) if ob.moving else ob.level(px, py)
            add_con(level, 1.0, np.inf, f"obstacle{i}[k={k}]")

    # Constraints and cost, stage by stage.
    for k in range(K):
        j, j_out = h.segment_of_node(k), h.segment_after_node(k)
        seg, seg_out = h.segments[j], h.segments[j_out]
        m_out = seg_out.model
        free = h.free_input_of(k) is not None
        if j != j_out:  # boundary node k = k_s: (z_ks, v_ks) = P (x_ks, u_ks)
            P = h.projections[j]
            own = inputs[k][: seg.model.nu]  # u_ks (and v_ks after it when free)
            zv = P(ca.vertcat(states[k], own))
            z, v = zv[: m_out.nx], (inputs[k][seg.model.nu :] if free else zv[m_out.nx :])
        else:
            z, v = states[k], inputs[k]
        f = m_out.discrete()
        next_states.append(f(z, v, seg_out.dt))
        add_con(states[k + 1] - next_states[k], 0.0, 0.0, f"gap[k={k}]")
        if k == 0:
            add_con(states[0] - x_current, 0.0, 0.0, "init")
        else:
            obstacle_constraints(k)
        if j != j_out:
            if seg.terminal_weight is not None:
                seg_cost[j] += quadratic_cost(
                    states[k], None, seg.terminal_weight, None, refs[j][0]
                )
            src = np.concatenate([x_index[k], u_index[k][: seg.model.nu]])
            tgt_lo = np.concatenate([m_out.state_lower, m_out.input_lower])
            tgt_hi = np.concatenate([m_out.state_upper, m_out.input_upper])
            if seg_out.ci and k == h.start[j_out + 1] - 1 and m_out.ci_input_zero:
                tgt_lo[m_out.nx :] = tgt_hi[m_out.nx :] = 0.0
            # a free v_ks has its bounds as a variable: projected rows for z_ks only
            for r in range(m_out.nx if free else zv.numel()):
                if np.isinf(tgt_lo[r]) and np.isinf(tgt_hi[r]):
                    continue
                if P.linear and _implied(
                    P.matrix[r], tgt_lo[r], tgt_hi[r], lbx_all[src], ubx_all[src]
                ):
                    continue
                add_con(zv[r], tgt_lo[r], tgt_hi[r], f"projected_bound[k={k},row={r}]")
            if h.boundary_stage_cost:
                seg_cost[j_out] += quadratic_cost(z, v, seg_out.Q, seg_out.R, *refs[j_out])
        else:
            seg_cost[j] += quadratic_cost(z, v, seg.Q, seg.R, *refs[j])
    obstacle_constraints(K)
    last = h.segments[-1]
    if last.terminal_weight is not None:
        seg_cost[-1] += quadratic_cost(states[K], None, last.terminal_weight, None, refs[-1][0])

    w_all, g_all = ca.vertcat(*w), ca.vertcat(*g)
    objective = sum(seg_cost[1:], seg_cost[0])
    nlp = {"x": w_all, "p": p, "f": objective, "g": g_all}
    lbg_all, ubg_all = np.concatenate(lbg), np.concatenate(ubg)
    shooting = None
    if transcription == "single_shooting":
        shooting = single_shooting(
            nlp,
            states,
            inputs,
            next_states,
            (lbx_all, ubx_all, lbg_all, ubg_all),
            labels,
            x_index,
            u_index,
            x_current,
        )
        structure = Structure(shooting.equality, shooting.labels)  # no stages
    else:
        structure = Structure(equality, labels, **stage_sizes(w_all, g_all, x_index, u_index))
    solver = build_solver(
        solver_cfg["name"],
        nlp if shooting is None else shooting.nlp,
        dict(solver_cfg.get("options") or {}),
        structure,
    )
    return OCP(
        horizon=h,
        solver=solver,
        lbx=lbx_all,
        ubx=ubx_all,
        lbg=lbg_all,
        ubg=ubg_all,
        x_index=x_index,
        u_index=u_index,
        g_labels=labels,
        cost_terms=ca.Function("cost_terms", [w_all, p], [ca.vertcat(*seg_cost)]),
        constraints=ca.Function("constraints", [w_all, p], [g_all]),
        layout=layout,
        scenario_values=layout.scenario_values(scenario),
        equality=equality,
        nlp=nlp,
        transcription=shooting,
    )


# Built OCPs of this process, by mgmpc.config.ocp_key, most recently used last: the runs of a
# sweep that share an OCP build (and for the generated backends compile and load) it once per
# worker process. A few entries: draws with the scenario as constants each have their own OCP.
SHARED_SIZE = 4
_SHARED: dict[str, OCP] = {}


def shared_ocp(key: str, horizon: Horizon, scenario: Scenario, build: Callable[[], OCP]) -> OCP:
    """The OCP of ``key`` built by an earlier call of this process, else ``build()``.

    A reused OCP gets the run's ``horizon`` (equal but for the references, which are parameters
    when they differ between runs of one key) and, when the scenario is a parameter, the run's
    scenario values (:meth:`OCP.set_scenario`); the solver, its evaluator and what
    :meth:`OCP.derived_value` built stay. Solves are calls of a stateless function of
    (x0, p): a reused OCP solves every step exactly as a fresh one (``tests/test_ocp.py``).
    """
    ocp = _SHARED.pop(key, None)
    if ocp is None:
        ocp = build()
    else:
        ocp.horizon = horizon
        if ocp.layout.scenario:
            ocp.set_scenario(scenario)
    _SHARED[key] = ocp
    while len(_SHARED) > SHARED_SIZE:
        _SHARED.pop(next(iter(_SHARED)))
    return ocp


def single_shooting(
    nlp: dict,
    states: list,
    inputs: list,
    next_states: list,
    bounds: tuple[np.ndarray, ...],
    labels: list[str],
    x_index: list[np.ndarray],
    u_index: list[np.ndarray],
    x_current: ca.SX,
) -> SingleShooting:
    """The single-shooting NLP of the multiple-shooting NLP ``nlp`` (:class:`SingleShooting`).

    Every state symbol is replaced by its forward simulation from x_0 = ``x_current`` (the
    measured state in the parameter ``p``): node k + 1's state is
    ``next_states[k]`` (the dynamics of the step leaving node k, through the projection at a
    boundary) with node k's state substituted, recursively. The dynamics gaps and x_0 = p (the
    rows labelled ``gap[...]`` and ``init``) vanish identically and are dropped; the finite
    bounds of the simulated states become rows of g. ``bounds`` are (lbx, ubx, lbg, ubg) of
    ``nlp``, ``labels`` its rows' names, ``x_index`` and ``u_index`` the places of the
    states and inputs in its w.
    """
    p = nlp["p"]
    lbx, ubx, lbg, ubg = bounds
    simulated = [x_current]
    for k, nxt in enumerate(next_states):
        simulated.append(ca.substitute(nxt, states[k], simulated[k]))
    x_sym, x_sim = ca.vertcat(*states), ca.vertcat(*simulated)
    keep = np.flatnonzero([not lab.startswith(DYNAMICS_LABELS) for lab in labels])
    rows = [ca.substitute(nlp["g"], x_sym, x_sim)[keep.tolist()]]
    lo, hi, names = [lbg[keep]], [ubg[keep]], [labels[i] for i in keep]
    for k in range(1, len(states)):
        idx = np.asarray(x_index[k])
        finite = np.flatnonzero(np.isfinite(lbx[idx]) | np.isfinite(ubx[idx]))
        if finite.size:
            rows.append(simulated[k][finite.tolist()])
            lo.append(lbx[idx[finite]])
            hi.append(ubx[idx[finite]])
            names += [f"state_bound[k={k}][{i}]" for i in finite]
    u_all = ca.vertcat(*inputs)
    kept = np.concatenate(u_index)
    lbg_ss, ubg_ss = np.concatenate(lo), np.concatenate(hi)
    ss_nlp = {
        "x": u_all,
        "p": p,
        "f": ca.substitute(nlp["f"], x_sym, x_sim),
        "g": ca.vertcat(*rows),
    }
    return SingleShooting(
        nlp=ss_nlp,
        lbx=lbx[kept],
        ubx=ubx[kept],
        lbg=lbg_ss,
        ubg=ubg_ss,
        labels=names,
        equality=[bool(a == b) for a, b in zip(lbg_ss, ubg_ss, strict=True)],
        kept=kept,
        lift=ca.Function("lift", [u_all, p], [ca.substitute(nlp["x"], x_sym, x_sim)]),
    )

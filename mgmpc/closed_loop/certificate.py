"""Theorem 1 checked in the loop: the proof's candidate at t+1, built from the solution at t.

The proof of Theorem 1 (recursive feasibility) constructs a feasible input sequence for t+1:

1. shift the detailed inputs [u_0|t ... u_(ks-1)|t] by one step;
2. extend them by an input that keeps x_ks in X_CI (x_(ks-1)|t+1 = x_ks|t lies in X_CI);
3. u_ks|t+1 enters nothing but its bounds: zero;
4. project (z_ks, v_ks) = P (x_ks, u_ks) and extend the coarse inputs inside Z_CI.

:func:`candidate` builds exactly this for any horizon: the first segment's inputs are the previous
ones one plant step later (zero-order hold, so a first step longer than the plant's is shifted by
time, not by index), every input after them is the model's CI-keeping input
(:meth:`~mgmpc.problem.models.Model.ci_input`: for the linear models it drives the CI-fixed
components, the velocities, to their fixed values; zero for a state already at rest and for the
coarse model), and the states are rolled out from the measured state through the OCP's own dynamics
and projections. :func:`check` evaluates every constraint of the OCP on it, at the measured state
and time (so moving obstacles are where the OCP puts them). Nothing here assumes the candidate is
feasible: rows whose CI set is not at the end of the first segment are checked the same way.

With a free boundary input (``controller.boundary_input=free``) the candidate's v_ks is the later
model's CI-keeping input too (zero for the coarse model), within V.

Theorem 1 covers the rows with X_CI at the end of the first segment. For the others (NUSH, gran)
the proof's extension is one choice among several, and its step 3 is a choice too where u_ks does
enter the later segment: NUSH's projection is the identity, so u_ks = 0 is its first 0.4 s input,
a coast. :data:`ALTERNATIVES` are reported beside it (:func:`certify_closed_loop`):

- ``brake_at_boundary``: the proof's, but u_ks such that the later segment's first input is that
  model's CI-keeping input (least squares through the projection's input columns; the same as the
  proof's wherever u_ks enters nothing, as with the paper's P);
- ``hold_one_step``: as ``brake_at_boundary``, but for one more node after the shifted first
  segment the input the previous plan foresaw at that node's time (zero-order hold, mapped into
  the node's model: NUSH's 0.4 s input u_ks|t one more 0.2 s step, gran's coarse velocity as zero
  force);
- ``hold_all``: the previous plan's inputs for every node its horizon still covers (the shifted
  initial guess's inputs), the CI-keeping inputs only after it.

The alternatives need a horizon whose projections are matrices (the shift is then a matrix,
:func:`mgmpc.mpc.guess.shift_operator`). In every one the states are rolled out from the
measured state.

The check is not needed to choose the input, so it runs after the closed loop
(:func:`certify_closed_loop`), not between its solves. The construction is written once, in
CasADi symbols, as one function (previous solution, OCP parameter) -> (violations, cost) per OCP
and plant step, and evaluated mapped over all steps at once (the node-by-node construction in
NumPy took ~1 ms a step, twice the fastest backend's solve).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from mgmpc.closed_loop.loop import Certificate, ClosedLoop
from mgmpc.mpc.guess import shift_operator
from mgmpc.mpc.ocp import OCP, Plan

DEFAULT_TOL = 1e-6
TIME_TOL = 1e-9  # s: node times are sums of steps, equal to a node's time up to rounding


@dataclass(frozen=True)
class Construction:
    """How a candidate extends the shifted first segment: ``hold`` more nodes keep the previous
    plan's input (None: every node the previous horizon covers), and at a boundary where u_ks
    enters the later segment, ``brake_at_boundary`` makes it that segment's CI-keeping input
    (else zero, as the proof's step 3)."""

    hold: int | None = 0
    brake_at_boundary: bool = False


PROOF = Construction()
# Candidates beside the proof's (module docstring)
ALTERNATIVES = {
    "brake_at_boundary": Construction(0, True),
    "hold_one_step": Construction(1, True),
    "hold_all": Construction(None, True),
}


def _boundary_input(ocp: OCP, k: int, xk: ca.SX, brake: bool) -> ca.SX:
    """The candidate's input at boundary node ``k``: u_ks (zero, or with ``brake`` the input that
    makes the later segment's first input its CI-keeping one), then a free v_ks (the later
    model's CI-keeping input)."""
    h = ocp.horizon
    j, j_out = h.segment_of_node(k), h.segment_after_node(k)
    m, s = h.segments[j].model, h.segments[j_out]
    P = h.projections[j]
    u = ca.SX(np.clip(np.zeros(m.nu), m.input_lower, m.input_upper))
    z = P(ca.vertcat(xk, u))[: s.model.nx]
    if h.free_input_of(k) is not None:
        return ca.vertcat(u, s.model.ci_input(z, s.dt))
    by_u = P.matrix[s.model.nx :, m.nx :] if P.linear else np.zeros(1)
    if brake and np.any(by_u != 0):  # u_ks is the later segment's first input (NUSH)
        by_x = P.matrix[s.model.nx :, : m.nx]
        wanted = s.model.ci_input(z, s.dt) - ca.DM(by_x) @ xk
        u = ca.fmin(ca.fmax(ca.DM(np.linalg.pinv(by_u)) @ wanted, m.input_lower), m.input_upper)
    return u


def _candidate_expr(
    ocp: OCP, w_prev: ca.SX, x: ca.SX, delta: float, how: Construction = PROOF
) -> ca.SX:
    """The candidate w as an expression of the previous solution and the measured state, built
    as ``how`` says (:data:`PROOF`, or one of :data:`ALTERNATIVES`)."""
    h = ocp.horizon
    hold = how.hold
    first_times = h.times[: h.start[1] + 1]  # node times of the previous first segment
    held = ca.mtimes(ca.DM(shift_operator(ocp, delta)), w_prev) if hold != 0 else None
    states, inputs, extra = [x], [], 0
    for k in range(h.n_nodes - 1):
        j, j_out = h.segment_of_node(k), h.segment_after_node(k)
        m, s = h.segments[j].model, h.segments[j_out]
        xk = states[k]
        # the previous first-segment input in force at t_old (zero-order hold): node n's; a time
        # within rounding of a node (sums of steps) is that node's time
        t_old = h.times[k] + delta
        n = int(np.searchsorted(first_times, t_old + TIME_TOL, side="right")) - 1
        if j_out == 0 and n < len(first_times) - 1:  # step 1: the shifted detailed inputs
            u = w_prev[ocp.u_index[n]]
        elif held is not None and (
            t_old < h.times[-1] - 1e-12 if hold is None else extra < hold
        ):  # an alternative: the previous plan's input at this time, held
            extra += 1
            u = held[ocp.u_index[k].tolist()]
        elif j != j_out:  # step 3: the boundary input u_ks enters nothing but its bounds
            u = _boundary_input(ocp, k, xk, how.brake_at_boundary)
        else:  # steps 2 and 4: keep the state in (or drive it towards) the CI set
            u = m.ci_input(xk, s.dt)
        inputs.append(u)
        if j != j_out:
            zv = h.projections[j](ca.vertcat(xk, u[: m.nu]))
            z = zv[: s.model.nx]
            v = u[m.nu :] if h.free_input_of(k) is not None else zv[s.model.nx :]
        else:
            z, v = xk, u
        states.append(s.model.discrete()(z, v, s.dt))
    w = ca.SX.zeros(ocp.n_w)
    for idx, value in (
        *zip(ocp.x_index, states, strict=True),
        *zip(ocp.u_index, inputs, strict=True),
    ):
        w[idx.tolist()] = value
    return w


def _violation_exprs(ocp: OCP, w: ca.SX, p: ca.SX) -> list[ca.SX]:
    g = ocp.constraints(w, p)
    lbg, ubg, lbx, ubx = (ca.DM(b) for b in (ocp.lbg, ocp.ubg, ocp.lbx, ocp.ubx))
    viol_g = ca.fmax(ca.fmax(lbg - g, g - ubg), 0)
    viol_x = ca.fmax(ca.fmax(lbx - w, w - ubx), 0)
    return [viol_g, viol_x, ca.sum1(ocp.cost_terms(w, p))]


def _function(
    ocp: OCP, kind: str, delta: float | None = None, how: Construction = PROOF
) -> ca.Function:
    """Built once per OCP: ``candidate`` (w_prev, p) -> w; ``certify`` (w_prev, p) ->
    (g violations, bound violations, cost) of the candidate; ``check`` (w, p) -> the same of w;
    p the OCP's parameter at the measured state (:meth:`mgmpc.mpc.ocp.OCP.parameter`); ``how``
    is the candidate's :class:`Construction`."""

    def build() -> ca.Function:
        w = ca.SX.sym("w", ocp.n_w)
        p = ca.SX.sym("p", ocp.layout.size)
        if kind == "check":
            out = _violation_exprs(ocp, w, p)
        else:
            cand = _candidate_expr(ocp, w, p[: ocp.layout.nx], delta, how)
            out = [cand] if kind == "candidate" else _violation_exprs(ocp, cand, p)
        return ca.Function(kind, [w, p], out)

    key = ("certificate", kind, None if delta is None else round(float(delta), 12), how)
    return ocp.derived_value(key, build)


def candidate(
    ocp: OCP,
    previous: Plan,
    x: np.ndarray,
    delta: float,
    t: float = 0.0,
    alternative: str | None = None,
) -> np.ndarray:
    """The proof's candidate w for the OCP at measured state ``x``, ``delta`` s after ``previous``
    (or one of :data:`ALTERNATIVES`).

    Parameters
    ----------
    ocp : OCP
    previous : Plan
        Solution of the OCP at the previous closed-loop step.
    x : ndarray
        Measured plant state now.
    delta : float
        Plant step since ``previous`` was computed (s).
    t : float
        Time now (s).
    alternative : str, optional
        A key of :data:`ALTERNATIVES` (needs a horizon whose projections are matrices).
    """
    f = _function(ocp, "candidate", delta, _construction(alternative))
    return np.asarray(f(previous.w, ocp.parameter(x, t))).ravel()


def _construction(alternative: str | None) -> Construction:
    if alternative is None:
        return PROOF
    if alternative not in ALTERNATIVES:
        raise ValueError(f"unknown candidate '{alternative}', expected one of {list(ALTERNATIVES)}")
    return ALTERNATIVES[alternative]


def _variable_labels(ocp: OCP) -> list[str]:
    def build() -> list[str]:
        labels = [f"bound w[{i}]" for i in range(ocp.n_w)]
        h = ocp.horizon
        for name, index in (("x", ocp.x_index), ("u", ocp.u_index)):
            for k, idx in enumerate(index):
                nu = h.segments[h.segment_of_node(k)].model.nu
                for c, i in enumerate(idx):  # after u_ks: a free v_ks
                    own = name == "x" or c < nu
                    labels[i] = f"bound {name}_{k}[{c}]" if own else f"bound v_{k}[{c - nu}]"
        return labels

    return ocp.derived_value(("variable_labels",), build)


def _certificates(ocp: OCP, f: ca.Function, w: np.ndarray, p: np.ndarray, tol: float):
    """``f`` (check or certify) mapped over the rows of ``w`` and of the parameters ``p``: one
    Certificate each."""
    w, p = np.atleast_2d(w), np.atleast_2d(p)
    viol_g, viol_x, cost = (np.asarray(v) for v in f.map(w.shape[0])(w.T, p.T))
    worst_g, worst_x = viol_g.argmax(axis=0), viol_x.argmax(axis=0)
    cols = np.arange(w.shape[0])
    max_g, max_x = viol_g[worst_g, cols], viol_x[worst_x, cols]
    labels = _variable_labels(ocp)
    certs = []
    for i in cols:
        violation = max(float(max_g[i]), float(max_x[i])) + 0.0  # no -0.0
        if violation <= tol:  # a constraint is named only where it fails the check
            worst = ""
        elif max_g[i] >= max_x[i]:
            worst = ocp.g_labels[worst_g[i]]
        else:
            worst = labels[worst_x[i]]
        certs.append(Certificate(violation <= tol, violation, worst, float(cost[0, i])))
    return certs


def check(
    ocp: OCP, w: np.ndarray, x: np.ndarray, tol: float = DEFAULT_TOL, t: float = 0.0
) -> Certificate:
    """Evaluate every constraint and bound of ``ocp`` at ``w`` (current state ``x``, time
    ``t``)."""
    return _certificates(ocp, _function(ocp, "check"), w, ocp.parameter(x, t), tol)[0]


def certify(
    ocp: OCP,
    previous: np.ndarray,
    x: np.ndarray,
    delta: float,
    tol: float = DEFAULT_TOL,
    t: np.ndarray | float = 0.0,
    alternative: str | None = None,
) -> list[Certificate]:
    """:func:`check` of the :func:`candidate` (or ``alternative``) built from every row of
    ``previous`` (solution vectors w, ``delta`` s old) at the matching row of ``x`` (measured
    states) and of ``t`` (times), in one mapped evaluation.
    """
    x = np.atleast_2d(x)
    times = np.broadcast_to(np.asarray(t, float), (x.shape[0],))
    p = np.array([ocp.parameter(xi, ti) for xi, ti in zip(x, times, strict=True)])
    f = _function(ocp, "certify", delta, _construction(alternative))
    return _certificates(ocp, f, previous, p, tol)


def certify_closed_loop(
    ocp: OCP, cl: ClosedLoop, dt: float, tol: float = DEFAULT_TOL, alternatives: bool = False
) -> None:
    """Fill in ``certificate`` of every step of ``cl`` that follows a successful solve, and with
    ``alternatives`` also ``alternatives`` (:data:`ALTERNATIVES`, where the horizon's projections
    are matrices).

    Parameters
    ----------
    ocp : OCP
        The OCP the loop solved.
    cl : ClosedLoop
        A closed loop of plant step ``dt`` (also a partial one).
    tol : float
        Constraint violation up to which the candidate counts as feasible.
    alternatives : bool
        Check the alternative candidates too (the exact feasibility analysis does: three more
        functions to build per OCP, ~0.3 s).
    """
    checked = [(prev, r) for prev, r in itertools.pairwise(cl.records) if prev.result.success]
    if not checked:
        return
    previous = np.array([prev.result.w for prev, _ in checked])
    x = np.array([r.x for _, r in checked])
    t = np.array([r.t for _, r in checked])
    certs = certify(ocp, previous, x, dt, tol, t=t)
    names = list(ALTERNATIVES) if alternatives and ocp.horizon.linear else []
    others = [certify(ocp, previous, x, dt, tol, t=t, alternative=name) for name in names]
    for i, ((_, r), c) in enumerate(zip(checked, certs, strict=True)):
        r.certificate = c
        r.alternatives = {name: alt[i] for name, alt in zip(names, others, strict=True)}

"""Theorem 1 checked in the loop: the proof's candidate at t+1, built from the solution at t.

The proof of Theorem 1 (recursive feasibility) constructs a feasible input sequence for t+1:

1. shift the detailed inputs [u_0|t ... u_(ks-1)|t] by one step;
2. extend them by an input that keeps x_ks in X_CI (x_(ks-1)|t+1 = x_ks|t lies in X_CI);
3. u_ks|t+1 enters nothing but its bounds: zero;
4. project (z_ks, v_ks) = P (x_ks, u_ks) and extend the coarse inputs inside Z_CI.

:func:`candidate` builds exactly this for any horizon: the first segment's inputs are the previous
ones one plant step later (zero-order hold, so a first step longer than the plant's is shifted by
time, not by index), every input after them is the model's CI-keeping input
(:meth:`mgmpc.models.LinearModel.brake`: it drives the CI-fixed components, the velocities, to
their fixed values; zero for a state already at rest and for the coarse model), and the states are
rolled out from the measured state through the OCP's own dynamics and projections. :func:`check`
evaluates every constraint of the OCP on it. Nothing here assumes the candidate is feasible: rows
whose CI set is not at the end of the first segment are checked the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mgmpc.ocp import OCP, Plan

DEFAULT_TOL = 1e-6


@dataclass(frozen=True)
class Certificate:
    """Constraint check of the proof's candidate at one closed-loop step."""

    feasible: bool
    violation: float  # largest violation over all constraints and bounds (0 when satisfied)
    worst: str  # label of the most violated constraint ("" when none is violated)
    cost: float  # OCP objective of the candidate


def candidate(ocp: OCP, previous: Plan, x: np.ndarray, delta: float) -> np.ndarray:
    """The proof's candidate w for the OCP at measured state ``x``, ``delta`` s after ``previous``.

    Parameters
    ----------
    ocp : OCP
    previous : Plan
        Solution of the OCP at the previous closed-loop step.
    x : ndarray
        Measured plant state now.
    delta : float
        Plant step since ``previous`` was computed (s).
    """
    h = ocp.horizon
    t_first_end = previous.times[0][-1]
    states, inputs = [np.asarray(x, float)], []
    for k in range(h.n_nodes - 1):
        j, j_out = h.segment_of_node(k), h.segment_after_node(k)
        m, s = h.segments[j].model, h.segments[j_out]
        xk = states[k]
        t_old = h.times[k] + delta
        if j_out == 0 and t_old < t_first_end - 1e-12:  # step 1: the shifted detailed inputs
            n = int(np.searchsorted(previous.times[0], t_old, side="right") - 1)
            u = previous.inputs[0][n]
        elif j != j_out:  # step 3: the boundary input u_ks enters nothing but its bounds
            u = np.clip(np.zeros(m.nu), m.input_lower, m.input_upper)
        else:  # steps 2 and 4: keep the state in (or drive it towards) the CI set
            u = m.brake(xk, s.dt)
        inputs.append(u)
        if j != j_out:
            zv = h.projections[j] @ np.concatenate([xk, u])
            z, v = zv[: s.model.nx], zv[s.model.nx :]
        else:
            z, v = xk, u
        states.append(s.model.step(z, v, s.dt))
    return ocp.pack(states, inputs)


def _variable_label(ocp: OCP, i: int) -> str:
    for name, index in (("x", ocp.x_index), ("u", ocp.u_index)):
        for k, idx in enumerate(index):
            if i in idx:
                return f"bound {name}_{k}[{int(np.flatnonzero(idx == i)[0])}]"
    return f"bound w[{i}]"


def check(ocp: OCP, w: np.ndarray, x: np.ndarray, tol: float = DEFAULT_TOL) -> Certificate:
    """Evaluate every constraint and bound of ``ocp`` at ``w`` (current state ``x``)."""
    g = np.asarray(ocp.constraints(w, x)).ravel()
    g_viol = np.maximum(np.maximum(ocp.lbg - g, g - ocp.ubg), 0.0)
    x_viol = np.maximum(np.maximum(ocp.lbx - w, w - ocp.ubx), 0.0)
    worst_g = int(np.argmax(g_viol)) if g_viol.size else 0
    worst_x = int(np.argmax(x_viol))
    violation = max(float(g_viol.max(initial=0.0)), float(x_viol.max(initial=0.0)))
    if violation <= 0.0:
        worst = ""
    elif g_viol.size and g_viol[worst_g] >= x_viol[worst_x]:
        worst = ocp.g_labels[worst_g]
    else:
        worst = _variable_label(ocp, worst_x)
    cost = float(np.sum(np.asarray(ocp.cost_terms(w, x))))
    return Certificate(violation <= tol, violation, worst, cost)

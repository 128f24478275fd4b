"""Initial guesses for each OCP solve (the paper does not state fmincon's).

- ``hold``: every predicted state is the current state (projected into each segment's space),
  every input zero; with ``hold="rest"`` the velocities after the first node are zero instead
  (the robot at rest at its current position).
- ``previous``: the previous solution as it is.
- ``shifted``: the previous solution advanced by one plant step. The new node times
  t_k + dt_plant fall between the old nodes of a non-uniform grid, so states are interpolated
  linearly and inputs held (zero-order hold); values from another segment are mapped through the
  projections (forward) or their pseudo-inverses (backward). Past the end of the old plan its last
  state is held with zero input.

- ``multistart``: one guess per homotopy class (pass above or below each obstacle: a straight
  line to the target at ``speed``, pushed out of every obstacle it crosses to the chosen side),
  plus the shifted previous solution; the loop solves from each and keeps the best successful.

``previous`` and ``shifted`` fall back to ``hold`` when there is no previous solution, or to the
homotopy guesses of ``multistart`` with ``first="multistart"`` (on long horizons, a first solve
from ``hold`` can end in a poor local optimum that the shifted guesses then carry along).
"""

from __future__ import annotations

import itertools

import numpy as np

from mgmpc.mpc.horizon import frozen
from mgmpc.mpc.ocp import OCP, Plan
from mgmpc.problem.scenario import Scenario

INFLATE = 1.1  # homotopy guesses keep 10 % clear of each obstacle's semi-axes


def sample_plan(plan: Plan, ocp: OCP, t: float, target: int) -> np.ndarray:
    """Joint (state, input) of ``plan`` at time ``t``, in the space of segment ``target``.

    Linear in the plan: a plan unpacked from a matrix of columns (``OCP.unpack``) gives the
    samples of every column.
    """
    h = ocp.horizon
    end = plan.times[-1][-1]
    if t >= end:
        i = len(plan.times) - 1
        last = plan.states[i][-1]
        joint = np.concatenate([last, np.zeros((h.segments[i].model.nu, *last.shape[1:]))])
        return h.map_joint(joint, i, target)
    i = next(i for i, ts in enumerate(plan.times) if t < ts[-1])
    ts, xs, us = plan.times[i], plan.states[i], plan.inputs[i]
    n = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(us) - 1))
    frac = (t - ts[n]) / (ts[n + 1] - ts[n])
    state = xs[n] + frac * (xs[n + 1] - xs[n])
    return h.map_joint(np.concatenate([state, us[n]]), i, target)


def _node_spaces(ocp: OCP):
    h = ocp.horizon
    for k in range(h.n_nodes):
        j = h.segment_of_node(k)
        yield k, j, h.segments[j].model


# Both guesses the closed loop makes at every step are linear maps (of the state, of the previous
# solution). Each is built once per OCP (and plant step) by running its node-by-node definition on
# the columns of an identity matrix, and applied as one matrix product per step: the node loop
# costs ~0.7 ms a step for the 14-node proposed horizon, the product ~2 us.


def _node_input(ocp: OCP, k: int, m, joint_in) -> np.ndarray:
    """Node ``k``'s input from its segment's joint (state, input) ``joint_in(j)`` in the space
    of segment j: the input part, and at a boundary with a free v_ks the later segment's input
    part after it."""
    own = joint_in(ocp.horizon.segment_of_node(k))[m.nx :]
    later = ocp.horizon.free_input_of(k)
    if later is None:
        return own
    return np.concatenate([own, joint_in(later)[ocp.horizon.segments[later].model.nx :]])


def _hold_nodes(ocp: OCP, x: np.ndarray) -> np.ndarray:
    h = ocp.horizon
    plant_u = np.zeros((h.segments[0].model.nu, *x.shape[1:]))
    states, inputs = [], []
    for k, j, m in _node_spaces(ocp):
        states.append(h.map_joint(np.concatenate([x, plant_u]), 0, j)[: m.nx])
        if k < h.n_nodes - 1:
            inputs.append(np.zeros((len(ocp.u_index[k]), *x.shape[1:])))
    return ocp.pack(states, inputs)


def _shifted_nodes(ocp: OCP, plan: Plan, delta: float) -> np.ndarray:
    h = ocp.horizon
    states, inputs = [], []
    for k, j, m in _node_spaces(ocp):
        t = h.times[k] + delta
        states.append(sample_plan(plan, ocp, t, j)[: m.nx])
        if k < h.n_nodes - 1:
            inputs.append(_node_input(ocp, k, m, lambda i, t=t: sample_plan(plan, ocp, t, i)))
    states[0] = np.zeros_like(states[0])  # replaced by the measured state
    return ocp.pack(states, inputs)


def shift_operator(ocp: OCP, delta: float) -> np.ndarray:
    """The matrix S with ``S @ w`` the solution w advanced by ``delta`` seconds (its first state
    zero: the measured state goes there), for a horizon whose projections are all matrices;
    built once per OCP and plant step."""
    return ocp.derived_value(
        ("shifted", round(float(delta), 12)),
        lambda: frozen(_shifted_nodes(ocp, ocp.unpack(np.eye(ocp.n_w)), delta)),
    )


def hold(ocp: OCP, x: np.ndarray, mode: str = "state") -> np.ndarray:
    """Current state everywhere (in each segment's space), zero inputs.

    ``mode="rest"``: the current position at rest (the model's ``at_rest``) at every node after
    the first (the first node is the measured state itself).
    """
    first = ocp.horizon.segments[0].model
    x = np.asarray(x, float)
    held = x if mode == "state" else first.at_rest(x)
    if ocp.horizon.linear:
        H = ocp.derived_value(("hold",), lambda: frozen(_hold_nodes(ocp, np.eye(first.nx))))
        w = H @ held
    else:  # a nonlinear projection: no matrix, the nodes one by one
        w = _hold_nodes(ocp, held)
    w[ocp.x_index[0]] = x
    return w


def shifted(ocp: OCP, previous: np.ndarray, x: np.ndarray, delta: float) -> np.ndarray:
    """The previous solution ``previous`` (a vector w) advanced by ``delta`` seconds, its first
    state replaced by the measured one."""
    if ocp.horizon.linear:
        w = shift_operator(ocp, delta) @ previous
    else:  # a nonlinear projection: no matrix, the nodes one by one
        w = _shifted_nodes(ocp, ocp.unpack(previous), delta)
    w[ocp.x_index[0]] = x
    return w


def homotopy(
    ocp: OCP, scenario: Scenario, x: np.ndarray, sides, speed: float, t: float = 0.0
) -> np.ndarray:
    """Guess passing obstacle ``i`` above (``sides[i] = +1``) or below (``-1``).

    Positions run along the straight line to the target at ``speed`` (m/s); a position inside an
    obstacle (inflated by ``INFLATE``; where it is at the node's time ``t + t_k``) is moved
    vertically onto its outline on the chosen side. Velocities are the finite differences of the
    positions, inputs zero; the plant's other states follow from them (``state_on_path``).
    """
    h, plant = ocp.horizon, scenario.plant
    ix, iy = plant.position
    p0 = x[[ix, iy]]
    goal = scenario.x_ref[[ix, iy]]
    dist = float(np.linalg.norm(goal - p0))
    direction = (goal - p0) / dist if dist > 0 else np.zeros(2)
    pos = p0 + np.minimum(speed * h.times, dist)[:, None] * direction
    for ob, side in zip(scenario.obstacles, sides, strict=True):
        a, b = INFLATE * ob.a, INFLATE * ob.b
        cx, cy = ob.centre(t + h.times) if ob.moving else (ob.x, ob.y)
        inside = ((pos[:, 0] - cx) / a) ** 2 + ((pos[:, 1] - cy) / b) ** 2 < 1
        cx_in = cx[inside] if ob.moving else cx
        half = b * np.sqrt(np.clip(1 - ((pos[inside, 0] - cx_in) / a) ** 2, 0, None))
        pos[inside, 1] = (cy[inside] if ob.moving else cy) + side * half
    pos[:, 1] = np.clip(pos[:, 1], plant.state_lower[iy], plant.state_upper[iy])
    vel = np.zeros_like(pos)
    vel[:-1] = np.diff(pos, axis=0) / np.diff(h.times)[:, None]
    states, inputs = [], []
    for k, j, m in _node_spaces(ocp):
        on_path = np.concatenate(
            [plant.state_on_path(np.zeros(plant.nx), pos[k], vel[k]), np.zeros(plant.nu)]
        )
        states.append(h.map_joint(on_path, 0, j)[: m.nx])
        if k < h.n_nodes - 1:
            # A kinematic model's input is the velocity itself (its projection); a force is zero.
            inputs.append(_node_input(ocp, k, m, lambda i, xu=on_path: h.map_joint(xu, 0, i)))
    states[0] = np.asarray(x, float)
    return ocp.pack(states, inputs)


def initial_guesses(
    strategy: str,
    ocp: OCP,
    scenario: Scenario,
    x: np.ndarray,
    previous: np.ndarray | None,
    delta: float,
    speed: float = 2.0,
    first: str = "hold",
    hold_mode: str = "state",
    t: float = 0.0,
) -> list[np.ndarray]:
    """Initial guesses w0 of ``strategy`` for the solve at state ``x`` (one, or several).

    Parameters
    ----------
    strategy : {"hold", "previous", "shifted", "multistart"}
    ocp : OCP
    scenario : Scenario
        Obstacles and target, for the homotopy guesses.
    x : ndarray
        Current plant state.
    previous : ndarray or None
        Last successful solution (the vector w).
    delta : float
        Time since ``previous`` was computed (s).
    speed : float
        Nominal speed of the homotopy guesses (m/s).
    first : {"hold", "multistart"}
        Guesses while there is no previous solution (the first step): ``hold``, or the
        homotopy guesses of ``multistart``.
    hold_mode : {"state", "rest"}
        What ``hold`` holds (:func:`hold`'s ``mode``).
    t : float
        Current time (s): where moving obstacles are, for the homotopy guesses.
    """
    if strategy == "multistart" or (previous is None and first == "multistart"):
        starts = [
            homotopy(ocp, scenario, x, sides, speed, t)
            for sides in itertools.product((1.0, -1.0), repeat=len(scenario.obstacles))
        ]
        if previous is not None:
            starts.append(shifted(ocp, previous, x, delta))
        return starts
    if previous is None or strategy == "hold":
        return [hold(ocp, x, hold_mode)]
    if strategy == "previous":
        return [np.array(previous, float)]
    if strategy == "shifted":
        return [shifted(ocp, previous, x, delta)]
    raise ValueError(f"guess.strategy: unknown '{strategy}'")

"""Peer: do-mpc 5.x with its defaults (IPOPT, MUMPS, its own NLP transcription) solving the
standard_n10 OCP; skipped when do-mpc (the `peers` extra) is not installed.

Same OCP as mgmpc's standard_n10: discrete double integrator, 10 x 0.2 s, stage cost l_s on
(x_k, u_k), terminal cost V_s(x_N), state/input bounds, X_CI as terminal bounds, both obstacles
as hard nonlinear constraints. Deviations forced by do-mpc's interface: its nonlinear constraints
act on x_0 ... x_{N-1} (mgmpc: x_1 ... x_N), and its warm start is the previous solution unshifted.
Only what is needed to pose the OCP is set: terminal bounds are enabled and IPOPT is silenced.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import pytest
from conftest import DT, STEPS, calibrated, problem

from mgmpc.closed_loop.metrics import side_passed, stage_costs

ROUNDS = 5


def _do_mpc():
    with warnings.catch_warnings():  # do-mpc warns about optional features on import
        warnings.simplefilter("ignore")
        return pytest.importorskip("do_mpc")


def build_do_mpc(do_mpc, scenario, horizon):
    seg = horizon.segments[0]
    m = seg.model
    model = do_mpc.model.Model("discrete", "SX")
    x = model.set_variable("_x", "x", shape=(m.nx, 1))
    u = model.set_variable("_u", "u", shape=(m.nu, 1))
    model.set_rhs("x", m.discrete()(x, u, seg.dt))
    e = x - seg.ref
    model.set_expression("lterm", e.T @ np.diag(seg.Q) @ e + u.T @ np.diag(seg.R) @ u)
    model.set_expression("mterm", e.T @ np.diag(seg.terminal_weight) @ e)
    for i, ob in enumerate(scenario.obstacles):
        model.set_expression(f"obs{i}", 1.0 - ob.level(x[m.position[0]], x[m.position[1]]))
    model.setup()

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # do-mpc warns that no rterm is set (none is wanted)
        mpc = do_mpc.controller.MPC(model)
        mpc.settings.n_horizon = seg.steps
        mpc.settings.t_step = seg.dt
        mpc.settings.use_terminal_bounds = True
        mpc.settings.supress_ipopt_output()
        mpc.set_objective(lterm=model.aux["lterm"], mterm=model.aux["mterm"])
        mpc.set_rterm(u=np.zeros(m.nu))
    for key, lo, hi in (("_x", m.state_lower, m.state_upper), ("_u", m.input_lower, m.input_upper)):
        name = "x" if key == "_x" else "u"
        mpc.bounds["lower", key, name] = np.where(np.isinf(lo), -1e20, lo)
        mpc.bounds["upper", key, name] = np.where(np.isinf(hi), 1e20, hi)
    lo = np.maximum(m.state_lower, m.ci_lower)
    hi = np.minimum(m.state_upper, m.ci_upper)
    mpc.terminal_bounds["lower", "x"] = np.where(np.isinf(lo), -1e20, lo)
    mpc.terminal_bounds["upper", "x"] = np.where(np.isinf(hi), 1e20, hi)
    for i in range(len(scenario.obstacles)):
        mpc.set_nl_cons(f"obs{i}", model.aux[f"obs{i}"], ub=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mpc.setup()
    return mpc


def do_mpc_loop(do_mpc, scenario, horizon, steps: int = STEPS) -> dict:
    """One closed loop of a freshly built do-mpc controller (no warm start across loops)."""
    plant = scenario.plant
    mpc = build_do_mpc(do_mpc, scenario, horizon)
    x = scenario.x0.copy()
    mpc.x0 = x
    mpc.set_initial_guess()
    X, U, step_s, iters = [x], [], [], []
    for _ in range(steps):
        t0 = time.perf_counter()
        u = np.asarray(mpc.make_step(x.reshape(-1, 1))).ravel()
        step_s.append(time.perf_counter() - t0)
        iters.append(int(mpc.solver_stats.get("iter_count", -1)))
        x = plant.step(x, u, DT)
        X.append(x)
        U.append(u)
    X, U = np.array(X), np.array(U)
    positions = X[:, list(plant.position)]
    return {
        "step_s": step_s,
        "iterations": iters,
        "cost": float(stage_costs(X, U, plant, scenario.x_ref)[0].sum()),
        "side": side_passed(positions, scenario.obstacles[scenario.side_obstacle]),
    }


def test_do_mpc_standard_n10(benchmark):
    do_mpc = _do_mpc()
    _, scenario, horizon, ocp = problem("standard_n10", "ipopt")
    rounds: list[dict] = []
    benchmark.group = "peers:standard_n10"
    benchmark.extra_info.update(name="do-mpc", version=do_mpc.__version__, row="standard_n10")
    calibrated(benchmark, lambda: rounds.append(do_mpc_loop(do_mpc, scenario, horizon)), ROUNDS)
    steps = np.concatenate([r["step_s"] for r in rounds])
    benchmark.extra_info["median_solve_s"] = float(np.median(steps))
    benchmark.extra_info["iterations_mean"] = float(np.mean([r["iterations"] for r in rounds]))
    benchmark.extra_info["cost"] = rounds[0]["cost"]
    benchmark.extra_info["side"] = rounds[0]["side"]
    benchmark.extra_info["n_vars"] = int(ocp.n_vars)

import re

import numpy as np
import pytest
from conftest import ROWS, make_problem

from mgmpc.solvers.common import Evaluator

# stages x (nx + nu) + last state; boundary stages carry (x_ks, u_ks) of the detailed model
N_VARS = {
    "standard_n10": 10 * 6 + 4,
    "standard_n13": 13 * 6 + 4,
    "standard_n16": 16 * 6 + 4,
    "standard_n8_dt04": 8 * 6 + 4,
    "nush": 13 * 6 + 4,
    "gran": 11 * 6 + 5 * 4 + 2,
    "proposed": 11 * 6 + 2 * 4 + 2,
}


@pytest.mark.parametrize("row", ROWS)
def test_number_of_decision_variables(row):
    *_, ocp = make_problem(f"controller={row}")
    assert ocp.n_vars == N_VARS[row]


def velocity_fixed(ocp, k):
    idx = ocp.x_index[k][[1, 3]]
    return bool(np.all(ocp.lbx[idx] == 0) and np.all(ocp.ubx[idx] == 0))


@pytest.mark.parametrize(
    "row, ci_nodes",
    [
        ("standard_n10", {10}),
        ("standard_n13", {13}),
        ("standard_n16", {16}),
        ("standard_n8_dt04", {8}),
        ("nush", {13}),
        ("gran", set()),
        ("proposed", {10}),
    ],
)
def test_x_ci_exactly_where_spec_places_it(row, ci_nodes):
    _, _, h, ocp = make_problem(f"controller={row}")
    detailed = {
        k for k in range(h.n_nodes) if h.segments[h.segment_of_node(k)].model.name == "detailed"
    }
    fixed = {k for k in detailed if velocity_fixed(ocp, k)}
    assert fixed == ci_nodes


@pytest.mark.parametrize("row", ["gran", "proposed"])
def test_z_ci_at_the_end_of_the_horizon(row):
    _, _, h, ocp = make_problem(f"controller={row}")
    last = ocp.x_index[-1]
    np.testing.assert_array_equal(ocp.lbx[last], [-np.inf, -5])
    np.testing.assert_array_equal(ocp.ubx[last], [np.inf, 5])
    # "standstill" reading: the last coarse input is fixed to zero, nothing else changes
    _, _, _, still = make_problem(f"controller={row}", "scenario.models.coarse.ci_input_zero=true")
    fixed = [
        k
        for k, idx in enumerate(still.u_index)
        if np.all(still.lbx[idx] == 0) and np.all(still.ubx[idx] == 0)
    ]
    assert fixed == [h.n_nodes - 2]


def test_constraints_are_ordered_stage_by_stage():
    *_, ocp = make_problem("controller=proposed")
    stages = [
        int(re.search(r"k=(\d+)", lab).group(1)) if "k=" in lab else 0 for lab in ocp.g_labels
    ]
    assert stages == sorted(stages)
    assert ocp.g_labels[:8] == [f"gap[k=0][{i}]" for i in range(4)] + [
        f"init[{i}]" for i in range(4)
    ]
    # the 4 -> 2 state change at k_s: the gap leaving node 10 has the coarse dimension
    assert [lab for lab in ocp.g_labels if lab.startswith("gap[k=10]")] == [
        "gap[k=10][0]",
        "gap[k=10][1]",
    ]
    # obstacles at every predicted node 1..k_f, both models
    assert sum(lab.startswith("obstacle0") for lab in ocp.g_labels) == 13
    # velocity bounds of v_ks are implied by those of x_ks: no duplicated projected bounds
    assert not any(lab.startswith("projected_bound") for lab in ocp.g_labels)


def quad(e, Q):
    return float(e @ (np.asarray(Q) * e))


def test_objective_is_the_printed_one():
    import casadi as ca

    _, scenario, _h, ocp = make_problem("controller=proposed")
    rng = np.random.default_rng(0)
    w = rng.normal(size=ocp.n_vars)
    xs, us = ocp.node_values(w)
    x_ref, z_ref = scenario.x_ref, np.array([20.0, 0.0])
    Qs, Rs, Qf, Rf = [1, 0, 5, 0], [0.1, 0.1], [2, 10], [0.02, 0.02]
    J = sum(quad(xs[k] - x_ref, Qs) + quad(us[k], Rs) for k in range(10))
    J += quad(xs[10] - x_ref, Qs)  # V_s(x_ks)
    z10, v10 = xs[10][[0, 2]], xs[10][[1, 3]]  # Proj(x_ks, u_ks)
    J += quad(z10 - z_ref, Qf) + quad(v10, Rf)  # l_f at k_s
    J += sum(quad(xs[k] - z_ref, Qf) + quad(us[k], Rf) for k in (11, 12))
    J += quad(xs[13] - z_ref, [1, 5])  # V_f(z_kf), unscaled
    terms = ocp.segment_costs(w, xs[0])
    assert terms.sum() == pytest.approx(J, rel=1e-12)
    # the solver's objective is the sum of the segments' shares
    f = ca.Function("f", [ocp.nlp["x"], ocp.nlp["p"]], [ocp.nlp["f"]])
    assert float(f(w, ocp.parameter(xs[0]))) == pytest.approx(J, rel=1e-12)


def test_solution_respects_every_constraint_and_obstacle():
    _, scenario, h, ocp = make_problem("controller=gran")
    from mgmpc.mpc.guess import hold

    res = ocp.solve(scenario.x0, hold(ocp, scenario.x0))
    assert res.success
    assert res.max_violation < 1e-6
    plan = ocp.unpack(res.w)
    assert [p.shape for p in plan.states] == [(11, 4), (7, 2)]
    assert [p.shape for p in plan.inputs] == [(10, 2), (6, 2)]
    for seg, xs in zip(h.segments, plan.states, strict=True):
        pos = xs[:, list(seg.model.position)]
        for ob in scenario.obstacles:
            assert np.all(ob.level(pos[1:, 0], pos[1:, 1]) >= 1 - 1e-6)


def bounds_of(ocp, prefix):
    rows = [i for i, lab in enumerate(ocp.g_labels) if lab.startswith(prefix)]
    return {ocp.g_labels[i]: (ocp.lbg[i], ocp.ubg[i]) for i in rows}


# Assumption 3 (P X_CI within Z_CI) needs the detailed CI set inside the tighter coarse bounds too
TIGHT_COARSE = (
    "scenario.models.detailed.ci_lower=[-inf,0,-4,0]",
    "scenario.models.detailed.ci_upper=[inf,0,4,0]",
    "scenario.models.coarse.state_lower=[-inf,-4]",
    "scenario.models.coarse.state_upper=[inf,4]",
    "scenario.models.coarse.input_lower=[-2,-2]",
    "scenario.models.coarse.input_upper=[2,2]",
)


def test_projected_bounds_at_k_s_where_the_coarse_model_is_tighter():
    # (z, v) = P (x_ks, u_ks): p_y within the coarse +-4, v_x, v_y within +-2; p_x unbounded
    *_, free = make_problem("controller=proposed", "controller.segments.0.terminal_set=none",
                            *TIGHT_COARSE)  # fmt: skip
    assert bounds_of(free, "projected_bound") == {
        "projected_bound[k=10,row=1]": (-4.0, 4.0),
        "projected_bound[k=10,row=2]": (-2.0, 2.0),
        "projected_bound[k=10,row=3]": (-2.0, 2.0),
    }
    # with X_CI at k_s (velocities 0, |p_y| <= 4 there) every projected bound is implied
    # a one-sided target bound is a row too; the standstill reading fixes v_ks only when k_s is
    # the coarse segment's last input (here it has three)
    one_sided = [o for o in TIGHT_COARSE if "coarse.state_upper" not in o and "ci_upper" not in o]
    *_, still = make_problem("controller=proposed", "controller.segments.0.terminal_set=none",
                             *one_sided, "scenario.models.detailed.ci_upper=[50,0,4,0]",
                             "scenario.models.coarse.state_upper=[100,4]",
                             "scenario.models.coarse.ci_input_zero=true")  # fmt: skip
    assert bounds_of(still, "projected_bound") == {
        "projected_bound[k=10,row=0]": (-np.inf, 100.0),
        "projected_bound[k=10,row=1]": (-4.0, 4.0),
        "projected_bound[k=10,row=2]": (-2.0, 2.0),
        "projected_bound[k=10,row=3]": (-2.0, 2.0),
    }
    *_, ocp = make_problem("controller=proposed", *TIGHT_COARSE)
    assert bounds_of(ocp, "projected_bound") == {}
    from mgmpc.closed_loop.certificate import check
    from mgmpc.mpc.guess import hold

    x = np.array([0.0, 0.0, 4.5, 0.0])  # at rest at p_y = 4.5: outside X_CI at k_s by 0.5
    cert = check(ocp, hold(ocp, x), x)
    assert cert.worst == "bound x_10[2]" and cert.violation == pytest.approx(0.5)


def test_standstill_on_a_one_step_coarse_segment_fixes_the_projected_input():
    *_, ocp = make_problem(
        "controller=proposed",
        "controller.segments.0.terminal_set=none",
        "controller.segments.1.steps=1",
        "scenario.models.coarse.ci_input_zero=true",
    )
    # v_ks = (v_x, v_y) of x_ks is the coarse segment's last input: zero
    assert bounds_of(ocp, "projected_bound") == {
        "projected_bound[k=10,row=2]": (0.0, 0.0),
        "projected_bound[k=10,row=3]": (0.0, 0.0),
    }
    u_ks = ocp.u_index[10]  # the detailed force at k_s enters nothing: its own bounds stay
    np.testing.assert_array_equal(ocp.lbx[u_ks], [-3.0, -0.5])
    np.testing.assert_array_equal(ocp.lbx[ocp.x_index[10]], [-np.inf, -3.0, -5.0, -3.0])


def test_variable_bounds_node_by_node():
    *_, ocp = make_problem("controller=proposed")
    np.testing.assert_array_equal(ocp.lbx[ocp.x_index[0]], -np.inf)  # x_0 = p is a constraint
    np.testing.assert_array_equal(ocp.ubx[ocp.x_index[0]], np.inf)
    for k in range(1, 10):
        np.testing.assert_array_equal(ocp.lbx[ocp.x_index[k]], [-np.inf, -3, -5, -3])
        np.testing.assert_array_equal(ocp.ubx[ocp.x_index[k]], [np.inf, 3, 5, 3])
    for k in range(10):
        np.testing.assert_array_equal(ocp.lbx[ocp.u_index[k]], [-3, -0.5])
        np.testing.assert_array_equal(ocp.ubx[ocp.u_index[k]], [3, 0.5])
    for k in (11, 12):
        np.testing.assert_array_equal(ocp.lbx[ocp.x_index[k]], [-np.inf, -5])
        np.testing.assert_array_equal(ocp.lbx[ocp.u_index[k]], [-3, -3])
    assert ocp.equality == [bool(lo == hi) for lo, hi in zip(ocp.lbg, ocp.ubg, strict=True)]
    kinds = {lab.split("[")[0]: eq for lab, eq in zip(ocp.g_labels, ocp.equality, strict=True)}
    assert kinds == {"gap": True, "init": True, "obstacle0": False, "obstacle1": False}
    assert set(bounds_of(ocp, "obstacle").values()) == {(1.0, np.inf)}  # outside: level >= 1
    # gaps (10 detailed, 3 coarse), x_0 = p, two obstacles at nodes 1 .. 13
    assert ocp.n_constraints == len(ocp.g_labels) == 10 * 4 + 3 * 2 + 4 + 2 * 13


def test_objective_split_per_segment_and_the_boundary_stage_cost_switch():
    rng = np.random.default_rng(1)
    _, scenario, _, ocp = make_problem("controller=nush")
    w = rng.normal(size=ocp.n_vars)
    xs, us = ocp.node_values(w)
    Qs, Rs, Q2, R2 = [1, 0, 5, 0], [0.1, 0.1], [2, 0, 10, 0], [0.2, 0.2]
    first = sum(quad(xs[k] - scenario.x_ref, Qs) + quad(us[k], Rs) for k in range(10))
    second = sum(quad(xs[k] - scenario.x_ref, Q2) + quad(us[k], R2) for k in range(10, 13))
    second += quad(xs[13] - scenario.x_ref, Qs)  # V_f; no V_s at k_s (terminal_cost: false)
    np.testing.assert_allclose(ocp.segment_costs(w, xs[0]), [first, second], rtol=1e-12)
    # proposed without the stage cost l_f(z_ks, v_ks) at the boundary
    _, _, _, on = make_problem("controller=proposed")
    _, _, _, off = make_problem("controller=proposed", "controller.boundary_stage_cost=false")
    w = rng.normal(size=on.n_vars)
    xs, _ = on.node_values(w)
    l_f = quad(xs[10][[0, 2]] - [20.0, 0.0], [2, 10]) + quad(xs[10][[1, 3]], [0.02, 0.02])
    a, b = on.segment_costs(w, xs[0]), off.segment_costs(w, xs[0])
    assert a[0] == pytest.approx(b[0], rel=1e-12)
    assert a[1] - b[1] == pytest.approx(l_f, rel=1e-9)


def test_unpack_projects_the_boundary_node_into_the_coarse_space():
    _, _, h, ocp = make_problem("controller=proposed")
    w = np.arange(ocp.n_vars, dtype=float)
    plan = ocp.unpack(w)
    xs, us = ocp.node_values(w)
    np.testing.assert_array_equal(plan.states[0], xs[:11])
    np.testing.assert_array_equal(plan.inputs[0], us[:10])
    np.testing.assert_array_equal(plan.states[1], [xs[10][[0, 2]], *xs[11:]])
    np.testing.assert_array_equal(plan.inputs[1], [xs[10][[1, 3]], *us[11:]])
    np.testing.assert_array_equal(plan.times[1], h.times[10:])
    np.testing.assert_array_equal(ocp.pack(xs, us), w)
    ints = ocp.unpack(list(range(ocp.n_vars)))  # a list of integers: the same plan, in floats
    assert ints.w.dtype == float and ints.states[0].dtype == float
    np.testing.assert_array_equal(ints.states[0], plan.states[0])


def test_solve_reports_what_the_solver_returned():
    from mgmpc.mpc.guess import hold
    from mgmpc.mpc.ocp import _implied, quadratic_cost

    _, scenario, _, ocp = make_problem("controller=standard_n10")
    res = ocp.solve(scenario.x0, hold(ocp, scenario.x0))
    assert (res.success, res.status, res.return_code) == (
        True,
        "Solve_Succeeded",
        "SOLVER_RET_SUCCESS",
    )
    assert res.iterations > 0 and 0 < res.t_wall_total <= res.solve_time
    assert res.objective == pytest.approx(ocp.segment_costs(res.w, scenario.x0).sum(), rel=1e-9)
    np.testing.assert_allclose(
        res.g, np.asarray(ocp.constraints(res.w, ocp.parameter(scenario.x0))).ravel()
    )
    lower, upper = res.bounds
    np.testing.assert_array_equal(lower, np.concatenate([ocp.lbx, ocp.lbg]))
    np.testing.assert_array_equal(upper, np.concatenate([ocp.ubx, ocp.ubg]))
    res.w[ocp.u_index[3][0]] = 3.25  # F_x beyond its bound by 0.25
    assert res.max_violation == pytest.approx(0.25)
    # helpers: the NumPy cost, and which projected bounds the variable bounds already imply
    e, u = np.array([1.0, 2.0]), np.array([3.0, 4.0])
    assert quadratic_cost(e, u, np.array([1.0, 2.0]), np.array([0.5, 0.1]), 0.0) == 9 + 4.5 + 1.6
    assert quadratic_cost(e, None, np.array([1.0, 2.0]), None, np.ones(2)) == 2.0
    lo, hi = np.array([-3.0, -1.0]), np.array([3.0, 1.0])
    assert _implied(np.array([1.0, 0.0]), -3.0, 3.0, lo, hi)
    assert not _implied(np.array([1.0, 0.0]), -2.0, 3.0, lo, hi)
    assert not _implied(np.array([1.0, 0.0]), -3.0, 2.0, lo, hi)
    assert not _implied(np.array([2.0, 0.0]), -9.0, 9.0, lo, hi)
    assert not _implied(np.array([1.0, 1.0]), -9.0, 9.0, lo, hi)


class StubEvaluator(Evaluator):
    """A backend that returns what the test sets: solution, objective, its own time, stats."""

    def __init__(self, ocp, stats, t_solver=0.125):
        self.x0, self.p = np.zeros(ocp.n_vars), np.zeros(ocp.layout.size)
        self.x, self.g, self.f = np.arange(ocp.n_vars, dtype=float), np.ones(3), np.array([7.5])
        self._stats, self._t, self.seen = stats, t_solver, []
        self.extra_stats = tuple(k for k in stats if k.startswith("extra"))

    def run(self):
        self.seen.append((self.x0.copy(), self.p.copy()))
        return self._t

    def stats(self):
        return self._stats


def test_solve_records_what_the_backend_reports_and_defaults_for_what_it_does_not():
    *_, ocp = make_problem("controller=standard_n10")
    stats = {"success": True, "return_status": "done", "unified_return_status": "OK",
             "iter_count": 12, "extra_gap": 0.5}  # fmt: skip
    ocp._evaluator = StubEvaluator(ocp, stats)
    w0, x = np.full(ocp.n_vars, 2.0), np.array([1.0, 2.0, 3.0, 4.0])
    res = ocp.solve(x, w0)
    np.testing.assert_array_equal(ocp._evaluator.seen[0][0], w0)  # the guess and the state in
    np.testing.assert_array_equal(ocp._evaluator.seen[0][1], ocp.parameter(x))  # p = [x, t]
    assert (res.success, res.status, res.return_code, res.iterations) == (True, "done", "OK", 12)
    assert res.objective == 7.5 and res.t_wall_total == 0.125 and res.info == {"extra_gap": 0.5}
    assert 0.0 < res.solve_time < 1.0  # perf_counter around the call (the stub returns at once)
    np.testing.assert_array_equal(res.w, np.arange(ocp.n_vars))
    ocp._evaluator.x[:] = -1.0  # the result is a copy, not the backend's buffer
    assert res.w[0] == 0.0 and res.g.tolist() == [1.0, 1.0, 1.0]
    ocp._evaluator = StubEvaluator(ocp, {})  # a backend that reports nothing: not a success
    res = ocp.solve(x, w0)
    assert (res.success, res.status, res.return_code, res.iterations) == (
        False, "unknown", "unknown", -1,
    )  # fmt: skip
    assert res.info == {}


def test_unpack_of_three_segments_and_pack_of_columns():
    _, _, h, ocp = make_problem(
        "controller=proposed",
        "controller.segments=[{model: detailed, dt: 0.2, steps: 2},"
        "{model: coarse, dt: 0.4, steps: 2}, {model: coarse, dt: 0.8, steps: 2}]",
    )
    w = np.arange(ocp.n_vars, dtype=float)
    xs, us = ocp.node_values(w)
    plan = ocp.unpack(w)
    assert plan.w is not None and np.array_equal(plan.w, w)
    # the third segment starts at the projection (identity, coarse to coarse) of node 4
    np.testing.assert_array_equal(plan.states[2], [xs[4], xs[5], xs[6]])
    np.testing.assert_array_equal(plan.inputs[2], [us[4], us[5]])
    np.testing.assert_array_equal(plan.states[1], [xs[2][[0, 2]], xs[3], xs[4]])
    for j, (a, b) in enumerate([(0, 3), (2, 5), (4, 7)]):
        np.testing.assert_array_equal(plan.times[j], h.times[a:b])
    np.testing.assert_allclose(plan.times[2], [1.2, 2.0, 2.8])
    # a matrix of columns w gives node values with a trailing column axis, and back
    W = np.stack([w, 2 * w], axis=1)
    cols = ocp.unpack(W)
    np.testing.assert_array_equal(cols.states[2][:, :, 1], 2 * plan.states[2])
    xs2, us2 = ocp.node_values(W)
    np.testing.assert_array_equal(ocp.pack(xs2, us2), W)


def test_quadratic_cost_with_an_input_reference_by_hand():
    import casadi as ca

    from mgmpc.mpc.ocp import quadratic_cost

    x, u, Q, R = (
        np.array([1.0, 2.0]),
        np.array([3.0, 4.0]),
        np.array([1.0, 2.0]),
        np.array([0.5, 0.25]),
    )
    ref, u_ref = np.array([0.0, 1.0]), np.array([1.0, 1.0])
    hand = 1 + 2 * 1 + 0.5 * 2**2 + 0.25 * 3**2  # 7.25
    assert quadratic_cost(x, u, Q, R, ref, u_ref) == hand
    sym = quadratic_cost(ca.DM(x), ca.DM(u), Q, R, ca.DM(ref), ca.DM(u_ref))
    assert float(sym) == hand


def test_scenario_as_parameters_splits_p_and_solves_another_scenario():
    """With controller.scenario_parameters the obstacles and the reference are entries of p:
    p = [x (4), t, obstacles (6 each: x, y, a, b, vx, vy), x_ref (4), u_ref (2)]."""
    import casadi as ca

    from mgmpc.mpc.guess import hold

    _, scenario, _, ocp = make_problem(
        "controller=standard_n10", "controller.scenario_parameters=true"
    )
    layout = ocp.layout
    assert layout.size == 4 + 1 + 12 + 4 + 2
    x, t, obstacles, x_ref, u_ref = layout.split(ca.DM(np.arange(23.0)))
    assert np.asarray(x).ravel().tolist() == [0, 1, 2, 3] and float(t) == 4
    assert [np.asarray(o).ravel().tolist() for o in obstacles] == [
        list(range(5, 11)),
        list(range(11, 17)),
    ]
    assert np.asarray(x_ref).ravel().tolist() == [17, 18, 19, 20]
    assert np.asarray(u_ref).ravel().tolist() == [21, 22]
    np.testing.assert_array_equal(
        ocp.scenario_values,
        [10, -0.1, 1.5, 1.5, 0, 0, 15.2, 1.3, 5, 1.4, 0, 0, 20, 0, 0, 0, 0, 0],
    )
    _, one, _, _ = make_problem("scenario.obstacles=[{name: c, a: 1.5, b: 1.5, x: 10.0, y: 0}]")
    with pytest.raises(
        ValueError, match=r"^the OCP was built for 2 obstacles, the scenario has 1$"
    ):
        ocp.set_scenario(one)
    # the same optimum as with the scenario as constants, before and after set_scenario
    _, moved, _, const_moved = make_problem("controller=standard_n10", "scenario.obstacles.0.y=0.6")
    *_, const = make_problem("controller=standard_n10")
    for sc, reference in ((scenario, const), (moved, const_moved), (scenario, const)):
        ocp.set_scenario(sc)
        a = ocp.solve(sc.x0, hold(ocp, sc.x0))
        b = reference.solve(sc.x0, hold(reference, sc.x0))
        assert a.success and b.success
        np.testing.assert_allclose(a.w, b.w, atol=1e-6)
    with pytest.raises(ValueError, match=r"^the OCP was built with the scenario as constants$"):
        const.set_scenario(moved)


def test_single_shooting_solve_returns_the_multiple_shooting_layout():
    """The backend solves over the inputs alone; the result is lifted back by forward
    simulation, its g that of the multiple-shooting constraints at the lifted w."""
    from mgmpc.mpc.guess import hold

    _, scenario, h, ocp = make_problem(
        "controller=standard_n10", "controller.transcription=single_shooting"
    )
    *_, ms = make_problem("controller=standard_n10")
    res = ocp.solve(scenario.x0, hold(ocp, scenario.x0))
    ref = ms.solve(scenario.x0, hold(ms, scenario.x0))
    assert res.success and res.w.shape == (ocp.n_w,)
    xs, us = ocp.node_values(res.w)
    model = h.segments[0].model
    np.testing.assert_array_equal(xs[0], scenario.x0)
    for k in range(10):
        np.testing.assert_allclose(xs[k + 1], model.step(xs[k], us[k], 0.2), atol=1e-12)
    g = np.asarray(ocp.constraints(res.w, ocp.parameter(scenario.x0))).ravel()
    np.testing.assert_allclose(res.g, g, atol=1e-12)
    assert res.objective == pytest.approx(ref.objective, rel=1e-6)
    np.testing.assert_allclose(res.w, ref.w, atol=1e-4)


class StubSolver:
    """build_solver's place in mgmpc.mpc.ocp: records what the OCP would be solved with."""

    def __init__(self):
        self.calls = []

    def __call__(self, name, nlp, options, structure):
        self.calls.append((name, nlp, options, structure))
        return "solver"


def test_build_defaults_and_the_transcription_checks(monkeypatch):
    import mgmpc.mpc.ocp
    from mgmpc.config import ConfigError
    from mgmpc.mpc.ocp import build_ocp
    from mgmpc.solvers import SolverBuildError

    stub = StubSolver()
    monkeypatch.setattr(mgmpc.mpc.ocp, "build_solver", stub)
    _, scenario, h, _ = make_problem("controller=standard_n10")
    ocp = build_ocp(h, scenario, {"name": "ipopt"})  # the scenario as constants, both layouts
    assert not ocp.layout.scenario and ocp.layout.size == 5 and ocp.transcription is None
    assert ocp.solver == "solver" and ocp.scenario_values.shape == (0,)
    name, nlp, options, structure = stub.calls[-1]
    assert (name, options) == ("ipopt", {}) and nlp is ocp.nlp
    assert nlp["x"].numel() == ocp.n_w == 64 and nlp["p"].numel() == 5
    assert structure.equality == ocp.equality and structure.labels == ocp.g_labels
    # the stages: 11 nodes of 4 states, 10 inputs of 2; gap + init at k = 0, obstacles after
    assert (structure.nx, structure.nu) == ([4] * 11, [2] * 10 + [0])
    assert structure.ng == [4] + [2] * 10
    with pytest.raises(ConfigError, match=r"^transcription: unknown 'direct', expected one of \("):
        build_ocp(h, scenario, {"name": "ipopt"}, transcription="direct")
    stages = r"^solver {}: needs the stage-wise multiple-shooting layout"
    for cfg in ({"name": "fatrop"}, {"name": "codegen", "options": None}):
        with pytest.raises(SolverBuildError, match=stages.format(cfg["name"])):
            build_ocp(h, scenario, cfg, transcription="single_shooting")
    # codegen takes single shooting with a backend that does not need the stages (its options)
    cfg = {"name": "codegen", "options": {"backend": "ipopt"}}
    ss = build_ocp(h, scenario, cfg, transcription="single_shooting")
    name, nlp, options, structure = stub.calls[-1]
    assert (name, options) == ("codegen", {"backend": "ipopt"}) and nlp is ss.transcription.nlp
    assert nlp["x"].numel() == ss.n_vars == 20 and ss.n_w == 64
    assert structure.labels == ss.transcription.labels and structure.nx == []
    assert structure.equality == ss.transcription.equality and sum(structure.equality) == 2
    with pytest.raises(SolverBuildError, match=stages.format("codegen")):
        build_ocp(h, scenario, {**cfg, "options": {"backend": "fatrop"}}, False, "single_shooting")


def test_single_shooting_of_a_two_step_problem_by_hand():
    """x = (p, v), x_{k+1} = (p + v, v + u): the gaps and x_0 = p go, path constraints stay, the
    finite state bounds of nodes 1 and 2 (one-sided and equal ones too) become rows."""
    import casadi as ca

    from mgmpc.mpc.ocp import single_shooting

    xs = [ca.SX.sym(f"x{k}", 2) for k in range(3)]
    us = [ca.SX.sym(f"u{k}") for k in range(2)]
    p = ca.SX.sym("p", 2)
    nxt = [ca.vertcat(x[0] + x[1], x[1] + u) for x, u in zip(xs, us, strict=False)]
    g = ca.vertcat(xs[1] - nxt[0], xs[0] - p, xs[1][0] ** 2, xs[2] - nxt[1], xs[2][0] ** 2)
    labels = ["gap[k=0][0]", "gap[k=0][1]", "init[0]", "init[1]", "path[k=1]",
              "gap[k=1][0]", "gap[k=1][1]", "path[k=2]"]  # fmt: skip
    nlp = {"x": ca.vertcat(xs[0], us[0], xs[1], us[1], xs[2]), "p": p,
           "f": ca.dot(xs[2], xs[2]) + us[0] ** 2, "g": g}  # fmt: skip
    inf = np.inf
    lbx = np.array([-5, -5, -2, -inf, -1, -2, 0, 0], float)  # node 0's bounds are no rows
    ubx = np.array([5, 5, 2, inf, 1, 2, inf, 0], float)
    lbg = np.array([0, 0, 0, 0, 1, 0, 0, 4], float)
    ubg = np.array([0, 0, 0, 0, inf, 0, 0, 9], float)
    x_index = [np.array([0, 1]), np.array([3, 4]), np.array([6, 7])]
    u_index = [np.array([2]), np.array([5])]
    ss = single_shooting(nlp, xs, us, nxt, (lbx, ubx, lbg, ubg), labels, x_index, u_index, p)
    assert ss.labels == ["path[k=1]", "path[k=2]", "state_bound[k=1][1]",
                         "state_bound[k=2][0]", "state_bound[k=2][1]"]  # fmt: skip
    np.testing.assert_array_equal(ss.lbg, [1, 4, -1, 0, 0])
    np.testing.assert_array_equal(ss.ubg, [inf, 9, 1, inf, 0])
    assert ss.equality == [False, False, False, False, True]
    np.testing.assert_array_equal(ss.kept, [2, 5])
    np.testing.assert_array_equal(ss.lbx, [-2, -2])
    np.testing.assert_array_equal(ss.ubx, [2, 2])
    # from x_0 = (1, 2) with u = (0.5, -1): x_1 = (3, 2.5), x_2 = (5.5, 1.5)
    u, x0 = [0.5, -1.0], [1.0, 2.0]
    gf = ca.Function("gf", [ss.nlp["x"], ss.nlp["p"]], [ss.nlp["g"], ss.nlp["f"]])
    g_val, f_val = (np.asarray(v).ravel() for v in gf(u, x0))
    np.testing.assert_allclose(g_val, [9.0, 30.25, 2.5, 5.5, 1.5], rtol=1e-15)
    assert float(f_val[0]) == pytest.approx(5.5**2 + 1.5**2 + 0.25, rel=1e-15)
    w = np.asarray(ss.lift(u, x0)).ravel()
    np.testing.assert_allclose(w, [1, 2, 0.5, 3, 2.5, -1, 5.5, 1.5], rtol=1e-15)
    restricted = ss.restrict(np.arange(8))  # an integer vector too gives the float inputs
    assert restricted.dtype == float and restricted.tolist() == [2.0, 5.0]


def test_single_shooting_layout_of_standard_n10():
    """The inputs are the variables; g is the obstacles of nodes 1..10, then v_x, p_y, v_y of
    nodes 1..10 (p_x is unbounded), the velocities of node 10 fixed by X_CI (equalities)."""
    *_, ocp = make_problem("controller=standard_n10", "controller.transcription=single_shooting")
    ss = ocp.transcription
    assert (ocp.n_vars, ocp.n_constraints, ocp.n_w) == (20, 50, 64)
    assert ss.labels[:2] == ["obstacle0[k=1]", "obstacle1[k=1]"]
    assert ss.labels[19:23] == ["obstacle1[k=10]", "state_bound[k=1][1]",
                                "state_bound[k=1][2]", "state_bound[k=1][3]"]  # fmt: skip
    assert ss.labels[-3:] == [f"state_bound[k=10][{i}]" for i in (1, 2, 3)]
    np.testing.assert_array_equal(ss.lbg[:20], 1.0)
    np.testing.assert_array_equal(ss.ubg[:20], np.inf)
    np.testing.assert_array_equal(ss.lbg[20:23], [-3, -5, -3])
    np.testing.assert_array_equal(ss.ubg[47:], [0, 5, 0])
    assert [i for i, eq in enumerate(ss.equality) if eq] == [47, 49]
    np.testing.assert_array_equal(ss.kept, np.concatenate(ocp.u_index))
    np.testing.assert_array_equal(ss.lbx, np.tile([-3, -0.5], 10))


def test_scenario_parameters_project_the_references_and_move_the_obstacles():
    """Three segments (detailed, coarse, coarse), a reference with every entry set and a moving
    obstacle: the parameter build has the costs and constraints of the constants build, zero cost
    on the reference, and a moving obstacle where it is at t + t_k."""
    overrides = (
        "controller=proposed",
        "controller.segments=[{model: detailed, dt: 0.2, steps: 2},"
        "{model: coarse, dt: 0.4, steps: 2}, {model: coarse, dt: 0.8, steps: 2}]",
        "scenario.x_ref=[20.0,0.5,1.0,-0.5]",
        "scenario.u_ref=[0.3,-0.2]",
        "scenario.obstacles.1.vx=-0.5",
        "scenario.obstacles.1.vy=0.25",
    )
    _, _, h, const = make_problem(*overrides)
    *_, par = make_problem(*overrides, "controller.scenario_parameters=true")
    # at the references (x_ref, u_ref detailed; z_ref = (20, 1), v_ref = (0.5, -0.5) coarse)
    states, inputs = [], []
    for k in range(h.n_nodes):
        detailed = h.segments[h.segment_of_node(k)].model.name == "detailed"
        states.append(np.array([20.0, 0.5, 1.0, -0.5]) if detailed else np.array([20.0, 1.0]))
        if k < h.n_nodes - 1:
            inputs.append(np.array([0.3, -0.2]) if detailed else np.array([0.5, -0.5]))
    w_ref, x = par.pack(states, inputs), np.zeros(4)
    np.testing.assert_array_equal(par.segment_costs(w_ref, x), [0.0, 0.0, 0.0])
    rng = np.random.default_rng(3)
    w = rng.normal(size=par.n_w)
    np.testing.assert_allclose(par.segment_costs(w, x), const.segment_costs(w, x), rtol=1e-12)
    g_par = np.asarray(par.constraints(w, par.parameter(x, 0.7))).ravel()
    g_const = np.asarray(const.constraints(w, const.parameter(x, 0.7))).ravel()
    np.testing.assert_allclose(g_par, g_const, rtol=1e-12)
    # obstacle 1 at node 3 (t = 0.7 + 0.8): centre (15.2 - 0.75, 1.3 + 0.375), semi-axes 5, 1.4
    z3 = w[par.x_index[3]]
    level = ((z3[0] - 14.45) / 5.0) ** 2 + ((z3[1] - 1.675) / 1.4) ** 2
    row = par.g_labels.index("obstacle1[k=3]")
    assert g_par[row] == pytest.approx(level, rel=1e-12)
    assert g_const[row] == pytest.approx(level, rel=1e-12)


class FakeOCP:
    """What shared_ocp touches of an OCP: its horizon, layout.scenario and set_scenario."""

    def __init__(self, scenario_parameters):
        self.horizon, self.seen = None, []
        self.layout = type("Layout", (), {"scenario": scenario_parameters})()

    def set_scenario(self, scenario):
        self.seen.append(scenario)


def test_shared_ocp_builds_once_per_key_and_keeps_the_latest_few(monkeypatch):
    import mgmpc.mpc.ocp
    from mgmpc.mpc.ocp import shared_ocp

    monkeypatch.setattr(mgmpc.mpc.ocp, "_SHARED", {})
    monkeypatch.setattr(mgmpc.mpc.ocp, "SHARED_SIZE", 2)
    built = []

    def build(params=False):
        built.append(FakeOCP(params))
        return built[-1]

    a = shared_ocp("a", "h1", "s1", lambda: build(True))
    assert a.horizon is None and a.seen == []  # a fresh build is used as it is
    again = shared_ocp("a", "h2", "s2", build)
    assert again is a and a.horizon == "h2" and a.seen == ["s2"] and len(built) == 1
    b = shared_ocp("b", "h3", "s3", build)
    assert shared_ocp("b", "h4", "s4", build) is b and b.horizon == "h4" and b.seen == []
    shared_ocp("a", "h5", "s5", build)  # a used last: b goes when c comes
    c = shared_ocp("c", "h6", "s6", build)
    assert list(mgmpc.mpc.ocp._SHARED) == ["a", "c"] and mgmpc.mpc.ocp._SHARED["c"] is c
    assert shared_ocp("b", "h7", "s7", build) is not b and len(built) == 4
    assert list(mgmpc.mpc.ocp._SHARED) == ["c", "b"]


def test_vks_free_makes_v_ks_a_variable_in_v_with_no_projected_row():
    """controller.boundary_input=free (reading vks_free): v_ks is a decision variable of its own,
    bounded by the coarse input bounds V, and no projected row constrains it; z_ks is still P's.
    gran (no X_CI at k_s) with V tighter than the detailed velocity bounds: projected, v_ks is
    x_ks's velocity and the projection adds rows bounding it by V."""
    tight = (
        "scenario.models.coarse.input_lower=[-2,-2]",
        "scenario.models.coarse.input_upper=[2,2]",
    )
    *_, projected = make_problem("controller=gran", *tight)
    *_, free = make_problem("controller=gran", "controller.boundary_input=free", *tight)
    ks = free.horizon.start[1]
    assert free.n_vars == projected.n_vars + 2
    v = free.u_index[ks][2:]  # after u_ks
    assert len(free.u_index[ks]) == 4 and len(projected.u_index[ks]) == 2
    np.testing.assert_array_equal(free.lbx[v], [-2, -2])
    np.testing.assert_array_equal(free.ubx[v], [2, 2])
    rows = lambda ocp: [lab for lab in ocp.g_labels if lab.startswith(f"projected_bound[k={ks},")]  # noqa: E731
    assert rows(projected) == [f"projected_bound[k={ks},row=2]", f"projected_bound[k={ks},row=3]"]
    assert rows(free) == []
    # the first coarse step moves by v_ks, not by the velocities of x_ks: d gap / d v = -dt I
    import casadi as ca

    gap = [i for i, lab in enumerate(free.g_labels) if lab.startswith(f"gap[k={ks}]")]
    J = ca.Function(
        "J", [free.nlp["x"], free.nlp["p"]], [ca.jacobian(free.nlp["g"], free.nlp["x"])]
    )
    jac = np.asarray(J(np.zeros(free.n_w), np.zeros(free.layout.size)))[gap]
    np.testing.assert_allclose(jac[:, v], -0.2 * np.eye(2))
    np.testing.assert_allclose(jac[:, free.x_index[ks][[1, 3]]], 0.0)  # x_ks's velocities
    np.testing.assert_allclose(jac[:, free.x_index[ks][[0, 2]]], -np.eye(2))  # z_ks = P x_ks


def test_vks_free_plan_takes_v_ks_from_w_and_solves_with_every_transcription():
    _, scenario, _, ocp = make_problem("controller=proposed", "controller.boundary_input=free")
    _, _, _, ss = make_problem(
        "controller=proposed", "controller.boundary_input=free",
        "controller.transcription=single_shooting",
    )  # fmt: skip
    from mgmpc.mpc.guess import hold

    res, res_ss = (o.solve(scenario.x0, hold(o, scenario.x0)) for o in (ocp, ss))
    assert res.success and res_ss.success and ss.n_vars == 28  # 14 inputs, v_ks the 14th
    plan = ocp.unpack(res.w)
    ks = ocp.horizon.start[1]
    np.testing.assert_allclose(plan.inputs[1][0], res.w[ocp.u_index[ks][2:]])
    np.testing.assert_allclose(plan.states[0][-1][[1, 3]], 0.0, atol=1e-6)  # X_CI at k_s ...
    assert abs(plan.inputs[1][0][0]) > 0.5  # ... yet the first coarse step moves
    assert res_ss.objective == pytest.approx(res.objective, rel=1e-6)


def test_a_free_v_ks_that_is_also_a_standstill_segments_last_input_is_bounded_to_zero():
    """One coarse step with X_CI and Z_CI read as standstill (zci_standstill): its only input is
    both v_ks and the segment's last, so v_ks = 0; with two steps v_ks keeps V."""
    common = ("controller=proposed", "controller.boundary_input=free",
              "scenario.models.coarse.ci_input_zero=true",
              "controller.segments.1.terminal_set=ci")  # fmt: skip
    *_, one = make_problem(*common, "controller.segments.1.steps=1")
    *_, two = make_problem(*common, "controller.segments.1.steps=2")
    for ocp, lo, hi in ((one, [0, 0], [0, 0]), (two, [-3, -3], [3, 3])):
        v = ocp.u_index[ocp.horizon.start[1]][2:]
        np.testing.assert_array_equal(ocp.lbx[v], lo)
        np.testing.assert_array_equal(ocp.ubx[v], hi)

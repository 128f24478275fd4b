"""Theorem 1 in the loop: the proof's candidate, its check, and safety between samples."""

import numpy as np
import pytest
from conftest import make_cfg, make_problem, solve_result
from hypothesis import assume, given
from hypothesis import strategies as st

from mgmpc.closed_loop.certificate import (
    DEFAULT_TOL,
    candidate,
    certify,
    certify_closed_loop,
    check,
)
from mgmpc.closed_loop.loop import run_closed_loop
from mgmpc.config import ConfigError
from mgmpc.mpc.guess import hold


def loop(steps, *overrides):
    _, scenario, _, ocp = make_problem(*overrides)
    cl = run_closed_loop(ocp, scenario, steps, 0.2)
    certify_closed_loop(ocp, cl, 0.2)
    return ocp, cl


def test_candidate_is_the_proofs_construction():
    _, scenario, _, ocp = make_problem("controller=proposed")
    res = ocp.solve(scenario.x0, hold(ocp, scenario.x0))
    plan = ocp.unpack(res.w)
    x1 = scenario.plant.step(scenario.x0, plan.inputs[0][0], 0.2)
    xs, us = ocp.node_values(candidate(ocp, plan, x1, 0.2))
    np.testing.assert_allclose(xs[0], x1)
    np.testing.assert_allclose(us[:9], plan.inputs[0][1:])  # shifted detailed inputs
    np.testing.assert_allclose(xs[9], plan.states[0][-1], atol=1e-9)  # x_(ks-1)|t+1 = x_ks|t
    np.testing.assert_allclose(us[9], 0.0, atol=1e-9)  # keeps x_ks in X_CI (already at rest)
    np.testing.assert_allclose(xs[10], xs[9], atol=1e-9)
    np.testing.assert_allclose(us[10], 0.0)  # u_ks enters nothing
    assert all(np.allclose(u, 0.0) for u in us[11:])  # coarse inputs inside Z_CI
    cert = check(ocp, candidate(ocp, plan, x1, 0.2), x1)
    assert cert.feasible and cert.violation < 1e-6  # IPOPT may relax bounds by 1e-8
    res1 = ocp.solve(x1, candidate(ocp, plan, x1, 0.2))
    assert res1.success and cert.cost >= res1.objective - 1e-6


def test_check_names_the_worst_constraint():
    _, _, _, ocp = make_problem("controller=proposed")
    centre = np.array([10.0, 0.0, -0.1, 0.0])  # every node at the circle's centre
    cert = check(ocp, hold(ocp, centre), centre)
    assert not cert.feasible
    assert cert.worst == "obstacle0[k=1]" and cert.violation == pytest.approx(1.0)


def test_proposed_certificate_holds_after_every_successful_solve():
    _, cl = loop(30, "controller=proposed")
    after_ok = [
        r for prev, r in zip(cl.records, cl.records[1:], strict=False) if prev.result.success
    ]
    # step 24's solve is fragile (IPOPT may stop infeasible, see reports/README.md): at most it
    assert len(after_ok) >= 28
    certs = [r.certificate for r in after_ok]
    assert all(c is not None and c.feasible for c in certs), certs
    checked = {r.step for r in after_ok}
    assert all(r.certificate is None for r in cl.records if r.step not in checked)


def test_certificate_fails_without_x_ci_at_the_end_of_segment_one():
    """Not vacuous: the same check fails once the CI set is removed from k_s."""
    _, cl = loop(8, "controller=proposed", "controller.segments.0.terminal_set=none")
    failed = [r for r in cl.records if r.certificate is not None and not r.certificate.feasible]
    assert failed, "the candidate should be infeasible on at least one step"
    assert all(r.certificate.worst.startswith("obstacle") for r in failed)


def test_no_certificate_after_a_failed_solve():
    _, cl = loop(3, "controller=proposed", "solver.options.max_iter=1")
    assert all(r.certificate is None for r in cl.records)


@given(
    px=st.floats(-2.0, 4.0),
    py=st.floats(-2.0, 2.0),
    vx=st.floats(0.0, 2.0),
    circle_y=st.floats(-0.6, 0.4),
    circle_x=st.floats(9.0, 11.0),
    radius=st.floats(1.2, 1.8),
    k_s=st.integers(5, 12),
    n_long=st.integers(2, 4),
    dt2=st.sampled_from([0.2, 0.4, 0.6]),
)
def test_proposed_candidate_feasible_after_every_optimal_solve(
    px, py, vx, circle_y, circle_x, radius, k_s, n_long, dt2
):
    overrides = [
        "controller=proposed",
        f"controller.segments.0.steps={k_s}",
        f"controller.segments.1.steps={n_long}",
        f"controller.segments.1.dt={dt2}",
        "controller.segments.1.Q=null",
        "controller.segments.1.R=null",
        f"scenario.x0=[{px},{vx},{py},0.0]",
        f"scenario.obstacles.0.x={circle_x}",
        f"scenario.obstacles.0.y={circle_y}",
        f"scenario.obstacles.0.a={radius}",
        f"scenario.obstacles.0.b={radius}",
    ]
    try:
        _, scenario, _, ocp = make_problem(*overrides)
    except ConfigError:
        assume(False)  # start inside an obstacle: not a feasible draw
    cl = run_closed_loop(ocp, scenario, 4, 0.2)
    certify_closed_loop(ocp, cl, 0.2)
    assume(cl.records[0].result.success)  # Assumption 2: initially feasible
    for prev, rec in zip(cl.records, cl.records[1:], strict=False):
        if prev.result.success:
            assert rec.certificate.feasible, (rec.step, rec.certificate)


# Hand-computable cases on standard_n10 (X_CI at k_s = 10: v_x = v_y = 0, |p_y| <= 5): from a
# previous plan of zero inputs the candidate coasts for 9 steps, then brakes with the model's
# CI-keeping input F = -m v / dt = -2.5 v (clipped to |F_x| <= 3, |F_y| <= 0.5).
def standard_n10():
    return make_problem("controller=standard_n10")[3]


def zero_plan(ocp):
    return ocp.unpack(np.zeros(ocp.n_vars))


def coasting(x, steps=10, dt=0.2):
    """States of a double integrator moving at constant velocity from ``x``."""
    return [
        np.array([x[0] + k * dt * x[1], x[1], x[2] + k * dt * x[3], x[3]]) for k in range(steps)
    ]


def test_candidate_brakes_a_moving_state_into_x_ci():
    ocp = standard_n10()
    x = np.array([0.0, 1.0, 0.0, -0.1])
    w = candidate(ocp, zero_plan(ocp), x, 0.2)
    xs, us = ocp.node_values(w)
    np.testing.assert_allclose(xs[:10], coasting(x), atol=1e-12)
    np.testing.assert_allclose(us[:9], 0.0)  # the shifted (zero) inputs
    np.testing.assert_allclose(us[9], [-2.5, 0.25])  # the brake, inside the bounds
    np.testing.assert_allclose(xs[10], [2.0, 0.0, -0.2, 0.0], atol=1e-12)  # at rest in X_CI
    cert = check(ocp, w, x)
    assert (cert.feasible, cert.violation, cert.worst) == (True, 0.0, "")
    # V = sum_k (p_x - 20)^2 + 5 p_y^2 + 0.1 |u_k|^2, plus V_s(x_10), by hand
    stage = sum((0.2 * k - 20) ** 2 + 5 * (0.02 * k) ** 2 for k in range(10))
    hand = stage + 0.1 * (2.5**2 + 0.25**2) + (2.0 - 20) ** 2 + 5 * 0.2**2
    assert cert.cost == pytest.approx(hand, rel=1e-12)
    assert certify(ocp, w[None] * 0, x[None], 0.2)[0] == cert  # the same through certify


def test_saturated_brake_leaves_x_ci_and_the_check_names_it():
    ocp = standard_n10()
    x = np.array([0.0, 3.0, 0.0, 0.0])
    w = candidate(ocp, zero_plan(ocp), x, 0.2)
    _, us = ocp.node_values(w)
    np.testing.assert_allclose(us[9], [-3.0, 0.0])  # -2.5 * 3 = -7.5, clipped to -3
    cert = check(ocp, w, x)
    # v_x at k_s: 3 - 0.2 * 3 / 0.5 = 1.8, outside X_CI = {0}
    assert not cert.feasible and cert.worst == "bound x_10[1]"
    assert cert.violation == pytest.approx(1.8, abs=1e-12)


def trajectory(ocp, states, inputs):
    return ocp.pack([np.asarray(s, float) for s in states], [np.asarray(u, float) for u in inputs])


def test_check_catches_a_state_bound_the_ci_set_and_an_input_bound():
    ocp = standard_n10()
    # at rest at p_y = 5.5 (|p_y| <= 5): every node from 1 on violates its bound by 0.5
    above = np.array([0.0, 0.0, 5.5, 0.0])
    cert = check(ocp, trajectory(ocp, [above] * 11, [[0, 0]] * 10), above)
    assert (cert.feasible, cert.worst) == (False, "bound x_1[2]")
    assert cert.violation == pytest.approx(0.5)
    # coasting at v_x = 1 m/s (inside |v_x| <= 3): only X_CI at k_s is violated
    x = np.array([0.0, 1.0, 0.0, 0.0])
    cert = check(ocp, trajectory(ocp, coasting(x, 11), [[0, 0]] * 10), x)
    assert (cert.feasible, cert.worst, cert.violation) == (False, "bound x_10[1]", 1.0)
    # F_x = 3.4 > 3 for one step, then -3.4 back to rest: only the input bounds are violated
    rest, moving = np.zeros(4), np.array([0.0, 0.2 * 3.4 / 0.5, 0.0, 0.0])
    parked = np.array([0.2 * moving[1], 0.0, 0.0, 0.0])
    states = [rest, moving, *[parked] * 9]
    inputs = [[3.4, 0.0], [-3.4, 0.0]] + [[0.0, 0.0]] * 8
    cert = check(ocp, trajectory(ocp, states, inputs), rest)
    assert (cert.feasible, cert.worst) == (False, "bound u_0[0]")
    assert cert.violation == pytest.approx(0.4)


@pytest.mark.parametrize(
    ("shift", "worst"), [(0.3, "bound x_1[2]"), (0.5, "gap[k=4][0]"), (0.7, "gap[k=4][0]")]
)
def test_worst_is_the_largest_violation_a_constraint_winning_a_tie(shift, worst):
    ocp = standard_n10()
    above = np.array([0.0, 0.0, 5.5, 0.0])  # bounds violated by 0.5 (see above)
    states = [above] * 11
    states[5] = above + np.array([shift, 0.0, 0.0, 0.0])  # dynamics gaps of +-shift around node 5
    cert = check(ocp, trajectory(ocp, states, [[0, 0]] * 10), above)
    assert cert.worst == worst and cert.violation == pytest.approx(max(shift, 0.5))


def test_certificate_tolerance_is_pinned():
    assert DEFAULT_TOL == 1e-6 == make_cfg().closed_loop.certificate_tol  # the runs' default too
    ocp = standard_n10()

    def at(p_y, **kw):
        x = np.array([0.0, 0.0, p_y, 0.0])
        return check(ocp, trajectory(ocp, [x] * 11, [[0, 0]] * 10), x, **kw)

    assert at(5.0 + 5e-7).feasible and not at(5.0 + 2e-6).feasible
    assert at(5.0 + 2e-6, tol=1e-5).feasible
    v = at(5.0 + 2e-6).violation
    assert at(5.0 + 2e-6, tol=v).feasible and not at(5.0 + 2e-6, tol=np.nextafter(v, 0)).feasible
    exact = at(5.0)
    assert exact.violation == 0.0 and np.copysign(1.0, exact.violation) == 1.0  # not -0.0


@pytest.mark.parametrize(
    ("row", "delta", "shift"),
    [
        ("standard_n10", 0.2, 1),
        ("standard_n10", 0.4, 2),
        ("standard_n8_dt04", 0.2, 0),
        ("standard_n8_dt04", 0.4, 1),
        ("standard_n10", 0.4 - 1e-12, 2),  # a sum of steps a rounding below a node: that node
        ("standard_n10", 2.0 - 1e-6, 9),  # just before the segment's end: its last input
        ("standard_n10", 1.9999999999989997, 10),  # the end, up to rounding: none kept
    ],
)
def test_candidate_shifts_the_first_segment_by_time(row, delta, shift):
    """A first step of 0.4 s shifted by a 0.2 s plant step keeps every input (zero-order hold);
    after 0.4 s it moves by one. A plant step within rounding (1e-9 s) of a node's time counts
    as that time, so the shift does not depend on how the sums of steps round."""
    *_, ocp = make_problem(f"controller={row}")
    n = ocp.horizon.segments[0].steps
    prev_u = [np.array([0.1 * k, -0.01 * k]) for k in range(n)]
    w_prev = trajectory(ocp, [np.zeros(4)] * (n + 1), prev_u)
    xs, us = ocp.node_values(candidate(ocp, ocp.unpack(w_prev), np.zeros(4), delta))
    kept = n - shift
    np.testing.assert_allclose(us[:kept], prev_u[shift:])
    seg = ocp.horizon.segments[0]
    if 0 < kept < n:  # not vacuous: the state the shifted inputs left moves, the brake acts
        assert np.abs(us[kept]).max() > 0.01
    for k in range(kept, n):  # then the brake, from the rolled-out state, with the segment's step
        np.testing.assert_allclose(us[k], seg.model.ci_input(xs[k], seg.dt))
        np.testing.assert_allclose(xs[k + 1], seg.model.step(xs[k], us[k], seg.dt))


def test_certify_maps_every_row_and_the_closed_loop_pairs_steps():
    from mgmpc.closed_loop.loop import ClosedLoop, StepRecord

    ocp = standard_n10()
    zeros = np.zeros(ocp.n_vars)
    xs = [np.zeros(4), np.array([0.0, 1.0, 0.0, -0.1]), np.zeros(4), np.array([0.0, 3, 0, 0])]

    def record(step, ok):
        res = solve_result(zeros, success=ok)
        return StepRecord(step, 0.2 * step, xs[step], np.zeros(2), xs[step], res, 1, "none", ocp)

    cl = ClosedLoop(
        [record(0, True), record(1, False), record(2, True), record(3, True)],
        np.zeros((5, 4)),
        np.zeros((4, 2)),
    )
    certify_closed_loop(ocp, cl, 0.2)
    first, second = (check(ocp, candidate(ocp, zero_plan(ocp), xs[k], 0.2), xs[k]) for k in (1, 3))
    assert [r.certificate for r in cl.records] == [None, first, None, second]
    assert first.feasible and not second.feasible
    assert certify(ocp, np.array([zeros, zeros]), np.array([xs[1], xs[3]]), 0.2) == [first, second]
    # the plant step is the candidate's shift: 0.4 s moves the previous inputs by two
    certify_closed_loop(ocp, cl, 0.4)
    assert cl.records[1].certificate == check(
        ocp, candidate(ocp, zero_plan(ocp), xs[1], 0.4), xs[1]
    )


def test_candidate_brakes_at_the_end_of_the_first_segment_not_with_the_old_boundary_input():
    """With a plant step equal to the first segment's, the last detailed input is the brake from
    the rolled-out state, never the previous plan's boundary input u_ks; u_ks itself is zero and
    the coarse inputs keep Z_CI (zero)."""
    *_, ocp = make_problem("controller=proposed")
    ks, seg = ocp.horizon.start[1], ocp.horizon.segments[0]
    prev_u = [np.array([0.1 * k + 0.05, -0.01 * k - 0.02]) for k in range(ocp.horizon.n_nodes - 1)]
    states, _ = ocp.node_values(np.zeros(ocp.n_w))
    w_prev = trajectory(ocp, states, prev_u)
    x = np.array([0.0, 1.0, 0.0, 0.1])
    xs, us = ocp.node_values(candidate(ocp, ocp.unpack(w_prev), x, seg.dt))
    np.testing.assert_allclose(us[: ks - 1], prev_u[1:ks])
    brake = seg.model.ci_input(xs[ks - 1], seg.dt)
    assert np.abs(brake - prev_u[ks]).max() > 0.1  # the two readings differ here
    np.testing.assert_allclose(us[ks - 1], brake)
    np.testing.assert_allclose(us[ks], 0.0)
    assert all(np.allclose(u, 0.0) for u in us[ks + 1 :])


@pytest.mark.parametrize(
    ("bound", "u_ks"),
    [("input_lower=[0.5,0.5]", [0.5, 0.5]), ("input_upper=[-0.5,-0.2]", [-0.5, -0.2])],
)
def test_boundary_input_is_zero_clipped_into_input_bounds_that_exclude_zero(bound, u_ks):
    *_, ocp = make_problem("controller=proposed", f"scenario.models.detailed.{bound}")
    _, us = ocp.node_values(candidate(ocp, zero_plan(ocp), np.zeros(4), 0.2))
    np.testing.assert_allclose(us[ocp.horizon.start[1]], u_ks)


def test_check_catches_a_state_below_its_lower_bound():
    ocp = standard_n10()
    below = np.array([0.0, 0.0, -5.5, 0.0])
    cert = check(ocp, trajectory(ocp, [below] * 11, [[0, 0]] * 10), below)
    assert (cert.feasible, cert.worst) == (False, "bound x_1[2]")
    assert cert.violation == pytest.approx(0.5)


def test_one_ocp_keeps_one_candidate_per_plant_step():
    """The candidate functions are cached per OCP and plant step: a second plant step on the same
    OCP builds its own (0.4 s shifts the inputs by two, 0.2 s by one)."""
    ocp = standard_n10()
    prev_u = [np.array([0.1 * k, -0.01 * k]) for k in range(10)]
    w_prev = trajectory(ocp, [np.zeros(4)] * 11, prev_u)
    for delta, shift in ((0.2, 1), (0.4, 2), (0.2, 1)):
        _, us = ocp.node_values(candidate(ocp, ocp.unpack(w_prev), np.zeros(4), delta))
        np.testing.assert_allclose(us[: 10 - shift], prev_u[shift:])
        certs = certify(ocp, w_prev[None], np.zeros((1, 4)), delta)
        w = candidate(ocp, ocp.unpack(w_prev), np.zeros(4), delta)
        assert certs[0] == check(ocp, w, np.zeros(4))


# Obstacle 0 moving at 5 m/s along x: at rest at p_x = 25 the robot is clear of it at t = 0 and
# 1 m from its centre at node 1 at t = 3 s (violation 1 - (1/1.5)^2).
MOVING = ("controller=standard_n10", "scenario.obstacles.0.vx=5.0")
PARKED = np.array([25.0, 0.0, -0.1, 0.0])
INSIDE = 1 - (1 / 1.5) ** 2


def test_check_and_certify_put_a_moving_obstacle_where_the_time_says():
    *_, ocp = make_problem(*MOVING)
    w = trajectory(ocp, [PARKED] * 11, [[0, 0]] * 10)
    assert check(ocp, w, PARKED) == check(ocp, w, PARKED, t=0.0)
    assert check(ocp, w, PARKED).feasible
    late = check(ocp, w, PARKED, t=3.0)
    assert (late.feasible, late.worst) == (False, "obstacle0[k=1]")
    assert late.violation == pytest.approx(INSIDE, rel=1e-12)
    zero = np.zeros((1, ocp.n_w))
    assert certify(ocp, zero, PARKED[None], 0.2) == certify(ocp, zero, PARKED[None], 0.2, t=0.0)
    assert certify(ocp, zero, PARKED[None], 0.2)[0].feasible
    both = certify(ocp, np.zeros((2, ocp.n_w)), np.array([PARKED, PARKED]), 0.2, t=[0.0, 3.0])
    assert both[0].feasible and both[1] == late  # the candidate from rest is the rest itself


def test_certify_closed_loop_checks_each_step_at_its_own_time():
    from mgmpc.closed_loop.loop import ClosedLoop, StepRecord

    *_, ocp = make_problem(*MOVING)
    res = solve_result(np.zeros(ocp.n_vars), success=True)
    records = [
        StepRecord(s, t, PARKED, np.zeros(2), PARKED, res, 1, "none", ocp)
        for s, t in ((0, 0.0), (1, 0.2), (15, 3.0))
    ]
    cl = ClosedLoop(records, np.zeros((4, 4)), np.zeros((3, 2)))
    certify_closed_loop(ocp, cl, 0.2)
    assert records[0].certificate is None and records[1].certificate.feasible
    late = records[2].certificate
    assert (late.feasible, late.worst) == (False, "obstacle0[k=1]")
    assert late.violation == pytest.approx(INSIDE, rel=1e-12)
    certify_closed_loop(ocp, cl, 0.2, tol=INSIDE + 1e-9)  # the loop's tolerance reaches check
    assert records[2].certificate.feasible and records[2].certificate.violation == late.violation


def test_worst_names_a_constraint_only_beyond_the_tolerance():
    ocp = standard_n10()

    def at(p_y):
        x = np.array([0.0, 0.0, p_y, 0.0])
        return check(ocp, trajectory(ocp, [x] * 11, [[0, 0]] * 10), x)

    within, beyond = at(5.0 + 5e-7), at(5.0 + 2e-6)
    assert within.feasible and within.violation > 0 and within.worst == ""
    assert not beyond.feasible and beyond.worst == "bound x_1[2]"


def test_alternative_candidates_are_the_config_names():
    from mgmpc.closed_loop.certificate import ALTERNATIVES
    from mgmpc.config import CANDIDATE_ALTERNATIVES

    assert tuple(ALTERNATIVES) == CANDIDATE_ALTERNATIVES


def test_nush_candidates_coast_brake_or_hold_the_old_04_s_input():
    """NUSH (identity projection: u_ks is its first 0.4 s input). The proof's candidate brakes at
    node 9 and coasts 0.4 s at the boundary (u_ks = 0); brake_at_boundary brakes there with the
    0.4 s step; hold_one_step first keeps the old 0.4 s input u_10|t one more 0.2 s step."""
    *_, ocp = make_problem("controller=nush")
    det = ocp.horizon.segments[0].model
    prev_u = [np.array([0.1 + 0.05 * k, -0.02 * k]) for k in range(13)]
    w_prev = trajectory(ocp, [np.zeros(4)] * 14, prev_u)
    x = np.array([1.0, 1.0, 0.0, 0.2])

    def inputs(alternative=None):
        xs, us = ocp.node_values(
            candidate(ocp, ocp.unpack(w_prev), x, 0.2, alternative=alternative)
        )
        return xs, us

    xs, us = inputs()
    np.testing.assert_allclose(us[:9], prev_u[1:10])
    np.testing.assert_allclose(us[9], det.ci_input(xs[9], 0.2))
    np.testing.assert_allclose(us[10], 0.0)  # the proof's step 3: a 0.4 s coast here
    xs, us = inputs("brake_at_boundary")
    np.testing.assert_allclose(us[10], det.ci_input(xs[10], 0.4))
    assert np.abs(us[10]).max() > 0.01
    xs, us = inputs("hold_one_step")
    np.testing.assert_allclose(us[9], prev_u[10])  # the old 0.4 s input, one more 0.2 s step
    np.testing.assert_allclose(us[10], det.ci_input(xs[10], 0.4))
    xs, us = inputs("hold_all")
    np.testing.assert_allclose(us[9:11], [prev_u[10], prev_u[10]])  # old times 2.0 and 2.2 s
    np.testing.assert_allclose(us[11:13], prev_u[11:13])  # 2.6 and 3.0 s


def _checked(cl):
    return [(p, r) for p, r in zip(cl.records, cl.records[1:], strict=False) if p.result.success]


def test_the_loop_checks_each_alternative_as_certify_does_at_every_step():
    from mgmpc.closed_loop.certificate import ALTERNATIVES

    _, scenario, _, ocp = make_problem("controller=nush")
    cl = run_closed_loop(ocp, scenario, 5, 0.2)
    certify_closed_loop(ocp, cl, 0.2, alternatives=True)
    checked = _checked(cl)
    assert len(checked) == 4
    previous = np.array([p.result.w for p, _ in checked])
    x, t = np.array([r.x for _, r in checked]), np.array([r.t for _, r in checked])
    for name in ALTERNATIVES:
        direct = certify(ocp, previous, x, 0.2, DEFAULT_TOL, t=t, alternative=name)
        assert [r.alternatives[name] for _, r in checked] == direct
    # NUSH's alternatives are other input sequences: their checks differ from the proof's
    assert any(r.alternatives["hold_all"] != r.certificate for _, r in checked)
    certify_closed_loop(ocp, cl, 0.2)  # by default the proof's candidate only
    assert all(r.alternatives == {} for _, r in checked)


def test_no_alternative_is_built_where_a_projection_is_no_matrix():
    _, scenario, _, ocp = make_problem("scenario=vehicle", "controller=vehicle/proposed")
    assert not ocp.horizon.linear
    cl = run_closed_loop(ocp, scenario, 2, 0.2)
    certify_closed_loop(ocp, cl, 0.2, alternatives=True)
    assert all(r.alternatives == {} and r.certificate is not None for _, r in _checked(cl))


def test_an_unknown_alternative_is_named_with_the_known_ones():
    *_, ocp = make_problem("controller=nush")
    w = np.zeros(ocp.n_w)
    with pytest.raises(ValueError, match=r"^unknown candidate 'nope', expected one of "
                       r"\['brake_at_boundary', 'hold_one_step', 'hold_all'\]$"):  # fmt: skip
        certify(ocp, w[None], np.zeros((1, 4)), 0.2, alternative="nope")


def test_a_violation_equal_to_the_tolerance_passes_and_names_no_constraint():
    _, _, _, ocp = make_problem("controller=proposed")
    centre = np.array([10.0, 0.0, -0.1, 0.0])
    w = hold(ocp, centre)
    violation = check(ocp, w, centre, tol=0.0).violation
    at = check(ocp, w, centre, tol=violation)
    assert violation > 0 and at.feasible and at.worst == ""


def test_a_free_boundary_input_is_the_later_models_ci_input_and_named_v():
    """With v_ks a variable of its own (controller.boundary_input=free) the candidate's boundary
    input is (u_ks = 0, v_ks = the coarse model's CI-keeping input at the projected state), and
    a bound of v_ks is named as v's, not as the detailed input's."""
    _, scenario, _, ocp = make_problem("controller=proposed", "controller.boundary_input=free")
    res = ocp.solve(scenario.x0, hold(ocp, scenario.x0))
    plan = ocp.unpack(res.w)
    x1 = scenario.plant.step(scenario.x0, plan.inputs[0][0], 0.2)
    w = candidate(ocp, plan, x1, 0.2)
    xs, us = ocp.node_values(w)
    coarse = ocp.horizon.segments[1].model
    assert us[10].shape == (4,)  # u_ks (2) and v_ks (2)
    np.testing.assert_allclose(us[10][:2], 0.0)
    np.testing.assert_allclose(us[10][2:], coarse.ci_input(xs[10][[0, 2]], 0.4), atol=1e-12)
    cert = check(ocp, w, x1)
    assert cert.feasible
    w_out = w.copy()
    w_out[ocp.u_index[10][2]] = 1e3  # v_ks beyond the coarse input bound
    assert check(ocp, w_out, x1).worst == "bound v_10[0]"

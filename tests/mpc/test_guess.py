import numpy as np
import pytest
from conftest import make_problem

from mgmpc.mpc.guess import hold, initial_guesses, sample_plan, shifted


def solved(row):
    _, scenario, h, ocp = make_problem(f"controller={row}")
    res = ocp.solve(scenario.x0, hold(ocp, scenario.x0))
    assert res.success
    return scenario, h, ocp, ocp.unpack(res.w)


def test_hold_puts_current_state_everywhere():
    _, _scenario, _h, ocp = make_problem("controller=proposed")
    x = np.array([1.0, 0.5, -0.3, 0.2])
    xs, us = ocp.node_values(hold(ocp, x))
    assert all(np.array_equal(xs[k], x) for k in range(11))
    assert all(np.array_equal(xs[k], x[[0, 2]]) for k in range(11, 14))
    assert all(not u.any() for u in us)


def test_shift_on_a_uniform_grid_is_the_plain_shift():
    _scenario, _h, ocp, plan = solved("standard_n10")
    xs_old, us_old = ocp.node_values(plan.w)
    x1 = plan.states[0][1] + 0.01
    xs, us = ocp.node_values(shifted(ocp, plan.w, x1, 0.2))
    np.testing.assert_array_equal(xs[0], x1)
    for k in range(1, 10):
        np.testing.assert_allclose(xs[k], xs_old[k + 1])
        np.testing.assert_allclose(us[k - 1], us_old[k])
    np.testing.assert_allclose(xs[10], xs_old[10])  # held past the end
    np.testing.assert_allclose(us[9], 0.0)


def test_shift_interpolates_on_the_non_uniform_grid():
    _scenario, _h, ocp, plan = solved("proposed")
    xs, us = ocp.node_values(shifted(ocp, plan.w, plan.states[0][1], 0.2))
    # new node 10 sits at old t = 2.2 s, halfway through the first coarse step [2.0, 2.4]
    z_mid = 0.5 * (plan.states[1][0] + plan.states[1][1])
    np.testing.assert_allclose(xs[10][[0, 2]], z_mid)
    np.testing.assert_allclose(xs[10][[1, 3]], plan.inputs[1][0])  # velocity lifted from v
    np.testing.assert_allclose(us[10], 0.0)  # the force is not known from the coarse model
    # new coarse node 11 at old t = 2.6 s
    np.testing.assert_allclose(xs[11], 0.5 * (plan.states[1][1] + plan.states[1][2]))


def test_sample_plan_maps_into_the_requested_segment():
    _scenario, h, ocp, plan = solved("gran")
    joint = sample_plan(plan, ocp, 0.3, 1)  # detailed time, coarse space
    assert joint.shape == (4,)
    full = sample_plan(plan, ocp, 0.3, 0)
    np.testing.assert_allclose(joint, h.projections[0](full))


@pytest.mark.parametrize(
    "strategy, n", [("hold", 1), ("previous", 1), ("shifted", 1), ("multistart", 5)]
)
def test_number_of_starts(strategy, n):
    scenario, _h, ocp, plan = solved("proposed")
    starts = initial_guesses(strategy, ocp, scenario, scenario.x0, plan.w, 0.2)
    assert len(starts) == n
    assert all(w.shape == (ocp.n_vars,) for w in starts)
    assert len(initial_guesses(strategy, ocp, scenario, scenario.x0, None, 0.2)) == max(1, n - 1)


def test_homotopy_guesses_pass_on_the_chosen_side():
    scenario, _h, ocp, _ = solved("gran")
    x = np.array([7.0, 2.0, 0.0, 0.0])
    above, *_, below = initial_guesses("multistart", ocp, scenario, x, None, 0.2)
    for w, sign in ((above, 1), (below, -1)):
        xs, _ = ocp.node_values(w)
        near = [k for k in range(1, 11) if 8.5 < xs[k][0] < 11.5]
        assert near and all(sign * (xs[k][2] - (-0.1)) > 0 for k in near)


@pytest.mark.parametrize("strategy", ["hold", "previous", "shifted"])
def test_first_guess_multistart_only_without_a_previous_solution(strategy):
    _scenario, _h, ocp, plan = solved("proposed")
    scenario = make_problem("controller=proposed")[1]
    first = initial_guesses(strategy, ocp, scenario, scenario.x0, None, 0.0, first="multistart")
    assert len(first) == 4  # above/below each of the two obstacles
    later = initial_guesses(strategy, ocp, scenario, scenario.x0, plan.w, 0.2, first="multistart")
    assert len(later) == 1


def test_homotopy_guess_by_hand():
    """From (7, 0) towards the target (20, 0) at 2 m/s; nodes inside the circle inflated by 10 %
    (semi-axes 1.65, centre (10, -0.1)) are lifted onto its outline on the chosen side."""
    from mgmpc.mpc.guess import INFLATE, homotopy

    assert INFLATE == 1.1
    _, scenario, h, ocp = make_problem(
        "controller=proposed", "scenario.obstacles=[{name: c, a: 1.5, b: 1.5, x: 10.0, y: -0.1}]"
    )
    x = np.array([7.0, 0.5, 0.0, 0.0])
    for side in (1.0, -1.0):
        xs, us = ocp.node_values(homotopy(ocp, scenario, x, (side,), 2.0))
        px = 7.0 + 2.0 * h.times
        inside = ((px - 10) / 1.65) ** 2 + (0.1 / 1.65) ** 2 < 1
        half = 1.65 * np.sqrt(np.clip(1 - ((px - 10) / 1.65) ** 2, 0, None))
        py = np.where(inside, -0.1 + side * half, 0.0)
        assert inside.sum() == 7  # t = 0.8 .. 2.0 s: p_x = 8.6 .. 11
        pos = np.array([[s[0], s[2]] if len(s) == 4 else s for s in xs])
        np.testing.assert_allclose(pos[1:], np.column_stack([px, py])[1:], atol=1e-12)
        np.testing.assert_array_equal(xs[0], x)  # the measured state itself
        vel = np.diff(np.column_stack([px, py]), axis=0) / np.diff(h.times)[:, None]
        np.testing.assert_allclose([s[[1, 3]] for s in xs[1:10]], vel[1:10], atol=1e-12)
        np.testing.assert_allclose(xs[10][[1, 3]], vel[10], atol=1e-12)
        assert all(not u.any() for u in us[:11])  # forces (also at k_s, the detailed node) zero
        np.testing.assert_allclose(us[11:], vel[11:], atol=1e-12)  # coarse inputs: velocities


def test_homotopy_stops_at_the_target_and_keeps_within_the_corridor():
    from mgmpc.mpc.guess import homotopy

    scenario, h, ocp, _ = solved("standard_n10")
    x = np.array([19.0, 0.0, -3.0, 0.0])  # 3.16 m from the target: reached at 1.58 s, then held
    xs, _ = ocp.node_values(homotopy(ocp, scenario, x, (1.0, 1.0), 2.0))
    d = np.array([1.0, 3.0]) / np.hypot(1.0, 3.0)
    reach = np.minimum(2.0 * h.times, np.hypot(1.0, 3.0))
    np.testing.assert_allclose([s[[0, 2]] for s in xs[1:]], (x[[0, 2]] + reach[:, None] * d)[1:])
    np.testing.assert_allclose(xs[-1][[0, 2]], [20.0, 0.0])
    # above the ellipse (centre (15.2, 1.3), semi-axes 5.5 x 1.54 inflated) is clipped at p_y = 5
    x = np.array([10.0, 0.0, 3.0, 0.0])
    xs, _ = ocp.node_values(homotopy(ocp, scenario, x, (1.0, 1.0), 2.0))
    assert max(s[2] for s in xs) <= 5.0
    xs_low, _ = ocp.node_values(homotopy(ocp, scenario, x, (1.0, -1.0), 2.0))
    assert min(s[2] for s in xs_low[1:]) < 0.0


def test_shifted_beyond_the_plan_holds_its_last_state_and_hold_at_rest():
    _scenario, _h, ocp, plan = solved("proposed")
    x = np.array([1.0, 0.5, -0.3, 0.2])
    xs, us = ocp.node_values(shifted(ocp, plan.w, x, 5.0))  # past the end (3.2 s) everywhere
    last = plan.states[1][-1]
    np.testing.assert_array_equal(xs[0], x)
    np.testing.assert_allclose([s[[0, 2]] for s in xs[1:11]], [last] * 10)
    np.testing.assert_allclose([s[[1, 3]] for s in xs[1:11]], 0.0)  # lifted: no velocity
    np.testing.assert_allclose(xs[11:], [last] * 3)
    assert all(not u.any() for u in us)
    # different shifts are different operators (cached per delta)
    assert not np.allclose(shifted(ocp, plan.w, x, 0.2), shifted(ocp, plan.w, x, 0.4))
    xs, us = ocp.node_values(hold(ocp, x, "rest"))
    np.testing.assert_array_equal(xs[0], x)
    assert all(np.array_equal(s, [1.0, 0.0, -0.3, 0.0]) for s in xs[1:11])
    assert all(np.array_equal(s, [1.0, -0.3]) for s in xs[11:])
    assert all(not u.any() for u in us)


def test_sample_plan_on_the_nodes_and_between():
    _scenario, h, ocp, plan = solved("proposed")
    for k in (0, 3, 10):
        joint = sample_plan(plan, ocp, h.times[k], 0)
        np.testing.assert_allclose(joint[:4], plan.states[0][k], atol=1e-12)
    mid = sample_plan(plan, ocp, 0.3, 0)
    np.testing.assert_allclose(mid[:4], 0.5 * (plan.states[0][1] + plan.states[0][2]))
    np.testing.assert_allclose(mid[4:], plan.inputs[0][1])  # inputs held (zero-order)
    end = sample_plan(plan, ocp, 3.2, 1)  # at the end: the last state, zero input
    np.testing.assert_allclose(end, [*plan.states[1][-1], 0.0, 0.0])


def test_initial_guesses_return_what_the_strategy_names():
    scenario, _h, ocp, plan = solved("standard_n10")
    x = np.array([1.0, 0.5, -0.3, 0.2])
    (prev,) = initial_guesses("previous", ocp, scenario, x, plan.w, 0.2)
    np.testing.assert_array_equal(prev, plan.w)
    assert prev is not plan.w
    (h0,) = initial_guesses("hold", ocp, scenario, x, plan.w, 0.2, hold_mode="rest")
    np.testing.assert_array_equal(h0, hold(ocp, x, "rest"))
    (s,) = initial_guesses("shifted", ocp, scenario, x, plan.w, 0.4)
    np.testing.assert_array_equal(s, shifted(ocp, plan.w, x, 0.4))
    *homotopies, last = initial_guesses("multistart", ocp, scenario, x, plan.w, 0.4, speed=1.0)
    np.testing.assert_array_equal(last, s)
    from mgmpc.mpc.guess import homotopy

    sides = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
    for w, side in zip(homotopies, sides, strict=True):
        np.testing.assert_array_equal(w, homotopy(ocp, scenario, x, side, 1.0))
    with pytest.raises(ValueError, match=r"guess\.strategy: unknown 'psychic'"):
        initial_guesses("psychic", ocp, scenario, x, plan.w, 0.2)


def test_homotopy_leaves_a_node_on_the_inflated_outline_and_a_start_at_the_target():
    from mgmpc.mpc.guess import homotopy

    # unit circle at the origin, inflated to 1.1: node 1 lands exactly on its top, (0, 1.1)
    _, scenario, _, ocp = make_problem(
        "controller=standard_n10",
        "scenario.obstacles=[{name: c, a: 1.0, b: 1.0, x: 0.0, y: 0.0}]",
        "scenario.x0=[-0.4,0,1.1,0]",
        "scenario.x_ref=[20,0,1.1,0]",
    )
    xs, _ = ocp.node_values(homotopy(ocp, scenario, scenario.x0, (-1.0,), 2.0))
    np.testing.assert_array_equal(xs[1][[0, 2]], [0.0, 1.1])  # clear already: not moved below
    assert xs[2][2] == 1.1
    at_target = np.array([20.0, 0.0, 1.1, 0.0])
    xs, _ = ocp.node_values(homotopy(ocp, scenario, at_target, (1.0,), 2.0))
    assert all(np.array_equal(s, at_target) for s in xs)  # no direction, no motion, no NaN


def test_homotopy_pushes_nodes_out_of_a_moving_obstacle_where_it_is_at_the_node_time():
    """The circle (semi-axes 1.65 inflated, centre y = -0.1) moves at -1 m/s from x = 10; the
    line runs at 10 m/s from the origin. At time t, node k (t_k = 0.2 k) meets the circle at
    10 - (t + t_k)."""
    from mgmpc.mpc.guess import homotopy

    circle = "scenario.obstacles=[{name: c, a: 1.5, b: 1.5, x: 10.0, y: -0.1, vx: -1.0}]"
    _, scenario, h, ocp = make_problem("controller=standard_n10", circle)
    px = np.minimum(10.0 * h.times, 20.0)
    for t in (0.0, 1.0):
        cx = 10.0 - (t + h.times)
        inside = ((px - cx) / 1.65) ** 2 + (0.1 / 1.65) ** 2 < 1
        py = np.where(inside, -0.1 + 1.65 * np.sqrt(np.clip(1 - ((px - cx) / 1.65) ** 2, 0, 1)), 0)
        xs, _ = ocp.node_values(homotopy(ocp, scenario, np.zeros(4), (1.0,), 10.0, t))
        np.testing.assert_allclose([s[2] for s in xs[1:]], py[1:], atol=1e-12)
        assert inside.sum() == (2 if t == 0.0 else 1)  # t = 0: nodes 4, 5; t = 1: node 4
    default = homotopy(ocp, scenario, np.zeros(4), (1.0,), 10.0)
    np.testing.assert_array_equal(default, homotopy(ocp, scenario, np.zeros(4), (1.0,), 10.0, 0.0))


def test_homotopy_moves_towards_a_target_less_than_a_metre_away_and_needs_one_side_each():
    from mgmpc.mpc.guess import homotopy

    _, scenario, h, ocp = make_problem("controller=standard_n10")
    x = np.array([19.4, 0.0, 0.0, 0.0])  # 0.6 m from the target (20, 0)
    xs, _ = ocp.node_values(homotopy(ocp, scenario, x, (1.0, 1.0), 2.0))
    np.testing.assert_allclose([s[0] for s in xs], 19.4 + np.minimum(2.0 * h.times, 0.6))
    with pytest.raises(ValueError):
        homotopy(ocp, scenario, x, (1.0,), 2.0)  # two obstacles, one side


def test_homotopy_measures_the_height_in_semi_axes_and_clips_to_the_corridor():
    from mgmpc.mpc.guess import homotopy

    # a line 1 m above the centre of the circle (1.65 inflated): inside where |p_x - 10| < 1.31
    _, scenario, _h, ocp = make_problem(
        "controller=standard_n10",
        "scenario.obstacles=[{name: c, a: 1.5, b: 1.5, x: 10.0, y: -0.1}]",
        "scenario.x0=[0,0,0.9,0]",
        "scenario.x_ref=[20,0,0.9,0]",
    )
    xs, _ = ocp.node_values(homotopy(ocp, scenario, scenario.x0, (1.0,), 10.0))
    px = np.array([s[0] for s in xs])
    lifted = np.array([s[2] for s in xs]) != 0.9
    np.testing.assert_array_equal(lifted, np.abs(px - 10.0) < np.sqrt(1.65**2 - 1.0))
    assert lifted.sum() == 1  # node 5, at p_x = 10
    # an obstacle taller than the corridor (|p_y| <= 5): pushed to its edge, not beyond
    _, scenario, _, ocp = make_problem(
        "controller=standard_n10", "scenario.obstacles=[{name: c, a: 1.0, b: 5.0, x: 10.0, y: 0.0}]"
    )
    for side in (1.0, -1.0):
        xs, _ = ocp.node_values(homotopy(ocp, scenario, np.zeros(4), (side,), 10.0))
        assert xs[5][0] == 10.0 and xs[5][2] == side * 5.0  # 5.5 inflated, clipped at 5


def test_multistart_guesses_pass_each_side_at_the_time_now_by_default_at_two_metres_a_second():
    from mgmpc.mpc.guess import homotopy

    _, scenario, _h, ocp = make_problem("controller=standard_n10", "scenario.obstacles.0.vx=-1.0")
    x = np.array([6.0, 0.5, 0.0, 0.0])  # 4 m before the circle: the guesses cross it
    sides = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
    for t, kw in ((0.0, {}), (1.0, {"t": 1.0})):
        starts = initial_guesses("multistart", ocp, scenario, x, None, 0.0, **kw)
        for w, side in zip(starts, sides, strict=True):
            np.testing.assert_array_equal(w, homotopy(ocp, scenario, x, side, 2.0, t))
    above, below = starts[0], starts[2]  # the sides differ: some node is inside the circle
    assert not np.array_equal(above, below)
    later = initial_guesses("multistart", ocp, scenario, x, None, 0.0, t=1.0)[0]
    assert not np.array_equal(later, initial_guesses("multistart", ocp, scenario, x, None, 0.0)[0])


def test_hold_keeps_the_whole_state_unless_asked_for_rest():
    _, scenario, _h, ocp = make_problem("controller=standard_n10")
    x = np.array([1.0, 0.5, -0.3, 0.2])
    for kw in ({}, {"hold_mode": "state"}):
        (w,) = initial_guesses("hold", ocp, scenario, x, None, 0.0, **kw)
        np.testing.assert_array_equal(w, hold(ocp, x))
    assert not np.array_equal(hold(ocp, x), hold(ocp, x, "rest"))


def test_sample_plan_at_a_segment_end_is_the_next_segments_first_node():
    """At the end of the first segment the sample is the coarse segment's first node, the
    projection of (x_ks, u_ks), not of (x_ks, u_(ks-1)): a projection whose v reads the force
    tells the two apart."""
    reads_u = "[[1,0,0,0,0,0],[0,0,1,0,0,0],[0,1,0,0,0.1,0],[0,0,0,1,0,0]]"
    _, _, _h, ocp = make_problem("controller=proposed", f"scenario.projections.0.matrix={reads_u}")
    w = np.random.default_rng(2).normal(size=ocp.n_w)
    plan = ocp.unpack(w)
    joint = sample_plan(plan, ocp, plan.times[0][-1], 1)
    np.testing.assert_allclose(joint, [*plan.states[1][0], *plan.inputs[1][0]], rtol=1e-12)


def test_guesses_through_a_nonlinear_projection_node_by_node():
    """The vehicle's bicycle-to-point projection is a function, not a matrix: hold and shifted
    run node by node. Hold: the state in the detailed nodes, its position in the coarse ones;
    shifted by half a step: midpoints of the detailed states, inputs held."""
    _, _, h, ocp = make_problem("scenario=vehicle", "controller=vehicle/proposed")
    assert not h.linear and h.start[1] == 10
    x = np.array([3.0, 1.0, 0.2, 20.0])  # p_x, p_y, heading, speed
    xs, us = ocp.node_values(hold(ocp, x))
    assert all(np.array_equal(s, x) for s in xs[:11])
    assert all(np.array_equal(s, x[:2]) for s in xs[11:])
    assert not np.concatenate(us).any()
    xs, _ = ocp.node_values(hold(ocp, x, "rest"))
    np.testing.assert_array_equal(xs[0], x)
    assert all(np.array_equal(s, [3.0, 1.0, 0.2, 0.0]) for s in xs[1:11])
    rng = np.random.default_rng(1)
    states, inputs = ocp.node_values(np.zeros(ocp.n_w))
    prev_x = [rng.normal(size=s.shape) for s in states]
    prev_u = [rng.normal(size=u.shape) for u in inputs]
    x_now = np.array([7.0, 1.5, 0.1, 19.0])
    xs, us = ocp.node_values(shifted(ocp, ocp.pack(prev_x, prev_u), x_now, 0.1))
    np.testing.assert_array_equal(xs[0], x_now)
    for k in range(1, 10):
        np.testing.assert_allclose(xs[k], (prev_x[k] + prev_x[k + 1]) / 2, rtol=1e-12)
        np.testing.assert_array_equal(us[k], prev_u[k])

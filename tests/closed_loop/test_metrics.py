"""Closed-loop figures: V* in both bookkeepings, the side passed, clearance and penetration."""

import numpy as np
import pytest
from conftest import make_problem

from mgmpc.closed_loop.loop import run_closed_loop
from mgmpc.closed_loop.metrics import min_clearance, penetration, side_passed, stage_costs
from mgmpc.problem.scenario import Obstacle


def test_closed_loop_cost_against_hand_computation():
    _, scenario, _, ocp = make_problem("controller=standard_n10")
    cl = run_closed_loop(ocp, scenario, 3, 0.2)
    Q, R, ref = np.array([1, 0, 5, 0]), np.array([0.1, 0.1]), np.array([20, 0, 0, 0])
    hand = sum(
        (cl.X[k + 1] - ref) @ np.diag(Q) @ (cl.X[k + 1] - ref) + cl.U[k] @ np.diag(R) @ cl.U[k]
        for k in range(3)
    )
    alt = sum(
        (cl.X[k] - ref) @ np.diag(Q) @ (cl.X[k] - ref) + cl.U[k] @ np.diag(R) @ cl.U[k]
        for k in range(3)
    )
    printed, alternative = stage_costs(cl.X, cl.U, scenario.plant, scenario.x_ref)
    assert printed.sum() == pytest.approx(hand, rel=1e-12)
    assert alternative.sum() == pytest.approx(alt, rel=1e-12)
    assert alternative[0] == pytest.approx(400.0 + cl.U[0] @ np.diag(R) @ cl.U[0])  # x_0 20 m away


def test_side_passed():
    ob = Obstacle(1.5, 1.5, 10.0, -0.1)
    assert side_passed(np.array([[8.0, 0.0], [12.0, 2.0]]), ob) == "above"
    assert side_passed(np.array([[8.0, -1.0], [12.0, -3.0]]), ob) == "below"
    assert side_passed(np.array([[0.0, 0.0], [5.0, 0.0]]), ob) == "none"


def test_clearance_and_penetration_by_hand():
    circle, far = Obstacle(1.5, 1.5, 10.0, -0.1), Obstacle(1.0, 2.0, 30.0, 0.0)
    # one step from (8, 0.5) to (12, 0.5): 0.6 m above the centre, the chord is 2 * 1.3748 m
    path = np.array([[8.0, 0.5], [12.0, 0.5]])
    assert min_clearance(path, [circle, far]) == pytest.approx((4 + 0.36) / 2.25)
    assert min_clearance(path, [far]) == pytest.approx((18 / 1) ** 2 + (0.5 / 2) ** 2)
    assert min_clearance(path, []) == float("inf")
    depth, inside = penetration(path, [far, circle], 0.2)
    # 20 points per step at p_x = 8 + 0.2 i: i = 4 .. 16 lie inside; the deepest, p_x = 10, is
    # 1.5 - 0.6 m inside; time inside 13 x 0.2 / 20 s
    assert depth == pytest.approx(0.9, abs=1e-12) and inside == pytest.approx(0.13, abs=1e-12)
    # the last sample counts for depth but ends the path: no time inside after it
    ends_inside = np.array([[6.0, 0.5], [10.0, 0.5]])
    depth, inside = penetration(ends_inside, [circle], 0.2)
    assert depth == pytest.approx(0.9, abs=1e-12)
    assert inside == pytest.approx(0.2 * 6 / 20, abs=1e-12)  # p_x = 8.8 .. 9.8 (i = 14 .. 19)
    assert penetration(path[:1], [circle], 0.2) == (0.0, 0.0)
    assert penetration(path, [], 0.2) == (0.0, 0.0)


def test_side_passed_interpolates_where_the_path_crosses():
    # from (8, -1) to (12, 1): at p_x = 10 the path is at p_y = 0
    path = np.array([[7.0, -1.0], [8.0, -1.0], [12.0, 1.0], [13.0, -3.0]])
    assert side_passed(path, Obstacle(1.0, 1.0, 10.0, -0.05)) == "above"
    assert side_passed(path, Obstacle(1.0, 1.0, 10.0, 0.05)) == "below"
    # the first crossing counts; a sample exactly at the centre's p_x is a crossing
    assert side_passed(np.array([[9.0, 3.0], [10.0, 3.0], [11.0, -3.0]]),
                       Obstacle(1.0, 1.0, 10.0, 0.0)) == "above"  # fmt: skip
    back = np.array([[9.0, 3.0], [11.0, 3.0], [9.0, -3.0], [11.0, -3.0]])
    assert side_passed(back, Obstacle(1.0, 1.0, 10.0, 0.0)) == "above"


def test_penetration_between_samples():
    ob = Obstacle(1.0, 1.0, 0.0, 0.0)
    depth, inside = penetration(np.array([[-2.0, 0.5], [2.0, 0.5]]), [ob], 0.2, substeps=1000)
    assert depth == pytest.approx(0.5, abs=1e-3)
    assert inside == pytest.approx(0.2 * np.sqrt(3) / 4, abs=1e-3)  # chord of length sqrt(3)
    assert penetration(np.array([[-2.0, 1.5], [2.0, 1.5]]), [ob], 0.2) == (0.0, 0.0)


def test_side_passed_edge_cases_of_a_fixed_obstacle():
    ob = Obstacle(1.0, 1.0, 10.0, 0.0)
    # starting beyond the centre, the path comes back and then crosses: (9, 0) -> (12, 1)
    assert side_passed(np.array([[11.0, 0.0], [9.0, 0.0], [12.0, 1.0]]), ob) == "above"
    # a path that starts at the centre's p_x has not drawn level with it from before
    assert side_passed(np.array([[10.0, -3.0], [11.0, 3.0]]), ob) == "none"
    # exactly at the centre's height is not above it
    assert side_passed(np.array([[8.0, -1.0], [12.0, 1.0]]), ob) == "below"


# A circle moving at -1 m/s along x and 0.2 m/s along y from (10.5, 0): the path, at 1 m/s,
# meets its centre's x at t = 5.25 s, a quarter of the way from the sample at 5 s to that at 6 s.
MOVING = Obstacle(1.0, 1.0, 10.5, 0.0, vx=-1.0, vy=0.2)
TIMES = np.arange(11.0)


def moving_path(y5, y6):
    """p_x = t; p_y relative to the moving centre is y5 at 5 s, y6 at 6 s (0 elsewhere)."""
    rel = np.zeros(11)
    rel[5], rel[6] = y5, y6
    return np.column_stack([TIMES, rel + 0.2 * TIMES])


@pytest.mark.parametrize(
    ("y5", "y6", "side"),
    [(0.1, -0.2, "above"), (-0.1, 0.2, "below"), (0.05, -0.1, "above"), (-0.05, 0.1, "below")],
)
def test_side_passed_a_moving_obstacle_where_the_path_draws_level_with_it(y5, y6, side):
    """Relative to the centre: x = 2 t - 10.5, from -0.5 at 5 s to 1.5 at 6 s, so the crossing
    is at frac 0.25; p_y there is y5 + 0.25 (y6 - y5), e.g. 0.1 - 0.075 = 0.025 (above)."""
    assert (y5 + 0.25 * (y6 - y5) > 0) == (side == "above")
    assert side_passed(moving_path(y5, y6), MOVING, TIMES) == side


def test_side_passed_a_moving_obstacle_none_and_crossing_on_a_sample():
    # the circle runs away at 2 m/s: the path at 1 m/s never draws level
    away = Obstacle(1.0, 1.0, 10.5, 0.0, vx=2.0)
    assert side_passed(moving_path(0.1, -0.2), away, TIMES) == "none"
    # relative x = 2 t - 10 is 0 exactly at the sample at 5 s: the crossing is that sample
    on = Obstacle(1.0, 1.0, 10.0, 0.0, vx=-1.0)
    path = np.column_stack([TIMES, np.where(TIMES == 5, -0.5, 0.5)])
    assert side_passed(path, on, TIMES) == "below"
    # drawn level only after moving away first: rel x from 1.0 at 0 s goes -1, then +1
    back = Obstacle(1.0, 1.0, 0.0, 0.0, vx=1.0)
    path = np.array([[1.0, 0.0], [0.0, 0.0], [4.0, 1.0]])
    assert side_passed(path, back, np.arange(3.0)) == "above"


def test_clearance_and_penetration_of_a_moving_obstacle():
    """A unit circle moving at 1 m/s along x from the origin; samples 1 s apart."""
    ob = Obstacle(1.0, 1.0, 0.0, 0.0, vx=1.0)
    path = np.array([[2.0, 0.0], [1.5, 0.0], [2.5, 0.0]])  # relative x: 2, 0.5, 0.5
    assert min_clearance(path, [ob], np.arange(3.0)) == pytest.approx(0.25)
    assert min_clearance(path, [ob]) == pytest.approx(2.25)  # no times: the circle at t = 0
    # between samples: relative x = 2 - 1.5 s (first step), 0.5 (second step); inside while
    # |rel x| < 1: sub-points 14 .. 19 of the first step (s = 0.7 .. 0.95), all of the second
    depth, inside = penetration(path, [ob], 1.0, substeps=20)
    assert depth == pytest.approx(0.5, abs=1e-12)  # rel x = 0.5 at the deepest
    assert inside == pytest.approx(26 / 20, abs=1e-12)
    assert penetration(path, [ob.at(0.0)], 1.0, substeps=20) == (0.0, 0.0)  # frozen: missed


def test_penetration_counts_the_samples_and_sub_steps_it_should():
    circle = Obstacle(1.0, 1.0, 0.0, 0.0)
    # a single sample inside: no step, nothing to measure
    assert penetration(np.array([[0.0, 0.5]]), [circle], 0.2) == (0.0, 0.0)
    # on the outline is not inside: from (1, 0) outwards, 10 sub-steps
    assert penetration(np.array([[1.0, 0.0], [3.0, 0.0]]), [circle], 0.2, substeps=10) == (
        0.0,
        0.0,
    )
    # 0.5 above the centre: of the sub-points at x = -3, -2, ..., 6 only x = 0 is inside
    path = np.array([[-3.0, 0.5], [0.0, 0.5], [3.0, 0.5], [6.0, 0.5]])
    depth, inside = penetration(path, [circle], 1.0, substeps=3)
    assert depth == pytest.approx(0.5) and inside == pytest.approx(1.0 / 3)
    ends = path[:3]  # the last-but-one sample inside: counted once
    assert penetration(ends, [circle], 1.0, substeps=3) == (0.5, pytest.approx(1.0 / 3))


def test_penetration_at_an_obstacles_centre_is_its_smaller_semi_axis():
    # sub-points x = 0 (the centre), 2 (on the outline), 4, ..., 10: only the centre is inside
    ellipse = Obstacle(2.0, 0.5, 0.0, 0.0)
    path = np.array([[0.0, 0.0], [10.0, 0.0]])
    assert penetration(path, [ellipse], 1.0, substeps=5) == (0.5, pytest.approx(0.2))
    # next to the centre the radial depth tends to the outline along that ray
    near = np.array([[1e-9, 0.0], [10.0, 0.0]])
    assert penetration(near, [ellipse], 1.0, substeps=5)[0] == pytest.approx(2.0, rel=1e-6)


def test_stage_costs_with_an_input_reference_by_hand():
    _, scenario, _, _ = make_problem("controller=standard_n10")
    X = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 0.5, 0.2, 0.0]])
    U = np.array([[2.0, -1.0]])
    u_ref = np.array([1.5, 0.5])
    printed, alternative = stage_costs(X, U, scenario.plant, scenario.x_ref, u_ref)
    # (U - u_ref) = (0.5, -1.5): 0.25, where U alone (u_ref ignored) gives 0.5 and U + u_ref 1.25
    u_cost = 0.1 * 0.5**2 + 0.1 * 1.5**2
    assert printed[0] == pytest.approx(19.0**2 + 5 * 0.2**2 + u_cost, rel=1e-15)
    assert alternative[0] == pytest.approx(20.0**2 + u_cost, rel=1e-15)


def test_lanes_visited_by_hand():
    from mgmpc.closed_loop.metrics import lanes_visited

    p_y = np.array([-2.1, -1.2, -0.8, 0.1, 0.9, 1.1, 1.9, 0.5])
    assert lanes_visited(p_y, [-2.0, 0.0, 2.0]) == [0, 1, 2, 1]
    assert lanes_visited(np.array([0.2, 0.3]), [-2.0, 0.0, 2.0]) == [1]


def test_side_passed_a_moving_obstacle_needs_the_path_to_come_from_behind_it():
    level = Obstacle(1.0, 1.0, 10.0, 0.0, vx=-1.0)  # relative x = 2 t - 10 for p_x = t
    times = np.arange(8.0)
    for start in (10.0, 10.5):  # level with the centre at the start, or half a metre ahead
        path = np.column_stack([start + times, np.full(8, 0.3)])
        assert side_passed(path, level, times) == "none"
    # exactly at the centre's height where it draws level: not above
    fixed_y = Obstacle(1.0, 1.0, 10.5, 0.0, vx=-1.0)
    path = np.column_stack([TIMES, np.where(TIMES == 5, 0.1, np.where(TIMES == 6, -0.3, 0.0))])
    assert 0.1 + 0.25 * (-0.3 - 0.1) == 0.0
    assert side_passed(path, fixed_y, TIMES) == "below"

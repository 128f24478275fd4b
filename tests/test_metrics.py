"""Closed-loop figures: V* in both bookkeepings, the side passed, clearance and penetration."""

import numpy as np
import pytest
from conftest import make_problem

from mgmpc.loop import run_closed_loop
from mgmpc.metrics import min_clearance, penetration, side_passed, stage_costs
from mgmpc.scenario import Obstacle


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

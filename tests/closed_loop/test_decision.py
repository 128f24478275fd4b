"""When a closed loop decides its path: which side a plan passes an obstacle, whether another
obstacle is in view, the detection and the commitment step (mgmpc/closed_loop/decision.py), on
hand-made plans of the proposed horizon."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import make_problem

from mgmpc.closed_loop.decision import (
    commitment_step,
    decision_steps,
    detection_step,
    in_view,
    plan_side,
)


@pytest.fixture(scope="module")
def problem():
    _, scenario, _, ocp = make_problem("controller=proposed")
    return scenario, ocp


def plan(ocp, xs, ys):
    """A plan whose node k sits at (xs[k], ys[k]) (everything else zero)."""
    w = np.zeros(ocp.n_w)
    for k, idx in enumerate(ocp.x_index):
        m = ocp.horizon.segments[ocp.horizon.segment_of_node(k)].model
        w[idx[m.position[0]]], w[idx[m.position[1]]] = xs[k], ys[k]
    return w


def test_the_side_of_a_plan_is_read_from_its_nodes_level_with_the_obstacle(problem):
    scenario, ocp = problem
    circle, ellipse = scenario.obstacles  # circle: centre (10, -0.1), radius 1.5
    n = len(ocp.x_index)
    xs = np.linspace(6.0, 12.0, n)  # through the circle's x-extent (8.5, 11.5)
    assert plan_side(ocp, plan(ocp, xs, np.full(n, 1.0)), circle) == "above"
    assert plan_side(ocp, plan(ocp, xs, np.full(n, -2.0)), circle) == "below"
    mixed = np.where(xs < 10.0, 1.0, -2.0)
    assert plan_side(ocp, plan(ocp, xs, mixed), circle) == "mixed"
    short = np.linspace(0.0, 8.4, n)  # never level with the circle
    assert plan_side(ocp, plan(ocp, short, np.zeros(n)), circle) == "none"
    # level with the centre's height counts as above (y >= centre), a node on the edge of the
    # x-extent is not level
    edge = np.full(n, 8.5)
    assert plan_side(ocp, plan(ocp, xs, np.full(n, circle.y)), circle) == "above"
    assert plan_side(ocp, plan(ocp, edge, np.full(n, -2.0)), circle) == "none"
    assert plan_side(ocp, np.full(ocp.n_w, np.nan), circle) == "none"  # a failed solve's
    # the ellipse's x-extent is (10.2, 20.2): a plan up to x = 10 has it not yet in view
    assert not in_view(ocp, plan(ocp, np.linspace(6.0, 10.0, n), np.zeros(n)), ellipse)
    far = np.linspace(6.0, 12.0, n) + 5.0
    assert in_view(ocp, plan(ocp, far, np.zeros(n)), ellipse)
    assert not in_view(ocp, np.full(ocp.n_w, np.inf), ellipse)


def test_detection_and_commitment_steps():
    assert detection_step([False, False, True, False, True]) == 2
    assert detection_step([False, False]) is None
    # plans pass below, above, mixed, then above twice: the loop (above) commits at step 3
    sides = ["below", "above", "mixed", "above", "above"]
    assert commitment_step(sides, "above") == 3
    assert commitment_step(["none", "above", "none", "above"], "above") == 1  # none is no side
    assert commitment_step(["above", "below"], "below") == 1
    assert commitment_step(["above", "none"], "below") is None  # never on its final side
    assert commitment_step(sides, "none") is None


def test_decision_steps_of_a_loop_read_each_plan_and_skip_failed_solves(problem):
    scenario, ocp = problem
    n = len(ocp.x_index)
    near = plan(ocp, np.linspace(6.0, 10.0, n), np.full(n, -2.0))  # the circle only, below
    farther = plan(ocp, np.linspace(6.0, 17.0, n), np.full(n, -2.0))  # and the ellipse in view
    above = plan(ocp, np.linspace(6.0, 10.0, n), np.full(n, 1.0))
    plans = [above, None, near, farther, farther]
    got = decision_steps(ocp, plans, scenario.obstacles, 0, "below")
    assert got == {"commitment_step": 2, "detection_step": 3}
    # the side obstacle is the one to pass, the others the ones to detect: swapped roles
    swapped = decision_steps(ocp, plans, scenario.obstacles, 1, "below")
    assert swapped["detection_step"] == 0  # the circle is in view from the first plan

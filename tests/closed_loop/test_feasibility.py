"""Recursive feasibility measured exactly: Gurobi's feasibility problem of an OCP at a state."""

import numpy as np
import pytest
from conftest import make_problem

from mgmpc.closed_loop.certificate import candidate, certify_closed_loop, check
from mgmpc.closed_loop.feasibility import Feasibility, check_closed_loop
from mgmpc.closed_loop.loop import run_closed_loop
from mgmpc.mpc.guess import hold

pytest.importorskip("gurobipy")


def test_infeasible_for_a_state_whose_next_position_is_inside_the_circle():
    """At p_x = 8.4, v_x = 1 m/s on the circle's centre line, x_1's position (fixed by the state:
    p_x + 0.2 v_x = 8.6) lies inside the circle whatever the inputs: no point of the OCP exists."""
    *_, ocp = make_problem("controller=proposed")
    assert ((8.6 - 10.0) / 1.5) ** 2 < 1  # by hand: x_1 inside the circle
    answer, violation = Feasibility(ocp).at(np.array([8.4, 1.0, -0.1, 0.0]))
    assert answer == "infeasible" and np.isnan(violation)


def test_feasible_where_theorem_1s_candidate_is():
    *_, scenario, _, ocp = make_problem("controller=proposed")
    res = ocp.solve(scenario.x0, hold(ocp, scenario.x0))
    plan = ocp.unpack(res.w)
    x1 = scenario.plant.step(scenario.x0, plan.inputs[0][0], 0.2)
    assert check(ocp, candidate(ocp, plan, x1, 0.2), x1).feasible
    answer, violation = Feasibility(ocp).at(x1)
    assert answer == "feasible" and violation <= 1e-6  # Gurobi's FeasibilityTol


def test_a_feasible_answer_is_a_point_of_the_ocp_not_of_a_relaxation():
    """Moved 1 mm back from the infeasible case above, x_1 lies just outside the circle and the
    robot can brake (F_x = -3 N takes 1.2 m/s off per step): the OCP is feasible, and the point
    found satisfies the OCP's own constraints (no objective, nothing dropped)."""
    *_, ocp = make_problem("controller=proposed")
    assert ((8.499 - 10.0) / 1.5) ** 2 > 1  # by hand: x_1 outside the circle
    answer, violation = Feasibility(ocp).at(np.array([8.299, 1.0, -0.1, 0.0]))
    assert answer == "feasible" and violation <= 1e-6


def test_closed_loop_checks_the_steps_after_a_successful_solve_only():
    _, scenario, _, ocp = make_problem("controller=nush")
    cl = run_closed_loop(ocp, scenario, 4, 0.2)
    cl.records[1].result.success = False  # as if step 1's solve had failed
    certify_closed_loop(ocp, cl, 0.2)
    check_closed_loop(ocp, cl)
    assert [r.feasibility for r in cl.records] == [None, "feasible", None, "feasible"]
    assert [r.certificate is not None for r in cl.records] == [False, True, False, True]

"""Theorem 1 in the loop: the proof's candidate, its check, and safety between samples."""

import numpy as np
import pytest
from conftest import make_problem
from hypothesis import assume, given
from hypothesis import strategies as st

from mgmpc.certificate import candidate, certify_closed_loop, check
from mgmpc.config import ConfigError
from mgmpc.guess import hold
from mgmpc.loop import run_closed_loop
from mgmpc.metrics import penetration
from mgmpc.scenario import Obstacle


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


def test_penetration_between_samples():
    ob = Obstacle(1.0, 1.0, 0.0, 0.0)
    depth, inside = penetration(np.array([[-2.0, 0.5], [2.0, 0.5]]), [ob], 0.2, substeps=1000)
    assert depth == pytest.approx(0.5, abs=1e-3)
    assert inside == pytest.approx(0.2 * np.sqrt(3) / 4, abs=1e-3)  # chord of length sqrt(3)
    assert penetration(np.array([[-2.0, 1.5], [2.0, 1.5]]), [ob], 0.2) == (0.0, 0.0)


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

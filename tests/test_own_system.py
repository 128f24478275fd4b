"""Your own system: nonlinear models, function projections, moving obstacles, plant-model
mismatch, the vehicle scenario and the Python API (including the docs' example, verbatim)."""

from __future__ import annotations

import re

import casadi as ca
import numpy as np
import pytest
from conftest import ROOT, make_cfg, make_problem

import mgmpc
from mgmpc.config import ConfigError
from mgmpc.mpc.guess import hold
from mgmpc.mpc.horizon import build_horizon
from mgmpc.mpc.ocp import build_ocp
from mgmpc.pipeline import validate
from mgmpc.problem.models import DoubleIntegrator, NonlinearModel, SingleIntegrator
from mgmpc.problem.projection import LinearProjection, check_assumption3
from mgmpc.problem.scenario import Obstacle, Scenario, build_scenario

INF = float("inf")
PAPER_P = [[1, 0, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 0, 1, 0, 0]]


def unicycle_ode(x, u):
    return ca.vertcat(x[3] * ca.cos(x[2]), x[3] * ca.sin(x[2]), u[1], u[0])


def unicycle(**kw) -> NonlinearModel:
    return NonlinearModel(
        ode=unicycle_ode, state_names=["p_x", "p_y", "th", "v"], input_names=["a", "w"],
        position=[0, 1], Q=[1, 1, 0, 0], R=[0.1, 0.1], **kw,
    )  # fmt: skip


def test_rk4_step_against_a_hand_integration():
    m = unicycle(substeps=2)
    x, u, dt = np.array([1.0, -2.0, 0.3, 2.0]), np.array([0.5, -0.4]), 0.3

    def f(x):
        return np.array([x[3] * np.cos(x[2]), x[3] * np.sin(x[2]), u[1], u[0]])

    y, h = x.copy(), dt / 2
    for _ in range(2):
        k1 = f(y)
        k2 = f(y + h / 2 * k1)
        k3 = f(y + h / 2 * k2)
        k4 = f(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(m.step(x, u, dt), y, rtol=1e-14, atol=1e-14)
    euler = unicycle(integrator="euler")
    np.testing.assert_allclose(euler.step(x, u, dt), x + dt * f(x), rtol=1e-14)


def test_linear_model_through_the_nonlinear_path_gives_the_same_solution():
    _, paper, _, ocp = make_problem("controller=proposed")
    as_maps = {}
    for name, m in paper.models.items():
        as_maps[name] = NonlinearModel(
            discrete_map=lambda x, u, dt, Ac=m.Ac, Bc=m.Bc: x + dt * (ca.DM(Ac) @ x)
            + dt * (ca.DM(Bc) @ u),
            state_names=m.state_names, input_names=m.input_names, position=m.position,
            Q=m.Q, R=m.R, state_lower=m.state_lower, state_upper=m.state_upper,
            input_lower=m.input_lower, input_upper=m.input_upper, ci_lower=m.ci_lower,
            ci_upper=m.ci_upper,
        )  # fmt: skip
    other = Scenario.create(
        models=as_maps, plant="detailed", x0=paper.x0, x_ref=paper.x_ref,
        projections={("detailed", "coarse"): LinearProjection(PAPER_P)},
        obstacles=paper.obstacles,
    )  # fmt: skip
    cfg = make_cfg("controller=proposed").controller
    ocp2 = build_ocp(build_horizon(cfg, other), other, {"name": "ipopt", "options": {}})
    a = ocp.solve(paper.x0, hold(ocp, paper.x0))
    b = ocp2.solve(paper.x0, hold(ocp2, paper.x0))
    assert a.success and b.success
    assert b.objective == pytest.approx(a.objective, rel=1e-9)
    np.testing.assert_allclose(b.w, a.w, atol=1e-7)


def test_a_projection_violating_assumption3_is_refused():
    detailed = DoubleIntegrator(
        mass=0.5, state_names=["p_x", "v_x", "p_y", "v_y"], input_names=["F_x", "F_y"],
        position=[0, 2], Q=[1, 0, 5, 0], R=[0.1, 0.1], state_lower=[-INF, -3, -5, -3],
        state_upper=[INF, 3, 5, 3], ci_lower=[-INF, 0, -5, 0], ci_upper=[INF, 0, 5, 0],
        name="detailed",
    )  # fmt: skip
    coarse = SingleIntegrator(
        state_names=["p_x", "p_y"], input_names=["v_x", "v_y"], position=[0, 1], Q=[1, 5],
        R=[0.01, 0.01], state_lower=[-INF, -5], state_upper=[INF, 5], name="coarse",
    )  # fmt: skip
    check_assumption3(LinearProjection(PAPER_P).bind(detailed, coarse))  # the paper's holds
    doubled = [list(r) for r in PAPER_P]
    doubled[1][2] = 2.0  # z_y = 2 p_y leaves |z_y| <= 5 for |p_y| > 2.5
    with pytest.raises(ConfigError, match=r"Assumption 3 fails.*z\[1\] in \[-10.0, 10.0\]"):
        check_assumption3(LinearProjection(doubled).bind(detailed, coarse))


def test_moving_obstacle_is_where_the_node_time_puts_it():
    cfg = make_cfg(
        "controller=proposed", "scenario.obstacles.0.vx=0.5", "scenario.obstacles.1.vy=-0.2"
    )
    validate(cfg)
    scenario = build_scenario(cfg.scenario)
    ocp = build_ocp(build_horizon(cfg.controller, scenario), scenario, cfg.solver)
    h = ocp.horizon
    w = np.random.default_rng(3).normal(size=ocp.n_vars)
    t = 1.4  # the closed loop's time: node k is at t + t_k on the non-uniform grid
    g = np.asarray(ocp.constraints(w, ocp.parameter(np.zeros(4), t))).ravel()
    for k in (1, 10, 12, 13):  # detailed nodes 0.2 s apart, coarse 0.4 s
        m = h.segments[h.segment_of_node(k)].model
        px, py = w[ocp.x_index[k][m.position[0]]], w[ocp.x_index[k][m.position[1]]]
        when = t + h.times[k]
        for i, ob in enumerate(scenario.obstacles):
            cx, cy = ob.x + ob.vx * when, ob.y + ob.vy * when
            expected = ((px - cx) / ob.a) ** 2 + ((py - cy) / ob.b) ** 2
            assert g[ocp.g_labels.index(f"obstacle{i}[k={k}]")] == pytest.approx(
                expected, rel=1e-12
            )
    assert h.times[12] == pytest.approx(2.8)


def test_plant_model_mismatch_is_one_config_line():
    cfg = make_cfg("+scenario.plant_overrides.mass=0.6")
    validate(cfg)
    scenario = build_scenario(cfg.scenario)
    assert scenario.plant.mass == 0.6 and scenario.models["detailed"].mass == 0.5
    u = np.array([1.0, 0.0])
    assert scenario.plant.step(np.zeros(4), u, 0.2)[1] == pytest.approx(0.2 / 0.6)


def test_obstacle_metrics_follow_a_moving_obstacle():
    from mgmpc.closed_loop.metrics import min_clearance, side_passed

    ob = Obstacle(a=1.0, b=1.0, x=5.0, y=0.0, vx=1.0)  # at x = 5 + t
    times = np.arange(0, 6.0, 1.0)
    path = np.column_stack([2.0 * times, np.full_like(times, 1.5)])  # overtakes at t = 5
    assert side_passed(path, ob, times) == "above"
    assert side_passed(path, ob.at(0.0), times) == "above"  # the frozen one is passed at x = 5
    assert min_clearance(path, [ob], times) == pytest.approx(1.5**2)


def test_vehicle_scenario_builds_and_runs_a_few_steps():
    _, scenario, horizon, ocp = make_problem("scenario=vehicle", "controller=vehicle/proposed")
    assert type(scenario.plant).__name__ == "KinematicBicycle"
    assert not horizon.linear  # the bicycle-to-point projection is a function
    assert [o.moving for o in scenario.obstacles] == [True, True]
    cl = mgmpc.run_closed_loop(ocp, scenario, steps=4, dt=0.2)
    assert all(r.result.success for r in cl.records)
    assert (cl.X[:, 3] > 20).all()  # still at speed


def test_global_backend_refuses_the_nonlinear_vehicle_in_one_line():
    with pytest.raises(ConfigError, match="not quadratic") as err:
        make_problem("scenario=vehicle", "controller=vehicle/standard_short", "solver=global")
    assert "\n" not in str(err.value)


def test_the_docs_python_example_runs_verbatim(capsys):
    text = (ROOT / "docs" / "own-system.md").read_text()
    block = re.search(r"<!-- example:python -->\s*```python\n(.*?)```", text, re.S)
    assert block, "docs/own-system.md has no '<!-- example:python -->' block"
    code = block.group(1)
    assert len(code.strip().splitlines()) < 35
    namespace: dict = {}
    exec(compile(code, "docs/own-system.md", "exec"), namespace)
    assert re.search(
        r"V\* = \d+\.\d, side (above|below|none), \d+ failed solves", capsys.readouterr().out
    )
    steps = namespace["steps"]
    assert len(steps) == 50 and steps["success"].all()
    assert abs(steps["x_next_p_x"].iloc[-1] - 20.0) < 0.5  # it reached the target


def cart_ode(x, u):  # a cart: x = (p, v), p'' = a
    return ca.vertcat(x[1], u[0])


def cart(**kw) -> NonlinearModel:
    args = {
        "ode": cart_ode, "state_names": ["p", "v"], "input_names": ["a"], "position": [0, 1],
        "Q": [1, 1], "R": [1],
    }  # fmt: skip
    return NonlinearModel(**{**args, **kw})


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"integrator": "rk5"}, "integrator: unknown 'rk5', expected one of ('rk4', 'euler')"),
        ({"substeps": 0}, "substeps: must be an integer in [1, 1000], got 0"),
        ({"substeps": 1001}, "substeps: must be an integer in [1, 1000], got 1001"),
        ({"substeps": 2.0}, "substeps: must be an integer in [1, 1000], got 2.0"),
        ({"discrete_map": lambda x, u, dt: x}, "ode, discrete_map: give one, not both"),
        ({"ode": None}, "ode: required (an ode(x, u) callable, a discrete_map, or a subclass)"),
        ({"ode": lambda x: x}, "ode: cannot be evaluated on 2 states, 1 inputs (TypeError: "
         "<lambda>() takes 1 positional argument but 2 were given)"),
        ({"ode": None, "discrete_map": lambda x, u, dt: ca.vertcat(x, u)},
         "ode: returns shape (3, 1), expected (2, 1)"),
    ],
)  # fmt: skip
def test_nonlinear_model_refuses_a_bad_argument_naming_it(kw, message):
    with pytest.raises(ConfigError) as err:
        cart(**kw)
    assert str(err.value) == message


def test_a_failing_ode_is_named_by_the_first_line_of_its_error():
    with pytest.raises(ConfigError) as err:
        cart(ode=lambda x, u: ca.vertcat(x[5], u[0]))  # CasADi's error takes two lines
    assert re.fullmatch(
        r"ode: cannot be evaluated on 2 states, 1 inputs \(RuntimeError: \S*slice\.cpp:\d+: "
        r'Assertion "stop<=len" failed:\)',
        str(err.value),
    )


def test_many_substeps_and_euler_substeps():
    fine = cart(integrator="euler", substeps=1000)  # the largest number allowed (0.5 s to build)
    assert (fine.integrator, fine.substeps) == ("euler", 1000)
    euler = cart(integrator="euler", substeps=2)  # two Euler steps of h = 0.5
    np.testing.assert_allclose(
        euler.step(np.array([0.0, 1.0]), np.array([2.0]), 1.0), [0.5 + 0.5 * 2.0, 3.0]
    )


def test_nonlinear_model_keeps_still_within_its_input_bounds():
    m = unicycle(input_lower=[0.5, -1.0], input_upper=[1.0, -0.2])  # zero is outside both
    np.testing.assert_array_equal(m.ci_input(np.zeros(4), 0.1), [0.5, -0.2])
    x = np.array([1.0, 2.0, 0.3, 4.0])
    np.testing.assert_array_equal(m.at_rest(x), x)  # no velocity state known: unchanged
    np.testing.assert_array_equal(m.state_on_path(x, [5.0, 6.0], [1.0, 1.0]), [5, 6, 0.3, 4])

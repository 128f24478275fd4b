import itertools
import threading
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import make_problem, solve_result

from mgmpc.closed_loop.certificate import certify_closed_loop, check
from mgmpc.closed_loop.loop import Interrupted, _best, run_closed_loop
from mgmpc.closed_loop.metrics import side_passed, stage_costs
from mgmpc.closed_loop.summary import summarize
from mgmpc.mpc.guess import hold, homotopy, initial_guesses, shifted
from mgmpc.report.sweep.tables import flags

GOLDEN = Path(__file__).parent / "golden"


def closed_loop(row, steps, *overrides, guess="shifted"):
    _cfg, scenario, horizon, ocp = make_problem(f"controller={row}", *overrides)
    return scenario, horizon, run_closed_loop(ocp, scenario, steps, 0.2, guess=guess)


@pytest.mark.parametrize("row", ["proposed", "gran", "nush"])
def test_short_closed_loop_is_safe_and_within_bounds(row):
    scenario, _, cl = closed_loop(row, 25)
    # a solve that fails (proposed's at step 24 stops "infeasible" on some CPUs, on an OCP that
    # Theorem 1's candidate shows feasible) is bridged: the loop stays safe all the same
    failed = [r for r in cl.records if not r.result.success]
    assert all(r.fallback != "none" for r in failed)
    plant = scenario.plant
    assert np.all(cl.X >= plant.state_lower - 1e-7) and np.all(cl.X <= plant.state_upper + 1e-7)
    assert np.all(cl.U >= plant.input_lower - 1e-7) and np.all(cl.U <= plant.input_upper + 1e-7)
    for ob in scenario.obstacles:
        assert np.all(ob.level(cl.X[:, 0], cl.X[:, 2]) >= 1 - 1e-6)
    # the robot made progress past the circle's leading edge
    assert cl.X[-1, 0] > 8.0


def test_applies_first_input_for_one_plant_step_with_a_longer_prediction_step():
    scenario, _, cl = closed_loop("standard_n8_dt04", 2)
    rec = cl.records[0]
    np.testing.assert_allclose(rec.u, rec.plan.inputs[0][0])
    np.testing.assert_allclose(cl.X[1], scenario.plant.step(cl.X[0], rec.u, 0.2))
    assert not np.allclose(cl.X[1], rec.plan.states[0][1])  # the prediction moved 0.4 s


def test_records_predictions_of_every_segment():
    _, _, cl = closed_loop("proposed", 2)
    plan = cl.records[0].plan
    assert [len(x) for x in plan.states] == [11, 4]
    np.testing.assert_allclose(plan.times[1], [2.0, 2.4, 2.8, 3.2])
    np.testing.assert_allclose(plan.states[0][-1][[1, 3]], 0.0, atol=1e-7)  # X_CI at k_s


def golden(row: str, scenario, cl, update: bool) -> pd.DataFrame:
    """The golden closed loop of ``row`` (states, applied inputs, whether each solve succeeded
    and its objective); rewritten from ``cl`` with ``--update-golden``."""
    plant = scenario.plant
    cols = [f"x_{n}" for n in plant.state_names] + [f"u_{n}" for n in plant.input_names]
    path = GOLDEN / f"{row}.csv"
    if update:
        frame = pd.DataFrame(np.hstack([cl.X[:-1], cl.U]), columns=cols).assign(
            success=[int(r.result.success) for r in cl.records],
            objective=[r.result.objective for r in cl.records],
        )
        frame.to_csv(path, index=False, float_format="%.10g")
    frame = pd.read_csv(path)
    assert list(frame.columns) == [*cols, "success", "objective"]
    return frame


GOLDEN_ROWS = ["standard_n10", "proposed", "gran", "nush"]


@pytest.mark.parametrize("row", GOLDEN_ROWS)
def test_golden_trajectory(row, update_golden):
    """do-mpc style regression: the whole 50-step closed loop of a Table I row. The multi-model
    rows pin the projection, the dt-scaled weights and the coarse model.

    Compared is what the science fixes, not one solver's path: every step up to the first failed
    solve (of either loop) to 1e-4, each being the OCP's optimum from the same state; then the
    side passed, V* (0.1 %) and the last state (1 cm). A failed solve is IPOPT's, not the OCP's
    (proposed's at step 24 stops "infeasible" here on an OCP that Theorem 1's candidate shows
    feasible, and may succeed on another CPU); after it the loop applies the last plan's input,
    and its path differs by centimetres, not in what the report concludes. The steps after a
    failure are compared by :func:`test_golden_optima_along_the_golden_states`."""
    scenario, _, cl = closed_loop(row, 50)
    plant = scenario.plant
    frame = golden(row, scenario, cl, update_golden)
    ref = frame.drop(columns=["success", "objective"]).to_numpy()
    ok = np.array([r.result.success for r in cl.records]) & frame["success"].astype(bool).to_numpy()
    first = len(ok) if ok.all() else int(np.argmin(ok))
    np.testing.assert_allclose(np.hstack([cl.X[:-1], cl.U])[:first], ref[:first], atol=1e-4, rtol=0)
    ref_u = ref[:, plant.nx :]
    ref_x = np.vstack([ref[:, : plant.nx], plant.step(ref[-1, : plant.nx], ref_u[-1], 0.2)])
    costs = [stage_costs(X, U, plant, scenario.x_ref, scenario.u_ref)[0].sum()
             for X, U in ((cl.X, cl.U), (ref_x, ref_u))]  # fmt: skip
    assert costs[0] == pytest.approx(costs[1], rel=1e-3)
    circle = scenario.obstacles[scenario.side_obstacle]
    sides = [side_passed(X[:, list(plant.position)], circle) for X in (cl.X, ref_x)]
    assert sides[0] == sides[1] != "none" or row == "standard_n10"
    np.testing.assert_allclose(cl.X[-1], ref_x[-1], atol=1e-2)


@pytest.mark.parametrize("row", GOLDEN_ROWS)
def test_golden_optima_along_the_golden_states(row):
    """The MPC law itself: at every state of the golden loop, the OCP solved from the loop's own
    (shifted) guess has the golden solve's optimal value (to 0.01 %: with guesses that differ at
    rounding level, IPOPT's tolerances leave a few 1e-6 of it) and nearly its input (0.01 N:
    where the optimum is flat in a direction, near the target, the problem does not fix the
    input), wherever both solves succeed. The states are the golden ones, so a solve that fails
    on one machine and not on another changes nothing after it, and every step counts, also
    those after proposed's fragile step 24. A 10 % change of a weight or of the projection
    fails it."""
    _cfg, scenario, _h, ocp = make_problem(f"controller={row}")
    plant = scenario.plant
    frame = pd.read_csv(GOLDEN / f"{row}.csv")
    states = frame.iloc[:, : plant.nx].to_numpy()
    inputs = frame.iloc[:, plant.nx : plant.nx + plant.nu].to_numpy()
    previous, last_ok, compared = None, 0, 0
    for t, x in enumerate(states):
        tau = (t - last_ok) * 0.2
        starts = initial_guesses("shifted", ocp, scenario, x, previous, tau, t=t * 0.2)
        res = _best([ocp.solve(x, w0, t * 0.2) for w0 in starts])
        if res.success and frame["success"][t]:
            assert res.objective == pytest.approx(frame["objective"][t], rel=1e-4), t
            np.testing.assert_allclose(res.w[ocp.u_index[0]], inputs[t], atol=1e-2, err_msg=t)
            compared += 1
        if res.success:
            previous, last_ok = res.w, t
    assert compared >= 48


def test_same_config_twice_is_identical():
    _, _, a = closed_loop("proposed", 15)
    _, _, b = closed_loop("proposed", 15)
    np.testing.assert_array_equal(a.X, b.X)
    np.testing.assert_array_equal(a.U, b.U)


def test_failed_solves_are_recorded_and_the_loop_goes_on():
    _scenario, _, cl = closed_loop("proposed", 12, "solver.options.max_iter=1")
    res = [r.result for r in cl.records]
    assert len(cl.records) == 12
    assert not any(r.success for r in res)
    assert {r.status for r in res} == {"Maximum_Iterations_Exceeded"}
    assert {r.fallback for r in cl.records} == {"brake"}  # no successful plan to fall back on
    assert np.all(np.isfinite(cl.X))


def test_fallback_uses_last_successful_plan():
    _cfg, scenario, _horizon, ocp = make_problem("controller=proposed")
    real = ocp.solve
    calls = {"n": 0}

    def flaky(x, w0, t=0.0):  # the 3rd and 4th solves fail (injected fault)
        calls["n"] += 1
        res = real(x, w0, t)
        if calls["n"] in (3, 4):
            res.success, res.status = False, "injected_fault"
        return res

    ocp.solve = flaky
    cl = run_closed_loop(ocp, scenario, 6, 0.2)
    fb = [r.fallback for r in cl.records]
    assert fb == ["none", "none", "previous_plan", "previous_plan", "none", "none"]
    plan = cl.records[1].plan
    np.testing.assert_allclose(cl.records[2].u, plan.inputs[0][1])
    np.testing.assert_allclose(cl.records[3].u, plan.inputs[0][2])
    # step 2 follows a success, so Theorem 1's candidate is checked there (feasible: a solver
    # failure on a feasible OCP); step 3 follows a failure, so it is not
    certify_closed_loop(ocp, cl, 0.2)
    s = summarize(cl, scenario, _horizon, 0.2)
    assert (s["failures"], s["failed_steps"], s["failures_feasible"]) == (2, [2, 3], 1)
    run = pd.Series(s)
    assert flags(run).startswith(
        "2 failed solves (2 fallbacks) at step 2, 3, 1 of them on an OCP that Theorem 1's "
        "candidate shows feasible; target missed"  # 6 steps only
    )


def test_jitter_perturbs_every_guess_reproducibly():
    _cfg, scenario, _horizon, ocp = make_problem("controller=standard_n10")
    seen = []
    real = ocp.solve

    def recording(x, w0, t=0.0):
        seen.append(np.array(w0))
        return real(x, w0, t)

    ocp.solve = recording
    for seed in (0, 0, 1):
        run_closed_loop(ocp, scenario, 3, 0.2, jitter=1e-3, jitter_seed=seed)
    run_closed_loop(ocp, scenario, 3, 0.2)
    a, b, c, plain = (seen[i : i + 3] for i in range(0, 12, 3))
    assert all(np.array_equal(u, v) for u, v in zip(a, b, strict=True))  # same seed, same noise
    # x0 is the origin: the first (hold) guess is all zeros, and noise times zero stays zero
    assert not a[0].any() and not np.array_equal(a[1], c[1])
    nz = plain[1] != 0
    rel = np.abs(a[1] - plain[1])[nz] / np.abs(plain[1][nz])
    assert np.all(a[1][~nz] == 0) and 1e-5 < np.median(rel) < 3e-3


def result(objective, success, solve_time=0.0, t_wall=0.0, iterations=0, w=None):
    w = np.full(3, objective) if w is None else w
    return solve_result(w, objective, success, solve_time, t_wall, iterations)


def test_best_start_is_the_successful_one_of_least_objective_with_effort_summed():
    results = [
        result(1.0, False, 0.001, 0.0005, 3),  # lowest objective, but failed
        result(7.0, True, 0.002, 0.0010, 5),
        result(4.0, True, 0.004, 0.0030, 11),
        result(9.0, True, 0.008, 0.0040, 2),
    ]
    best = _best(results)
    assert best.objective == 4.0 and best.success
    np.testing.assert_array_equal(best.w, results[2].w)
    assert best.solve_time == pytest.approx(0.015, abs=1e-15)
    assert best.t_wall_total == pytest.approx(0.0085, abs=1e-15)
    assert best.iterations == 21
    assert results[2].solve_time == 0.004  # the inputs are left as they were
    # none successful: the first, effort still summed; a single start is returned as it is
    failed = _best([result(5.0, False, 0.001, 0.0, 2), result(3.0, False, 0.002)])
    assert (failed.objective, failed.success, failed.iterations) == (5.0, False, 2)
    assert failed.solve_time == pytest.approx(0.003)
    only = result(2.0, True, 0.001, 0.0005, 4)
    assert _best([only]) is only


def test_best_start_sums_the_function_evaluations_and_keeps_its_other_solver_info():
    def start(objective, func_count, name):
        return solve_result(np.zeros(3), objective, info={"func_count": func_count, "name": name})

    best = _best([start(3.0, 10, "a"), start(2.0, 7, "b"), start(5.0, 1, "c")])
    assert best.info == {"func_count": 18, "name": "b"}
    # a backend that does not count evaluations: nothing is added
    plain = _best([solve_result(np.zeros(3), 1.0, info={"name": "a"})] * 2)
    assert plain.info == {"name": "a"}


def test_multistart_loop_applies_the_best_start_and_sums_its_effort():
    _cfg, scenario, _h, ocp = make_problem("controller=gran")
    seen = []
    real = ocp.solve

    def recording(x, w0, t=0.0):
        seen.append(real(x, w0, t))
        return seen[-1]

    ocp.solve = recording
    cl = run_closed_loop(ocp, scenario, 2, 0.2, guess="multistart")
    assert [r.n_starts for r in cl.records] == [4, 5]  # 2 x 2 homotopy classes (+ the shifted)
    above_both = homotopy(ocp, scenario, scenario.x0, (1.0, 1.0), 2.0)  # at 2 m/s, the default
    np.testing.assert_allclose(seen[0].w, real(scenario.x0, above_both).w)
    first, starts = cl.records[0].result, seen[:4]
    best = min((r for r in starts if r.success), key=lambda r: r.objective)
    assert first.objective == best.objective
    np.testing.assert_array_equal(cl.records[0].u, best.w[ocp.u_index[0]])
    assert first.iterations == sum(r.iterations for r in starts)
    assert first.solve_time == pytest.approx(sum(r.solve_time for r in starts))
    assert first.t_wall_total == pytest.approx(sum(r.t_wall_total for r in starts))


def test_default_guesses_are_the_plain_hold_then_the_shifted_plan():
    """No jitter, ``hold`` of the whole state first (velocities kept), then the last solution
    shifted by one plant step."""
    _cfg, scenario, _h, ocp = make_problem("controller=proposed", "scenario.x0=[0,1.0,0,0.2]")
    seen, real = [], ocp.solve

    def recording(x, w0, t=0.0):
        seen.append(np.array(w0))
        return real(x, w0, t)

    ocp.solve = recording
    cl = run_closed_loop(ocp, scenario, 3, 0.2)
    np.testing.assert_array_equal(seen[0], hold(ocp, scenario.x0))
    for k in (1, 2):
        expected = shifted(ocp, cl.records[k - 1].result.w, cl.records[k].x, 0.2)
        np.testing.assert_array_equal(seen[k], expected)
    # jitter without a seed is seed 0
    seen.clear()
    run_closed_loop(ocp, scenario, 1, 0.2, jitter=1e-3)
    run_closed_loop(ocp, scenario, 1, 0.2, jitter=1e-3, jitter_seed=0)
    np.testing.assert_array_equal(seen[0], seen[1])
    assert not np.array_equal(seen[0], hold(ocp, scenario.x0))


def test_brake_fallback_stops_a_moving_robot():
    _cfg, scenario, _h, ocp = make_problem(
        "controller=proposed", "solver.options.max_iter=1", "scenario.x0=[0.0,1.0,0.0,-0.1]"
    )
    cl = run_closed_loop(ocp, scenario, 2, 0.2)
    assert [r.fallback for r in cl.records] == ["brake", "brake"]
    np.testing.assert_allclose(cl.U[0], [-2.5, 0.25])  # F = -m v / dt: at rest after one step
    np.testing.assert_allclose(cl.X[1], [0.2, 0.0, -0.02, 0.0], atol=1e-12)
    np.testing.assert_allclose(cl.U[1], 0.0, atol=1e-12)


def test_solver_output_fallback_clips_the_failed_first_input():
    _cfg, scenario, _h, ocp = make_problem("controller=standard_n10")

    first = [np.nan, 5.0]

    def failing(x, w0, t=0.0):
        w = np.zeros(ocp.n_vars)
        w[ocp.u_index[0]] = first
        return result(0.0, False, w=w)

    ocp.solve = failing
    cl = run_closed_loop(ocp, scenario, 1, 0.2, fallback="solver_output")
    assert cl.records[0].fallback == "solver_output"
    np.testing.assert_array_equal(cl.U[0], [0.0, 0.5])  # NaN -> 0, 5 -> the bound 0.5
    first[:] = [-5.0, -np.inf]
    cl = run_closed_loop(ocp, scenario, 1, 0.2, fallback="solver_output")
    np.testing.assert_array_equal(cl.U[0], [-3.0, -0.5])  # the lower bounds


def test_previous_plan_is_used_while_its_first_segment_lasts_then_brake():
    _cfg, scenario, _horizon, ocp = make_problem("controller=proposed")
    real, calls = ocp.solve, {"n": 0}

    def fails_after_two(x, w0, t=0.0):
        calls["n"] += 1
        res = real(x, w0, t)
        if calls["n"] > 2:
            res.success = False
        return res

    ocp.solve = fails_after_two
    steps = []
    cl = run_closed_loop(ocp, scenario, 14, 0.2, on_step=steps.append)
    assert steps == cl.records and [r.step for r in steps] == list(range(14))
    # the plan of step 1 covers 2 s (its first segment): steps 2 .. 10 are 0.2 .. 1.8 s into it
    assert [r.fallback for r in cl.records] == ["none"] * 2 + ["previous_plan"] * 9 + ["brake"] * 3
    plan = cl.records[1].plan
    for r in cl.records[2:11]:
        np.testing.assert_allclose(r.u, plan.inputs[0][r.step - 1])
    for r in cl.records[11:]:
        np.testing.assert_allclose(r.u, scenario.plant.ci_input(r.x, 0.2))
    for a, b in itertools.pairwise(cl.records):
        np.testing.assert_array_equal(a.x_next, b.x)
        assert b.t == pytest.approx(0.2 * b.step)
    np.testing.assert_array_equal(cl.X[1:], [r.x_next for r in cl.records])


def test_stop_flag_interrupts_with_the_steps_done():
    _cfg, scenario, _h, ocp = make_problem("controller=standard_n10")
    stop = threading.Event()

    def stop_at_third(rec):
        if rec.step == 2:
            stop.set()

    with pytest.raises(Interrupted) as info:
        run_closed_loop(ocp, scenario, 10, 0.2, on_step=stop_at_third, stop=stop.is_set)
    partial = info.value.partial
    assert len(partial.records) == 3 and partial.X.shape == (4, 4) and partial.U.shape == (3, 2)
    assert str(info.value) == "interrupted after 3 steps"


def recording_solves(ocp):
    """Replace ``ocp.solve`` by one that records (x, w0, t) of every call."""
    seen, real = [], ocp.solve

    def recording(x, w0, t=0.0):
        seen.append((np.array(x), np.array(w0), t))
        return real(x, w0, t)

    ocp.solve = recording
    return seen


MOVING = ("controller=standard_n10", "scenario.obstacles.0.vx=-1.0")


def test_a_moving_obstacle_is_avoided_where_it_is_at_each_solve():
    """Every solve is posed at the loop's time: its solution keeps clear of the obstacle where it
    is then (posed at t = 0, steps 3 .. 9 cut into it by up to 0.68)."""
    _cfg, scenario, _h, ocp = make_problem(*MOVING)
    seen = recording_solves(ocp)
    cl = run_closed_loop(ocp, scenario, 10, 0.2)
    assert [t for *_, t in seen] == pytest.approx([0.2 * k for k in range(10)])
    for r in cl.records:
        assert r.result.success
        assert check(ocp, r.result.w, r.x, t=r.t).violation < 1e-6


def test_multistart_guesses_follow_the_moving_obstacle_and_first_guess_multistart():
    _cfg, scenario, _h, ocp = make_problem(*MOVING)
    seen = recording_solves(ocp)
    cl = run_closed_loop(ocp, scenario, 2, 0.2, guess="shifted", first_guess="multistart")
    assert [r.n_starts for r in cl.records] == [4, 1]  # four homotopy classes, then shifted
    # from x = 5 m the guesses reach the circle within 2 s
    _cfg, scenario, _h, ocp = make_problem(*MOVING, "scenario.x0=[5.0,0,0,0]")
    seen = recording_solves(ocp)
    cl = run_closed_loop(ocp, scenario, 2, 0.2, guess="multistart", guess_speed=1.5)
    x1, t1 = cl.records[1].x, 0.2
    for (_, w0, _), sides in zip(seen[4:8], itertools.product((1.0, -1.0), repeat=2), strict=True):
        np.testing.assert_array_equal(w0, homotopy(ocp, scenario, x1, sides, 1.5, t1))
    assert not np.array_equal(seen[4][1], homotopy(ocp, scenario, x1, (1.0, 1.0), 1.5, 0.0))
    assert cl.records[1].n_starts == 5  # and the shifted previous solution


def test_hold_rest_holds_the_position_at_rest():
    _cfg, scenario, _h, ocp = make_problem("controller=proposed", "scenario.x0=[0,1.0,0,0.2]")
    seen = recording_solves(ocp)
    run_closed_loop(ocp, scenario, 1, 0.2, hold_mode="rest")
    np.testing.assert_array_equal(seen[0][1], hold(ocp, scenario.x0, "rest"))
    assert not np.array_equal(seen[0][1], hold(ocp, scenario.x0))


def test_jitter_multiplies_each_entry_by_one_plus_jitter_times_a_normal_draw():
    _cfg, scenario, _h, ocp = make_problem("controller=proposed", "scenario.x0=[0,1.0,0,0.2]")
    seen = recording_solves(ocp)
    cl = run_closed_loop(ocp, scenario, 2, 0.2, jitter=0.05, jitter_seed=7)
    rng = np.random.default_rng(7)
    plain = [
        hold(ocp, scenario.x0),
        shifted(ocp, cl.records[0].result.w, cl.records[1].x, 0.2),
    ]
    for (_, w0, _), w in zip(seen, plain, strict=True):
        np.testing.assert_allclose(w0, w * (1.0 + 0.05 * rng.standard_normal(w.shape)), rtol=1e-15)


def test_plan_is_used_up_exactly_at_the_end_of_its_first_segment():
    """Plant step 0.25 s = the first segment's: 10 failures after the first solve are 0.25 ..
    2.5 s into its plan, and at 2.5 s, its end, the loop brakes."""
    _cfg, scenario, _h, ocp = make_problem(
        "controller=standard_n10", "controller.segments.0.dt=0.25"
    )
    real = ocp.solve

    def fails_after_one(x, w0, t=0.0):
        res = real(x, w0, t)
        res.success = t == 0.0
        return res

    ocp.solve = fails_after_one
    cl = run_closed_loop(ocp, scenario, 11, 0.25)
    assert ocp.horizon.times[10] == 2.5 == 10 * 0.25
    assert [r.fallback for r in cl.records] == ["none"] + ["previous_plan"] * 9 + ["brake"]


@pytest.mark.parametrize(
    "kw, line",
    [
        ({"steps": 0}, "closed_loop.steps: must be >= 1 and <= 10000, got 0"),
        ({"steps": -3}, "closed_loop.steps: must be >= 1 and <= 10000, got -3"),
        ({"steps": 2.5}, "closed_loop.steps: must be an integer, got 2.5"),
        ({"dt": 1e308}, "closed_loop.dt: must be finite and >= 1e-06 and <= 10000, got 1e+308"),
        ({"guess": "psychic"}, "guess.strategy: unknown 'psychic', expected one of"),
        ({"jitter": 3.0}, "guess.jitter: must be finite and >= 0 and <= 0.5, got 3.0"),
    ],
    ids=["steps-zero", "steps-negative", "steps-float", "dt-huge", "guess", "jitter"],
)
def test_the_loop_refuses_what_a_config_could_not_say_before_any_solve(kw, line):
    """The same check and line as the config's (mgmpc.checks.check_loop): no solve is made."""
    from mgmpc.config import ConfigError

    _cfg, scenario, _horizon, ocp = make_problem("controller=standard_n10")
    calls = []
    ocp.solve = lambda *a, **k: calls.append(a)
    args = {"steps": 3, "dt": 0.2, **kw}
    with pytest.raises(ConfigError) as err:
        run_closed_loop(ocp, scenario, **args)
    assert str(err.value).startswith(line) and "\n" not in str(err.value) and not calls

"""The figures of a run's record: every summary figure on a small hand-made closed loop, the steps
and predictions frames, the console line and the provenance (writing and verifying records:
test_records.py)."""

from __future__ import annotations

import dataclasses
import datetime
import os
import platform
import re
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import IN_GIT, ROOT, make_problem, solve_result

from mgmpc.closed_loop.certificate import Certificate
from mgmpc.closed_loop.loop import ClosedLoop, StepRecord, run_closed_loop
from mgmpc.closed_loop.summary import predictions_frame, steps_frame, summarize
from mgmpc.store.records import provenance, summary_line


@pytest.fixture(scope="module")
def problem():
    return make_problem("controller=standard_n10")


def hand_loop(ocp, positions, results, certificates=None):
    """A closed loop of plant states at ``positions`` (velocities 1 m/s in x), inputs (0.5, -0.2),
    with the given (success, objective, solve_time, t_wall, iterations) per step."""
    X = np.array([[px, 1.0, py, 0.0] for px, py in positions])
    U = np.tile([0.5, -0.2], (len(X) - 1, 1))
    zeros = np.zeros(ocp.n_vars)
    records = []
    for t, (ok, obj, solve, wall, iters) in enumerate(results):
        res = solve_result(zeros, obj, ok, solve, wall, iters, status="s", return_code="r")
        cert = None if certificates is None else certificates[t]
        fb = "none" if ok else "brake"
        records.append(StepRecord(t, 0.2 * t, X[t], U[t], X[t + 1], res, 1, fb, ocp, cert))
    return ClosedLoop(records, X, U)


# (8, -0.7) -> (12, -0.7) crosses the circle (centre (10, -0.1), radius 1.5) 0.6 m below its
# centre; the last sample, 0.5 m from the target, is the one nearest the ellipse (centre
# (15.2, 1.3), semi-axes 5 and 1.4)
PATH = [(0.0, 0.0), (8.0, -0.7), (12.0, -0.7), (19.5, 0.0)]
RESULTS = [
    (True, 100.0, 0.001, 0.0008, 10),
    (False, 50.0, 0.003, 0.0020, 30),
    (True, 80.0, 0.002, 0.0010, 20),
]
CERTS = [
    None,
    Certificate(True, 0.0, "", 70.0),  # feasible, yet the solve failed
    Certificate(False, 0.25, "bound x_10[1]", 60.0),  # after a failed solve: not counted below
]


def test_every_summary_figure_against_a_hand_computation(problem):
    _, scenario, horizon, ocp = problem
    cl = hand_loop(ocp, PATH, RESULTS, CERTS)
    s = summarize(cl, scenario, horizon, 0.2)
    ref = np.array([20.0, 1.0, 0.0, 0.0])  # x_ref; v_x = 1 adds (1 - 0)^2 Q_vx = 0
    e = [np.array([px, 1.0, py, 0.0]) - [20, 0, 0, 0] for px, py in PATH]
    Q, u_cost = np.array([1.0, 0.0, 5.0, 0.0]), 0.1 * (0.25 + 0.04)
    assert ref[1] * Q[1] == 0.0
    assert s["cost"] == pytest.approx(sum(e[k] @ (Q * e[k]) + u_cost for k in (1, 2, 3)))
    assert s["cost_alt"] == pytest.approx(sum(e[k] @ (Q * e[k]) + u_cost for k in (0, 1, 2)))
    assert s["cost"] == pytest.approx((144 + 2.45) + (64 + 2.45) + 0.25 + 3 * 0.029)
    # solve times 1, 3, 2 ms; the solver's own 0.8, 2, 1 ms
    assert (s["solve_ms_mean"], s["solve_ms_median"], s["solve_ms_max"]) == pytest.approx(
        (2.0, 2.0, 3.0)
    )
    assert s["solve_ms_p95"] == pytest.approx(2.9)  # linear between 2 and 3 at 95 %
    assert (s["solver_ms_mean"], s["solver_ms_median"]) == pytest.approx((3.8 / 3, 1.0))
    assert (s["iters_mean"], s["iters_max"]) == (20.0, 30)
    assert (s["failures"], s["failed_steps"], s["fallbacks"]) == (1, [1], 1)
    assert s["failures_feasible"] == 1  # step 1: failed although its candidate was feasible
    # safety: clearance at the samples, depth and time inside between them (see test_loop)
    assert s["min_clearance"] == pytest.approx((4.3 / 5) ** 2 + (1.3 / 1.4) ** 2)  # (19.5, 0)
    assert s["min_clearance"] < (4 + 0.36) / 2.25  # the circle's, at (8, -0.7)
    assert s["max_penetration_m"] == pytest.approx(0.9, abs=1e-12)
    assert s["time_inside_s"] == pytest.approx(0.13, abs=1e-12)
    assert s["side"] == "below"
    assert s["final_distance"] == pytest.approx(0.5) and s["reached"] is True  # 0.5 <= 0.5 m
    assert (s["certificate_held"], s["certificate_checked"]) == (1, 2)
    assert s["certificate_max_violation"] == 0.25
    assert s["candidate_below_optimum"] == 0  # step 2's candidate is infeasible
    assert s["n_steps"] == 3
    assert {k: s[k] for k in ("k_s", "dt1", "n_long", "dt2", "long_model")} == {
        "k_s": 10, "dt1": 0.2, "n_long": 0, "dt2": None, "long_model": None,
    }  # fmt: skip
    assert s["covered_s"] == pytest.approx(2.0)


def test_summary_counts_a_candidate_that_beats_the_optimum_and_a_missed_target(problem):
    _, scenario, horizon, ocp = problem
    path = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]
    results = [(True, 100.0, 0.001, 0.001, 1), (True, 100.0, 0.001, 0.001, 1)]
    below = Certificate(True, 0.0, "", 100.0 - 2e-4)  # by more than 1e-6 relative: counted
    cl = hand_loop(ocp, path, results, [None, below])
    s = summarize(cl, scenario, horizon, 0.2)
    assert s["candidate_below_optimum"] == 1 and s["certificate_held"] == 1
    barely = Certificate(True, 0.0, "", 100.0 - 5e-5)  # within 1e-6 x 100: not counted
    cl = hand_loop(ocp, path, results, [None, barely])
    assert summarize(cl, scenario, horizon, 0.2)["candidate_below_optimum"] == 0
    assert s["final_distance"] == 18.0 and s["reached"] is False
    assert s["side"] == "none" and s["max_penetration_m"] == 0.0 and s["time_inside_s"] == 0.0
    assert s["min_clearance"] == pytest.approx((13.2 / 5) ** 2 + (1.3 / 1.4) ** 2)  # (2, 0)
    assert s["certificate_max_violation"] == 0.0 and s["failures_feasible"] == 0


def test_steps_frame_has_one_row_per_step(problem):
    _, scenario, _, ocp = problem
    cl = hand_loop(ocp, PATH, RESULTS, CERTS)
    df = steps_frame(cl, scenario)
    assert len(df) == 3 and list(df["step"]) == [0, 1, 2]
    np.testing.assert_allclose(df["t"], [0.0, 0.2, 0.4])
    np.testing.assert_array_equal(df[["x_p_x", "x_p_y"]], [p for p in PATH[:3]])
    np.testing.assert_array_equal(df[["x_next_p_x", "x_next_p_y"]], [p for p in PATH[1:]])
    np.testing.assert_array_equal(df[["u_F_x", "u_F_y"]], [[0.5, -0.2]] * 3)
    assert list(df["success"]) == [True, False, True] and list(df["iterations"]) == [10, 30, 20]
    assert list(df["objective"]) == [100.0, 50.0, 80.0]
    np.testing.assert_allclose(df["solve_time_s"], [0.001, 0.003, 0.002])
    np.testing.assert_allclose(df["t_wall_total_s"], [0.0008, 0.002, 0.001])
    assert list(df["fallback"]) == ["none", "brake", "none"]
    assert list(df["status"]) == ["s"] * 3 and list(df["return_code"]) == ["r"] * 3
    assert df["candidate_feasible"].tolist() == [None, True, False]
    assert df["candidate_worst"].isna().tolist() == [True, False, False]
    assert df["candidate_worst"].tolist()[1:] == ["", "bound x_10[1]"]
    np.testing.assert_array_equal(df["candidate_violation"], [np.nan, 0.0, 0.25])
    np.testing.assert_array_equal(df["candidate_cost"], [np.nan, 70.0, 60.0])
    # the printed stage cost l_s(x_{t+1}, u_t) and the alternative l_s(x_t, u_t)
    assert df["stage_cost"].iloc[0] == pytest.approx(144 + 2.45 + 0.029)
    assert df["stage_cost_alt"].iloc[0] == pytest.approx(400 + 0.029)
    zeros_cost = ocp.segment_costs(np.zeros(ocp.n_vars), cl.X[1])
    np.testing.assert_allclose(df["objective_segment_0"].iloc[1], zeros_cost[0])
    assert df["max_violation"].tolist() == [0.0] * 3


def test_predictions_frame_holds_every_node_of_every_segment():
    _, scenario, horizon, ocp = make_problem("controller=proposed")
    cl = run_closed_loop(ocp, scenario, 2, 0.2)
    df = predictions_frame(cl, horizon)
    assert len(df) == 2 * (11 + 4)
    one = df[(df.step == 1) & (df.segment == 1)]
    plan = cl.records[1].plan
    assert list(one["node"]) == [0, 1, 2, 3] and set(one["model"]) == {"coarse"}
    np.testing.assert_allclose(one["t"], 0.2 + np.array([2.0, 2.4, 2.8, 3.2]))
    np.testing.assert_allclose(one[["p_x", "p_y"]], plan.states[1])
    np.testing.assert_allclose(np.stack(one["state"]), plan.states[1])
    np.testing.assert_allclose(np.stack(one["input"].iloc[:3]), plan.inputs[1])
    assert np.isnan(one["input"].iloc[3]).all()  # no input at a segment's last node
    first = df[(df.step == 0) & (df.segment == 0)]
    np.testing.assert_allclose(first[["p_x", "p_y"]], cl.records[0].plan.states[0][:, [0, 2]])


def test_summary_line_and_provenance():
    s = {"controller": "gran", "guess": "hold", "cost": 5530.04, "cost_alt": 5800.0,
         "side": "above", "reached": True, "solve_ms_median": 4.04, "failures": 2}  # fmt: skip
    assert summary_line(s, "runs/x") == (
        "gran [hold]: V*=5530.0 (alt 5800.0) side=above reached=True solve median 4.0 ms, "
        "2 failures -> runs/x"
    )
    assert summary_line({**s, "skipped": True}, "d") == (
        "gran [hold]: complete record found, skipped -> d"
    )
    assert summary_line({**s, "status": "rejected", "reason": "inside"}, "d") == (
        "gran [hold]: rejected: inside -> d"
    )
    p = provenance()
    assert set(p) == {"git_sha", "packages", "python", "host", "machine", "cpu_count", "timestamp"}
    assert p["packages"]["casadi"] == "3.8.2" and p["packages"]["mgmpc"] == "0.1.0"
    if IN_GIT:
        assert re.fullmatch(r"[0-9a-f]{40}(-dirty)?", p["git_sha"]), p["git_sha"]
    else:  # a release archive: no commit to name
        assert p["git_sha"] == "unknown"


def test_summary_of_a_scenario_without_obstacles_and_without_checked_candidates(problem):
    _, scenario, horizon, ocp = problem
    open_field = dataclasses.replace(scenario, obstacles=())
    cl = hand_loop(ocp, PATH, RESULTS)  # no certificates
    s = summarize(cl, open_field, horizon, 0.2)
    assert s["side"] == "none" and s["min_clearance"] == float("inf")
    assert (s["max_penetration_m"], s["time_inside_s"]) == (0.0, 0.0)
    assert (s["certificate_held"], s["certificate_checked"]) == (0, 0)
    assert s["certificate_max_violation"] == 0.0 and s["candidate_below_optimum"] == 0


@pytest.mark.parametrize(
    "objective, cost, counted",
    [
        (0.5, 0.5 - 1.5e-6, True),  # |V| < 1: the margin is 1e-6, not 1e-6 |V|
        (0.5, 0.5 - 0.5e-6, False),
        (-200.0, -200.0 - 1e-4, False),  # the margin is 1e-6 |V| = 2e-4 below a negative V
        (-200.0, -200.0 - 3e-4, True),
    ],
)
def test_candidate_below_optimum_margin(problem, objective, cost, counted):
    _, scenario, horizon, ocp = problem
    path = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]
    results = [(True, objective, 0.001, 0.001, 1)] * 2
    cl = hand_loop(ocp, path, results, [None, Certificate(True, 0.0, "", cost)])
    assert summarize(cl, scenario, horizon, 0.2)["candidate_below_optimum"] == int(counted)


def test_solver_figures_go_into_their_own_columns(problem):
    _, scenario, _, ocp = problem
    cl = hand_loop(ocp, PATH[:2], RESULTS[:1])
    cl.records[0].result.info.update(gap=1e-7, nodes=3)
    df = steps_frame(cl, scenario)
    assert (df["solver_gap"][0], df["solver_nodes"][0]) == (1e-7, 3)


def fake_git(sha="a" * 40, porcelain="", fail=None):
    def run(cmd, **kw):
        if fail is not None:
            raise fail
        out = sha if cmd[1] == "rev-parse" else porcelain
        assert kw["check"] and kw["capture_output"] and kw["text"]
        # in the checkout of the code itself, wherever the run was started
        assert Path(kw["cwd"]).resolve() == ROOT
        return subprocess.CompletedProcess(cmd, 0, stdout=out + "\n", stderr="")

    return run


def test_provenance_names_the_commit_and_marks_a_dirty_tree(monkeypatch):
    import mgmpc.store.records as records

    calls = []
    real = fake_git(porcelain=" M mgmpc/mpc/ocp.py")
    monkeypatch.setattr(
        records.subprocess, "run", lambda cmd, **kw: calls.append(cmd) or real(cmd, **kw)
    )
    assert records._git_sha() == "a" * 40 + "-dirty"
    assert calls == [
        ["git", "rev-parse", "HEAD"],
        [
            "git",
            "--no-optional-locks",
            "status",
            "--porcelain",
            "--untracked-files=no",
            "--",
            ".",
            ":(exclude)reports",
            ":(exclude)README.md",
        ],
    ]
    monkeypatch.setattr(records.subprocess, "run", fake_git())
    assert records._git_sha() == "a" * 40
    for error in (OSError("no git"), subprocess.CalledProcessError(128, "git")):
        monkeypatch.setattr(records.subprocess, "run", fake_git(fail=error))
        assert records._git_sha() == "unknown"
    monkeypatch.setattr(records, "PACKAGES", ("numpy", "no-such-package-mgmpc"))
    records._process_git_sha.cache_clear()  # looked up once per process: look again, failing
    p = records.provenance()
    records._process_git_sha.cache_clear()
    assert p["packages"] == {"numpy": "2.4.6", "no-such-package-mgmpc": None}
    assert p["git_sha"] == "unknown" and p["cpu_count"] == os.cpu_count()
    assert (p["python"], p["host"], p["machine"]) == (
        platform.python_version(), platform.node(), platform.machine(),
    )  # fmt: skip
    stamp = datetime.datetime.fromisoformat(p["timestamp"])
    assert stamp.utcoffset() == datetime.timedelta(0) and stamp.microsecond == 0


def test_a_changed_report_does_not_make_the_code_dirty(tmp_path):
    """What mgmpc writes into the repository (reports/, the README's block) leaves the commit
    clean; any other tracked file changed makes it dirty."""
    import mgmpc.store.records as records

    def git(*args):
        subprocess.run(["git", *args], cwd=tmp_path, check=True, capture_output=True)

    for name in ("mgmpc/mpc/ocp.py", "reports/table1.md", "README.md"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("v1\n")
    git("init", "-q")
    git("add", "-A")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "c")
    sha = records._git_sha(tmp_path)
    assert len(sha) == 40
    (tmp_path / "reports" / "table1.md").write_text("v2\n")
    (tmp_path / "README.md").write_text("v2\n")
    assert records._git_sha(tmp_path) == sha
    (tmp_path / "mgmpc" / "mpc" / "ocp.py").write_text("v2\n")
    assert records._git_sha(tmp_path) == sha + "-dirty"


def test_summary_of_a_moving_obstacle_an_input_reference_and_lanes():
    """The circle moves at (2, -3) m/s from (10, -0.1): at the samples (0.2 s apart) of the hand
    loop's path its centre is at (10 + 0.4 k, -0.1 - 0.6 k); lanes at p_y = 0 and -0.8."""
    _, scenario, horizon, ocp = make_problem(
        "controller=standard_n10",
        "scenario.obstacles.0.vx=2.0",
        "scenario.obstacles.0.vy=-3.0",
        "scenario.u_ref=[0.5,0.0]",
        "scenario.lanes=[0.0,-0.8]",
    )
    cl = hand_loop(ocp, PATH, RESULTS)
    s = summarize(cl, scenario, horizon, 0.2)
    # (12, -0.7) at 0.4 s is (1.2, 0.6) from the centre (10.8, -1.3): the nearest sample
    assert s["min_clearance"] == pytest.approx((1.2 / 1.5) ** 2 + (0.6 / 1.5) ** 2, rel=1e-12)
    # relative to the centre the path goes from (-2.4, 0) at 0.2 s to (1.2, 0.6) at 0.4 s:
    # level with it two thirds of the way, 0.4 above (below the circle where it was at 0)
    assert s["side"] == "above"
    e = [np.array([px, 1.0, py, 0.0]) - [20, 0, 0, 0] for px, py in PATH]
    Q, u_cost = np.array([1.0, 0.0, 5.0, 0.0]), 0.1 * (0.0**2 + 0.2**2)  # U - u_ref = (0, -0.2)
    assert s["cost"] == pytest.approx(sum(e[k] @ (Q * e[k]) + u_cost for k in (1, 2, 3)))
    assert s["lanes_visited"] == [0, 1, 0]  # p_y 0, -0.7, -0.7, 0


def test_summary_of_one_step_means_the_evaluations_and_counts_a_candidate_at_the_margin(problem):
    _, scenario, horizon, ocp = problem
    cl = hand_loop(ocp, PATH[:2], RESULTS[:1])
    cl.records[0].result.info.update(func_count=12)
    assert summarize(cl, scenario, horizon, 0.2)["func_count_mean"] == 12.0
    cl = hand_loop(ocp, PATH[:3], RESULTS[:1] * 2)
    cl.records[0].result.info.update(func_count=12)
    cl.records[1].result.info.update(func_count=7)
    assert summarize(cl, scenario, horizon, 0.2)["func_count_mean"] == 9.5
    # a candidate exactly at the margin below the optimum is not counted
    objective = 100.0
    edge = Certificate(True, 0.0, "", objective - 1e-6 * max(1.0, abs(objective)))
    cl = hand_loop(ocp, PATH[:3], [(True, objective, 0.001, 0.001, 1)] * 2, [None, edge])
    assert summarize(cl, scenario, horizon, 0.2)["candidate_below_optimum"] == 0


def test_predictions_frame_has_a_plain_row_index():
    _, _, horizon, ocp = make_problem("controller=proposed")
    cl = hand_loop(ocp, PATH[:3], RESULTS[:1] * 2)
    df = predictions_frame(cl, horizon)
    assert df.index.equals(pd.RangeIndex(len(df)))


def test_steps_frame_stage_costs_use_the_input_reference():
    _, scenario, _, ocp = make_problem("controller=standard_n10", "scenario.u_ref=[0.5,0.0]")
    df = steps_frame(hand_loop(ocp, PATH[:2], RESULTS[:1]), scenario)
    e = np.array([8.0, 1.0, -0.7, 0.0]) - [20, 0, 0, 0]
    hand = e @ (np.array([1.0, 0.0, 5.0, 0.0]) * e) + 0.1 * 0.2**2  # U - u_ref = (0, -0.2)
    assert df["stage_cost"].tolist() == [pytest.approx(hand, rel=1e-15)]


@pytest.mark.parametrize("side_obstacle, side", [(1, "above"), (0, "below")])
def test_the_side_is_judged_at_the_side_obstacle(side_obstacle, side):
    """A small obstacle far above the path listed first: ``side_obstacle=1`` is the circle, which
    the proposed loop passes above as in the paper's order; the marker (0) it passes below. A
    summary that judged the first obstacle whatever side_obstacle says fails one of the two."""
    obstacles = (
        "scenario.obstacles=[{name:marker,a:0.1,b:0.1,x:5.0,y:4.5},"
        "{name:circle,a:1.5,b:1.5,x:10.0,y:-0.1},{name:ellipse,a:5.0,b:1.4,x:15.2,y:1.3}]"
    )
    _, scenario, horizon, ocp = make_problem(
        "controller=proposed", obstacles, f"scenario.side_obstacle={side_obstacle}"
    )
    cl = run_closed_loop(ocp, scenario, 50, 0.2)
    assert summarize(cl, scenario, horizon, 0.2)["side"] == side


def test_the_exact_check_and_the_alternatives_are_counted_from_their_steps(problem):
    """The next OCP's exact feasibility (analysis.exact_feasibility) and the alternative
    candidates, set on a hand-made loop's steps: counted in the summary, one column each in the
    steps frame; a loop without them has none of their keys."""
    _, scenario, horizon, ocp = problem
    cl = hand_loop(ocp, PATH, RESULTS, CERTS)
    plain = summarize(cl, scenario, horizon, 0.2)
    assert not [k for k in plain if k.startswith(("next_ocp_", "certificate_held_"))]
    held, failed = Certificate(True, 0.0, "", 1.0), Certificate(False, 0.5, "obstacle0[k=1]", 1.0)
    marks = [("feasible", 3e-7), ("infeasible", float("nan")), ("undecided", float("nan"))]
    alternatives = [{}, {"hold_all": held, "hold_one_step": failed},
                    {"hold_all": held, "hold_one_step": held}]  # fmt: skip
    cl.records[:] = [
        dataclasses.replace(r, feasibility=f, feasibility_violation=v, alternatives=a)
        for r, (f, v), a in zip(cl.records, marks, alternatives, strict=True)
    ]
    cl.records[0] = dataclasses.replace(cl.records[0], feasibility="feasible",
                                        feasibility_violation=1e-8)  # fmt: skip
    s = summarize(cl, scenario, horizon, 0.2)
    assert {k: s[k] for k in s if k.startswith("next_ocp_")} == {
        "next_ocp_checked": 3, "next_ocp_feasible": 1, "next_ocp_infeasible": 1,
        "next_ocp_undecided": 1, "next_ocp_infeasible_steps": [1], "next_ocp_max_violation": 1e-8,
    }  # fmt: skip
    # over the steps whose candidate was checked (1 and 2), as certificate_held
    assert (s["certificate_held_hold_all"], s["certificate_held_hold_one_step"]) == (2, 1)
    none_found = dataclasses.replace(cl, records=[
        dataclasses.replace(r, feasibility="infeasible") for r in cl.records
    ])  # fmt: skip
    assert summarize(none_found, scenario, horizon, 0.2)["next_ocp_max_violation"] == 0.0
    frame = steps_frame(cl, scenario)
    assert frame["ocp_feasibility"].tolist() == ["feasible", "infeasible", "undecided"]
    np.testing.assert_allclose(frame["ocp_feasibility_violation"], [1e-8, np.nan, np.nan])


def test_a_swept_runs_line_names_its_value_of_every_swept_key_but_the_row_and_guess():
    s = {"controller": "gran", "guess": "hold", "cost": 5530.04, "cost_alt": 5800.0,
         "side": "above", "reached": True, "solve_ms_median": 4.04, "failures": 0,
         "overrides": ["controller=gran", "guess.strategy=hold", "controller.scale_weights=false",
                       "solver.options.tol=1e-6"]}  # fmt: skip
    swept = ["controller", "guess.strategy", "controller.scale_weights"]
    assert summary_line(s, "d", swept).startswith("gran [hold] scale_weights=false: V*=5530.0")
    assert summary_line({**s, "skipped": True}, "d", swept) == (
        "gran [hold] scale_weights=false: complete record found, skipped -> d"
    )
    assert summary_line({**s, "overrides": None}, "d", swept).startswith("gran [hold]: V*=")

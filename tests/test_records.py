"""Run records: every summary figure on a small hand-made closed loop, the frames, and reading a
record back."""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
import os
import platform
import subprocess

import numpy as np
import pandas as pd
import pytest
from conftest import make_problem, solve_result

from mgmpc.certificate import Certificate
from mgmpc.loop import ClosedLoop, StepRecord
from mgmpc.records import (
    PREDICTIONS,
    STEPS,
    SUMMARY,
    predictions_frame,
    provenance,
    read_summary,
    steps_frame,
    summarize,
    summary_line,
    write_incomplete,
    write_json,
    write_parquet,
    write_run,
)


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
    from mgmpc.loop import run_closed_loop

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
    assert len(p["git_sha"].removesuffix("-dirty")) == 40


def record(tmp_path, n_steps=3, **summary):
    steps = pd.DataFrame({"step": range(n_steps)})
    write_run(tmp_path, steps, pd.DataFrame({"step": [0]}), {"n_steps": n_steps, **summary})
    return tmp_path


def test_write_run_and_read_it_back(tmp_path):
    record(tmp_path, cost=1.5)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([STEPS, PREDICTIONS, SUMMARY])
    data = read_summary(tmp_path)
    assert data == {"n_steps": 3, "cost": 1.5, "complete": True}
    assert len(pd.read_parquet(tmp_path / STEPS)) == 3


@pytest.mark.parametrize(
    "damage, message",
    [
        (lambda d: (d / SUMMARY).write_text('{"n_steps": 3, "comp'), "unreadable summary"),
        (lambda d: (d / SUMMARY).unlink(), "unreadable summary"),
        (lambda d: (d / SUMMARY).write_text("[1, 2]"), "run is not marked complete"),
        (lambda d: write_json(d / SUMMARY, {"n_steps": 3, "complete": False}), "not marked"),
        (lambda d: write_json(d / SUMMARY, {"n_steps": 3, "complete": 1}), "not marked"),
        (lambda d: (d / STEPS).unlink(), "unreadable steps"),
        (lambda d: (d / STEPS).write_bytes((d / STEPS).read_bytes()[:50]), "unreadable steps"),
        (lambda d: write_json(d / SUMMARY, {"n_steps": 4, "complete": True}),
         "holds 3 steps, summary says 4"),
    ],
)  # fmt: skip
def test_read_summary_names_what_is_wrong(tmp_path, damage, message):
    damage(record(tmp_path))
    with pytest.raises(ValueError, match=message) as info:
        read_summary(tmp_path)
    assert str(info.value).startswith(str(tmp_path))


def test_incomplete_record_and_atomic_writes(tmp_path):
    write_incomplete(tmp_path, None, {"status": "interrupted", "n_steps": 0})
    assert json.loads((tmp_path / SUMMARY).read_text()) == {
        "status": "interrupted", "n_steps": 0, "complete": False,
    }  # fmt: skip
    assert not (tmp_path / STEPS).exists()
    write_incomplete(tmp_path, pd.DataFrame({"step": [0, 1]}), {"n_steps": 2})
    assert len(pd.read_parquet(tmp_path / STEPS)) == 2
    # a write that fails leaves neither the file nor its temporary
    bad = pd.DataFrame({"mixed": [1, "a"]})
    with pytest.raises(Exception, match="mixed"):
        write_parquet(tmp_path / "new.parquet", bad)
    assert sorted(p.name for p in tmp_path.iterdir()) == [STEPS, SUMMARY]
    write_json(tmp_path / "nan.json", {"v": math.nan})  # NaN is kept (allow_nan)
    assert math.isnan(json.loads((tmp_path / "nan.json").read_text())["v"])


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
        return subprocess.CompletedProcess(cmd, 0, stdout=out + "\n", stderr="")

    return run


def test_provenance_names_the_commit_and_marks_a_dirty_tree(monkeypatch):
    import mgmpc.records as records

    calls = []
    real = fake_git(porcelain=" M mgmpc/ocp.py")
    monkeypatch.setattr(
        records.subprocess, "run", lambda cmd, **kw: calls.append(cmd) or real(cmd, **kw)
    )
    assert records._git_sha() == "a" * 40 + "-dirty"
    assert calls == [
        ["git", "rev-parse", "HEAD"],
        ["git", "status", "--porcelain", "--untracked-files=no"],
    ]
    monkeypatch.setattr(records.subprocess, "run", fake_git())
    assert records._git_sha() == "a" * 40
    for error in (OSError("no git"), subprocess.CalledProcessError(128, "git")):
        monkeypatch.setattr(records.subprocess, "run", fake_git(fail=error))
        assert records._git_sha() == "unknown"
    monkeypatch.setattr(records, "PACKAGES", ("numpy", "no-such-package-mgmpc"))
    p = records.provenance()
    assert p["packages"] == {"numpy": "2.4.6", "no-such-package-mgmpc": None}
    assert p["git_sha"] == "unknown" and p["cpu_count"] == os.cpu_count()
    assert (p["python"], p["host"], p["machine"]) == (
        platform.python_version(), platform.node(), platform.machine(),
    )  # fmt: skip
    stamp = datetime.datetime.fromisoformat(p["timestamp"])
    assert stamp.utcoffset() == datetime.timedelta(0) and stamp.microsecond == 0


def test_files_are_written_whole_through_a_temporary_beside_them(tmp_path):
    from mgmpc.records import _atomic

    target = tmp_path / "new" / "deeper" / "file.txt"  # missing directories are made
    seen = []

    def write(tmp):
        seen.append((tmp.parent, tmp.name, sorted(p.name for p in tmp.parent.iterdir())))
        tmp.write_text("x")

    _atomic(target, write)
    ((parent, name, present),) = seen
    assert parent == target.parent and name.startswith(".file.txt.") and name.endswith(".tmp")
    assert present == [name] and target.read_text() == "x"
    assert [p.name for p in target.parent.iterdir()] == ["file.txt"]
    write_json(tmp_path / "s.json", {"a": 1})
    assert (tmp_path / "s.json").read_text() == '{\n  "a": 1\n}\n'
    indexed = pd.DataFrame({"v": [1.0, 2.0]}, index=[5, 7])  # the index is not written
    write_parquet(tmp_path / "f.parquet", indexed)
    back = pd.read_parquet(tmp_path / "f.parquet")
    assert list(back.index) == [0, 1] and list(back.columns) == ["v"]

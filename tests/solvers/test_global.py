"""The ``global`` backend: the same OCP as a QCQP, solved to a certified global optimum, and the
ground truth along a closed loop (mgmpc.closed_loop.ground_truth)."""

from __future__ import annotations

import builtins
import itertools
import json

import casadi as ca
import numpy as np
import pandas as pd
import pytest
from conftest import make_cfg, make_problem, run_python

from mgmpc.config import ConfigError
from mgmpc.mpc.guess import hold, homotopy
from mgmpc.solvers import SolverBuildError
from mgmpc.solvers.gurobi import DEFAULT_PARAMS
from mgmpc.solvers.qcqp import QCQP

# Gurobi's bound and IPOPT's polished objective are computed in different orders: a polished point
# may lie a few 1e-9 (relative) below the bound
ROUNDING = 1e-8


def certified_gap_allowed(objective, polished):
    """How far above Gurobi's proven lower bound (``ObjBound``) an OPTIMAL solve may lie.

    Gurobi reports OPTIMAL when the relative gap is at most ``MIPGap`` *or* the absolute gap at
    most ``MIPGapAbs`` (so a reported relative gap may exceed ``MIPGap``, by a margin that
    depends on the CPU's path through the tree); a polished point is accepted up to
    ``MIPGap * |f| + MIPGapAbs`` above Gurobi's incumbent (mgmpc.solvers.gurobi.GlobalEvaluator).
    """
    rel, absolute = DEFAULT_PARAMS["MIPGap"], DEFAULT_PARAMS["MIPGapAbs"]
    promised = np.maximum(rel * np.abs(objective), absolute)
    return promised + (rel * np.abs(objective) + absolute) * np.asarray(polished, float)


# states of the Table I loops where the local solver's choice of side is made (p_x, v_x, p_y, v_y)
STATES = [np.zeros(4), np.array([3.1, 3.0, 0.0, 0.0]), np.array([6.1, 3.0, 0.21, 0.6])]


@pytest.mark.parametrize("row", ["standard_n10", "nush", "gran", "proposed"])
def test_transcription_reproduces_objective_and_constraints(row):
    *_, ocp = make_problem(f"controller={row}")
    q = QCQP(ocp.nlp)
    f = ca.Function("f", [ocp.nlp["x"], ocp.nlp["p"]], [ocp.nlp["f"]])
    rng = np.random.default_rng(1)
    for _ in range(5):
        w = rng.normal(scale=3.0, size=ocp.n_vars)
        p = ocp.parameter(rng.normal(size=4), t=rng.uniform(0, 10))
        d = q.data(p)
        assert d.objective(w) == pytest.approx(float(f(w, p)), rel=1e-12, abs=1e-9)
        np.testing.assert_allclose(
            d.constraints(w), np.asarray(ocp.constraints(w, p)).ravel(), rtol=1e-12, atol=1e-9
        )
    # the obstacles are the only quadratic constraints: two per node after the first
    assert len(q.quadratic_rows) == 2 * (ocp.horizon.n_nodes - 1)
    assert not q.parametric  # the state enters constant terms only


def test_a_problem_that_is_not_a_qcqp_is_refused():
    w, p = ca.SX.sym("w", 2), ca.SX.sym("p")
    cubic = {"x": w, "p": p, "f": ca.sumsqr(w), "g": ca.vertcat(w[0] ** 3 - p, w[1])}
    with pytest.raises(SolverBuildError, match=r"constraint g\[0\] is not quadratic"):
        QCQP(cubic)
    quartic = {"x": w, "p": p, "f": ca.sumsqr(w) ** 2, "g": w[1]}
    with pytest.raises(SolverBuildError, match="objective is not quadratic"):
        QCQP(quartic)


def test_missing_gurobipy_is_one_line(monkeypatch):
    real_import = builtins.__import__

    def no_gurobi(name, *args, **kwargs):
        if name == "gurobipy":
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_gurobi)
    with pytest.raises(SolverBuildError) as err:
        make_problem("controller=standard_n10", "solver=global")
    assert "needs gurobipy" in str(err.value) and "\n" not in str(err.value)


gurobipy = pytest.importorskip("gurobipy", reason="the global backend needs the extra [global]")


@pytest.fixture(scope="module")
def problems():
    """Local (IPOPT) and global OCPs of two rows, built once."""
    out = {}
    for row in ("gran", "proposed"):
        _, scenario, _, local = make_problem(f"controller={row}")
        *_, glob = make_problem(f"controller={row}", "solver=global")
        out[row] = scenario, local, glob
    return out


@pytest.mark.parametrize("row", ["gran", "proposed"])
@pytest.mark.parametrize("state", range(len(STATES)))
def test_global_objective_is_no_worse_than_any_local_optimum(problems, row, state):
    scenario, local, glob = problems[row]
    x = STATES[state]
    best = glob.solve(x, np.zeros(glob.n_vars))
    assert best.success and best.status == "OPTIMAL", best.status
    gap = best.objective - best.info["objective_bound"]
    assert -ROUNDING * abs(best.objective) <= gap, "the bound is a lower bound"
    assert gap <= certified_gap_allowed(best.objective, best.info["polished"]) * (1 + ROUNDING)
    assert best.max_violation <= DEFAULT_PARAMS["FeasibilityTol"]
    guesses = [hold(local, x)] + [
        homotopy(local, scenario, x, sides, 2.0)
        for sides in itertools.product((1.0, -1.0), repeat=len(scenario.obstacles))
    ]
    optima = [r.objective for r in (local.solve(x, w0) for w0 in guesses) if r.success]
    assert optima, "no local solve succeeded"
    # within the certified gap, no local optimum beats the global one
    assert best.objective <= min(optima) * (1 + 1e-6) + 1e-9


@pytest.mark.parametrize("row", ["gran", "proposed"])
def test_ipopt_started_at_the_global_solution_returns_it(problems, row):
    _, local, glob = problems[row]
    x = STATES[1]
    best = glob.solve(x, np.zeros(glob.n_vars))
    again = local.solve(x, best.w)
    assert again.success
    assert again.objective == pytest.approx(best.objective, rel=1e-6)


@pytest.mark.parametrize("side", ["above", "below"])
def test_forced_side_optimum_passes_that_side(problems, side):
    from mgmpc.closed_loop.ground_truth import GroundTruth, plan_side

    scenario, local, _ = problems["proposed"]
    gt = GroundTruth(local, scenario)
    x = STATES[1]  # the obstacle is in view, both sides reachable
    opt = gt.at(x)
    assert opt[side].success, opt[side].status
    assert plan_side(local, opt[side].x, gt.obstacle) == side
    assert opt[side].f >= opt["global"].f * (1 - 1e-6)
    # the global optimum is the better of the two sides
    assert opt["global"].f == pytest.approx(min(opt["above"].f, opt["below"].f), rel=1e-5)
    # the forced plan is feasible for the OCP itself (only the side is added)
    assert local.solve(x, opt[side].x).success


def test_a_side_out_of_reach_is_infeasible_not_a_failure(problems):
    from mgmpc.closed_loop.ground_truth import GroundTruth, preferred_side

    scenario, local, _ = problems["proposed"]
    gt = GroundTruth(local, scenario)
    past_above = np.array([9.72, 3.0, 1.54, 1.38])  # level with the circle, above it (step 18)
    opt = gt.at(past_above)
    assert opt["below"].status == "INFEASIBLE" and opt["above"].success
    assert preferred_side(opt["above"], opt["below"]) == "above"


def test_problem_beyond_the_size_limited_licence_is_refused_in_one_line(monkeypatch):
    """Refused from the config's sizes before anything is built (1000 steps of standard_n16 once
    ended in std::bad_alloc while the QCQP was extracted); the build's own probe of the licence
    still refuses what the licence does not take."""
    from mgmpc.pipeline import validate
    from mgmpc.solvers import gurobi

    monkeypatch.delenv("GRB_LICENSE_FILE", raising=False)
    for steps, n_vars in ((60, 364), (1000, 6004)):
        cfg = make_cfg("controller=standard_n16", f"controller.segments.0.steps={steps}",
                       "solver=global")  # fmt: skip
        with pytest.raises(ConfigError) as exc:
            validate(cfg)
        assert str(exc.value) == (
            f"solver global: the OCP has {n_vars} variables, more than the 200 this backend takes "
            "(Gurobi's size-limited licence with quadratic terms; GRB_LICENSE_FILE names a full "
            "one); shorten the horizon or choose another backend"
        )
    monkeypatch.setattr(gurobi, "max_variables", lambda: (10**6, "as if a full licence"))
    try:
        make_problem("controller=standard_n10", "controller.segments.0.steps=60", "solver=global")
    except ConfigError as exc:
        assert "exceeds Gurobi's size-limited licence" in str(exc) and "\n" not in str(exc)
    else:
        pytest.skip("a full Gurobi licence is installed: no size limit to test")


def test_global_closed_loop_is_an_ordinary_run(tmp_path):
    proc = run_python(
        "-m", "mgmpc", "controller=proposed", "solver=global", "closed_loop.steps=4",
        "analysis.global_reference=true", f"hydra.run.dir={tmp_path}",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["complete"] and s["solver"] == "global" and s["failures"] == 0
    steps = pd.read_parquet(tmp_path / "steps.parquet")
    assert (steps["status"] == "OPTIMAL").all()
    # each certified solution refined locally: feasible to IPOPT's accuracy, gap still certified
    assert steps["solver_polished"].all() and (steps["max_violation"] < 1e-7).all()
    gap = steps["objective"] - steps["solver_objective_bound"]
    allowed = certified_gap_allowed(steps["objective"], steps["solver_polished"])
    assert (gap >= -ROUNDING * steps["objective"].abs()).all(), gap.min()
    assert (gap <= allowed * (1 + ROUNDING)).all(), gap.max()
    # the ground truth of a global loop is the loop itself
    np.testing.assert_allclose(steps["gt_objective"], steps["objective"], rtol=1e-6)
    assert (steps["gt_suboptimality_pct"].abs() < 1e-4).all()
    assert s["gt_steps_not_optimal"] == 0 and s["gt_steps_other_side"] == 0
    assert (tmp_path / "run.rrd").is_file()


def test_ground_truth_columns_of_a_local_loop(tmp_path):
    proc = run_python(
        "-m", "mgmpc", "controller=proposed", "closed_loop.steps=5",
        "analysis.global_reference=true", "logging.rerun=false", f"hydra.run.dir={tmp_path}",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    steps = pd.read_parquet(tmp_path / "steps.parquet")
    # the first OCPs do not reach the circle (8.5 m away, 2 s at most 3 m/s): no side, no margin
    first = steps.iloc[0]
    assert first["local_side"] == "none" and first["gt_side"] == "none"
    assert first["gt_margin_pct"] == pytest.approx(0.0, abs=1e-4)
    assert first["gt_above_objective"] == pytest.approx(first["gt_objective"], rel=1e-6)
    # the local solver can only match or lose against the certified optimum
    assert (steps["gt_suboptimality_pct"] >= -1e-4).all()
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["gt_steps_not_optimal"] == 0 and s["analysis_s"] > 0
    assert json.loads((tmp_path / "summary.json").read_text(), parse_constant=_no_nan)


def _no_nan(name):
    raise AssertionError(f"summary.json holds {name}")

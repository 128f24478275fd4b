"""The fmincon-class backends (fmincon_like, slsqp): finite differences as fmincon takes them,
fmincon's limits respected, the same optimum as IPOPT, evaluations in the records."""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pandas as pd
import pytest
from conftest import make_problem, run_python

from mgmpc.closed_loop.loop import run_closed_loop
from mgmpc.closed_loop.metrics import side_passed
from mgmpc.mpc.guess import hold
from mgmpc.solvers import SolverBuildError
from mgmpc.solvers.blackbox import FD_STEP, BlackBox

DENSE = ["fmincon_like", "slsqp"]
# every backend and method: the fmincon_like candidates (mgmpc/solvers/fmincon_like.py) and slsqp
METHODS = {
    "fmincon_like": ["solver=fmincon_like"],
    "trust-constr": ["solver=fmincon_like", "solver.options.method=trust-constr"],
    "slsqp": ["solver=slsqp"],
}
TRANSCRIPTIONS = ["single_shooting", "multiple_shooting"]


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
def test_forward_differences_match_the_exact_derivatives(transcription):
    _, scenario, _, ocp = make_problem(
        "controller=proposed", f"controller.transcription={transcription}"
    )
    nlp = (ocp.transcription or ocp).nlp
    exact = ca.Function(
        "d", [nlp["x"], nlp["p"]], [ca.jacobian(ca.vertcat(nlp["f"], nlp["g"]), nlp["x"])]
    )
    box = BlackBox(nlp)
    n = box.n
    rng = np.random.default_rng(1)
    for _ in range(3):
        y, p = rng.uniform(-2, 2, n), ocp.parameter(scenario.x0 + rng.normal(size=4))
        box.start(p, y, np.arange(n), None, None, np.inf)
        fd, J = box.jacobian(y), np.asarray(exact(y, p))
        assert box.count == n + 1  # the point itself, then one per variable
        # the objective's gradient to 1e-5 relative (its scale: thousands)
        assert np.linalg.norm(fd[0] - J[0]) <= 1e-5 * np.linalg.norm(J[0])
        # every constraint row: forward-difference truncation error O(h) of its curvature
        assert np.abs(fd[1:] - J[1:]).max() <= 1e-5 * max(1.0, np.abs(J[1:]).max())
        box.jacobian(y)
        assert box.count == n + 1  # cached


def test_finite_difference_steps_stay_within_the_bounds():
    *_, ocp = make_problem("controller=standard_n10", "controller.transcription=single_shooting")
    tr = ocp.transcription
    box = BlackBox(tr.nlp)
    seen = []
    raw = box._raw
    box._raw = lambda y: (seen.append(y.copy()), raw(y))[1]
    y = tr.ubx.copy()  # every input at its upper bound
    box.start(ocp.parameter(np.zeros(4)), y, np.arange(y.size), tr.lbx, tr.ubx, np.inf)
    box.jacobian(y)
    assert all(np.all(s <= tr.ubx) and np.all(s >= tr.lbx) for s in seen)
    assert FD_STEP == pytest.approx(np.sqrt(np.finfo(float).eps))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
def test_first_ocp_has_ipopt_solution(method, transcription):
    _, scenario, _, ref = make_problem("controller=proposed")
    *_, ocp = make_problem(
        "controller=proposed", *METHODS[method], f"controller.transcription={transcription}"
    )
    w0 = hold(ref, scenario.x0)
    a, b = ref.solve(scenario.x0, w0), ocp.solve(scenario.x0, w0)
    assert b.success, b.status
    # fmincon's OptimalityTolerance is 1e-6 relative to the first gradient: the objective to 1e-5
    assert b.objective == pytest.approx(a.objective, rel=1e-5)
    assert b.max_violation <= 1e-6
    assert b.return_code == "SOLVER_RET_SUCCESS"
    assert 0 < b.iterations and b.info["func_count"] > b.iterations
    assert 0 < b.t_wall_total <= b.solve_time


@pytest.mark.parametrize("method", METHODS)
def test_iteration_limit_is_respected(method):
    _, scenario, _, ocp = make_problem(
        "controller=proposed", *METHODS[method], "solver.options.MaxIterations=3"
    )
    res = ocp.solve(scenario.x0, hold(ocp, scenario.x0))
    assert not res.success
    assert res.status == "MaxIterations" and res.return_code == "SOLVER_RET_LIMITED"
    assert res.iterations <= 3


@pytest.mark.parametrize(
    "method, limit",
    [(m, limit) for m in METHODS for limit in (1, 50)] + [("fmincon_like", 3000)],
)
def test_evaluation_limit_is_respected(method, limit):
    """At fmincon's default 3000 the ms transcription of the proposed OCP (76 variables: 77
    evaluations per gradient) runs out before converging from the hold guess, or converges."""
    _, scenario, _, ocp = make_problem(
        "controller=proposed",
        *METHODS[method],
        "controller.transcription=multiple_shooting",
        f"solver.options.MaxFunctionEvaluations={limit}",
    )
    res = ocp.solve(scenario.x0, hold(ocp, scenario.x0))
    assert res.info["func_count"] <= limit
    if res.status == "MaxFunctionEvaluations":
        assert not res.success and res.info["func_count"] >= limit - ocp.n_vars - 1
        assert np.isfinite(res.w).all()
    else:
        assert limit == 3000 and res.success


@pytest.mark.parametrize("backend", DENSE)
def test_bad_options_are_one_line(backend):
    cases = [
        ("+solver.options.MaxIter=5", f"solver.options.MaxIter: unknown option of {backend}"),
        ("solver.options.MaxIterations=0", "solver.options.MaxIterations: must be >= 1 and"),
        ("solver.options.StepTolerance=inf", "solver.options.StepTolerance: must be finite"),
    ]
    if backend == "fmincon_like":
        cases.append(("solver.options.method=sqp", "solver.options.method: unknown 'sqp'"))
    for bad, text in cases:
        with pytest.raises(SolverBuildError) as info:
            make_problem(f"solver={backend}", bad)
        assert "\n" not in str(info.value) and str(info.value).startswith(text)


def test_a_run_records_evaluations(tmp_path):
    proc = run_python(
        "-m", "mgmpc", "controller=gran", "solver=slsqp",
        "controller.transcription=single_shooting", "closed_loop.steps=3", "logging.rerun=false",
        f"hydra.run.dir={tmp_path}",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["solver"] == "slsqp" and s["transcription"] == "single_shooting"
    assert s["n_vars"] == 32 and s["failures"] == 0
    steps = pd.read_parquet(tmp_path / "steps.parquet")
    assert (steps["solver_func_count"] > steps["iterations"]).all()
    assert s["func_count_mean"] == pytest.approx(steps["solver_func_count"].mean())


@pytest.mark.slow
@pytest.mark.parametrize("backend", DENSE)
def test_closed_loop_passes_the_side_of_ipopt(backend):
    _, scenario, _, ref = make_problem("controller=standard_n10")
    *_, ocp = make_problem(
        "controller=standard_n10", f"solver={backend}", "controller.transcription=single_shooting"
    )
    a, b = run_closed_loop(ref, scenario, 50, 0.2), run_closed_loop(ocp, scenario, 50, 0.2)
    circle = scenario.obstacles[scenario.side_obstacle]
    pos = list(scenario.plant.position)
    assert side_passed(b.X[:, pos], circle) == side_passed(a.X[:, pos], circle)
    assert np.linalg.norm(b.X[-1, pos] - a.X[-1, pos]) < 0.5

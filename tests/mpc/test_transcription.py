"""controller.transcription: single shooting (the inputs only) is the same OCP as multiple
shooting; plans, guesses and the certificate keep the multiple-shooting layout."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROWS, make_cfg, make_problem, run_python
from test_ocp import N_VARS

from mgmpc.closed_loop.certificate import check
from mgmpc.closed_loop.loop import run_closed_loop
from mgmpc.config import ConfigError, config_hash
from mgmpc.mpc.guess import hold, homotopy
from mgmpc.pipeline import validate

SS = "controller.transcription=single_shooting"
# Hand count: every node's input (2 per detailed and per coarse step), u_{k_s} at the boundary
# included (it enters nothing but its bounds, as in the paper's decision vector).
SS_VARS = {
    "standard_n10": 10 * 2,
    "standard_n13": 13 * 2,
    "standard_n16": 16 * 2,
    "standard_n8_dt04": 8 * 2,
    "nush": (10 + 3) * 2,  # same model: u_10 is segment 2's first input
    "gran": 10 * 2 + 2 + 5 * 2,  # detailed inputs, u_ks, coarse v_11..v_15 (v_10 = P(x_10))
    "proposed": 10 * 2 + 2 + 2 * 2,
}
# obstacles at nodes 1..N, bounds of the simulated states (v_x, p_y, v_y; coarse: p_y)
SS_CONSTRAINTS = {
    "standard_n10": 2 * 10 + 3 * 10,
    "gran": 2 * 16 + 3 * 10 + 1 * 6,
    "proposed": 2 * 13 + 3 * 10 + 1 * 3,
}


@pytest.mark.parametrize("row", ROWS)
def test_single_shooting_variables_are_the_inputs(row):
    *_, ss = make_problem(f"controller={row}", SS)
    assert ss.n_vars == SS_VARS[row]
    assert ss.n_w == N_VARS[row]  # plans keep the multiple-shooting layout
    if row in SS_CONSTRAINTS:
        assert ss.n_constraints == SS_CONSTRAINTS[row]
    assert not any(lab.startswith(("gap", "init")) for lab in ss.transcription.labels)


@pytest.mark.parametrize("row", ["standard_n10", "nush", "gran", "proposed"])
def test_same_optimum_from_the_same_guess(row):
    _, scenario, _, ms = make_problem(f"controller={row}")
    *_, ss = make_problem(f"controller={row}", SS)
    for w0 in (hold(ms, scenario.x0), homotopy(ms, scenario, scenario.x0, (-1.0, 1.0), 2.0)):
        a, b = ms.solve(scenario.x0, w0), ss.solve(scenario.x0, w0)
        assert a.success and b.success
        assert b.objective == pytest.approx(a.objective, rel=1e-6)
        # the lifted solution is a plan of the multiple-shooting OCP: dynamics hold exactly
        np.testing.assert_allclose(b.w, a.w, atol=1e-4)
        assert b.max_violation < 1e-6
        assert check(ss, b.w, scenario.x0).feasible
        np.testing.assert_allclose(ss.segment_costs(b.w, scenario.x0).sum(), b.objective)


def test_restrict_then_lift_simulates_the_inputs():
    _, scenario, _, ss = make_problem("controller=proposed", SS)
    rng = np.random.default_rng(0)
    w = rng.normal(size=ss.n_w)
    tr = ss.transcription
    u = tr.restrict(w)
    assert u.size == ss.n_vars
    p = ss.parameter(scenario.x0)
    lifted = np.asarray(tr.lift(u, p)).ravel()
    plan = ss.unpack(lifted)
    np.testing.assert_allclose(plan.states[0][0], scenario.x0)
    np.testing.assert_allclose(tr.restrict(lifted), u)
    gaps = np.asarray(ss.constraints(lifted, p)).ravel()
    dyn = [i for i, lab in enumerate(ss.g_labels) if lab.startswith(("gap", "init"))]
    assert np.abs(gaps[dyn]).max() < 1e-12


def test_closed_loop_follows_the_same_path():
    _, scenario, _, ms = make_problem("controller=gran")
    *_, ss = make_problem("controller=gran", SS)
    a, b = run_closed_loop(ms, scenario, 6, 0.2), run_closed_loop(ss, scenario, 6, 0.2)
    assert all(r.result.success for r in b.records)
    np.testing.assert_allclose(b.X, a.X, atol=1e-5)


@pytest.mark.parametrize(
    "solver, options",
    [("fatrop", []), ("fatrop_c", []), ("sqp_hpipm", []), ("codegen", [])],
)
def test_stagewise_backends_refuse_single_shooting_in_one_line(solver, options):
    cfg = make_cfg(f"solver={solver}", SS, *options)
    with pytest.raises(ConfigError) as info:
        validate(cfg)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"solver {solver}: needs the stage-wise")


def test_codegen_of_a_general_backend_takes_single_shooting():
    # conf/solver/codegen.yaml's backend_options are fatrop's: IPOPT gets its own (here none)
    validate(make_cfg("solver=codegen", "solver.options.backend=ipopt",
                      "~solver.options.backend_options", SS))  # fmt: skip


def test_unknown_transcription_is_one_line():
    with pytest.raises(ConfigError, match=r"^controller.transcription: unknown 'direct'"):
        validate(make_cfg("controller.transcription=direct"))


def test_cli_refusal_is_one_line(tmp_path):
    proc = run_python("-m", "mgmpc", "solver=fatrop", SS, f"hydra.run.dir={tmp_path}")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mgmpc: error: solver fatrop: needs the")


def test_default_transcription_keeps_the_config_hash():
    assert config_hash(make_cfg()) == config_hash(
        make_cfg("controller.transcription=multiple_shooting")
    )
    assert config_hash(make_cfg()) != config_hash(make_cfg(SS))


def test_global_backend_takes_single_shooting():
    """The simulated states are linear in the inputs: obstacles stay quadratic, the objective
    quadratic, so the single-shooting NLP is a QCQP and its global optimum the same."""
    pytest.importorskip("gurobipy")
    _, scenario, _, ms = make_problem("controller=proposed", "solver=global")
    *_, ss = make_problem("controller=proposed", "solver=global", SS)
    a, b = ms.solve(scenario.x0, np.zeros(ms.n_w)), ss.solve(scenario.x0, np.zeros(ss.n_w))
    assert a.success and b.success
    assert b.objective == pytest.approx(a.objective, rel=1e-6)
    assert b.max_violation < 1e-6

"""Solver backends: each solves the OCPs to IPOPT's solution; a bad set-up fails in one line."""

import numpy as np
import pytest
from conftest import ROWS, make_cfg, make_problem, run_python

from mgmpc.config import ConfigError
from mgmpc.guess import hold
from mgmpc.loop import run_closed_loop
from mgmpc.metrics import side_passed, stage_costs
from mgmpc.solvers import SOLVERS, SolverBuildError, build_solver
from mgmpc.solvers import codegen as codegen_mod

BACKENDS = ["fatrop", "sqp", "codegen", "fatrop_c"]


@pytest.fixture(autouse=True)
def _private_codegen_cache(tmp_path_factory, monkeypatch):
    # one compile per session, never into the repository's cache
    monkeypatch.setenv("MGMPC_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "mgmpc-cache"))


def test_every_backend_is_registered_and_has_a_config():
    assert set(SOLVERS) == {"ipopt", *BACKENDS}
    for name in SOLVERS:
        assert make_cfg(f"solver={name}").solver.name == name


@pytest.mark.parametrize("backend", BACKENDS)
def test_first_ocp_has_ipopt_solution(backend):
    _, scenario, _, ref = make_problem("controller=proposed")
    *_, ocp = make_problem("controller=proposed", f"solver={backend}")
    w0 = hold(ref, scenario.x0)
    a, b = ref.solve(scenario.x0, w0), ocp.solve(scenario.x0, w0)
    assert a.success and b.success, b.status
    assert b.objective == pytest.approx(a.objective, rel=1e-6)
    np.testing.assert_allclose(b.w, a.w, atol=1e-4)
    assert b.max_violation < 1e-6
    # the solver's own statistics are meaningful for every backend
    assert b.iterations > 0
    assert 0 < b.t_wall_total <= b.solve_time
    assert b.return_code == "SOLVER_RET_SUCCESS"


@pytest.mark.parametrize("backend", BACKENDS)
def test_short_closed_loop_agrees_with_ipopt(backend):
    _, scenario, _, ref = make_problem("controller=gran")
    *_, ocp = make_problem("controller=gran", f"solver={backend}")
    a = run_closed_loop(ref, scenario, 8, 0.2)
    b = run_closed_loop(ocp, scenario, 8, 0.2)
    np.testing.assert_allclose(b.X, a.X, atol=1e-4)
    assert all(r.result.success for r in b.records)


def one_line_error(*overrides):
    with pytest.raises(SolverBuildError) as info:
        make_problem(*overrides)
    msg = str(info.value)
    assert "\n" not in msg
    return msg


def test_bad_options_fail_in_one_line():
    assert "No such IPOPT option: foo" in one_line_error("+solver.options.foo=1")
    msg = one_line_error("solver=fatrop", "+solver.options.fatrop.bogus=1")
    assert msg.startswith("solver fatrop:") and "bogus" in msg
    msg = one_line_error("solver=sqp", "solver.options.qpsol=nope")
    assert msg.startswith("solver sqp: CasADi plugin 'nope' not available")
    msg = one_line_error("solver=sqp", "+solver.options.qpsol_options.bar=2")
    assert "Unknown option: bar" in msg
    msg = one_line_error("solver=codegen", "solver.options.compiler=no-such-cc")
    assert msg == "solver codegen: C compiler 'no-such-cc' not found on PATH"
    assert "unknown option(s) ['flagz']" in one_line_error(
        "solver=codegen", "+solver.options.flagz=1"
    )
    msg = one_line_error("solver=fatrop_c", "+solver.options.backend_options.fatrop.bogus=1")
    assert msg.startswith("solver fatrop_c:") and "bogus" in msg
    msg = one_line_error("solver=fatrop_c", "solver.options.compiler=no-such-cc")
    assert msg == "solver fatrop_c: C compiler 'no-such-cc' not found on PATH"


def test_build_error_is_a_config_error_and_unknown_plugin_is_named():
    assert issubclass(SolverBuildError, ConfigError)
    with pytest.raises(SolverBuildError, match="solver nope: unknown backend"):
        build_solver("nope", {}, {})


def test_cli_exits_2_with_one_line_on_a_build_error(tmp_path):
    proc = run_python(
        "-m",
        "mgmpc",
        "solver=sqp",
        "solver.options.qpsol=nope",
        f"hydra.run.dir={tmp_path}",
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "mgmpc: error: solver sqp: CasADi plugin 'nope' not available: "
        f"libcasadi_conic_nope is not shipped with casadi {__import__('casadi').__version__}"
    ]


def test_codegen_library_is_cached_by_source_and_flags():
    _, scenario, _, ocp = make_problem("controller=standard_n10", "solver=codegen")
    libs = sorted(codegen_mod.cache_root().glob("*/mgmpc_nlp.so"))
    assert libs
    stamp = {p: p.stat().st_mtime_ns for p in libs}
    make_problem("controller=standard_n10", "solver=codegen")  # same problem: no recompile
    assert {p: p.stat().st_mtime_ns for p in libs} == stamp
    assert sorted(codegen_mod.cache_root().glob("*/mgmpc_nlp.so")) == libs
    make_problem("controller=standard_n10", "solver=codegen", "solver.options.flags=[-O1]")
    assert len(list(codegen_mod.cache_root().glob("*/mgmpc_nlp.so"))) == len(libs) + 1
    assert ocp.solve(scenario.x0, hold(ocp, scenario.x0)).success


def test_fatrop_c_is_fatrop_compiled_whole_and_ocps_on_one_library_are_independent():
    _, scenario, _, plain_ocp = make_problem("controller=proposed", "solver=fatrop")
    *_, a = make_problem("controller=proposed", "solver=fatrop_c")
    *_, b = make_problem("controller=proposed", "solver=fatrop_c")  # same library, own memory
    assert a.solver.path == b.solver.path
    assert a.solver.path.name == "mgmpc_fatrop.so"
    w0 = hold(plain_ocp, scenario.x0)
    ref = plain_ocp.solve(scenario.x0, w0)
    x1 = scenario.x0 + np.array([0.05, -0.05, 0.0, 0.0])
    ra = a.solve(scenario.x0, w0)
    b.solve(x1, w0)  # another problem on the other memory in between
    rb = b.solve(scenario.x0, w0)
    for r in (ra, rb):  # the same fatrop: same iterations, same iterate to rounding
        assert r.success and r.return_code == "SOLVER_RET_SUCCESS"
        assert r.iterations == ref.iterations
        np.testing.assert_allclose(r.w, ref.w, atol=1e-9)
        assert 0 < r.t_wall_total <= r.solve_time
    # a failed solve is reported as one, not raised
    *_, c = make_problem(
        "controller=proposed", "solver=fatrop_c", "solver.options.backend_options.fatrop.max_iter=2"
    )
    rc = c.solve(scenario.x0, w0)
    assert not rc.success and rc.iterations <= 3 and rc.return_code != "SOLVER_RET_SUCCESS"


@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("row", ROWS)
def test_closed_loop_cost_and_side_agree_with_ipopt(row, backend):
    def run(*overrides):
        _, scenario, _, ocp = make_problem(f"controller={row}", *overrides)
        cl = run_closed_loop(ocp, scenario, 50, 0.2)
        cost = stage_costs(cl.X, cl.U, scenario.plant, scenario.x_ref)[0].sum()
        positions = cl.X[:, list(scenario.plant.position)]
        return cost, side_passed(positions, scenario.obstacles[scenario.side_obstacle])

    (v_ref, side_ref), (v, side) = run(), run(f"solver={backend}")
    assert side == side_ref
    assert v == pytest.approx(v_ref, rel=5e-3)

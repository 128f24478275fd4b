"""Solver backends: each solves the OCPs to IPOPT's solution; a bad set-up fails in one line."""

import re

import casadi as ca
import numpy as np
import pytest
from conftest import CONF, ROWS, make_cfg, make_problem, run_python

import mgmpc.mpc.ocp
from mgmpc.closed_loop.loop import run_closed_loop
from mgmpc.closed_loop.metrics import side_passed, stage_costs
from mgmpc.config import ConfigError
from mgmpc.mpc.guess import hold
from mgmpc.solvers import SOLVERS, SolverBuildError, build_solver, sqp_hpipm
from mgmpc.solvers import codegen as codegen_mod
from mgmpc.solvers.common import Structure, stage_sizes

BACKENDS = ["fatrop", "sqp", "codegen", "fatrop_c", "sqp_hpipm"]
# Closed loops that end in another local solution than IPOPT's (V* beyond 0.5 %), measured
# 2026-12-15: sqp_hpipm on proposed +0.56 % (from step 7 its warm-started SQP stays in the
# local solution that fatrop also finds from the same initial guess, V 3031.9 against 3028.5).
OTHER_LOCAL_SOLUTION = {("proposed", "sqp_hpipm")}


@pytest.fixture(autouse=True)
def _private_codegen_cache(tmp_path_factory, monkeypatch):
    # one compile per session, never into the repository's cache
    monkeypatch.setenv("MGMPC_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "mgmpc-cache"))


def test_every_backend_is_registered_and_has_a_config():
    """The backends a user can name (conf/solver/*.yaml) are exactly those that can be built."""
    assert {p.stem for p in (CONF / "solver").glob("*.yaml")} == set(SOLVERS)
    for name in SOLVERS:
        assert make_cfg(f"solver={name}").solver.name == name
    # every other one tested here; the dense fmincon-class ones in test_dense_solvers.py
    assert set(BACKENDS) == set(SOLVERS) - {"ipopt", "global", "fmincon_like", "slsqp"}


@pytest.mark.parametrize("backend", sorted(SOLVERS))
def test_every_backend_has_a_schema_its_own_config_passes(backend):
    """A schema that refused the options its backend ships with, or a backend without one,
    would fail every run of it; each shipped option is in the schema."""
    from mgmpc.solvers import check_options
    from mgmpc.solvers.schema import Table

    assert isinstance(SOLVERS[backend].OPTIONS, Table)
    check_options(backend, make_cfg(f"solver={backend}").solver.options)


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
    """Each backend's schema (OPTIONS) names the option by its config key before anything is
    built; what only the build can find (a compiler missing) is a build error of one line."""
    msg = one_line_error("+solver.options.foo=1")
    assert msg.startswith("solver.options.foo: unknown option of ipopt (known: acceptable_c")
    msg = one_line_error("solver=fatrop", "+solver.options.fatrop.bogus=1")
    assert msg.startswith("solver.options.fatrop.bogus: unknown option of fatrop's own")
    msg = one_line_error("solver=sqp", "solver.options.qpsol=nope")
    assert msg == (
        "solver.options.qpsol: unknown 'nope', expected one of "
        "['qrqp', 'osqp', 'hpipm', 'daqp', 'proxqp']"
    )
    msg = one_line_error("solver=sqp", "+solver.options.qpsol_options.bar=2")
    assert msg.startswith("solver.options.qpsol_options.bar: unknown option of qrqp")
    msg = one_line_error("solver=sqp", "solver.options.qpsol=osqp",
                         "+solver.options.qpsol_options.osqp.eps_abs=-1")  # fmt: skip
    assert (
        msg
        == "solver.options.qpsol_options.osqp.eps_abs: must be finite and > 0 and <= 1e+10, got -1"
    )
    msg = one_line_error("solver=codegen", "solver.options.compiler=gcc-999")
    assert msg == "solver codegen: C compiler 'gcc-999' not found on PATH"
    msg = one_line_error("solver=codegen", "solver.options.compiler=no-such-cc")
    assert msg.startswith("solver.options.compiler: 'no-such-cc' is not an allowed compiler")
    msg = one_line_error("solver=codegen", "+solver.options.flagz=1")
    assert msg.startswith("solver.options.flagz: unknown option of codegen")
    msg = one_line_error("solver=fatrop_c", "+solver.options.backend_options.fatrop.bogus=1")
    assert msg.startswith("solver.options.backend_options.fatrop.bogus: unknown option of fatrop")
    msg = one_line_error("solver=codegen", "solver.options.backend_options.fatrop.tol=0")
    assert msg.startswith("solver.options.backend_options.fatrop.tol: must be finite and > 0")
    msg = one_line_error("solver=codegen", "solver.options.backend=ipopt")  # fatrop's options
    assert msg.startswith("solver.options.backend_options.structure_detection: unknown option")
    msg = one_line_error("solver=fatrop_c", "solver.options.compiler=gcc-999")
    assert msg == "solver fatrop_c: C compiler 'gcc-999' not found on PATH"


def test_build_error_is_a_config_error_and_unknown_plugin_is_named():
    assert issubclass(SolverBuildError, ConfigError)
    with pytest.raises(SolverBuildError, match="solver nope: unknown backend"):
        build_solver("nope", {}, {})


def test_cli_exits_2_with_one_line_on_a_build_error(tmp_path):
    proc = run_python(
        "-m",
        "mgmpc",
        "solver=codegen",
        "solver.options.compiler=gcc-999",
        f"hydra.run.dir={tmp_path}",
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "mgmpc: error: solver codegen: C compiler 'gcc-999' not found on PATH"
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
def test_closed_loop_cost_and_side_agree_with_ipopt(row, backend, request):
    if (row, backend) in OTHER_LOCAL_SOLUTION:
        request.applymarker(pytest.mark.xfail(reason="another local solution", strict=True))

    def run(*overrides):
        _, scenario, _, ocp = make_problem(f"controller={row}", *overrides)
        cl = run_closed_loop(ocp, scenario, 50, 0.2)
        cost = stage_costs(cl.X, cl.U, scenario.plant, scenario.x_ref)[0].sum()
        positions = cl.X[:, list(scenario.plant.position)]
        return cost, side_passed(positions, scenario.obstacles[scenario.side_obstacle])

    (v_ref, side_ref), (v, side) = run(), run(f"solver={backend}")
    assert side == side_ref
    assert v == pytest.approx(v_ref, rel=5e-3)


def built_structure(*overrides) -> tuple[Structure, object]:
    """The Structure that build_ocp hands to the backend, and the built OCP."""
    seen = []
    build = mgmpc.mpc.ocp.build_solver

    def spy(name, nlp, options, structure=None):
        seen.append(structure)
        return build(name, nlp, options, structure)

    mgmpc.mpc.ocp.build_solver = spy
    try:
        *_, ocp = make_problem(*overrides)
    finally:
        mgmpc.mpc.ocp.build_solver = build
    return seen[0], ocp


@pytest.mark.parametrize("steps", [(10, 3), (40, 12)])
def test_stage_sizes_match_the_ocp(steps):
    k_s, n_long = steps
    structure, ocp = built_structure(
        "controller=proposed",
        "solver=sqp_hpipm",
        f"controller.segments.0.steps={k_s}",
        f"controller.segments.1.steps={n_long}",
    )
    K = ocp.horizon.n_nodes - 1
    assert structure.n_stages == K == len(ocp.u_index)
    assert structure.nx == [len(i) for i in ocp.x_index]
    assert structure.nu == [len(i) for i in ocp.u_index] + [0]
    assert structure.nx[k_s] == 4 and structure.nx[k_s + 1] == 2  # the 4 -> 2 state change
    # every row of g is either a dynamics gap or counted in ng of the stage its label names
    ng = [0] * (K + 1)
    for label in ocp.g_labels:
        if label.startswith("gap["):
            continue
        k = re.search(r"k=(\d+)", label)
        ng[int(k.group(1)) if k else 0] += 1  # "init" constrains x_0
    assert structure.ng == ng
    assert ng[0] == 4 and ng[K] == 2  # x_0 = p; two obstacles at x_K
    assert sum(structure.nx) + sum(structure.nu) == ocp.n_vars
    assert sum(structure.nx[1:]) + sum(structure.ng) == ocp.n_constraints
    assert structure.equality == ocp.equality
    qp = sqp_hpipm.nlpsol_options({"convexify_strategy": "eigen-clip"}, structure)["qpsol_options"]
    assert (qp["N"], qp["nx"], qp["nu"], qp["ng"]) == (K, structure.nx, structure.nu, ng)


def test_stage_sizes_reject_a_layout_out_of_stage_order():
    w = ca.SX.sym("w", 5)  # x_0, u_0, x_1, u_1, x_2 (scalars)
    gap0, gap1 = w[2] - w[0] - w[1], w[4] - w[2] - w[3]
    sizes = stage_sizes(w, ca.vertcat(gap0, w[0], gap1, w[4]), [[0], [2], [4]], [[1], [3]])
    assert sizes == {"nx": [1, 1, 1], "nu": [1, 1, 0], "ng": [1, 0, 1]}
    with pytest.raises(ValueError, match="does not follow"):
        stage_sizes(w, ca.vertcat(gap0, w[4], gap1), [[0], [2], [4]], [[1], [3]])
    with pytest.raises(ValueError, match="gap 0"):  # x_1 in the gap through more than a diagonal
        stage_sizes(w, ca.vertcat(w[2] * w[4] - w[0], gap1), [[0], [2], [4]], [[1], [3]])


def test_sqp_hpipm_fails_in_one_line_without_what_it_needs():
    msg = one_line_error("solver=sqp_hpipm", "+solver.options.qpsol_options.N=3")
    assert msg == (
        "solver.options.qpsol_options.N: not an option to set: the stage sizes come from the OCP"
    )
    msg = one_line_error("solver=sqp_hpipm", "+solver.options.qpsol=qrqp")
    assert msg == "solver.options.qpsol: unknown 'qrqp', expected one of ['hpipm']"
    assert "needs convexify_strategy" in one_line_error(
        "solver=sqp_hpipm", "solver.options.convexify_strategy=NONE"
    )
    assert "bogus: unknown option of hpipm" in one_line_error(
        "solver=sqp_hpipm", "+solver.options.qpsol_options.hpipm.bogus=1"
    )
    x = ca.SX.sym("x", 2)
    with pytest.raises(SolverBuildError, match="needs the stage sizes of the OCP"):
        build_solver("sqp_hpipm", {"x": x, "f": ca.sumsqr(x)}, {"convexify_strategy": "eigen-clip"})

"""A sweep's runs that share an OCP build it once per process (mgmpc.mpc.ocp.shared_ocp), and a
reused OCP gives the record of a fresh one."""

from __future__ import annotations

import pandas as pd
import pytest
from conftest import make_cfg

import mgmpc.mpc.ocp
from mgmpc.config import ocp_key
from mgmpc.pipeline import run
from mgmpc.store.records import PREDICTIONS, STEPS

TIMING = ("solve_time_s", "t_wall_total_s")
FAST = ("closed_loop.steps=8", "logging.rerun=false")
MC = ("scenario.perturbation.enabled=true", "controller.scenario_parameters=true")


@pytest.fixture
def builds(monkeypatch):
    """Every build_ocp call of the test, the process's OCP cache empty at its start."""
    monkeypatch.setattr(mgmpc.mpc.ocp, "_SHARED", {})
    calls = []
    real = mgmpc.mpc.ocp.build_ocp

    def counting(*args, **kwargs):
        calls.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(mgmpc.mpc.ocp, "build_ocp", counting)
    return calls


def frames(run_dir):
    steps = pd.read_parquet(run_dir / STEPS).drop(columns=list(TIMING))
    return steps, pd.read_parquet(run_dir / PREDICTIONS)


def assert_same_record(a, b):
    for fa, fb in zip(frames(a), frames(b), strict=True):
        pd.testing.assert_frame_equal(fa, fb, check_exact=True)


@pytest.mark.parametrize("solver", ["ipopt", "fatrop"])
def test_a_reused_ocp_gives_the_record_of_a_fresh_one(builds, tmp_path, solver):
    first = make_cfg("controller=proposed", f"solver={solver}", *FAST)
    other = make_cfg("controller=gran", f"solver={solver}", *FAST)
    # the same OCP, another config (the seed of a jitter that is off changes nothing else)
    again = make_cfg("controller=proposed", f"solver={solver}", "guess.jitter_seed=3", *FAST)
    run(first, tmp_path / "a")
    run(other, tmp_path / "b")  # the solver has solved another problem in between
    s = run(again, tmp_path / "c")
    assert len(builds) == 2, "the third run builds nothing"
    assert s["status"] == "ok"
    assert_same_record(tmp_path / "a", tmp_path / "c")


def test_monte_carlo_draws_share_one_ocp_when_the_scenario_is_a_parameter(builds, tmp_path):
    draws = [make_cfg(*FAST, *MC, f"scenario.perturbation.index={i}") for i in (1, 2)]
    for i, cfg in enumerate(draws):
        run(cfg, tmp_path / f"shared{i}")
    assert len(builds) == 1
    mgmpc.mpc.ocp._SHARED.clear()
    run(draws[1], tmp_path / "fresh")  # draw 2 with an OCP built for it
    assert len(builds) == 2
    assert_same_record(tmp_path / "shared1", tmp_path / "fresh")


def test_draws_with_the_scenario_as_constants_each_build_their_own(builds, tmp_path):
    for i in (1, 2):
        run(make_cfg(*FAST, MC[0], f"scenario.perturbation.index={i}"), tmp_path / f"r{i}")
    assert len(builds) == 2


def _key(*overrides):
    from mgmpc.problem.perturb import perturb

    return ocp_key(perturb(make_cfg(*overrides))[0])


def test_the_key_holds_what_the_ocp_is_built_from():
    base = _key()
    assert _key("scenario.x0=[0,1,0,0]") == base  # the start is the measured state
    assert _key("solver.options.tol=1e-7") != base
    assert _key("controller=gran") != base
    assert _key("scenario.obstacles.0.x=9.0") != base  # a constant of this OCP
    assert _key("controller.scenario_parameters=true") != base
    params = _key("controller.scenario_parameters=true")
    assert _key("controller.scenario_parameters=true", "scenario.obstacles.0.x=9.0") == params
    assert _key("controller.scenario_parameters=true", "scenario.x_ref=[20,0,0,0]") == params
    assert _key("controller.scenario_parameters=true", *MC[:1]) == params  # a draw: values only

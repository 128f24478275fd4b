"""Shared fixtures: configs composed with Hydra's compose API, and built problems."""

from __future__ import annotations

import copy
import functools
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hypothesis import HealthCheck, settings

from mgmpc.config import register_configs
from mgmpc.mpc.horizon import build_horizon
from mgmpc.mpc.ocp import SolveResult, build_ocp
from mgmpc.pipeline import validate
from mgmpc.problem.scenario import build_scenario
from mgmpc.report.sweep.tables import TABLE1_ROWS

ROOT = Path(__file__).resolve().parent.parent
CONF = ROOT / "conf"
# a git checkout, or the files alone (a release archive, the documented-commands test's copy)
IN_GIT = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True).returncode == 0
ROWS = list(TABLE1_ROWS)

register_configs()

# A handful of examples by default, the same ones in every run (derandomized, no example
# database: a run cannot fail on an example another run stored); `pytest
# --hypothesis-profile=thorough` for hundreds, random.
settings.register_profile(
    "default", max_examples=6, deadline=None, derandomize=True, database=None,
    suppress_health_check=[HealthCheck.too_slow],
)  # fmt: skip
settings.register_profile(
    "thorough", max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("default")


def pytest_collection_modifyitems(config, items):
    """Under ``make mutation`` (tools/mutation.py), only the test files of the module being
    mutated (``MGMPC_MUTATION_TESTS``); all of them while mutmut learns which tests call which
    function (``MUTANT_UNDER_TEST`` is ``stats`` or ``list_all_tests`` then)."""
    files = os.environ.get("MGMPC_MUTATION_TESTS")
    if not files or os.environ.get("MUTANT_UNDER_TEST") in ("stats", "list_all_tests"):
        return
    keep = set(files.split(","))
    config.hook.pytest_deselected(items=[i for i in items if i.path.name not in keep])
    items[:] = [i for i in items if i.path.name in keep]


# Where mgmpc writes when a test forgets hydra.run.dir / hydra.sweep.dir (conf/config.yaml and the
# presets' defaults, relative to the repository, where run_python starts every process)
DEFAULT_OUTPUTS = ("runs", "outputs", "multirun")


def _outputs_in_repo() -> set[str]:
    """The directories two levels below :data:`DEFAULT_OUTPUTS` in the repository
    (``runs/<preset>/<stamp>``): what a test writing outside its tmp dir leaves behind."""
    found = set()
    for top in DEFAULT_OUTPUTS:
        for child in (ROOT / top).glob("*"):
            found.add(str(child.relative_to(ROOT)))
            found.update(str(p.relative_to(ROOT)) for p in child.glob("*"))
    return found


@pytest.fixture(autouse=True)
def no_output_in_the_repository():
    """Every test writes into its tmp dirs only: fail the test that leaves a run or sweep
    directory under the repository's ``runs/`` (or Hydra's ``outputs/``, ``multirun/``)."""
    before = _outputs_in_repo()
    yield
    new = sorted(_outputs_in_repo() - before)
    assert not new, f"the test wrote into the repository: {new} (give it hydra.*.dir=<tmp>)"


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", help="rewrite tests/golden/ files")


@pytest.fixture
def update_golden(request) -> bool:
    return request.config.getoption("--update-golden")


def run_python(*args: str, env: dict | None = None, timeout: float = 300):
    """``python <args>`` from the repository root (the real entry points), output as text."""
    return subprocess.run(
        [sys.executable, *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


def run_cli(*args: str, module: str = "mgmpc") -> subprocess.CompletedProcess:
    """``python -m <module> <args>`` in this process (the module's ``__main__`` run as the
    command runs it), for cases where a subprocess's start-up is all the difference: exit
    status and stderr as :func:`run_python` returns them. What the command sets for its
    process (environment, signal handlers, Hydra's log handlers) is restored afterwards."""
    import contextlib
    import io
    import logging
    import runpy
    import signal

    from mgmpc import callbacks
    from mgmpc.jobs import interrupt

    env, argv, hook = dict(os.environ), sys.argv, sys.unraisablehook
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    root = logging.getLogger()
    logs = (root.handlers[:], root.level)
    err, out, code = io.StringIO(), io.StringIO(), 0
    sys.argv = [module, *args]
    # runpy runs <module>.__main__ afresh; one imported by another test stays as it was
    imported = sys.modules.pop(f"{module}.__main__", None)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            runpy.run_module(module, run_name="__main__", alter_sys=True)
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    finally:
        sys.argv, sys.unraisablehook = argv, hook
        if imported is not None:
            sys.modules[f"{module}.__main__"] = imported
        os.environ.clear()
        os.environ.update(env)
        for signum, handler in handlers.items():
            signal.signal(signum, handler)
        for handler in root.handlers[:]:
            if handler not in logs[0]:
                root.removeHandler(handler)
                handler.close()
        root.setLevel(logs[1])
        for noted in (callbacks.EMPTY_SWEEPS, callbacks.FAILED_REPORTS, callbacks.SWEEP):
            noted.clear()
        interrupt.STOP.clear()
    return subprocess.CompletedProcess([module, *args], code, out.getvalue(), err.getvalue())


# What the pipeline logs once a run's first closed-loop step is done (mgmpc.__main__): the marker
# that signal tests wait for, instead of a sleep that a loaded machine can outlast
UNDER_WAY = "closed loop under way"


def wait_under_way(where: Path, proc, runs: int = 1, timeout: float = 300) -> None:
    """Wait until ``runs`` runs have logged :data:`UNDER_WAY` in ``where`` (a log file, or every
    ``*.log`` below a directory), while ``proc`` is alive."""
    import time

    deadline = time.monotonic() + timeout
    while True:
        files = [where] if where.is_file() else list(where.rglob("*.log")) if where.is_dir() else []
        text = "".join(f.read_text(errors="replace") for f in files)
        if text.count(UNDER_WAY) >= runs:
            return
        assert proc.poll() is None, f"exit {proc.returncode} before {runs} runs got under way"
        assert time.monotonic() < deadline, f"not {runs} runs under way in {timeout} s: {where}"
        time.sleep(0.1)


def local_slurm_env() -> dict:
    """Environment variables that point SLURM's commands at ``scripts/slurm-local``'s cluster;
    skips the test when that cluster is not up (``make slurm-up``: root, apt)."""
    conf = Path(os.environ.get("MGMPC_SLURM_DIR", "/var/lib/mgmpc-slurm")) / "etc" / "slurm.conf"
    status = subprocess.run(
        [str(ROOT / "scripts" / "slurm-local"), "status"], capture_output=True, text=True
    )
    if status.returncode != 0:
        pytest.skip(f"no local SLURM cluster ({conf}): `make slurm-up` starts one (root, apt)")
    return {"SLURM_CONF": str(conf)}


@functools.cache
def _composed(overrides: tuple[str, ...]):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose("config", overrides=list(overrides))


def make_cfg(*overrides: str):
    """The composed config of ``conf/config.yaml`` with ``overrides`` (not validated): a fresh
    copy of one composition per distinct overrides (Hydra's compose takes ~0.1-1 s, a copy
    ~10-70 ms)."""
    return copy.deepcopy(_composed(overrides))


def make_problem(*overrides: str):
    """(cfg, scenario, horizon, ocp) of a validated config."""
    cfg = make_cfg(*overrides)
    validate(cfg)
    scenario = build_scenario(cfg.scenario)
    horizon = build_horizon(cfg.controller, scenario)
    return (
        cfg,
        scenario,
        horizon,
        build_ocp(
            horizon, scenario, cfg.solver, cfg.controller.scenario_parameters,
            cfg.controller.transcription,
        ),
    )  # fmt: skip


def resign(run_dir: Path, edit=None) -> None:
    """Rewrite a record's ``summary.json`` (after ``edit(data)``) with valid checksums of every
    file it lists, as anyone who shares a sweep can: checksums detect damage, not a forger."""
    import json

    from mgmpc.files import sha256_file
    from mgmpc.store.records import write_summary

    data = json.loads((run_dir / "summary.json").read_text())
    listed = list(data["files"])
    for key in ("files", "checksum", "non_finite"):
        data.pop(key, None)
    if edit is not None:
        edit(data)
    write_summary(run_dir, data, {name: sha256_file(run_dir / name) for name in listed})


def solve_result(w, objective=0.0, success=True, solve_time=0.0, t_wall=0.0, iterations=1, **kw):
    """A :class:`SolveResult` made by hand (no constraint values, unbounded), for tests of what
    the loop and the records do with it."""
    w = np.asarray(w, float)
    unbounded = (np.full(w.size, -np.inf), np.full(w.size, np.inf))
    fields = {"status": "", "return_code": "", **kw}
    return SolveResult(
        w, np.zeros(0), objective, success, iterations=iterations, solve_time=solve_time,
        t_wall_total=t_wall, bounds=unbounded, **fields,
    )  # fmt: skip

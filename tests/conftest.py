"""Shared fixtures: configs composed with Hydra's compose API, and built problems."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hypothesis import HealthCheck, settings

from mgmpc.config import register_configs, validate
from mgmpc.horizon import build_horizon
from mgmpc.ocp import build_ocp
from mgmpc.report.tables import TABLE1_ROWS
from mgmpc.scenario import build_scenario

ROOT = Path(__file__).resolve().parent.parent
CONF = ROOT / "conf"
ROWS = list(TABLE1_ROWS)

register_configs()

# A handful of examples by default; `pytest --hypothesis-profile=thorough` for hundreds.
settings.register_profile(
    "default", max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "thorough", max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("default")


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


def make_cfg(*overrides: str):
    """The composed config of ``conf/config.yaml`` with ``overrides`` (not validated)."""
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose("config", overrides=list(overrides))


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
    from mgmpc.records import write_summary

    data = json.loads((run_dir / "summary.json").read_text())
    listed = list(data["files"])
    for key in ("files", "checksum", "non_finite"):
        data.pop(key, None)
    if edit is not None:
        edit(data)
    write_summary(run_dir, data, {name: sha256_file(run_dir / name) for name in listed})

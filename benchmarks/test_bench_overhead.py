"""Per-run overhead of a sweep, by phase, for the basic and the joblib launcher.

A real ``python -m mgmpc -m`` sweep in a subprocess (24 closed loops: Monte-Carlo draws 0-7 x
the three rows of the ``montecarlo`` preset, IPOPT, Rerun logging on), timed by
``benchmarks/overhead/sitecustomize.py`` (``MGMPC_PROFILE``): every phase of every run, Hydra's
share of each job, the sweep's launch and aggregation (``overhead/phases.py``). The overhead of a
run is its wall time without its solves. ``MGMPC_BENCH_ROOT`` points the sweep at another
checkout (the same venv; ``MGMPC_BENCH_COMMIT`` names it): how the "before" figures of
reports/bench.md were measured at the start commit of issue 18::

    git archive 8ec5840 | tar -x -C /tmp/before
    MGMPC_BENCH_ROOT=/tmp/before MGMPC_BENCH_COMMIT=8ec5840 OPENBLAS_NUM_THREADS=1 \
        .venv/bin/python -m pytest benchmarks/test_bench_overhead.py --benchmark-only \
        -p no:cacheprovider -o addopts=--strict-markers \
        --benchmark-json=reports/bench/overhead_before.json

``MGMPC_BENCH_BATCH`` adds the same sweep in batch mode (``hydra/sweeper=batch``) when the
checkout has it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from overhead.phases import analyse, read_profile

HERE = Path(__file__).resolve().parent
ROOT = Path(os.environ.get("MGMPC_BENCH_ROOT", HERE.parent))
DRAWS = 8
SWEEP = [
    "experiment=montecarlo",
    f"scenario.perturbation.index=range(0,{DRAWS})",
    "logging.rerun=true",
]
MODES = {
    "basic": ["hydra/launcher=basic"],
    "joblib": ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"],
    "batch_basic": ["hydra/sweeper=batch", "hydra/launcher=basic"],
    # two tasks of 12: one for each worker
    "batch_joblib": [
        "hydra/sweeper=batch",
        "hydra.sweeper.runs_per_task=12",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
    ],
}


def sweep(mode: str, tmp_path: Path) -> dict:
    """Run the sweep of ``mode`` once and analyse its profile."""
    profile, sweep_dir = tmp_path / f"{mode}.jsonl", tmp_path / mode
    env = {
        **os.environ,
        "MGMPC_PROFILE": str(profile),
        "PYTHONPATH": os.pathsep.join([str(HERE / "overhead"), str(ROOT)]),
        "MGMPC_PROGRESS": "off",
    }
    t0 = time.time()
    proc = subprocess.run(
        [sys.executable, "-m", "mgmpc", "-m", *SWEEP, *MODES[mode], f"hydra.sweep.dir={sweep_dir}"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    t1 = time.time()
    assert proc.returncode == 0, proc.stderr[-3000:]
    summaries = list(sweep_dir.glob("*/summary.json"))
    assert len(summaries) == 3 * DRAWS
    return analyse(read_profile(profile), t0, t1)


@pytest.mark.parametrize("mode", list(MODES))
def test_sweep_overhead(benchmark, mode, tmp_path):
    if mode.startswith("batch") and not os.environ.get("MGMPC_BENCH_BATCH", "1") == "1":
        pytest.skip("MGMPC_BENCH_BATCH=0")
    if (
        mode.startswith("batch")
        and not (ROOT / "conf" / "hydra" / "sweeper" / "batch.yaml").exists()
    ):
        pytest.skip(f"{ROOT} has no batch sweeper")
    benchmark.group = "overhead"
    result: dict = {}
    benchmark.pedantic(lambda: result.update(sweep(mode, tmp_path)), rounds=1, iterations=1)
    benchmark.extra_info.update(mode=mode, root=str(ROOT), load=list(os.getloadavg()), **result)
    assert result["n_runs"] > 0
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    )
    benchmark.extra_info["commit"] = os.environ.get("MGMPC_BENCH_COMMIT") or (
        commit.stdout.strip() or "not a git checkout"
    )

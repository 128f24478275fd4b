"""Sweeps through SLURM for real: the single-node cluster of ``scripts/slurm-local``.

``make slurm-up && make test-slurm && make slurm-down``. The cluster tests are slow and are
skipped when that cluster is not up (it needs root and apt to install). They talk to it through
``SLURM_CONF`` (its own slurm.conf), never to another cluster's configuration. The first test
checks the task side's signal handling without SLURM, in the fast suite.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import ROOT, local_slurm_env, wait_under_way

# 4 rows x 2 guesses of 50 steps: a few seconds each, two at a time
EIGHT = ["controller=standard_n10,gran,proposed,nush", "guess.strategy=shifted,hold"]
# a quick build, then minutes of steps (as tests/jobs/test_interrupt.py)
LONG_RUN = ["controller=proposed", "guess.strategy=multistart", "closed_loop.steps=2000"]
# about 0.3 s a step: standard MPC with a 150-step horizon, every step from several guesses
SLOW = ["controller=standard_n10", "controller.segments.0.steps=150", "guess.strategy=multistart"]


# A submitit job process as submitit leaves it (submitit/core/job_environment.py): SIGTERM
# bypassed, its time-limit signal raising from wherever the task is; then the job runs mgmpc.
SUBMITIT_LIKE_TASK = """
import signal, sys
signal.signal(signal.SIGTERM, lambda s, f: print("submitit bypassed SIGTERM", file=sys.stderr))
def submitit_handler(signum, frame):
    raise RuntimeError("submitit's handler ran")
signal.signal(signal.SIGUSR2, submitit_handler)
from mgmpc.__main__ import main
try:
    main()
finally:
    restored = signal.getsignal(signal.SIGUSR2) is submitit_handler
    print("handler restored:", restored, file=sys.stderr)
"""


@pytest.mark.parametrize("sig", [signal.SIGUSR2, signal.SIGTERM], ids=["SIGUSR2", "SIGTERM"])
def test_submitit_task_ends_its_run_on_the_time_limit_signal_and_sigterm(tmp_path, sig):
    run_dir, out_file = tmp_path / "run", tmp_path / "task.out"
    with open(out_file, "w") as out:
        proc = subprocess.Popen(
            [sys.executable, "-c", SUBMITIT_LIKE_TASK, *LONG_RUN, f"hydra.run.dir={run_dir}"],
            cwd=ROOT,
            # HYDRA_MAIN_MODULE: find conf/ from mgmpc/__main__.py as `python -m mgmpc` does
            env={**os.environ, "SUBMITIT_EXECUTOR": "slurm", "RERUN": "off",
                 "HYDRA_MAIN_MODULE": "__main__"},
            stdout=out, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
    wait_under_way(out_file, proc)  # mgmpc's log lines go to stdout; 2000 steps take minutes
    proc.send_signal(sig)
    proc.wait(timeout=60)
    err = out_file.read_text()
    assert proc.returncode == 130, err
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["complete"] is False and summary["status"] == "interrupted"
    assert 0 < summary["n_steps"] < 2000
    assert len(pd.read_parquet(run_dir / "steps.parquet")) == summary["n_steps"]
    assert f"interrupted after {summary['n_steps']} steps by {sig.name}" in err, err
    assert "submitit's handler ran" not in err and "bypassed" not in err, err
    assert "handler restored: True" in err and "Traceback" not in err, err


SBATCH_FAILS = (
    "#!/bin/sh\necho 'sbatch: error: fetch_config: DNS SRV lookup failed' >&2\n"
    "echo 'sbatch: fatal: Could not establish a configuration source' >&2\nexit 1\n"
)


@pytest.mark.parametrize(
    "installed, why",
    [
        # SLURM's commands installed, no controller: once a 16-frame traceback
        ({"sbatch": SBATCH_FAILS, "srun": "#!/bin/sh\nexit 1\n"},
         "sbatch: fatal: Could not establish a configuration source"),
        # no SLURM at all: once submitit's RuntimeError traceback about srun
        ({}, "sbatch and srun not found on PATH"),
        ({"sbatch": SBATCH_FAILS}, "srun not found on PATH"),
    ],
    ids=["no-controller", "not-installed", "no-srun"],
)  # fmt: skip
def test_a_sweep_submitted_where_there_is_no_slurm_is_one_line(
    tmp_path, monkeypatch, installed, why
):
    from conftest import run_cli

    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for name, script in installed.items():
        (bin_dir / name).write_text(script)
        (bin_dir / name).chmod(0o755)
    # this machine's own SLURM commands, if any, hidden: the test is the same everywhere
    path = [d for d in os.environ["PATH"].split(os.pathsep)
            if not any((Path(d) / c).exists() for c in ("sbatch", "srun"))]  # fmt: skip
    monkeypatch.setenv("PATH", os.pathsep.join([str(bin_dir), *path]))
    proc = run_cli("-m", "hydra/launcher=submitit_slurm", "closed_loop.steps=1",
                   f"hydra.sweep.dir={tmp_path / 'sweep'}")  # fmt: skip
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stderr == (
        f"mgmpc: error: hydra/launcher=submitit_slurm: the sweep could not be submitted ({why}); "
        "is there a SLURM cluster here? (`make slurm-up` starts a local one, see docs/slurm.md)\n"
    )


@pytest.fixture(scope="module")
def slurm_env():
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "MGMPC_PROGRESS")}
    # pinned, so that a commit between a sweep and its re-run does not void the runs
    return {**env, **local_slurm_env(), "RERUN": "off", "MGMPC_CODE_VERSION": "slurm"}


def start_sweep(env, root: Path, *overrides: str, cwd: Path = ROOT, log: str = "sweep.log"):
    """``python -m mgmpc -m <overrides>`` through SLURM into ``root``; output to a file."""
    root.mkdir(parents=True, exist_ok=True)
    with open(root.parent / log, "w") as fh:
        return subprocess.Popen(
            [sys.executable, "-m", "mgmpc", "-m", *overrides, "hydra/launcher=submitit_slurm",
             f"hydra.sweep.dir={root}"],
            cwd=cwd, env=env, stdout=fh, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip


def finish(proc, root: Path, log: str = "sweep.log", timeout: float = 400) -> str:
    proc.wait(timeout=timeout)
    return (root.parent / log).read_text()


def end_mid_sweep(env, root: Path, sweep, started, what: str, *scancel: str, delay: float = 0):
    """Start ``sweep``, wait until ``started()`` (and ``delay`` s more), run ``scancel <scancel>``
    (``{job}`` is the array's id); the sweep must end incomplete. Returns (array id, output)."""
    proc = start_sweep(env, root, *sweep)
    job = array_id(root)
    wait_for(started, what)
    time.sleep(delay)
    subprocess.run(["scancel", *(a.format(job=job) for a in scancel)], env=env, check=True)
    out = finish(proc, root)
    assert proc.returncode == 1 and "sweep incomplete:" in out, out
    return job, out


def rerun(env, root: Path, *overrides: str) -> None:
    """The same sweep again into ``root``; it must finish."""
    proc = start_sweep(env, root, *overrides, log="again.log")
    out = finish(proc, root, log="again.log")
    assert proc.returncode == 0, out


def records(root: Path) -> dict[str, dict]:
    return {p.parent.name: json.loads(p.read_text()) for p in sorted(root.glob("*/summary.json"))}


def complete(root: Path) -> dict[str, dict]:
    return {k: s for k, s in records(root).items() if s.get("complete") is True}


def array_id(root: Path) -> str:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        ids = [p.name for p in (root / ".submitit").glob("*") if p.name.isdigit()]
        if ids:
            return ids[0]
        time.sleep(0.2)
    raise AssertionError("no job array submitted")


def wait_for(predicate, what: str, timeout: float = 240):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.2)


def basic_sweep(env, root: Path, *overrides: str) -> None:
    """The same sweep with the basic launcher, the reference of the SLURM ones."""
    proc = subprocess.run(
        [sys.executable, "-m", "mgmpc", "-m", *overrides, f"hydra.sweep.dir={root}",
         "hydra.callbacks.aggregate.enabled=false"],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=400,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr


def assert_same_records(root: Path, ref_root: Path, n: int) -> dict[str, dict]:
    """``n`` complete records in both, equal run by run (identity, side, failed solves, V*,
    states and inputs); returns ``root``'s."""
    ours, ref = complete(root), complete(ref_root)
    assert len(ref) == n and sorted(ours) == sorted(ref)
    for name, s in ref.items():
        assert ours[name]["config_hash"] == s["config_hash"]
        assert (ours[name]["side"], ours[name]["failures"]) == (s["side"], s["failures"]), name
        assert ours[name]["cost"] == pytest.approx(s["cost"], rel=0, abs=1e-9), name
        a = pd.read_parquet(root / name / "steps.parquet")
        b = pd.read_parquet(ref_root / name / "steps.parquet")
        states = [c for c in b.columns if c.startswith(("x_", "u_"))]  # states, next, inputs
        np.testing.assert_allclose(a[states].to_numpy(), b[states].to_numpy(), rtol=0, atol=1e-9)
    return ours


@pytest.mark.slow
def test_table1_through_slurm_equals_the_basic_launcher(slurm_env, tmp_path):
    """28 runs as one job array, from an empty working directory: the records equal the basic
    launcher's, only the sweep directory is written, each task pinned to one core and thread,
    and the submitting side aggregates once (and `python -m mgmpc.report` again, alone)."""
    common = ["experiment=table1", "closed_loop.steps=10"]
    basic_sweep(slurm_env, tmp_path / "basic", *common)
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    root = tmp_path / "slurm"
    out = finish(start_sweep(slurm_env, root, *common, cwd=cwd), root)
    assert "submitted 28 runs as SLURM job array" in out, out
    assert "Traceback" not in out and "sacct" not in out, out
    assert list(cwd.iterdir()) == []  # records only in the sweep directory

    assert_same_records(root, tmp_path / "basic", 28)

    script = next((root / ".submitit").glob("*/*_submission.sh")).read_text()
    assert "--cpus-per-task=1" in script and "--mem=1GB" in script
    assert "export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1" in script

    report = pd.read_parquet(root / "report" / "results.parquet")
    assert len(report) == 28
    again = subprocess.run(
        [sys.executable, "-m", "mgmpc.report", str(root), "--out", str(tmp_path / "again")],
        cwd=ROOT, env=slurm_env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert again.returncode == 0, again.stderr
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "again" / "results.parquet"), report)


@pytest.mark.slow
def test_batch_mode_through_slurm_writes_the_records_of_an_ordinary_sweep(slurm_env, tmp_path):
    """8 runs in array tasks of 3 (the last one of 2): each run its own verified record, equal
    to the basic launcher's; the runs removed afterwards are what the same command runs again."""
    common = [*EIGHT, "closed_loop.steps=10"]
    basic_sweep(slurm_env, tmp_path / "basic", *common)
    root = tmp_path / "batch"
    batch = [*common, "hydra/sweeper=batch", "hydra.sweeper.runs_per_task=3"]
    out = finish(start_sweep(slurm_env, root, *batch), root)
    assert "submitted 3 batch tasks as SLURM job array" in out, out
    assert "Traceback" not in out, out
    ours = assert_same_records(root, tmp_path / "basic", 8)
    assert len(list((root / ".mgmpc" / "tasks").glob("*.json"))) == 3
    # two runs removed: the same command runs exactly those again, the others' records kept
    for name in sorted(ours)[-2:]:
        shutil.rmtree(root / name)
    kept = {n: (root / n / "summary.json").read_bytes() for n in sorted(ours)[:-2]}
    rerun(slurm_env, root, *batch)
    again = (root.parent / "again.log").read_text()
    assert "submitted 3 batch tasks" in again and len(complete(root)) == 8, again
    assert {n: (root / n / "summary.json").read_bytes() for n in kept} == kept  # reused as is


@pytest.mark.slow
def test_cancelled_array_resumes_exactly_the_missing_runs(slurm_env, tmp_path):
    root = tmp_path / "sweep"
    sweep = [*EIGHT, "closed_loop.steps=50", "hydra.launcher.array_parallelism=2"]
    _, out = end_mid_sweep(
        slurm_env, root, sweep, lambda: len(complete(root)) >= 2, "two complete runs", "{job}"
    )
    assert f"re-run with hydra.sweep.dir={root} to finish them" in out, out
    before = complete(root)
    assert 2 <= len(before) < 8, "the cancel came too late to test resuming"

    rerun(slurm_env, root, *sweep)
    after = complete(root)
    assert len(after) == 8 and all(s["n_steps"] == 50 for s in after.values())
    for name, s in before.items():  # kept, not recomputed
        assert after[name]["provenance"]["timestamp"] == s["provenance"]["timestamp"]
    logs = "".join(p.read_text() for p in root.glob("*/*.log"))
    assert logs.count("complete record found, skipped") == len(before)


@pytest.mark.slow
def test_task_killed_by_the_node_leaves_no_complete_record(slurm_env, tmp_path):
    root = tmp_path / "sweep"
    sweep = [*SLOW, "closed_loop.steps=40", "guess.speed=1.0,2.0,3.0"]
    first = root / "0_standard_n10_multistart"
    job, out = end_mid_sweep(
        slurm_env, root, sweep, (first / ".hydra").is_dir, "the first task to start",
        "--signal=KILL", "{job}_0", delay=4,  # mid-run
    )  # fmt: skip
    assert f"1 of 3 runs ended without a result (SLURM tasks {job}_0" in out, out
    assert first.name not in complete(root)  # no summary, or one marked incomplete
    assert len(complete(root)) == 2

    rerun(slurm_env, root, *sweep)
    assert len(complete(root)) == 3 and complete(root)[first.name]["n_steps"] == 40


@pytest.mark.slow
def test_time_limit_signal_writes_partial_steps_and_the_rerun_completes_them(slurm_env, tmp_path):
    """timeout_min=1 with signal_delay_s=20: SLURM sends submitit's signal (SIGUSR2) 10-40 s
    after the start (it checks every 30 s), long before this ~60 s run could end."""
    root = tmp_path / "sweep"
    run = [*SLOW, "closed_loop.steps=200"]
    limit = ["hydra.launcher.timeout_min=1", "hydra.launcher.signal_delay_s=20"]
    proc = start_sweep(slurm_env, root, *run, *limit)
    out = finish(proc, root)
    assert proc.returncode == 1 and "sweep incomplete: 1 of 1 runs" in out, out
    (name,) = records(root)
    partial = records(root)[name]
    assert partial["complete"] is False and partial["status"] == "interrupted"
    assert 0 < partial["n_steps"] < 200
    steps = pd.read_parquet(root / name / "steps.parquet")
    assert len(steps) == partial["n_steps"]
    log = "".join(p.read_text() for p in (root / ".submitit").glob("*/*_log.*"))
    assert f"interrupted after {partial['n_steps']} steps by SIGUSR2" in log, log

    rerun(slurm_env, root, *run, "hydra.launcher.timeout_min=5")
    done = complete(root)[name]
    assert done["n_steps"] == 200
    full = pd.read_parquet(root / name / "steps.parquet")
    pd.testing.assert_frame_equal(
        full.iloc[: len(steps)].drop(columns=_timing(full)), steps.drop(columns=_timing(steps))
    )


def _timing(frame: pd.DataFrame) -> list[str]:
    return [c for c in frame.columns if "time" in c or c.endswith("_s") or "wall" in c]

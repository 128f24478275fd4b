"""Interrupted runs never look complete; the same config gives the same closed loop."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from conftest import ROOT, run_python, wait_under_way

LONG_RUN = ["controller=proposed", "guess.strategy=multistart", "closed_loop.steps=2000"]


def start(run_dir: Path, err_file: Path):
    """The long run, its stderr (with the step bar, forced on) into ``err_file``."""
    with open(err_file, "w") as err:
        return subprocess.Popen(
            [sys.executable, "-m", "mgmpc", *LONG_RUN, f"hydra.run.dir={run_dir}"],
            cwd=ROOT,
            stdout=subprocess.DEVNULL,
            stderr=err,
            text=True,
            env={**os.environ, "MGMPC_PROGRESS": "on"},
        )


# SIGTERM in make test-all: the same handler as SIGINT (and SIGTERM of a SLURM task is in the
# fast suite, tests/jobs/test_slurm.py)
@pytest.mark.parametrize(
    "sig",
    [signal.SIGINT, pytest.param(signal.SIGTERM, marks=pytest.mark.slow)],
    ids=["SIGINT", "SIGTERM"],
)
def test_signal_leaves_a_record_marked_incomplete(tmp_path, sig):
    err_file = tmp_path.parent / f"{tmp_path.name}.err"
    proc = start(tmp_path, err_file)
    deadline = time.monotonic() + 120
    while max(map(int, re.findall(r"(\d+)/2000", err_file.read_text())), default=0) < 3:
        assert proc.poll() is None and time.monotonic() < deadline, err_file.read_text()
        time.sleep(0.1)  # until the bar shows the closed loop under way (2000 steps take minutes)
    proc.send_signal(sig)
    proc.wait(timeout=60)
    err = err_file.read_text()
    assert proc.returncode == 130, err
    # CasADi may print its own warning first when the signal lands inside a solve
    last = err.strip().splitlines()[-1]
    assert last.startswith("mgmpc: interrupted after ") and "Traceback" not in err, err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["complete"] is False and summary["status"] == "interrupted"
    done = summary["n_steps"]
    assert 0 < done < 2000
    assert int(re.search(r"after (\d+) steps", last).group(1)) == done
    assert len(pd.read_parquet(tmp_path / "steps.parquet")) == done
    assert not (tmp_path / "predictions.parquet").exists()
    # the report refuses it as a complete run
    rep = run_python(
        "-m", "mgmpc.report", str(tmp_path), "--out", str(tmp_path / "r"), "--guess", "multistart"
    )
    assert rep.returncode == 2 and "holds no complete run" in rep.stderr
    assert f"excluded {tmp_path}: incomplete (interrupted)" in rep.stderr


def test_ctrl_c_during_a_global_solve_ends_the_run_instead_of_failing_the_solve(tmp_path):
    """Gurobi takes SIGINT for itself while it optimises and returns INTERRUPTED: that is the
    user's Ctrl-C, and the run is recorded as interrupted, not finished with a failed solve."""
    pytest.importorskip("gurobipy")
    err_file = tmp_path.parent / f"{tmp_path.name}.err"
    with open(err_file, "w") as err:
        proc = subprocess.Popen(
            [sys.executable, "-m", "mgmpc", "controller=proposed_6x04", "solver=global",
             "closed_loop.steps=2000", "logging.rerun=false", f"hydra.run.dir={tmp_path}"],
            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=err, text=True,
            env={**os.environ, "MGMPC_PROGRESS": "on"},
        )  # fmt: skip
    deadline = time.monotonic() + 120
    while max(map(int, re.findall(r"(\d+)/2000", err_file.read_text())), default=0) < 3:
        assert proc.poll() is None and time.monotonic() < deadline, err_file.read_text()
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)  # most of a global step is spent inside Gurobi
    proc.wait(timeout=60)
    err = err_file.read_text()
    assert proc.returncode == 130, err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["complete"] is False and summary["status"] == "interrupted", err
    steps = pd.read_parquet(tmp_path / "steps.parquet")
    assert len(steps) == summary["n_steps"] and steps["success"].all()  # no solve failed by it


def test_same_config_twice_gives_the_same_closed_loop(tmp_path):
    frames, costs = [], []
    for i in range(2):
        d = tmp_path / str(i)
        proc = run_python("-m", "mgmpc", "controller=gran", f"hydra.run.dir={d}")
        assert proc.returncode == 0, proc.stderr
        frames.append(pd.read_parquet(d / "steps.parquet"))
        s = json.loads((d / "summary.json").read_text())
        costs.append(s["cost"])
        assert (
            s["config_hash"]
            == json.loads((tmp_path / "0" / "summary.json").read_text())["config_hash"]
        )
    assert abs(costs[0] - costs[1]) <= 1e-9
    timing = ["solve_time_s", "t_wall_total_s"]
    pd.testing.assert_frame_equal(
        frames[0].drop(columns=timing), frames[1].drop(columns=timing), check_exact=True
    )


def test_nothing_in_mgmpc_unpickles():
    banned = re.compile(r"\bpickle\b|read_pickle|allow_pickle\s*=\s*True|joblib\.load|dill\b")
    offenders = [str(p) for p in (ROOT / "mgmpc").rglob("*.py") if banned.search(p.read_text())]
    assert offenders == []


def _group_alive(pgid: int) -> list[str]:
    """Processes of the group that have not exited (zombies excluded)."""
    out = subprocess.run(["ps", "-eo", "pgid=,stat=,args="], capture_output=True, text=True).stdout
    return [
        ln for ln in out.splitlines() if ln.split()[0] == str(pgid) and "Z" not in ln.split()[1]
    ]


def _parallel_sweep(root: Path, log: Path):
    # three 5-step runs, then three of 6000 steps (over 10 s each: under way when signalled)
    cmd = [sys.executable, "-m", "mgmpc", "-m", "closed_loop.steps=5,6000",
           "guess.strategy=shifted,hold,previous", "logging.rerun=false",
           "hydra/launcher=joblib", f"hydra.sweep.dir={root}",
           "hydra.callbacks.aggregate.enabled=false"]  # fmt: skip
    with open(log, "w") as fh:
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=fh, stderr=subprocess.STDOUT,
                                start_new_session=True)  # fmt: skip
    wait_under_way(root, proc, runs=5)  # the short runs, and a long one in each worker
    return proc


# ctrl-c in the fast suite; the same hand-over for SIGTERM and SIGKILL in make test-all
@pytest.mark.parametrize(
    "how", ["ctrl-c", pytest.param("sigterm", marks=pytest.mark.slow),
            pytest.param("sigkill", marks=pytest.mark.slow)],
)  # fmt: skip
def test_an_interrupted_parallel_sweep_ends_every_worker_and_keeps_resumable_records(tmp_path, how):
    """Ctrl-C (SIGINT to the whole process group, as a terminal sends it), SIGTERM of the sweep
    process alone (a batch system; the sweep hands it to its workers before loky kills them) or
    SIGKILL of it (the workers' watchdog): no worker outlives the sweep by more than a few
    seconds, no traceback, every run in progress is recorded as incomplete, and the message says
    what was kept."""
    root, log = tmp_path / "sweep", tmp_path / "sweep.log"
    proc = _parallel_sweep(root, log)
    if how == "ctrl-c":
        os.killpg(proc.pid, signal.SIGINT)
    elif how == "sigterm":
        proc.terminate()
    else:
        proc.kill()
    proc.wait(timeout=60)
    deadline = time.monotonic() + 8  # GRACE_S of mgmpc.jobs.interrupt, and some
    while _group_alive(proc.pid):
        assert time.monotonic() < deadline, _group_alive(proc.pid)
        time.sleep(0.1)
    text = log.read_text()
    assert "Traceback" not in text and "leaked" not in text, text
    stopped = [json.loads(p.read_text()) for p in root.glob("*/summary.json")]
    assert any(s["complete"] is False and s["status"] == "interrupted" for s in stopped), text
    assert all(s["complete"] is False or s["n_steps"] in (5, 6000) for s in stopped)
    if how != "sigkill":
        assert proc.returncode == 130
        last = text.strip().splitlines()[-1]
        assert last.startswith("mgmpc: sweep interrupted: ") and "stopped mid-run" in last, text


def test_an_interrupt_that_lands_in_a_finalizer_prints_no_traceback(monkeypatch, capsys):
    """A signal's KeyboardInterrupt raised inside a weakref callback cannot propagate; once STOP
    is set (the loop stops on it) it is dropped instead of printed; other errors still print."""
    import gc
    import weakref

    from mgmpc.jobs import interrupt

    monkeypatch.setattr(sys, "unraisablehook", interrupt._unraisable)
    monkeypatch.setattr(interrupt, "STOP", threading.Event())

    class Thing:
        pass

    def finalize(exc):
        def callback(_):
            raise exc

        obj = Thing()
        ref = weakref.ref(obj, callback)
        del obj
        gc.collect()
        return ref

    interrupt.STOP.set()
    finalize(KeyboardInterrupt())
    assert capsys.readouterr().err == ""
    finalize(ValueError("a real error"))
    assert "ValueError: a real error" in capsys.readouterr().err


def test_ctrl_c_while_a_basic_sweep_composes_its_next_job_exits_130(tmp_path, monkeypatch):
    """Ctrl-C that lands in OmegaConf while Hydra composes the next job left OmegaConf to fail
    on its own half-made node ('NoneType' object has no attribute '_invalidate_flags_cache',
    seen at 2 of 8 delays), printed as a config error with exit 2: whatever fails after a
    signal is the interrupt."""
    from conftest import run_cli
    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from omegaconf.errors import ConfigAttributeError

    from mgmpc.jobs import interrupt

    compose, calls = ConfigLoaderImpl.load_sweep_config, []

    def interrupted_second(self, master_config, sweep_overrides):
        calls.extend(o for o in sweep_overrides if o == "controller=gran")
        if len(calls) == 2:  # the launcher composing job 1 (after the sweeper checked it)
            interrupt.STOP.set()
            raise ConfigAttributeError(
                "'NoneType' object has no attribute '_invalidate_flags_cache'"
            )
        return compose(self, master_config, sweep_overrides)

    monkeypatch.setattr(ConfigLoaderImpl, "load_sweep_config", interrupted_second)
    sweep = tmp_path / "sweep"
    proc = run_cli("-m", "controller=standard_n10,gran", "closed_loop.steps=1",
                   "logging.rerun=false", f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.splitlines()[-1].startswith(
        f"mgmpc: sweep interrupted: 1 of 2 runs complete and kept in {sweep}"
    ), proc.stderr
    assert "error" not in proc.stderr

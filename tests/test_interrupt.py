"""Interrupted runs never look complete; the same config gives the same closed loop."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from conftest import ROOT, run_python

LONG_RUN = ["controller=proposed", "guess.strategy=multistart", "closed_loop.steps=2000"]


def start(run_dir: Path):
    return subprocess.Popen(
        [sys.executable, "-m", "mgmpc", *LONG_RUN, f"hydra.run.dir={run_dir}"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_leaves_a_record_marked_incomplete(tmp_path, sig):
    proc = start(tmp_path)
    deadline = time.monotonic() + 60
    while not (tmp_path / ".hydra" / "config.yaml").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(2.0)  # well into the closed loop (2000 steps take minutes)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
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
    assert rep.returncode == 2 and "not marked complete" in rep.stderr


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

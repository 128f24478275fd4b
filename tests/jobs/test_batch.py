"""Batch mode (hydra/sweeper=batch, mgmpc/jobs/batch.py): many closed loops per Hydra task, each
with the run directory and the record it has in an ordinary sweep."""

from __future__ import annotations

import json
import os
import shutil

import pandas as pd
import pytest
from conftest import run_python

from mgmpc.store.records import PREDICTIONS, STEPS, SUMMARY, verify_record

# 2 draws x 3 rows of the montecarlo preset, 2 steps each, no report: 6 runs
SWEEP = [
    "experiment=montecarlo",
    "scenario.perturbation.index=range(0,2)",
    "closed_loop.steps=2",
    # a subdir with Hydra's resolver and the job's overrides, as ground_truth's: resolved per run
    "hydra.sweep.subdir=${hydra.job.num}_${hydra:runtime.choices.controller}_"
    "${scenario.perturbation.index}_${hydra.job.override_dirname}",
    "hydra.callbacks.aggregate.enabled=false",
]
BATCH = ["hydra/sweeper=batch", "hydra.sweeper.runs_per_task=4"]
TIMINGS = {"solve_ms_mean", "solve_ms_median", "solve_ms_p95", "solve_ms_max", "solver_ms_mean",
           "solver_ms_median", "build_s", "wall_s", "provenance", "files", "checksum"}  # fmt: skip


def sweep(directory, *extra, launcher="basic"):
    proc = run_python(
        "-m", "mgmpc", "-m", *SWEEP, *extra, f"hydra/launcher={launcher}",
        f"hydra.sweep.dir={directory}",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc


def records(directory) -> dict:
    out = {}
    for path in sorted(directory.glob(f"*/{SUMMARY}")):
        summary, problem = verify_record(path.parent)
        assert problem is None, (path, problem)
        out[path.parent.name] = summary
    return out


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    """The same sweep, ordinary and in batch mode (2 tasks of up to 4 runs)."""
    root = tmp_path_factory.mktemp("batch")
    sweep(root / "ordinary", "hydra/sweeper=basic")  # the preset's default is batch
    batch = sweep(root / "batch", *BATCH)
    return root / "ordinary", root / "batch", batch


def test_a_batch_sweep_writes_the_records_of_an_ordinary_one(both):
    ordinary, batch, proc = both
    a, b = records(ordinary), records(batch)
    assert len(a) == 6 and set(a) == set(b)  # the same run directories: job numbers as Hydra's
    assert "4_gran_1_closed_loop.steps=2,controller=gran" in "".join(a)
    for name in a:
        same = {k: v for k, v in a[name].items() if k not in TIMINGS}
        assert same == {k: v for k, v in b[name].items() if k not in TIMINGS}, name
        steps = [pd.read_parquet(d / name / STEPS) for d in (ordinary, batch)]
        timing = ["solve_time_s", "t_wall_total_s"]
        pd.testing.assert_frame_equal(*(s.drop(columns=timing) for s in steps), check_exact=True)
        preds = [pd.read_parquet(d / name / PREDICTIONS) for d in (ordinary, batch)]
        pd.testing.assert_frame_equal(*preds, check_exact=True)
        assert (ordinary / name / "config.yaml").read_bytes() == (
            batch / name / "config.yaml"
        ).read_bytes()
    assert "6 runs in 2 tasks of up to 4" in proc.stderr + proc.stdout
    tasks = sorted(p.name for p in (batch / ".mgmpc" / "tasks").iterdir() if p.is_dir())
    assert tasks == ["0", "1"]  # Hydra's files of each task, none in the run directories
    assert not list(batch.glob("*/.hydra"))


def test_batch_and_ordinary_sweeps_resume_each_other(both, tmp_path):
    ordinary, batch, _ = both
    copy = tmp_path / "sweep"
    shutil.copytree(ordinary, copy)
    lost = next(copy.glob("4_gran_1_*"))
    (lost / SUMMARY).unlink()  # one run lost
    proc = sweep(copy, *BATCH)
    out = proc.stderr + proc.stdout
    assert out.count("complete record found, skipped") == 5
    assert verify_record(lost)[1] is None
    summary = json.loads((lost / SUMMARY).read_text())
    assert summary["config_hash"] == records(batch)[lost.name]["config_hash"]


@pytest.mark.parametrize("value", ["0", "true", "many"])
def test_runs_per_task_must_be_a_positive_integer_or_auto(value, tmp_path):
    proc = run_python(
        "-m", "mgmpc", "-m", *SWEEP, *BATCH[:1], f"hydra.sweeper.runs_per_task={value}",
        f"hydra.sweep.dir={tmp_path}",
    )  # fmt: skip
    assert proc.returncode == 2
    assert "hydra.sweeper.runs_per_task: must be an integer >= 1 or 'auto', got" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_auto_runs_per_task_makes_four_tasks_per_worker_and_one_for_the_basic_launcher(tmp_path):
    from omegaconf import OmegaConf

    from hydra_plugins.mgmpc_batch.batch_sweeper import launcher_workers

    def workers(**node):
        return launcher_workers(OmegaConf.create(node))

    cores = os.cpu_count()
    assert workers(_target_="x.JoblibLauncher", n_jobs=3) == 3
    assert workers(_target_="x.JoblibLauncher", n_jobs=-1) == cores  # joblib: every core
    assert workers(_target_="x.JoblibLauncher", n_jobs=-cores - 5) == 1
    assert workers(_target_="x.SlurmLauncher", array_parallelism=64) == 64
    assert workers(_target_="x.submitit_launcher.LocalLauncher") == cores
    assert workers(_target_="x.BasicLauncher") == 1
    proc = sweep(tmp_path / "basic", "hydra/sweeper=batch")
    assert "batch sweep: 6 runs in 1 task of up to 6" in proc.stderr + proc.stdout
    assert "runs_per_task=auto: 1 task for 1 worker)" in proc.stderr + proc.stdout


@pytest.mark.slow
def test_a_batch_sweep_under_submitit(both, tmp_path):
    ordinary, _, _ = both
    directory = tmp_path / "submitit"
    sweep(directory, *BATCH, launcher="submitit_local")
    assert set(records(directory)) == set(records(ordinary))
    assert (directory / ".submitit").is_dir()


def test_compare_sweeps_finds_identical_records_and_sizes_a_difference(both, tmp_path):
    import importlib.util

    from conftest import ROOT

    spec = importlib.util.spec_from_file_location("compare", ROOT / "tools" / "compare_sweeps.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    ordinary, batch, _ = both
    assert tool.compare(ordinary, batch)["identical"] == 6
    changed = tmp_path / "changed"
    shutil.copytree(batch, changed)
    run = sorted(changed.glob("*/summary.json"))[0]
    data = json.loads(run.read_text())
    data["cost"] += 0.5
    run.write_text(json.dumps(data))
    result = tool.compare(ordinary, changed)
    assert result["identical"] == 5 and result["summary_keys"] == {"cost": 1}
    assert max(result["cost_abs"]) == pytest.approx(0.5)
    assert "identical (timings aside): 5 of 6" in tool.report(result)
    # runs named otherwise (another subdir pattern) are matched by their identity
    renamed = tmp_path / "renamed"
    shutil.copytree(batch, renamed)
    for i, run_dir in enumerate(sorted(p for p in renamed.iterdir() if p.name[0].isdigit())):
        run_dir.rename(renamed / f"run{i}")
    assert tool.compare(ordinary, renamed)["runs"][2] == 0
    assert tool.compare(ordinary, renamed, by="hash")["identical"] == 6


@pytest.mark.slow
def test_an_interrupted_batch_sweep_records_its_run_and_resumes(tmp_path):
    """Ctrl-C of a joblib batch sweep: exit 130 without a traceback, the run in progress named
    and recorded as incomplete, and the same command finishes exactly what is missing."""
    import os
    import signal
    import subprocess
    import sys

    from conftest import ROOT, wait_under_way

    root, log = tmp_path / "sweep", tmp_path / "sweep.log"
    # three 5-step runs, then three of 6000 steps: the interrupt lands in one under way
    cmd = [sys.executable, "-m", "mgmpc", "-m", "closed_loop.steps=5,6000",
           "guess.strategy=shifted,hold,previous", "logging.rerun=false",
           "hydra/launcher=joblib", *BATCH[:1], "hydra.sweeper.runs_per_task=2",
           f"hydra.sweep.dir={root}", "hydra.callbacks.aggregate.enabled=false"]  # fmt: skip
    with open(log, "w") as fh:
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=fh, stderr=subprocess.STDOUT,
                                start_new_session=True)  # fmt: skip
    wait_under_way(root, proc, runs=4)  # the three short runs, and one long
    os.killpg(proc.pid, signal.SIGINT)
    assert proc.wait(timeout=60) == 130
    text = log.read_text()
    assert "Traceback" not in text, text
    stopped = [p for p in root.glob("*/summary.json") if not json.loads(p.read_text())["complete"]]
    assert stopped, text
    assert f"mgmpc: {stopped[0].parent}: interrupted after" in text
    assert ".mgmpc/tasks" not in text.split("interrupted after")[0].splitlines()[-1]
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr[-2000:]
    assert len(records(root)) == 6

"""Ablation presets, launchers, resumable sweeps, Monte-Carlo draws and their aggregation."""

from __future__ import annotations

import io
import json
import os
import pickle
import shlex
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
from conftest import CONF, ROOT, local_slurm_env, make_cfg, run_python
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from mgmpc.callbacks import SweepProgress, sweep_size
from mgmpc.config import ConfigError, count_jobs
from mgmpc.files import DirLock
from mgmpc.jobs.progress import SWEEP_BAR_ENV, bar
from mgmpc.mpc.horizon import build_horizon
from mgmpc.pipeline import validate
from mgmpc.problem.perturb import perturb
from mgmpc.problem.scenario import build_scenario
from mgmpc.report.stats import bootstrap_ci, pareto_front, ratio_of_means
from mgmpc.report.sweep.aggregate import montecarlo
from mgmpc.store.records import verify_record

# Our launcher files share the plugins' names (see mgmpc.config.register_resolvers).
LAUNCHER_NAME = "ignore:\\s*'hydra/launcher/\\w+' is validated against ConfigStore schema"
PRESETS = {
    "table1": (28, "BasicLauncher"),
    "table1_global": (7, "BasicLauncher"),
    "ground_truth": (48, "JoblibLauncher"),
    "verdicts": (64, "JoblibLauncher"),
    "robustness": (224, "JoblibLauncher"),
    "horizon": (192, "JoblibLauncher"),
    "ci_placement": (16, "JoblibLauncher"),
    "weights": (24, "JoblibLauncher"),
    "init": (84, "JoblibLauncher"),
    "solver": (42, "JoblibLauncher"),
    "jitter": (112, "JoblibLauncher"),
    "montecarlo": (630, "JoblibLauncher"),
}
# A fast sweep: 3 rows x 2 guesses, 3 closed-loop steps, no recordings, no aggregation.
SMALL = [
    "controller=standard_n10,gran,proposed",
    "guess.strategy=shifted,hold",
    "closed_loop.steps=3",
    "logging.rerun=false",
    "hydra.callbacks.aggregate.enabled=false",
]


def compose_hydra(*overrides: str):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose("config", overrides=list(overrides), return_hydra_config=True)


@pytest.mark.filterwarnings(LAUNCHER_NAME)
@pytest.mark.parametrize("name", sorted(PRESETS))
def test_every_preset_composes_and_expands_to_its_run_count(name):
    runs, launcher = PRESETS[name]
    cfg = compose_hydra(f"experiment={name}")
    assert cfg.hydra.mode.name == "MULTIRUN"
    assert sweep_size(cfg) == runs
    assert cfg.hydra.launcher._target_.endswith(launcher)
    assert str(cfg.hydra.sweep.dir).startswith(f"runs/{name}/")


@pytest.mark.filterwarnings(LAUNCHER_NAME)
def test_a_preset_is_narrowed_by_a_key_of_its_swept_controllers():
    # docs/ablations-and-sweeps.md: make sweep EXP=horizon ARGS='controller.params.k_s=8,10
    # controller.params.dt2=0.4'. Hydra first composes the config with the overrides that are
    # no sweep; it once was standard_n10's, without controller.params ("Key 'dt2' is not in
    # struct")
    cfg = compose_hydra("experiment=horizon", "controller.params.dt2=0.4")
    assert cfg.controller.params.dt2 == 0.4
    params = OmegaConf.to_container(cfg.hydra.sweeper.params)
    task = ["controller.params.k_s=8,10", "controller.params.dt2=0.4"]
    assert count_jobs(params, task) == 3 * 2 * 4 * 1


LAUNCHERS = {
    "joblib": ("hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher", "n_jobs"),
    "submitit_local": (
        "hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher",
        "timeout_min",
    ),
    "submitit_slurm": (  # submitit's, waiting for a whole job array (hydra_plugins/mgmpc_slurm)
        "hydra_plugins.mgmpc_slurm.slurm_launcher.SlurmLauncher",
        "timeout_min",
    ),
}


@pytest.mark.filterwarnings(LAUNCHER_NAME)
@pytest.mark.parametrize("launcher", sorted(LAUNCHERS))
def test_launcher_configs_compose(launcher):
    from hydra.plugins.launcher import Launcher
    from hydra.utils import get_class

    target, key = LAUNCHERS[launcher]
    cfg = compose_hydra(f"hydra/launcher={launcher}", f"hydra.launcher.{key}=3")
    assert cfg.hydra.launcher._target_ == target
    assert issubclass(get_class(target), Launcher)  # the plugin is installed and is a launcher
    assert cfg.hydra.launcher[key] == 3  # the override reached the launcher's node
    if launcher == "submitit_slurm":
        assert {"partition", "array_parallelism", "cpus_per_task"} <= set(cfg.hydra.launcher)


@pytest.mark.parametrize(("k_s", "n_long", "dt2"), [(5, 2, 0.2), (13, 6, 0.8), (8, 3, 0.6)])
def test_horizon_baselines_cover_the_same_time(k_s, n_long, dt2):
    covered = {}
    for row in ("h_proposed", "h_gran", "h_standard"):
        cfg = make_cfg(
            f"controller={row}",
            f"controller.params.k_s={k_s}",
            f"controller.params.n_long={n_long}",
            f"controller.params.dt2={dt2}",
        )
        validate(cfg)
        h = build_horizon(cfg.controller, build_scenario(cfg.scenario)).describe()
        covered[row] = h["covered_s"]
        assert h["k_s"] == (k_s if row != "h_standard" else round(k_s + n_long * dt2 / 0.2))
    assert np.allclose(list(covered.values()), k_s * 0.2 + n_long * dt2)


def test_perturbation_is_deterministic_per_index_and_off_by_default():
    base = make_cfg()
    assert perturb(base) == (base, None)
    on = ("scenario.perturbation.enabled=true",)
    a, info_a = perturb(make_cfg(*on, "scenario.perturbation.index=3"))
    _, info_b = perturb(make_cfg(*on, "scenario.perturbation.index=3"))
    _, info_c = perturb(make_cfg(*on, "scenario.perturbation.index=4"))
    drawn = ("obstacles", "x0")  # what a draw sets (the record also names its index)
    assert info_a == info_b and all(info_a[k] != info_c[k] for k in drawn)
    circle = info_a["obstacles"][0]
    assert -0.6 <= circle["y"] <= 0.4 and 9.0 <= circle["x"] <= 11.0
    assert 1.2 <= circle["a"] == circle["b"] <= 1.8
    assert list(a.scenario.x0) == info_a["x0"]
    with pytest.raises(ConfigError, match="radius_rel"):
        perturb(make_cfg(*on, "scenario.perturbation.radius_rel=1.5"))


def test_rejected_draw_is_recorded_not_raised(tmp_path):
    from mgmpc.pipeline import run

    # draw 11 of the default stream puts the target inside the perturbed ellipse
    cfg = make_cfg("scenario.perturbation.enabled=true", "scenario.perturbation.index=11")
    s = run(cfg, tmp_path)
    assert s["status"] == "rejected" and "inside scenario.obstacles" in s["reason"]
    disk = json.loads((tmp_path / "summary.json").read_text())
    assert disk["complete"] is True and disk["status"] == "rejected"
    assert not (tmp_path / "steps.parquet").exists()
    assert run(cfg, tmp_path)["skipped"] is True  # a rejection is a complete record too


def test_run_skips_a_complete_record_and_reruns_anything_else(tmp_path):
    from mgmpc.pipeline import run

    cfg = make_cfg("closed_loop.steps=2", "logging.rerun=false")
    first = run(cfg, tmp_path)
    assert "skipped" not in first
    again = run(cfg, tmp_path)
    assert again["skipped"] is True and again["config_hash"] == first["config_hash"]
    assert (
        again["provenance"]["timestamp"]
        == json.loads((tmp_path / "summary.json").read_text())["provenance"]["timestamp"]
    )
    # a half-written run (summary marked incomplete) is rerun
    path = tmp_path / "summary.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), "complete": False}))
    assert "skipped" not in run(cfg, tmp_path)
    # another config in the same directory is rerun, not reused
    other = make_cfg("closed_loop.steps=3", "logging.rerun=false")
    assert run(other, tmp_path)["n_steps"] == 3


def test_progress_bar_is_quiet_under_ci(monkeypatch):
    from mgmpc.jobs.progress import wanted

    tty = io.StringIO()
    tty.isatty = lambda: True
    monkeypatch.delenv("MGMPC_PROGRESS", raising=False)
    monkeypatch.delenv("CI", raising=False)
    assert wanted(tty)
    monkeypatch.setenv("CI", "true")
    assert not wanted(tty)
    monkeypatch.setenv("MGMPC_PROGRESS", "on")
    assert wanted(io.StringIO())


def test_progress_bar_draws_only_when_wanted(monkeypatch, capsys):
    monkeypatch.setenv("MGMPC_PROGRESS", "on")
    with bar(10, "sweep", unit="run") as b:
        b.update(3)
    assert "3/10" in capsys.readouterr().err
    monkeypatch.setenv("MGMPC_PROGRESS", "off")
    with bar(10, "sweep") as b:
        b.update(3)
    assert capsys.readouterr().err == ""


@pytest.mark.filterwarnings(LAUNCHER_NAME)
def test_sweep_progress_callback_pickles_while_its_bar_runs(tmp_path, monkeypatch):
    # the joblib and submitit launchers pickle the callbacks after on_multirun_start
    monkeypatch.setenv("MGMPC_PROGRESS", "on")
    cfg = compose_hydra("experiment=ci_placement", f"hydra.sweep.dir={tmp_path}")
    cb = SweepProgress(interval=0.05)
    cb.on_multirun_start(cfg)
    try:
        assert cb._thread is not None and cb._thread.is_alive()
        clone = pickle.loads(pickle.dumps(cb))
        assert clone.interval == 0.05 and clone._thread is None
        assert os.environ[SWEEP_BAR_ENV] == "1"
    finally:
        cb.on_multirun_end(cfg)
    assert SWEEP_BAR_ENV not in os.environ


@pytest.mark.skipif(shutil.which("script") is None, reason="needs script(1) from util-linux")
@pytest.mark.parametrize(
    "launcher",
    # the parallel launchers' sweeps are in the fast suite too (test_two_job_sweep_...)
    [
        "basic",
        pytest.param("joblib", marks=pytest.mark.slow),
        pytest.param("submitit_local", marks=pytest.mark.slow),
        pytest.param("submitit_slurm", marks=pytest.mark.slow),
    ],
)
def test_sweep_in_a_terminal_through_every_launcher(tmp_path, launcher):
    """What a user types, in a pseudo-terminal (the bar is on): every run completes, its result
    line is printed above the bar, and nothing is a traceback."""
    root = tmp_path / "sweep"
    cmd = [
        sys.executable, "-m", "mgmpc", "-m", "controller=standard_n10,proposed",
        "closed_loop.steps=3", "logging.rerun=false", f"hydra/launcher={launcher}",
        f"hydra.sweep.dir={root}", "hydra.callbacks.aggregate.enabled=false",
    ]  # fmt: skip
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "MGMPC_PROGRESS")}
    if launcher == "submitit_slurm":  # tests/jobs/test_slurm.py: the local cluster, or skipped
        env.update(local_slurm_env())
    proc = subprocess.run(
        ["script", "-qefc", shlex.join(cmd), str(tmp_path / "typescript")],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=240, stdin=subprocess.DEVNULL,
    )  # fmt: skip
    out = (tmp_path / "typescript").read_text(errors="replace")
    assert proc.returncode == 0, out
    assert "Traceback" not in out and "Error" not in out, out
    assert "2/2" in out, out  # the bar was drawn, and reached the end
    lines = [ln.rsplit("\r", 1)[-1] for ln in out.splitlines()]
    assert sum(ln.startswith(("standard_n10 [shifted]: V*=", "proposed [shifted]: V*="))
               for ln in lines) == 2, out  # fmt: skip
    assert all(s["complete"] and s["n_steps"] == 3 for s in _records(root).values())
    assert len(_records(root)) == 2


def test_montecarlo_statistics_pair_runs_by_scenario():
    rows = []
    rows_of = (("standard_n10", 100, 1.0), ("gran", 95, 2.0), ("proposed", 90, 1.5))
    for i in range(40):
        for ctrl, cost, ms in rows_of:
            rows.append(
                {
                    "status": "ok",
                    "ov.controller": ctrl,
                    "ov.scenario.perturbation.index": str(i),
                    "cost": cost * (1 + 0.01 * (i % 5)),
                    "solve_ms_mean": ms,
                    "side": "below" if (ctrl == "proposed" and i < 10) else "above",
                    "failures": 0,
                    "min_clearance": 1.5,
                    "reached": not (ctrl == "standard_n10" and i == 0),
                    "reason": None,
                }
            )
    rows.append({"status": "rejected", "ov.controller": "gran", "reason": "target inside",
                 "ov.scenario.perturbation.index": "40"})  # fmt: skip
    mc = montecarlo(pd.DataFrame(rows))
    stats = mc["stats"].set_index("quantity")
    assert mc["rejected"] == 1 and mc["scenarios_drawn"] == 41
    assert stats.loc["cost_ratio_proposed_standard", "mean"] == pytest.approx(0.9)
    assert stats.loc["time_ratio_proposed_gran", "mean"] == pytest.approx(0.75)
    assert stats.loc["path_changed_proposed_vs_standard", "mean"] == pytest.approx(0.25)
    assert stats.loc["reached_proposed_minus_standard", "mean"] == pytest.approx(1 / 40)
    m, lo, hi = bootstrap_ci((np.arange(100.0),))
    assert lo < m < hi and m == pytest.approx(49.5)
    assert pareto_front([1, 2, 3], [3, 1, 4]).tolist() == [True, True, False]
    assert pareto_front([1, 1, 2], [2, 2, 1]).tolist() == [True, True, True]  # ties beat nothing


def test_paired_bootstrap_keeps_pairs_together():
    rng = np.random.default_rng(3)
    common = rng.lognormal(0.0, 0.5, 30)  # round-to-round speed of the machine, shared by a pair
    a, b = 1.2 * common, common * (1 + 0.01 * rng.standard_normal(30))
    r, lo, hi = bootstrap_ci((a, b), ratio_of_means, paired=True)
    _, ulo, uhi = bootstrap_ci((a, b), ratio_of_means, paired=False)
    assert lo < r < hi and r == pytest.approx(1.2, rel=0.01)
    assert hi - lo < 0.2 * (uhi - ulo)  # pairing removes the shared noise


def _sweep(root, log, extra=(), **kw):
    """The SMALL sweep in ``root``, output to the file ``log`` (a pipe could fill and block)."""
    with open(log, "w") as fh:
        return subprocess.Popen(
            [sys.executable, "-m", "mgmpc", "-m", *SMALL, *extra, f"hydra.sweep.dir={root}"],
            cwd=ROOT,
            stdout=fh,
            stderr=subprocess.STDOUT,
            text=True,
            # pinned, so that a commit landing between kill and restart does not void the runs
            env={**os.environ, "MGMPC_CODE_VERSION": "test-sweeps"},
            **kw,
        )


def _records(root):
    out = {}
    for path in sorted(root.glob("*/summary.json")):
        s = json.loads(path.read_text())
        out[path.parent.name] = s
    return out


@pytest.mark.slow  # resuming is in the fast suite: tests/jobs/test_batch.py, test_interrupt.py
def test_sweep_killed_with_sigkill_resumes_exactly_the_missing_runs(tmp_path):
    root = tmp_path / "sweep"
    proc = _sweep(root, tmp_path / "first.log", start_new_session=True)  # own process group
    deadline = time.monotonic() + 180
    while len(list(root.glob("*/summary.json"))) < 2:
        assert proc.poll() is None, (tmp_path / "first.log").read_text()
        assert time.monotonic() < deadline, "the sweep made no progress"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = _records(root)
    assert 2 <= len(before) < 6, "kill came too late to test resuming"
    assert all(s["complete"] for s in before.values())

    again = _sweep(root, tmp_path / "again.log")
    again.wait(timeout=240)
    err = (tmp_path / "again.log").read_text()
    assert again.returncode == 0, err
    after = _records(root)
    # every expected run exactly once, each complete, each its own config
    assert sorted(after) == sorted(
        f"{n}_{c}_{g}"
        for n, (c, g) in enumerate(
            (c, g) for c in ("standard_n10", "gran", "proposed") for g in ("shifted", "hold")
        )
    )
    assert all(s["complete"] and s["n_steps"] == 3 for s in after.values())
    assert len({s["config_hash"] for s in after.values()}) == 6
    # the runs completed before the kill were kept, not recomputed
    for name, s in before.items():
        assert after[name]["provenance"]["timestamp"] == s["provenance"]["timestamp"]
    assert err.count("complete record found, skipped") == len(before)
    assert err.count("V*=") == 6 - len(before)  # each missing run solved once, no other


@pytest.mark.parametrize(
    "launcher", ["joblib", pytest.param("submitit_local", marks=pytest.mark.slow)]
)
def test_two_job_sweep_through_a_parallel_launcher(tmp_path, launcher):
    root = tmp_path / launcher
    # joblib: an ablation (not Table I-shaped) aggregated by the callback; submitit: two rows
    sweep = (
        ["controller=proposed", "controller.segments.0.steps=8,10", "hydra.launcher.n_jobs=2"]
        if launcher == "joblib"
        else ["controller=standard_n10,proposed", "hydra.callbacks.aggregate.enabled=false"]
    )
    proc = run_python(
        "-m",
        "mgmpc",
        "-m",
        *sweep,
        "closed_loop.steps=3",
        "logging.rerun=false",
        f"hydra/launcher={launcher}",
        f"hydra.sweep.dir={root}",
    )
    assert proc.returncode == 0, proc.stderr
    records = _records(root)
    assert all(s["complete"] and s["n_steps"] == 3 for s in records.values())
    if launcher == "joblib":
        # the directories and the result lines name the value of the swept key
        assert sorted(records) == [
            "0_proposed_shifted_segments.0.steps=8", "1_proposed_shifted_segments.0.steps=10"
        ]  # fmt: skip
        assert {s["k_s"] for n, s in records.items()} == {8, 10}
        assert "proposed [shifted] segments.0.steps=10: V*=" in proc.stdout + proc.stderr
        report = root / "report"
        df = pd.read_parquet(report / "results.parquet")
        assert len(df) == 2 and {"cost", "ov.controller.segments.0.steps", "prov.git_sha"} <= set(
            df.columns
        )
        assert "contended" in (report / "sweep.md").read_text()
        assert (report / "pareto.png").is_file() and not (report / "table1.md").exists()
    else:
        assert sorted(records) == ["0_standard_n10_shifted", "1_proposed_shifted"]
        assert (root / ".submitit").is_dir()


def test_small_montecarlo_sweep_counts_its_rejected_draw(tmp_path):
    root = tmp_path / "mc"
    proc = run_python(
        "-m",
        "mgmpc",
        "-m",
        "experiment=montecarlo",
        "scenario.perturbation.index=range(10,12)",  # draw 11 is rejected
        "closed_loop.steps=3",
        f"hydra.sweep.dir={root}",
    )
    assert proc.returncode == 0, proc.stderr
    assert (root / "report" / "montecarlo.csv").is_file(), proc.stderr[-3000:]
    stats = pd.read_csv(root / "report" / "montecarlo.csv").set_index("quantity")
    assert stats.loc["cost_ratio_proposed_standard", "n"] == 1
    text = (root / "report" / "sweep.md").read_text()
    assert "2 scenarios drawn, 1 rejected before solving" in text
    df = pd.read_parquet(root / "report" / "results.parquet")
    assert (df["status"] == "rejected").sum() == 3 and len(df) == 6


def test_a_sweep_whose_report_fails_keeps_its_runs_and_exits_1_with_one_line(tmp_path):
    root, blocker = tmp_path / "sweep", tmp_path / "not-a-dir"
    blocker.write_text("")  # the report directory cannot be created where a file is
    proc = run_python(
        "-m", "mgmpc", "-m", "controller=standard_n10,proposed", "closed_loop.steps=3",
        "logging.rerun=false", f"hydra.sweep.dir={root}",
        f"hydra.callbacks.aggregate.out={blocker}",
    )  # fmt: skip
    assert proc.returncode == 1, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith(f"mgmpc: error: {root}: the sweep's runs are kept, but its report")
    assert last.endswith(f"python -m mgmpc.report {root} --out {blocker}")
    assert "Traceback" not in proc.stderr
    assert len(list(root.glob("*/summary.json"))) == 2


def _solved(log_text):
    return log_text.count("V*=")


@pytest.mark.slow  # a directory in use is refused in the fast suite too (test_bad_inputs.py)
def test_a_second_sweep_into_a_directory_in_use_refuses_and_leaves_the_first_intact(tmp_path):
    root = tmp_path / "sweep"
    # long enough runs (about a second each) that the first is still running when the second starts
    first = _sweep(root, tmp_path / "first.log", ["closed_loop.steps=120"], start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not list(root.glob("*/summary.json")):
            assert first.poll() is None, (tmp_path / "first.log").read_text()
            assert time.monotonic() < deadline
            time.sleep(0.05)
        multirun = (root / "multirun.yaml").read_bytes()
        second = run_python(
            "-m", "mgmpc", "-m", *SMALL, f"hydra.sweep.dir={root}", "closed_loop.steps=4"
        )
        assert second.returncode == 2, second.stderr
        assert second.stderr.count("\n") == 1 and "Traceback" not in second.stderr
        assert f"{root}: sweep directory in use by another process (pid {first.pid} " in (
            second.stderr
        )
        assert (root / "multirun.yaml").read_bytes() == multirun  # not even Hydra's file
        assert first.wait(timeout=240) == 0, (tmp_path / "first.log").read_text()
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
            first.wait()
    records = _records(root)
    assert len(records) == 6 and all(s["n_steps"] == 120 for s in records.values())
    assert all(verify_record(root / name)[0] is not None for name in records)


def test_a_run_directory_in_use_is_refused(tmp_path):
    with DirLock(tmp_path, "run"):
        proc = run_python("-m", "mgmpc", "closed_loop.steps=2", f"hydra.run.dir={tmp_path}")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert f"{tmp_path}: run directory in use by another process (pid {os.getpid()} " in (
        proc.stderr
    )
    assert not (tmp_path / "summary.json").exists()


def test_a_run_is_its_config_whatever_the_order_or_the_subdir(tmp_path):
    """Parameters in another order, then one constant subdir for every job: nothing is solved
    again, and the report counts every run once."""
    root = tmp_path / "sweep"
    fast = ["closed_loop.steps=3", "logging.rerun=false"]
    base = ["controller=standard_n10,proposed", "guess.strategy=shifted,hold", *fast]
    variants = [
        base,
        ["guess.strategy=hold,shifted", "controller=proposed,standard_n10", *fast],
        [*base, "hydra.sweep.subdir=all_in_one"],
    ]
    for i, overrides in enumerate(variants):
        last = i == len(variants) - 1
        report = [] if last else ["hydra.callbacks.aggregate.enabled=false"]
        proc = run_python("-m", "mgmpc", "-m", *overrides, *report, f"hydra.sweep.dir={root}")
        assert proc.returncode == 0, proc.stderr
        assert _solved(proc.stdout + proc.stderr) == (4 if i == 0 else 0), proc.stdout
        verified = [verify_record(p.parent)[0] for p in root.rglob("summary.json")]
        assert (
            sorted(s["config_hash"] for s in verified if s)
            == sorted({s["config_hash"] for s in verified if s})
            and len([s for s in verified if s]) == 4
        )
    results = pd.read_parquet(root / "report" / "results.parquet")
    assert len(results) == 4 and results["config_hash"].nunique() == 4
    assert "**4 used** of the 4 runs the sweep defines, **0 excluded**" in (
        (root / "report" / "sweep.md").read_text()
    )


def test_a_directory_of_sweeps_is_contended_if_one_of_its_sweeps_is(tmp_path):
    """make reproduce's local/ (two joblib workers) and global/ (basic) under one report."""
    from mgmpc.report.sweep.aggregate import sweep_meta

    def multirun(name, launcher):
        (tmp_path / name).mkdir()
        (tmp_path / name / "multirun.yaml").write_text(f"hydra:\n  launcher:\n{launcher}")

    multirun("global", "    _target_: hydra._internal.core_plugins.basic_launcher.BasicLauncher\n")
    assert sweep_meta(tmp_path)["contended"] is False
    multirun(
        "local",
        "    _target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher\n"
        "    n_jobs: 2\n",
    )
    assert sweep_meta(tmp_path / "local")["contended"] is True
    assert sweep_meta(tmp_path)["contended"] is True

"""Every bad input ends in exit status 2 and one line on stderr, before any work is done."""

from __future__ import annotations

import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from conftest import run_python

P = "scenario.projections.0.matrix"
RANK2 = "[[1.0,0,0,0,0,0],[1.0,0,0,0,0,0],[0,1.0,0,0,0,0],[0,0,0,1.0,0,0]]"

# (id, arguments after `python -m mgmpc`, text the single stderr line must contain)
RUN_CASES = [
    ("unknown-controller", ["controller=nonexistent"], "Could not find 'controller/nonexistent'"),
    ("unknown-solver", ["solver=fmincon"], "Could not find 'solver/fmincon'"),
    ("unknown-scenario", ["scenario=mars"], "Could not find 'scenario/mars'"),
    ("unknown-experiment", ["experiment=nope"], "Could not find 'experiment/nope'"),
    ("unknown-solver-name", ["solver.name=fmincon"], "solver.name: unknown solver 'fmincon'"),
    ("misspelled-key", ["controller.segments.0.dtt=0.2"], "Key 'dtt' not in 'SegmentConf'"),
    ("misspelled-top-key", ["closed_loop.stepz=3"], "Key 'stepz' not in 'ClosedLoopConf'"),
    ("type-int", ["controller.segments.0.steps=ten"], "(key: controller.segments[0].steps)"),
    ("type-float", ["closed_loop.dt=fast"], "(key: closed_loop.dt)"),
    ("type-node", ["guess=hold"], "(key: guess)"),
    (
        "dt-zero",
        ["controller.segments.0.dt=0"],
        "controller.segments[0].dt: must be finite and > 0",
    ),
    (
        "dt-negative",
        ["controller=gran", "controller.segments.1.dt=-0.2"],
        "controller.segments[1].dt",
    ),
    (
        "dt-nan",
        ["controller=proposed", "controller.segments.1.dt=nan"],
        "controller.segments[1].dt",
    ),
    ("plant-dt-inf", ["closed_loop.dt=inf"], "closed_loop.dt: must be finite and > 0, got inf"),
    ("obstacle-nan", ["scenario.obstacles.0.x=nan"], "scenario.obstacles[0]: must be finite"),
    ("x0-inf", ["scenario.x0=[0,inf,0,0]"], "scenario.x0: must be finite"),
    ("steps-zero", ["controller.segments.0.steps=0"], "controller.segments[0].steps: must be >= 1"),
    ("steps-negative", ["controller=gran", "controller.segments.1.steps=-3"], "segments[1].steps"),
    ("loop-steps-zero", ["closed_loop.steps=0"], "closed_loop.steps: must be >= 1"),
    ("coarse-first", ["controller.segments.0.model=coarse"], "must use the plant model 'detailed'"),
    (
        "projection-shape",
        ["controller=proposed", f"{P}=[[1.0,0,0,0,0,0]]"],
        "expected shape (4, 6)",
    ),
    ("projection-rank", ["controller=proposed", f"{P}={RANK2}"], "must be surjective"),
    ("projection-target", ["scenario.projections.0.target=fine"], "unknown model 'fine'"),
    ("Q-not-psd", ["controller.segments.0.Q=[1,0,-5,0]"], "positive semi-definite"),
    ("R-not-psd", ["scenario.models.coarse.R=[-0.01,0.01]"], "scenario.models.coarse.R"),
    ("Q-wrong-length", ["controller.segments.0.Q=[1,5]"], "controller.segments[0].Q: expected 4"),
    ("bounds-crossed", ["scenario.models.detailed.state_lower=[-inf,4,-5,-3]"], "exceeds upper"),
    ("obstacle-a", ["scenario.obstacles.0.a=0"], "scenario.obstacles[0].a: semi-axis must be > 0"),
    ("obstacle-b", ["scenario.obstacles.1.b=-1.4"], "scenario.obstacles[1].b: semi-axis"),
    (
        "start-in-obstacle",
        ["scenario.x0=[10,0,0,0]"],
        "scenario.x0: position [10.0, 0.0] lies inside",
    ),
    ("start-out-of-bounds", ["scenario.x0=[0,0,6,0]"], "scenario.x0[2]: 6.0 lies outside"),
    ("start-wrong-length", ["scenario.x0=[0,0]"], "scenario.x0: expected 4 entries, got 2"),
    (
        "reference-out-of-bounds",
        ["scenario.x_ref=[20,0,7,0]"],
        "scenario.x_ref[2]: 7.0 lies outside",
    ),
    (
        "ci-set-incompatible",
        [
            "scenario.models.detailed.ci_lower=[-inf,0,5.5,0]",
            "scenario.models.detailed.ci_upper=[inf,0,6,0]",
        ],
        "control-invariant set [5.5, 6.0] does not meet the state bounds [-5.0, 5.0]",
    ),
    ("terminal-set-name", ["controller.segments.0.terminal_set=maybe"], "terminal_set: unknown"),
    ("mass-zero", ["scenario.models.detailed.mass=0"], "scenario.models.detailed.mass"),
    ("guess-name", ["guess.strategy=psychic"], "guess.strategy: unknown 'psychic'"),
    ("fallback-name", ["closed_loop.fallback=pray"], "closed_loop.fallback: unknown 'pray'"),
    (
        "jitter-negative",
        ["guess.jitter=-1e-13"],
        "guess.jitter: must be finite and >= 0, got -1e-13",
    ),
    ("empty-sweep", ["-m", "controller=glob(zzz*)"], "empty sweep"),
]


def _run(args, env=None):
    return run_python(*args, env=env)


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    """All bad runs at once (two at a time per core), keyed by case id."""
    root = tmp_path_factory.mktemp("bad")

    def one(case):
        cid, args, _ = case
        d = root / cid
        extra = [f"hydra.sweep.dir={d}"] if "-m" in args else [f"hydra.run.dir={d}"]
        return cid, (_run(["-m", "mgmpc", *args, *extra]), d)

    with ThreadPoolExecutor(max_workers=4) as pool:
        return dict(pool.map(one, RUN_CASES))


def assert_one_line(proc, fragment):
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.endswith("\n") and proc.stderr.count("\n") == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert fragment in proc.stderr, proc.stderr


@pytest.mark.parametrize("cid, args, fragment", RUN_CASES, ids=[c[0] for c in RUN_CASES])
def test_bad_run_input(outcomes, cid, args, fragment):
    proc, run_dir = outcomes[cid]
    assert_one_line(proc, fragment)
    assert proc.stderr.startswith("mgmpc: error: ")
    assert not list(Path(run_dir).rglob("summary.json"))
    assert not list(Path(run_dir).rglob("*.parquet"))


def test_full_error_restores_hydras_traceback(tmp_path):
    proc = _run(
        ["-m", "mgmpc", "solver=fmincon", f"hydra.run.dir={tmp_path}"],
        env={"HYDRA_FULL_ERROR": "1"},
    )
    assert proc.returncode != 0 and "Traceback" in proc.stderr


def _corrupt_summary(sweep):
    victim = sorted(sweep.rglob("summary.json"))[0]
    victim.write_text(victim.read_text()[:50])
    return victim


def _truncated_steps(sweep):
    victim = sorted(sweep.rglob("steps.parquet"))[-1]
    victim.write_bytes(victim.read_bytes()[:100])
    return victim


def _incomplete_run(sweep):
    victim = sorted(sweep.rglob("summary.json"))[0]
    victim.write_text('{"controller": "gran", "complete": false, "status": "interrupted"}')
    return victim


REPORT_CASES = [
    ("report-missing-dir", lambda s, t: [str(t / "nowhere")], "sweep directory does not exist"),
    ("report-empty-dir", lambda s, t: [str(t)], "holds no complete run"),
    (
        "report-out-not-writable",
        lambda s, t: [
            str(s),
            "--out",
            str(s / "0_standard_n10_shifted" / "steps.parquet" / "reports"),
        ],
        "cannot create",
    ),
    (
        "report-paper-missing",
        lambda s, t: [str(s), "--paper", str(t / "none.yaml")],
        "cannot read the paper's reference table",
    ),
]


@pytest.fixture(scope="module")
def small_sweep(tmp_path_factory):
    root = tmp_path_factory.mktemp("small")
    proc = _run(
        [
            "-m",
            "mgmpc",
            "-m",
            "controller=standard_n10,proposed",
            "closed_loop.steps=3",
            f"hydra.sweep.dir={root}",
        ]
    )
    assert proc.returncode == 0, proc.stderr
    return root


@pytest.mark.parametrize("cid, argv, fragment", REPORT_CASES, ids=[c[0] for c in REPORT_CASES])
def test_bad_report_input(small_sweep, tmp_path, cid, argv, fragment):
    proc = _run(
        [
            "-m",
            "mgmpc.report",
            *argv(small_sweep, tmp_path),
            *([] if "--out" in argv(small_sweep, tmp_path) else ["--out", str(tmp_path / "o")]),
        ]
    )
    assert_one_line(proc, fragment)
    assert proc.stderr.startswith("mgmpc.report: error: ")


@pytest.mark.parametrize("damage", [_corrupt_summary, _truncated_steps, _incomplete_run])
def test_damaged_run_is_skipped_naming_the_file(small_sweep, tmp_path, damage):
    sweep = tmp_path / "sweep"
    subprocess.run(["cp", "-r", str(small_sweep), str(sweep)], check=True)
    victim = damage(sweep)
    out = tmp_path / "out"
    proc = _run(["-m", "mgmpc.report", str(sweep), "--out", str(out), "--guess", "shifted"])
    assert proc.returncode == 0, proc.stderr
    assert f"skipping {victim}" in proc.stderr
    assert (out / "table1.csv").read_text().count("\n") == 2  # header + the undamaged run

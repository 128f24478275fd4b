"""Every bad input ends in exit status 2 and one line on stderr, before any work is done.

The classes of bad input, each with its cases: values that pass type checks but mean nothing
(RUN_CASES, first block), errors of the OS and of YAML (FS_CASES), directories in use
(FS_CASES ``*-in-use``), damaged records (test_damaged_run_is_skipped_naming_the_file), the
reference report (REPORT_CASES), targets, loggers and compilers named by a config (RUN_CASES,
last block). None prints a traceback (:func:`assert_one_line`).
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from conftest import ROOT, resign, run_cli, run_python

from mgmpc.files import DirLock

P = "scenario.projections.0.matrix"
RANK2 = "[[1.0,0,0,0,0,0],[1.0,0,0,0,0,0],[0,1.0,0,0,0,0],[0,0,0,1.0,0,0]]"

# (id, arguments after `python -m mgmpc`, text the single stderr line must contain)
RUN_CASES = [
    ("unknown-controller", ["controller=nonexistent"], "Could not find 'controller/nonexistent'"),
    ("unknown-solver", ["solver=fmincon"], "Could not find 'solver/fmincon'"),
    ("unknown-scenario", ["scenario=mars"], "Could not find 'scenario/mars'"),
    ("unknown-experiment", ["experiment=nope"], "Could not find 'experiment/nope'"),
    ("unknown-solver-name", ["solver.name=fmincon"], "solver.name: unknown solver 'fmincon'"),
    (
        "misspelled-key",
        ["controller.segments.0.dtt=0.2"],
        "controller.segments.0.dtt: unknown key; did you mean controller.segments.0.dt?",
    ),
    (
        "misspelled-top-key",
        ["closed_loop.stepz=3"],
        "closed_loop.stepz: unknown key; did you mean closed_loop.steps? closed_loop has steps,",
    ),
    ("type-int", ["controller.segments.0.steps=ten"], "(key: controller.segments[0].steps)"),
    ("type-float", ["closed_loop.dt=fast"], "(key: closed_loop.dt)"),
    ("type-node", ["guess=hold"], "(key: guess)"),
    (
        "dt-zero",
        ["controller.segments.0.dt=0"],
        "controller.segments[0].dt: must be finite and >= 1e-06",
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
    ("plant-dt-inf", ["closed_loop.dt=inf"], "closed_loop.dt: must be finite and >= 1e-06 and"),
    ("obstacle-nan", ["scenario.obstacles.0.x=nan"], "scenario.obstacles[0].x: must be finite"),
    ("x0-inf", ["scenario.x0=[0,inf,0,0]"], "scenario.x0: must be finite"),
    ("steps-zero", ["controller.segments.0.steps=0"], "controller.segments[0].steps: must be >= 1"),
    ("steps-negative", ["controller=gran", "controller.segments.1.steps=-3"], "segments[1].steps"),
    ("loop-steps-zero", ["closed_loop.steps=0"], "closed_loop.steps: must be >= 1"),
    (
        "coarse-first",
        ["controller.segments.0.model=coarse"],
        "must use the plant's states and inputs",
    ),
    (
        "projection-shape",
        ["controller=proposed", f"{P}=[[1.0,0,0,0,0,0]]"],
        "expected shape (4, 6)",
    ),
    ("projection-rank", ["controller=proposed", f"{P}={RANK2}"], "must be surjective"),
    ("projection-target", ["scenario.projections.0.target=fine"], "unknown model 'fine'"),
    (
        "model-dimensions",
        ["scenario.models.detailed.state_names=[a,b,c]"],
        "scenario.models.detailed: DoubleIntegrator has 4 states and 2 inputs, got 3 and 2",
    ),
    (
        "model-target-unknown",
        ["scenario.models.coarse._target_=mgmpc.problem.models.Nope"],
        "scenario.models.coarse._target_: cannot import 'mgmpc.problem.models.Nope'",
    ),
    (
        "model-target-not-a-model",
        ["scenario.models.coarse._target_=os.system"],
        "'os.system' is not a subclass of mgmpc.Model",
    ),
    (
        "model-unknown-argument",
        ["+scenario.models.coarse.masss=1"],
        "SingleIntegrator got an unexpected keyword argument 'masss'",
    ),
    (
        "assumption-3",
        ["scenario.models.coarse.ci_upper=[inf,4.0]"],
        "scenario.projections[0]: Assumption 3 fails",
    ),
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
        "guess.jitter: must be finite and >= 0 and <= 0.5, got -1e-13",
    ),
    ("empty-sweep", ["-m", "controller=glob(zzz*)"], "empty sweep"),
    # values in range only by type: guess, jitter, perturbation, seeds, indices, sizes
    ("guess-speed-zero", ["guess.speed=0"], "guess.speed: must be finite and > 0 and <= 1e+06"),
    (
        "guess-speed-nan",
        ["guess.speed=nan"],
        "guess.speed: must be finite and > 0 and <= 1e+06, got nan",
    ),
    ("jitter-inf", ["guess.jitter=inf"], "guess.jitter: must be finite and >= 0 and <= 0.5"),
    ("jitter-huge", ["guess.jitter=3"], "guess.jitter: must be finite and >= 0 and <= 0.5, got 3"),
    (
        "jitter-seed-negative",
        ["guess.jitter_seed=-1"],
        "guess.jitter_seed: must be >= 0, got -1",
    ),
    ("mc-seed-negative", ["scenario.perturbation.seed=-5"], "scenario.perturbation.seed: must be"),
    (
        "mc-range-nan-while-off",
        ["scenario.perturbation.obstacle_dx=nan"],
        "scenario.perturbation.obstacle_dx: must be finite and >= 0 and <= 1e+06, got nan",
    ),
    (
        "mc-index-negative",
        ["scenario.perturbation.enabled=true", "scenario.perturbation.index=-1"],
        "scenario.perturbation.index: must be >= 0, got -1",
    ),
    ("mc-radius-one", ["scenario.perturbation.radius_rel=1.0"], "radius_rel: must be < 1"),
    ("reach-tol-zero", ["scenario.reach_tol=0"], "scenario.reach_tol: must be finite and > 0"),
    ("certificate-tol-nan", ["closed_loop.certificate_tol=nan"], "closed_loop.certificate_tol"),
    (
        "position-repeated",
        ["scenario.models.detailed.position=[0,0]"],
        "scenario.models.detailed.position: p_x and p_y must be distinct states, got [0, 0]",
    ),
    (
        "state-names-repeated",
        ["scenario.models.coarse.state_names=[p_x,p_x]"],
        "scenario.models.coarse.state_names: names must be distinct",
    ),
    (
        "loop-steps-absurd",
        ["closed_loop.steps=100000000"],
        "closed_loop.steps: must be >= 1 and <=",
    ),
    (
        "segment-steps-absurd",
        ["controller.segments.0.steps=5000"],
        "controller.segments[0].steps: must be >= 1 and <= 1000, got 5000",
    ),
    (
        "horizon-steps-absurd",
        ["controller=gran", "controller.segments.0.steps=1000", "controller.segments.1.steps=1000"],
        "controller.segments: 2000 horizon steps in all, at most 1500",
    ),
    (
        "plus-unknown-key",
        ["+closed_loop.stepz=3"],
        "closed_loop.stepz: unknown key; did you mean closed_loop.steps? closed_loop has",
    ),
    ("plus-unknown-top-key", ["+foo=1"], "foo: unknown key; the config has controller, scenario"),
    (
        "plus-unknown-model-key",
        ["+scenario.models.detailed.zz=1"],
        "DoubleIntegrator got an unexpected keyword argument 'zz'",
    ),
    ("plus-unknown-list-key", ["+controller.segments.0.dtt=1"], "segments[0].dtt: unknown key"),
    (
        "removed-logging-level",
        ["logging.level=DEBUG"],
        "logging.level: unknown key; logging has rerun",
    ),
    # malformed command lines
    ("malformed-override", ["controller=["], "no viable alternative at input '['"),
    ("override-without-value", ["closed_loop.steps"], "Error parsing override 'closed_loop.steps'"),
    (
        "cfg-job-with-multirun",
        ["--cfg", "job", "-m", "controller=gran,proposed"],
        "cannot be combined",
    ),
    # only what mgmpc ships is instantiated or run
    (
        "callback-target",
        [
            "+hydra.callbacks.evil._target_=mgmpc.store.records.write_json",
            "+hydra.callbacks.evil.path=x",
        ],
        "hydra.callbacks.evil._target_: 'mgmpc.store.records.write_json' is not instantiated",
    ),
    (
        "callback-target-interpolated",
        ["hydra.callbacks.aggregate._target_=${oc.env:EVIL_TARGET}"],
        "hydra.callbacks.aggregate._target_: '${oc.env:EVIL_TARGET}' is not instantiated",
    ),
    (
        "launcher-target",
        ["hydra.launcher._target_=mgmpc.solvers.codegen.compile_library"],
        "hydra.launcher._target_: 'mgmpc.solvers.codegen.compile_library' is not instantiated",
    ),
    (
        "logging-class",
        ["hydra.job_logging.handlers.console.class=logging.handlers.SocketHandler"],
        "hydra.job_logging.handlers.console.class: 'logging.handlers.SocketHandler' is not an",
    ),
    (
        "compiler-not-allowed",
        ["solver=codegen", "solver.options.compiler=sh"],
        "solver.options.compiler: 'sh' is not an allowed compiler name",
    ),
    (
        "compiler-flag-not-allowed",
        ["solver=fatrop_c", "solver.options.flags=[-O2,-wrapper,/bin/sh]"],
        "solver.options.flags: '-wrapper' is not an allowed compiler flag",
    ),
]


# Cases through the command's own entry point in this process (tests/conftest.py:run_cli): the
# same exit status and line, without a Python start-up each. ``{tmp}`` is the case's directory.
EVIL_ARGUMENT = (
    "+scenario.models.detailed.extra={_target_:mgmpc.store.records.write_json,"
    "path:{tmp}/evil.json,data:{a:1}}"
)
INPROCESS_CASES = [
    # every backend's options checked against its schema before anything is built; once each
    # of these built a solver whose every solve failed, recorded as ok
    ("solver-tol-nan", ["solver.options.tol=nan"], "solver.options.tol: must be finite and > 0"),
    (
        "fatrop-tol-nan",
        ["solver=fatrop", "solver.options.fatrop.tol=nan"],
        "solver.options.fatrop.tol: must be finite and > 0 and <= 1e+10, got nan",
    ),
    (
        "sqp-max-iter-negative",
        ["solver=sqp", "solver.options.max_iter=-1"],
        "solver.options.max_iter: must be >= 0 and <= 1000000000, got -1",
    ),
    ("solver-option-unknown", ["+solver.options.foo=1"], "solver.options.foo: unknown option of"),
    (
        "solver-option-type",
        ["solver.options.mu_strategy=3"],
        "solver.options.mu_strategy: unknown '3', expected one of ['monotone', 'adaptive']",
    ),
    (
        "gurobi-time-limit-inf",
        ["solver=global", "solver.options.params.TimeLimit=inf"],
        "solver.options.params.TimeLimit: must be finite and >= 0 and <= 1e+07, got inf",
    ),
    (
        "ground-truth-option",
        ["analysis.global_reference=true", "analysis.solver.options.params.Threads=-2"],
        "analysis.solver.options.params.Threads: must be >= 0 and <= 1024, got -2",
    ),
    (
        "compiler-flags-a-string",  # once refused character by character ('-')
        ["solver=fatrop_c", "solver.options.flags=-O2"],
        "solver.options.flags: must be a list of compiler flags, e.g. [-O2], got '-O2'",
    ),
    # physical quantities in the ranges of mgmpc.checks: 1e308 once ended in an SVD traceback
    (
        "plant-dt-huge",
        ["closed_loop.dt=1e308"],
        "closed_loop.dt: must be finite and >= 1e-06 and <= 10000, got 1e+308",
    ),
    (
        "segment-dt-huge",
        ["controller.segments.0.dt=1e308"],
        "controller.segments[0].dt: must be finite and >= 1e-06 and <= 10000, got 1e+308",
    ),
    (
        "semi-axis-huge",
        ["scenario.obstacles.0.a=1e308"],
        "scenario.obstacles[0].a: must be finite and > 0 and <= 1e+06, got 1e+308",
    ),
    (
        "reference-huge",
        ["scenario.x_ref=[1e300,0,0,0]"],
        "scenario.x_ref[0]: 1e+300 lies outside [-1e+06, 1e+06]",
    ),
    (
        "obstacle-speed-huge",
        ["scenario.obstacles.1.vx=1e300"],
        "scenario.obstacles[1].vx: must be finite and >= -1e+06 and <= 1e+06, got 1e+300",
    ),
    (
        "mc-range-huge",
        ["scenario.perturbation.obstacle_dvx=1e300"],
        "scenario.perturbation.obstacle_dvx: must be finite and >= 0 and <= 1e+06, got 1e+300",
    ),
    ("flag-not-a-bool", ["controller.segments.0.terminal_cost=3"], "must be true or false, got 3"),
    # sizes beyond what a backend states it takes, refused before anything is built
    (
        "global-too-large",  # once std::bad_alloc while the QCQP was extracted
        [
            "controller=standard_n16",
            "solver=global",
            "controller.segments.0.steps=1000",
            "closed_loop.steps=1",
        ],
        "solver global: the OCP has 6004 variables, more than the 200 this backend takes",
    ),
    (
        "dense-too-large",
        ["controller=standard_n10", "solver=slsqp", "controller.segments.0.steps=400"],
        "solver slsqp: the OCP has 2404 variables, more than the 2000 this backend takes",
    ),
    # data never executes: a _target_ only where mgmpc expects a class
    (
        "target-in-model-arguments",
        [
            "+scenario.models.detailed.extra={_target_:mgmpc.store.records.write_json,"
            "path:{tmp}/evil.json,data:{a:1}}"
        ],
        "scenario.models.detailed.extra._target_: 'mgmpc.store.records.write_json' is not",
    ),
    (
        "target-in-plant-overrides",
        ["+scenario.plant_overrides.Q={_target_:os.getcwd}"],
        "scenario.plant_overrides.Q._target_: 'os.getcwd' is not instantiated",
    ),
    (
        "instantiation-key-in-model",
        ["+scenario.models.coarse._partial_=true"],
        "scenario.models.coarse._partial_: not accepted in a model or projection entry",
    ),
    # one line, also for what OmegaConf and Hydra raise inside a job
    ("override-without-key", ["=3"], "Config group override must be a string or a list"),
    (
        "plant-override-unknown",
        ["+scenario.plant_overrides.bogus=1"],
        "scenario.plant_overrides: DoubleIntegrator got an unexpected keyword argument 'bogus'",
    ),
    (
        "obstacle-incomplete",
        ["scenario.obstacles=[{a:1}]"],
        "scenario.obstacles[0].b: required, but no value was given",
    ),
    (
        "interpolation-unset",
        ["scenario.name=${oc.env:MGMPC_TEST_UNSET_VARIABLE}"],
        "Environment variable 'MGMPC_TEST_UNSET_VARIABLE' not found\" (key: scenario.name)",
    ),
]


@pytest.mark.parametrize(
    "cid, args, fragment", INPROCESS_CASES, ids=[c[0] for c in INPROCESS_CASES]
)
def test_bad_input_in_process(tmp_path, cid, args, fragment):
    proc = run_cli(*[a.replace("{tmp}", str(tmp_path)) for a in args], f"hydra.run.dir={tmp_path}")
    assert_one_line(proc, fragment)
    assert proc.stderr.startswith("mgmpc: error: ")
    assert not list(tmp_path.rglob("summary.json")) and not (tmp_path / "evil.json").exists()


def _read_only(d: Path, stack: contextlib.ExitStack) -> str | None:
    """Make ``d`` read-only even for root; the reason when this machine cannot."""
    d.mkdir(parents=True)
    if os.geteuid() != 0:
        d.chmod(0o555)
        stack.callback(d.chmod, 0o755)
        return None
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(d)],
                      capture_output=True).returncode == 0:  # fmt: skip
        stack.callback(subprocess.run, ["umount", str(d)], check=False)
        return None
    if shutil.which("chattr") and subprocess.run(["chattr", "+i", str(d)],
                                                 capture_output=True).returncode == 0:  # fmt: skip
        stack.callback(subprocess.run, ["chattr", "-i", str(d)], check=False)
        return None
    return "root, and neither a read-only tmpfs mount nor chattr +i is permitted here"


def _small_disk(d: Path, stack: contextlib.ExitStack) -> str | None:
    """A 128 kB tmpfs at ``d``: room for Hydra's files and the Parquet files, not run.rrd."""
    d.mkdir(parents=True)
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=128k", "tmpfs", str(d)],
                      capture_output=True).returncode != 0:  # fmt: skip
        return "mounting a small tmpfs is not permitted here"
    stack.callback(subprocess.run, ["umount", str(d)], check=False)
    return None


def _hold(d: Path, what: str, stack: contextlib.ExitStack) -> None:
    stack.enter_context(DirLock(d, what))


def _fs_case(cid: str, d: Path, stack: contextlib.ExitStack):
    """``(arguments, fragment of the one line, reason to skip)`` of an OS/YAML/lock case."""
    fast = ["closed_loop.steps=3"]
    if cid == "run-dir-is-a-file":
        d.write_text("not a directory")
        return [*fast, f"hydra.run.dir={d}"], f"{d}: Not a directory", None
    if cid == "sweep-dir-is-a-file":
        d.write_text("not a directory")
        return ["-m", *fast, f"hydra.sweep.dir={d}"], f"{d}: Not a directory", None
    if cid == "run-dir-read-only":
        why = _read_only(d, stack)
        return [*fast, f"hydra.run.dir={d}"], f"{d}", why
    if cid == "sweep-dir-read-only":
        why = _read_only(d, stack)
        return ["-m", *fast, f"hydra.sweep.dir={d}"], f"{d}", why
    if cid == "disk-full":
        why = _small_disk(d, stack)
        return [*fast, f"hydra.run.dir={d}/run"], "run.rrd: No space left on device", why
    if cid == "yaml-syntax-error":
        bad = d / "experiment" / "broken.yaml"
        bad.parent.mkdir(parents=True)
        bad.write_text("# @package _global_\nclosed_loop: {steps: [3, 4}\n")
        args = ["--config-dir", str(d), "experiment=broken", f"hydra.run.dir={d}/run"]
        return args, f"{bad}:2:", None
    if cid == "run-dir-in-use":
        _hold(d, "run", stack)
        return [*fast, f"hydra.run.dir={d}"], f"{d}: run directory in use by another process", None
    if cid == "sweep-dir-in-use":
        _hold(d, "sweep", stack)
        args = ["-m", *fast, f"hydra.sweep.dir={d}"]
        return args, f"{d}: sweep directory in use by another process", None
    if cid == "run-dir-not-mgmpcs":  # hydra.run.dir=conf once replaced conf/config.yaml
        d.mkdir()
        shutil.copy(ROOT / "conf" / "config.yaml", d / "config.yaml")
        args = [*fast, f"hydra.run.dir={d}"]
        return args, f"{d}: not a run directory of mgmpc: it holds config.yaml, which", None
    if cid == "subdir-outside-sweep":
        args = ["-m", *fast, f"hydra.sweep.dir={d}", "hydra.sweep.subdir=../elsewhere"]
        return args, "hydra.sweep.subdir: '../elsewhere' must name a directory inside", None
    raise KeyError(cid)


FS_CASES = [
    "run-dir-is-a-file",
    "sweep-dir-is-a-file",
    "run-dir-read-only",
    "sweep-dir-read-only",
    "disk-full",
    "yaml-syntax-error",
    "run-dir-in-use",
    "sweep-dir-in-use",
    "subdir-outside-sweep",
    "run-dir-not-mgmpcs",
]


def _run(args, env=None):
    return run_python(*args, env=env)


# RUN_CASES run through the command's own entry point in this process (run_cli), these few
# through a real `python -m mgmpc` process too: the exit status and stderr of the command itself,
# for a bad group, a bad value, a malformed override, a sweep, and code a config names
THROUGH_A_PROCESS = {
    "unknown-controller", "dt-nan", "malformed-override", "empty-sweep", "callback-target",
    "compiler-flag-not-allowed",
}  # fmt: skip


def _extra(args: list[str], d: Path) -> list[str]:
    return [f"hydra.sweep.dir={d}"] if "-m" in args else [f"hydra.run.dir={d}"]


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    """The cases of THROUGH_A_PROCESS at once (two at a time per core), keyed by case id."""
    root = tmp_path_factory.mktemp("bad")

    def one(case):
        cid, args, _ = case
        return cid, (_run(["-m", "mgmpc", *args, *_extra(args, root / cid)]), root / cid)

    with ThreadPoolExecutor(max_workers=4) as pool:
        return dict(pool.map(one, [c for c in RUN_CASES if c[0] in THROUGH_A_PROCESS]))


@pytest.fixture(scope="module")
def fs_outcomes(tmp_path_factory):
    """The OS/YAML/lock cases at once, each with its set-up held until all have run."""
    root = tmp_path_factory.mktemp("fs")
    with contextlib.ExitStack() as stack:
        cases = {cid: _fs_case(cid, root / cid, stack) for cid in FS_CASES}

        def one(cid):
            args, fragment, why = cases[cid]
            proc = None if why else _run(["-m", "mgmpc", *args])
            return cid, (proc, fragment, why, root / cid)

        with ThreadPoolExecutor(max_workers=4) as pool:
            return dict(pool.map(one, FS_CASES))


def assert_one_line(proc, fragment):
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.endswith("\n") and proc.stderr.count("\n") == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert fragment in proc.stderr, proc.stderr


@pytest.mark.parametrize("cid, args, fragment", RUN_CASES, ids=[c[0] for c in RUN_CASES])
def test_bad_run_input(request, tmp_path, cid, args, fragment):
    if cid in THROUGH_A_PROCESS:
        proc, run_dir = request.getfixturevalue("outcomes")[cid]
    else:
        run_dir = tmp_path / cid
        proc = run_cli(*args, *_extra(args, run_dir))
    assert_one_line(proc, fragment)
    assert proc.stderr.startswith("mgmpc: error: ")
    assert not list(Path(run_dir).rglob("summary.json"))
    assert not list(Path(run_dir).rglob("*.parquet"))


@pytest.mark.parametrize("cid", FS_CASES)
def test_bad_environment(fs_outcomes, cid):
    proc, fragment, why, d = fs_outcomes[cid]
    if why:
        pytest.skip(why)
    assert_one_line(proc, fragment)
    assert proc.stderr.startswith("mgmpc: error: ")
    if d.is_dir():
        assert not list(d.rglob("summary.json")) and not list(d.rglob(".*.tmp"))
    if cid == "run-dir-not-mgmpcs":  # left as it was: not even Hydra's files or a lock
        assert [p.name for p in d.iterdir()] == ["config.yaml"]
        assert (d / "config.yaml").read_bytes() == (ROOT / "conf" / "config.yaml").read_bytes()


def test_full_error_restores_hydras_traceback(tmp_path):
    proc = _run(
        ["-m", "mgmpc", "solver=fmincon", f"hydra.run.dir={tmp_path}"],
        env={"HYDRA_FULL_ERROR": "1"},
    )
    assert proc.returncode != 0 and "Traceback" in proc.stderr


def _runs(sweep):
    return sorted(p.parent for p in sweep.glob("*/summary.json"))


# Each damages a copy of a two-run sweep: (excluded run directory, reason, runs left in Table I)
def _corrupt_summary(sweep):
    victim = _runs(sweep)[0] / "summary.json"
    victim.write_text(victim.read_text()[:50])
    return victim.parent, "summary.json unreadable", 1


def _deep_summary(sweep):  # hostile: once a RecursionError in the report and in resume
    victim = _runs(sweep)[0] / "summary.json"
    victim.write_text("[" * 100_000 + "]" * 100_000)
    return victim.parent, "summary.json unreadable (nested deeper than 64 levels)", 1


def _truncated_steps(sweep):
    victim = _runs(sweep)[-1] / "steps.parquet"
    victim.write_bytes(victim.read_bytes()[:100])
    return victim.parent, "steps.parquet truncated or changed", 1


def _corrupt_rrd(sweep):
    victim = _runs(sweep)[0] / "run.rrd"
    data = bytearray(victim.read_bytes())
    data[len(data) // 3] ^= 0x01
    victim.write_bytes(bytes(data))
    return victim.parent, "run.rrd corrupt (SHA-256 differs", 1


def _missing_predictions(sweep):
    (_runs(sweep)[0] / "predictions.parquet").unlink()
    return _runs(sweep)[0], "predictions.parquet missing", 1


def _incomplete_run(sweep):
    victim = _runs(sweep)[0] / "summary.json"
    victim.write_text('{"controller": "gran", "complete": false, "status": "interrupted"}')
    return victim.parent, "incomplete (interrupted)", 1


def _edited_cost(sweep):
    victim = _runs(sweep)[0] / "summary.json"
    victim.write_text(victim.read_text().replace('"cost": ', '"cost": 1', 1))
    return victim.parent, "summary.json was changed after it was written", 1


def _vstar_mismatch(sweep):
    run_dir = _runs(sweep)[0]
    resign(run_dir, lambda d: d.update(cost=d["cost"] - 100.0))
    return run_dir, "is not the sum of the stage costs in steps.parquet", 1


def _other_code_version(sweep):
    run_dir = _runs(sweep)[0]
    older = {"code_version": "0" * 40}  # and older, so that the sweep's version is the other

    def edit(d):
        d.update(older, provenance={**d["provenance"], "timestamp": "2000"})

    resign(run_dir, edit)
    return run_dir, f"other code version {'0' * 40}", 1


def _duplicate(sweep):
    copy = sweep / "9_copy"
    shutil.copytree(_runs(sweep)[0], copy)
    return copy, f"duplicate of {_runs(sweep)[0].name} (same config)", 2


DAMAGE = [_corrupt_summary, _deep_summary, _truncated_steps, _corrupt_rrd, _missing_predictions,
          _incomplete_run, _edited_cost, _vstar_mismatch, _other_code_version,
          _duplicate]  # fmt: skip
DAMAGE_IDS = [f"damaged-{d.__name__.strip('_')}" for d in DAMAGE]


REPORT_CASES = [
    ("report-missing-dir", lambda s, t: [str(t / "nowhere")], "sweep directory does not exist"),
    ("report-empty-dir", lambda s, t: [str(t)], "holds no complete run"),
    (
        "report-sweep-is-a-file",
        lambda s, t: [str(s / "multirun.yaml")],
        "multirun.yaml: not a directory (give the sweep's directory)",
    ),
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
    (
        "report-out-is-a-file",
        lambda s, t: [str(s), "--out", str(s / "multirun.yaml")],
        "multirun.yaml: cannot create the report directory",
    ),
    (
        "report-reference-not-a-preset",
        lambda s, t: [str(s), "--reference", str(t / "ref")],
        "ref left unchanged: not a whole preset (overrides of the runs: controller=",
    ),
]
REPORT_ENV_CASES = ["report-out-read-only", "report-out-in-use"]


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
    args = argv(small_sweep, tmp_path)
    args += [] if "--out" in args else ["--out", str(tmp_path / "o")]
    # in this process (run_cli), one of them through a real `python -m mgmpc.report` too
    proc = run_cli(*args, module="mgmpc.report")
    if cid == "report-missing-dir":
        assert _run(["-m", "mgmpc.report", *args]).stderr == proc.stderr
    assert_one_line(proc, fragment)
    assert proc.stderr.startswith("mgmpc.report: error: ")


@pytest.mark.parametrize("cid", REPORT_ENV_CASES)
def test_bad_report_environment(small_sweep, tmp_path, cid):
    out = tmp_path / "out"
    with contextlib.ExitStack() as stack:
        if cid == "report-out-read-only":
            why = _read_only(out, stack)
            if why:
                pytest.skip(why)
        else:
            _hold(out, "report", stack)
        proc = _run(["-m", "mgmpc.report", str(small_sweep), "--out", str(out)])
    assert_one_line(proc, f"{out}: cannot write the report (")
    assert not [p for p in out.iterdir() if not p.name.startswith(".mgmpc")]


@pytest.mark.parametrize("damage", DAMAGE, ids=DAMAGE_IDS)
def test_damaged_run_is_excluded_naming_why(small_sweep, tmp_path, damage, caplog):
    from mgmpc.report.__main__ import reference_refusal
    from mgmpc.report.sweep.scan import scan_sweep

    sweep = tmp_path / "sweep"
    shutil.copytree(small_sweep, sweep)
    victim, reason, rows = damage(sweep)
    scan = scan_sweep(sweep)
    assert [(d, why) for d, why in scan.excluded if reason in why] == scan.excluded
    assert [d for d, _ in scan.excluded] == [victim]
    assert scan.count("ok") == rows and "**1 excluded**" in scan.header()
    assert f"excluded {victim}: " in caplog.text  # loudly, as a warning
    assert reference_refusal(scan).startswith("1 records excluded")


def test_a_damaged_run_is_excluded_loudly_by_the_report(small_sweep, tmp_path):
    """A warning naming the run and why, the header's count, report.json, and Table I without
    it."""
    sweep = tmp_path / "sweep"
    subprocess.run(["cp", "-r", str(small_sweep), str(sweep)], check=True)
    victim, reason, rows = _truncated_steps(sweep)
    out = tmp_path / "out"
    proc = _run(["-m", "mgmpc.report", str(sweep), "--out", str(out), "--guess", "shifted"])
    assert proc.returncode == 0, proc.stderr
    assert f"WARNING: excluded {victim}: " in proc.stderr and reason in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr
    assert (out / "table1.csv").read_text().count("\n") == 1 + rows
    assert "**1 excluded**" in (out / "README.md").read_text()
    assert "**1 excluded**" in (out / "sweep.md").read_text()
    excluded = json.loads((out / "report.json").read_text())["excluded"]
    assert [e["run"] for e in excluded] == [victim.name] and reason in excluded[0]["reason"]


def test_the_docs_state_the_number_of_cases():
    """docs/faults.md ("Bad input, faults and interruptions") says how many bad inputs this file
    checks; a case added or removed here without it makes the page untrue."""
    import re

    ids = [c[0] for c in RUN_CASES] + FS_CASES + [c[0] for c in REPORT_CASES] + DAMAGE_IDS
    ids += REPORT_ENV_CASES + [c[0] for c in INPROCESS_CASES]
    (stated,) = re.findall(r"checks (\d+) bad inputs", (ROOT / "docs" / "faults.md").read_text())
    assert len(set(ids)) == len(ids) == int(stated)

"""Nothing in data or config runs code unasked (README, "Threat model")."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pandas as pd
import pytest
import yaml
from conftest import ROOT, resign, run_python

from mgmpc import files
from mgmpc.report.sweep.scan import run_config
from mgmpc.solvers.codegen import compile_library
from mgmpc.solvers.common import SolverBuildError
from mgmpc.store.records import CONFIG


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    proc = run_python(
        "-m", "mgmpc", "-m", "controller=standard_n10,proposed", "closed_loop.steps=2",
        "logging.rerun=false", "hydra.callbacks.aggregate.enabled=false",
        f"hydra.sweep.dir={root}",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return root


def _forge(run_dir, edit):
    """Change a record's config.yaml and re-sign the record (:func:`conftest.resign`)."""
    cfg = yaml.safe_load((run_dir / CONFIG).read_text())
    edit(cfg)
    (run_dir / CONFIG).write_text(yaml.safe_dump(cfg))
    resign(run_dir)


def test_reading_a_run_directory_never_resolves_interpolations(sweep, tmp_path, monkeypatch):
    copy = tmp_path / "sweep"
    shutil.copytree(sweep, copy)
    secret = "s3cr3t-value-of-the-environment"
    monkeypatch.setenv("MGMPC_TEST_SECRET", secret)
    interpolation = "${oc.env:MGMPC_TEST_SECRET}"
    run_dir = sorted(copy.glob("0_*"))[0]
    _forge(run_dir, lambda c: c["scenario"].update(name=interpolation))
    (run_dir / ".hydra" / "config.yaml").write_text(f"scenario:\n  name: '{interpolation}'\n")
    out = tmp_path / "out"
    proc = run_python("-m", "mgmpc.report", str(copy), "--out", str(out),
                      env={"MGMPC_TEST_SECRET": secret})  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    df = pd.read_parquet(out / "results.parquet")
    assert interpolation in set(df["cfg.scenario.name"])
    for path in out.iterdir():
        assert secret.encode() not in path.read_bytes(), path
    # Hydra's copy, read when a record has none of its own, stays text too
    (run_dir / CONFIG).unlink()
    assert run_config(run_dir)["scenario"]["name"] == interpolation


def test_yaml_aliases_in_run_files_are_refused(tmp_path):
    (tmp_path / CONFIG).write_text("a: &x [1, 2]\nb: *x\n")
    with pytest.raises(yaml.YAMLError, match="aliases are not accepted"):
        files.read_yaml(tmp_path / CONFIG)
    assert run_config(tmp_path) == {}


@pytest.mark.parametrize(
    "compiler, flags, allowed",
    [
        ("gcc", ["-O2", "-march=native", "-DNDEBUG", "-fno-math-errno", "-Wall"], True),
        ("clang-17", ["-O3", "-ffast-math"], True),
        ("cc", ["-fvisibility=hidden", "-DCASADI_MAX_NUM_THREADS=64"], True),
        ("/usr/bin/gcc", ["-O2"], False),
        ("sh", ["-O2"], False),
        ("gcc -wrapper", [], False),
        ("gcc", ["-wrapper", "/bin/sh,-c,touch pwned"], False),
        ("gcc", ["-fplugin=/tmp/evil.so"], False),
        ("gcc", ["-B/tmp/evil"], False),
        ("gcc", ["-Wl,--wrap=main"], False),
        ("gcc", ["-O2; rm -rf ~"], False),
    ],
)
def test_only_an_allowlisted_compiler_and_flags_run(compiler, flags, allowed, monkeypatch):
    from mgmpc.solvers.codegen import ANY_COMPILER, check_compiler

    monkeypatch.delenv(ANY_COMPILER, raising=False)
    if allowed:
        check_compiler(compiler, flags, "codegen")
        return
    with pytest.raises(SolverBuildError, match=r"^solver\.options\.(compiler|flags): .* not an"):
        check_compiler(compiler, flags, "codegen")
    monkeypatch.setenv(ANY_COMPILER, "1")  # the person running it opts out
    check_compiler(compiler, flags, "codegen")


def test_a_compiler_outside_the_allowlist_never_runs(tmp_path, monkeypatch):
    marker = tmp_path / "ran"
    fake = tmp_path / "bin" / "evilcc"
    fake.parent.mkdir()
    fake.write_text(f"#!/bin/sh\ntouch '{marker}'\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake.parent}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.setenv("MGMPC_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("MGMPC_ANY_COMPILER", raising=False)
    with pytest.raises(SolverBuildError, match="'evilcc' is not an allowed compiler name"):
        compile_library("int f(void) { return 1; }\n", "evilcc", ["-O2"])
    assert not marker.exists()
    monkeypatch.setenv("MGMPC_ANY_COMPILER", "1")
    with pytest.raises(SolverBuildError, match="failed"):
        compile_library("int f(void) { return 1; }\n", "evilcc", ["-O2"])
    assert marker.exists()  # the opt-out is what let it run


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_a_cached_library_is_loaded_only_if_its_recorded_hash_matches(tmp_path, monkeypatch):
    monkeypatch.setenv("MGMPC_CACHE_DIR", str(tmp_path))
    source = "int mgmpc_answer(void) { return 42; }\n"
    lib = compile_library(source, "gcc", ["-O1"])
    recorded = lib.with_name(lib.name + ".sha256")
    assert recorded.read_text().strip() == files.sha256_file(lib)
    built = lib.stat().st_mtime_ns
    assert compile_library(source, "gcc", ["-O1"]) == lib and lib.stat().st_mtime_ns == built
    lib.write_bytes(b"\x7fELF not the library that was compiled")  # swapped or damaged
    assert compile_library(source, "gcc", ["-O1"]) == lib
    assert recorded.read_text().strip() == files.sha256_file(lib)
    assert b"not the library" not in lib.read_bytes()


def test_makefile_targets_quote_every_path(tmp_path):
    """A sweep directory named like a command substitution is a name to make, not a command."""
    if shutil.which("make") is None:
        pytest.skip("needs make")
    work = tmp_path / "clone"
    evil = work / "runs" / "table1" / "$(touch PWNED)`touch PWNED2`"
    (evil / "0_x").mkdir(parents=True)
    (evil / "0_x" / "run.rrd").write_bytes(b"rrd")
    stamp = work / ".venv" / ".installed"
    (work / ".venv" / "bin").mkdir(parents=True)
    stamp.touch()
    for installed_from in ("pyproject.toml", "requirements.lock"):
        (work / installed_from).write_text("")
        os.utime(work / installed_from, (0, 0))  # older than the stamp: nothing to install
    args_log = tmp_path / "rerun.args"
    fake = work / ".venv" / "bin" / "rerun"
    fake.write_text(  # `rerun rrd merge -o OUT FILES...`: log the arguments, write OUT
        f'#!/bin/sh\nprintf "%s\\n" "$@" > "{args_log}"\n'
        'while [ $# -gt 0 ]; do [ "$1" = -o ] && : > "$2"; shift; done\n'
    )
    fake.chmod(0o755)
    proc = subprocess.run(
        ["make", "-s", "-f", str(ROOT / "Makefile"), "-C", str(work), "merge-rrd"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert not list(work.rglob("PWNED*")) and not list(ROOT.glob("PWNED*"))
    assert f"{evil}/0_x/run.rrd".replace(f"{work}/", "") in args_log.read_text()
    assert (evil / "sweep.rrd").is_file()


def test_make_sweep_narrowed_by_args_never_writes_the_committed_report(tmp_path):
    """The README's narrowing example, quoting as documented: the sweep runs only the
    narrowed runs and reports next to itself; reports/<preset>/ stays byte-identical."""
    if shutil.which("make") is None:
        pytest.skip("needs make")
    committed = ROOT / "reports" / "ci_placement"
    before = {p: p.read_bytes() for p in committed.rglob("*") if p.is_file()}
    sweep = tmp_path / "ci"
    installed = tmp_path / "installed"  # a stamp newer than pyproject.toml and the lock
    installed.touch()
    proc = subprocess.run(
        ["make", "-s", "sweep", "EXP=ci_placement", f"SWEEP_DIR={sweep}",
         f"PY={sys.executable}", f"STAMP={installed}",
         "ARGS=controller=proposed guess.strategy=shifted closed_loop.steps=3 "
         "controller.segments.1.terminal_set=ci"],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert len(list(sweep.glob("*/summary.json"))) == 2  # 2 of the preset's 16
    assert (sweep / "report" / "sweep.md").is_file()
    assert "reports/ci_placement left unchanged (not a whole preset" in proc.stdout + proc.stderr
    assert {p: p.read_bytes() for p in committed.rglob("*") if p.is_file()} == before

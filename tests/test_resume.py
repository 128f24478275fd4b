"""Resuming a sweep: which records are reused, and what is removed before a job reruns."""

from __future__ import annotations

import json
import logging

import pandas as pd
import pytest

from mgmpc.records import PREDICTIONS, STEPS, SUMMARY, write_json, write_run
from mgmpc.resume import ENV, RECORD_FILES, code_version, completed

HASH, VERSION = "abc123def456", "v1"


def complete_record(run_dir, **extra):
    summary = {"config_hash": HASH, "code_version": VERSION, "n_steps": 2, **extra}
    write_run(run_dir, pd.DataFrame({"step": [0, 1]}), pd.DataFrame({"step": [0]}), summary)
    (run_dir / "run.rrd").write_bytes(b"rrd")
    return run_dir


def test_a_complete_record_of_the_same_identity_is_reused(tmp_path):
    complete_record(tmp_path, cost=5.0)
    assert completed(tmp_path, HASH, VERSION) == {
        "config_hash": HASH, "code_version": VERSION, "n_steps": 2, "cost": 5.0, "complete": True,
    }  # fmt: skip
    assert {p.name for p in tmp_path.iterdir()} == {SUMMARY, STEPS, PREDICTIONS, "run.rrd"}


def test_a_rejected_draw_is_complete_without_steps(tmp_path):
    write_json(tmp_path / SUMMARY, {"config_hash": HASH, "code_version": VERSION,
                                    "status": "rejected", "complete": True})  # fmt: skip
    assert completed(tmp_path, HASH, VERSION)["status"] == "rejected"


def break_summary(d):
    (d / SUMMARY).write_text((d / SUMMARY).read_text()[:30])


def mark_incomplete(d):
    data = json.loads((d / SUMMARY).read_text())
    (d / SUMMARY).write_text(json.dumps({**data, "complete": False}))


@pytest.mark.parametrize(
    "damage, config_hash, version, why",
    [
        (lambda d: None, "other0000000", VERSION, f"record of config {HASH}, job is other0000000"),
        (lambda d: None, HASH, "v2", "record of code v1, running v2"),
        (lambda d: (d / STEPS).unlink(), HASH, VERSION, f"{STEPS} missing"),
        (break_summary, HASH, VERSION, "incomplete record"),
        (mark_incomplete, HASH, VERSION, "incomplete record"),
        (lambda d: (d / SUMMARY).write_text('"a string"'), HASH, VERSION, "incomplete record"),
        (lambda d: (d / SUMMARY).unlink(), HASH, VERSION, "no summary"),
    ],
    ids=["other-config", "other-code-version", "steps-missing", "summary-truncated",
         "summary-incomplete", "summary-not-an-object", "summary-missing"],
)  # fmt: skip
def test_anything_else_is_removed_and_rerun(tmp_path, caplog, damage, config_hash, version, why):
    complete_record(tmp_path)
    (tmp_path / f".{STEPS}.x1.tmp").write_bytes(b"half")  # a temporary of a killed write
    (tmp_path / "job.log").write_text("Hydra's, kept")
    damage(tmp_path)
    with caplog.at_level(logging.WARNING, logger="mgmpc"):
        assert completed(tmp_path, config_hash, version) is None
    assert [p.name for p in tmp_path.iterdir()] == ["job.log"]
    (line,) = caplog.messages
    assert line.startswith(f"{tmp_path}: rerunning ({why}); removing [")
    assert f".{STEPS}.x1.tmp" in line


def test_an_empty_directory_is_left_alone(tmp_path, caplog):
    with caplog.at_level(logging.WARNING, logger="mgmpc"):
        assert completed(tmp_path / "new", HASH, VERSION) is None
    assert caplog.messages == []
    assert RECORD_FILES == (SUMMARY, STEPS, PREDICTIONS, "run.rrd")


# Known gap: only the existence of steps.parquet is checked; issue 14 adds checksums of the
# record's files to summary.json (remove the mark when it lands).
@pytest.mark.xfail(strict=True, reason="a truncated steps.parquet is reused")
def test_a_truncated_steps_file_is_not_reused(tmp_path):
    complete_record(tmp_path)
    (tmp_path / STEPS).write_bytes((tmp_path / STEPS).read_bytes()[:40])
    assert completed(tmp_path, HASH, VERSION) is None


def test_code_version_is_the_commit_unless_overridden(monkeypatch):
    monkeypatch.delenv(ENV, raising=False)
    sha = code_version()
    assert len(sha) == 40 and all(c in "0123456789abcdef" for c in sha)  # no "-dirty"
    monkeypatch.setenv(ENV, "pinned")
    assert code_version() == "pinned"
    monkeypatch.setenv(ENV, "")  # empty: not an override
    assert code_version() == sha


def test_code_version_outside_a_git_checkout_is_the_package_version(monkeypatch):
    import subprocess

    import mgmpc.resume as resume

    monkeypatch.delenv(ENV, raising=False)
    calls = []

    def no_git(cmd, **kw):
        calls.append((cmd, kw["cwd"], kw["check"]))
        raise subprocess.CalledProcessError(128, cmd)

    monkeypatch.setattr(resume.subprocess, "run", no_git)
    assert code_version() == "mgmpc-0.1.0"
    ((cmd, cwd, check),) = calls
    assert cmd == ["git", "rev-parse", "HEAD"] and check and (cwd / "mgmpc" / "resume.py").is_file()
    monkeypatch.setattr(resume.subprocess, "run", lambda *a, **kw: (_ for _ in ()).throw(OSError))
    assert code_version() == "mgmpc-0.1.0"

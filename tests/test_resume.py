"""The code version a sweep's records are matched on when it resumes (which records are reused
and what is removed before a job reruns: test_records.py)."""

from __future__ import annotations

from mgmpc.resume import ENV, code_version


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

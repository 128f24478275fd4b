"""Resume: the code version records are matched on, the sweep's index and pool, and which
record a job takes, moves or removes (records written by hand, no solves; resuming real runs
and damaged records: test_records.py)."""

from __future__ import annotations

import json
import logging
import os
import re
import subprocess
import sys

import pandas as pd
import pytest
from conftest import IN_GIT

from mgmpc.files import LEDGER, DirLock, NotOwnedError, write_owned
from mgmpc.store.records import STEPS, SUMMARY, write_run
from mgmpc.store.resume import ENV, STATE, build_index, code_version, completed, identity_key, kept


@pytest.mark.skipif(not IN_GIT, reason="not a git checkout: the next test is this case")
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

    import mgmpc.store.resume as resume

    monkeypatch.delenv(ENV, raising=False)
    calls = []

    def no_git(cmd, **kw):
        calls.append((cmd, kw["cwd"], kw["check"]))
        raise subprocess.CalledProcessError(128, cmd)

    monkeypatch.setattr(resume.subprocess, "run", no_git)
    resume._installed_version.cache_clear()  # looked up once per process: look again
    assert code_version() == "mgmpc-0.1.0"
    assert code_version() == "mgmpc-0.1.0"  # and only once
    ((cmd, cwd, check),) = calls
    assert (
        cmd == ["git", "rev-parse", "HEAD"]
        and check
        and (cwd / "mgmpc" / "store" / "resume.py").is_file()
    )
    monkeypatch.setattr(resume.subprocess, "run", lambda *a, **kw: (_ for _ in ()).throw(OSError))
    resume._installed_version.cache_clear()
    assert code_version() == "mgmpc-0.1.0"
    resume._installed_version.cache_clear()


V = "v1"


def record(d, config_hash, version=V, complete=True):
    """A verified record of one step (V* = 1) of identity (config_hash, version) in ``d``."""
    d.mkdir(parents=True, exist_ok=True)
    summary = {"config_hash": config_hash, "code_version": version, "status": "ok"}
    summary |= {"n_steps": 1, "cost": 1.0}
    steps = pd.DataFrame({"step": [0], "stage_cost": [1.0]})
    preds = pd.DataFrame({"step": [0], "p_x": [0.0]})
    return write_run(d, summary, "a: 1\n", steps, preds, complete=complete)


def messages(caplog):
    """The log lines, whole (not a substring of the captured text)."""
    return [r.getMessage() for r in caplog.records]


def index_of(sweep):
    return json.loads((sweep / STATE / "index.json").read_text())


def test_identity_key_is_the_hash_and_eight_digits_of_the_code_version():
    assert (
        identity_key("abc", "v1") == "abc-" + "3bfc269594ef649228e9a74bab00f042efc91d5acc6e8ecb"[:8]
    )
    assert identity_key("abc", "v1") != identity_key("abc", "v2") != identity_key("abd", "v2")


def test_build_index_lists_each_complete_identity_once(tmp_path):
    (tmp_path / "0").mkdir()
    (tmp_path / "0" / SUMMARY).write_text("{broken")  # skipped, and the search goes on
    record(tmp_path / "a", "hz")
    record(tmp_path / "b" / "deep", "ha")
    record(tmp_path / "c", "hz")  # the same identity again: the first (sorted) is kept
    record(tmp_path / "d", "h3", complete=False)
    (tmp_path / "f").mkdir()
    (tmp_path / "f" / SUMMARY).write_text('{"complete": true}')  # no config hash
    want = {identity_key("hz", V): "a", identity_key("ha", V): "b/deep"}
    assert build_index(tmp_path) == want
    assert index_of(tmp_path) == want
    text = (tmp_path / STATE / "index.json").read_text()
    assert text == json.dumps(want, indent=1, sort_keys=True)
    assert text.index(identity_key("ha", V)) < text.index(identity_key("hz", V))  # sorted


def test_own_record_is_returned_and_another_codes_is_removed_naming_why(tmp_path, caplog):
    run = tmp_path / "run"
    mine = record(run, "h1")
    assert completed(run, "h1", V) == mine
    assert completed(run, "h1", V, tmp_path) == mine
    with caplog.at_level(logging.WARNING, logger="mgmpc"):
        assert completed(run, "h1", "v2") is None
    assert "rerunning (record of code v1, running v2)" in caplog.text
    assert not (run / SUMMARY).exists() and not (run / STEPS).exists()
    record(run, "h1")
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="mgmpc"):
        assert completed(run, "h9", V) is None  # a lone run directory reused for another config
    assert "rerunning (record of config h1, job is h9)" in caplog.text
    assert not (run / SUMMARY).exists()


def test_a_record_of_another_config_goes_to_the_pool_and_to_the_job_it_belongs_to(tmp_path):
    sweep = tmp_path
    theirs = record(sweep / "0", "h2")  # job 0 is now h1: its directory holds h2's record
    build_index(sweep)
    assert completed(sweep / "0", "h1", V, sweep) is None
    pool = sweep / STATE / "pool" / identity_key("h2", V)
    assert (pool / SUMMARY).exists() and not (sweep / "0" / SUMMARY).exists()
    assert index_of(sweep) == {identity_key("h2", V): f"{STATE}/pool/{identity_key('h2', V)}"}
    assert completed(sweep / "1", "h2", V, sweep) == theirs  # job 1 is h2: it takes it
    assert (sweep / "1" / SUMMARY).exists() and not pool.exists()
    assert index_of(sweep) == {identity_key("h2", V): "1"}


def test_a_record_elsewhere_in_the_sweep_is_moved_not_copied(tmp_path, caplog):
    sweep = tmp_path
    mine = record(sweep / "old", "h1")
    build_index(sweep)
    (sweep / STATE / "index.json").write_text("[1]")  # not an index: rebuilt
    (sweep / "new").mkdir()  # the job's directory exists (its lock lives there)
    with caplog.at_level(logging.INFO, logger="mgmpc"):
        assert completed(sweep / "new", "h1", V, sweep) == mine
    assert (
        f"{sweep / 'new'}: complete record of this config found in {sweep / 'old'}, moved here"
        in messages(caplog)
    )
    assert not (sweep / "old" / SUMMARY).exists() and (sweep / "new" / SUMMARY).exists()
    assert index_of(sweep) == {identity_key("h1", V): "new"}
    (sweep / STATE / "index.json").unlink()  # a lost index is rebuilt too
    assert completed(sweep / "again", "h1", V, sweep) == mine  # one record per identity
    assert index_of(sweep) == {identity_key("h1", V): "again"}
    # a fresh job with nothing to find changes nothing
    before = (sweep / STATE / "index.json").read_text()
    assert completed(sweep / "fresh", "h7", V, sweep) is None
    assert (sweep / STATE / "index.json").read_text() == before


HOLD = (
    "import fcntl, os, sys, time; fd = os.open(sys.argv[1], os.O_RDWR | os.O_CREAT); "
    "fcntl.flock(fd, fcntl.LOCK_EX); print('held', flush=True); time.sleep(float(sys.argv[2])); "
    "open(sys.argv[3], 'w').close(); os.close(fd)"
)


def hold(lock_path, seconds, marker):
    """Another process holding ``lock_path`` for ``seconds``, touching ``marker`` just before it
    lets go."""
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(lock_path), str(seconds), str(marker)],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert holder.stdout.readline() == "held\n"
    return holder


@pytest.mark.parametrize("case", ["running", "outside", "damaged", "other-identity", "itself"])
def test_a_record_that_is_not_free_and_whole_is_not_taken(tmp_path, case):
    sweep, outside = tmp_path / "sweep", tmp_path / "elsewhere"
    key = identity_key("h1", V)
    src = {"outside": outside}.get(case, sweep / "old")
    record(src, "h1" if case != "other-identity" else "h2")
    if case == "damaged":
        (src / STEPS).write_bytes(b"no parquet")
    where = {"outside": "../elsewhere", "itself": "new"}.get(case, "old")
    if case == "itself":
        record(sweep / "new", "h1", version="v0")  # removed: another code version
    (sweep / STATE).mkdir(parents=True, exist_ok=True)
    (sweep / STATE / "index.json").write_text(json.dumps({key: where}))
    holder = None
    if case == "running":  # another process holds the run directory's lock
        holder = hold(DirLock(src, "run").path, 60, tmp_path / "released")
    try:
        assert completed(sweep / "new", "h1", V, sweep) is None
    finally:
        if holder is not None:
            holder.kill()
            holder.communicate()
    assert (src / SUMMARY).exists() and not (sweep / "new" / SUMMARY).exists()


def test_kept_counts_whole_and_interrupted_records(tmp_path):
    record(tmp_path / "a", "h1")
    record(tmp_path / "b", "h2")
    record(tmp_path / "c", "h3", complete=False)
    record(tmp_path / "g", "h5", complete=False)
    record(tmp_path / "d", "h4")
    (tmp_path / "d" / STEPS).write_bytes(b"damaged")  # neither whole nor marked incomplete
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / SUMMARY).write_text("[1]")
    assert kept(tmp_path) == (2, 2)


def test_jobs_take_the_sweeps_index_one_at_a_time(tmp_path):
    """A job waits for the index lock that another job holds (steps 2 and 4 of the module
    docstring), and then finds what that one left."""
    sweep = tmp_path / "sweep"
    mine = record(sweep / "old", "h1")
    build_index(sweep)
    marker = tmp_path / "released"
    holder = hold(DirLock(sweep / STATE, "index").path, 0.5, marker)
    try:
        assert completed(sweep / "new", "h1", V, sweep) == mine
        assert marker.exists()  # it waited for the other job
    finally:
        holder.kill()
        holder.communicate()


def test_what_is_removed_before_a_job_reruns_is_logged_with_why(tmp_path, caplog):
    from mgmpc.files import temporary_path

    sweep, run = tmp_path, tmp_path / "run"
    record(run, "h1", version="v0")
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    pid = int(dead.stdout)
    stale = run / temporary_path(run / STEPS).name.replace(f".{os.getpid()}.", f".{pid}.")
    stale.write_text("half")
    with caplog.at_level(logging.WARNING, logger="mgmpc"):
        assert completed(run, "h1", V, sweep) is None
    files = "['steps.parquet', 'predictions.parquet', 'config.yaml', 'summary.json']"
    assert f"{run}: rerunning (record of code v0, running v1); removing {files}" in messages(caplog)
    assert f"{run}: removed temporaries of processes that no longer run: ['{stale.name}']" in (
        messages(caplog)
    )
    assert not stale.exists()
    write_owned(run / "config.yaml", b"a: 1\n")  # a run killed before its summary
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="mgmpc"):
        assert completed(run, "h1", V) is None
    assert f"{run}: rerunning (no summary.json); removing ['config.yaml']" in messages(caplog)


def test_a_record_moved_to_the_pool_is_logged(tmp_path, caplog):
    record(tmp_path / "0", "h2")
    with caplog.at_level(logging.INFO, logger="mgmpc"):
        completed(tmp_path / "0", "h1", V, tmp_path)
    pool = tmp_path / STATE / "pool" / identity_key("h2", V)
    assert f"{tmp_path / '0'}: record of config h2 moved to {pool}" in messages(caplog)


def test_a_directory_holding_files_mgmpc_did_not_write_is_refused_and_left_alone(tmp_path):
    """A run never removes, moves or replaces a file it cannot prove it wrote (``hydra.run.dir=
    conf`` once replaced the project's conf/config.yaml): the directory is refused, in one
    line naming what it holds, and nothing in it changes."""
    run = tmp_path / "conf"
    run.mkdir()
    (run / "config.yaml").write_text("defaults: [precious]\n")
    (run / SUMMARY).write_text("{}")
    (run / "notes.txt").write_text("mine")
    (run / "controller").mkdir()
    before = {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()}
    for sweep in (None, tmp_path):
        with pytest.raises(NotOwnedError) as refused:
            completed(run, "h1", V, sweep)
        assert str(refused.value).count("\n") == 0
        assert (
            "it holds config.yaml, controller/, notes.txt, summary.json, which mgmpc did not"
            in (str(refused.value))
        )
    assert {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()} == before
    with pytest.raises(NotOwnedError, match="was not written by mgmpc: not replaced"):
        write_run(run, {"status": "ok"}, "a: 1\n")
    assert (run / "config.yaml").read_text() == "defaults: [precious]\n"


def test_hydras_files_and_mgmpcs_own_are_what_a_run_directory_may_hold(tmp_path):
    run = tmp_path / "run"
    record(run, "h1", version="v0")
    (run / ".hydra").mkdir()
    (run / ".hydra" / "config.yaml").write_text("anything: 1\n")  # Hydra's, never looked into
    (run / "__main__.log").write_text("log")
    DirLock(run, "run").acquire().release()
    assert completed(run, "h1", V) is None  # another code version: removed, run again
    assert sorted(p.name for p in run.iterdir()) == [".hydra", ".mgmpc-run.lock", "__main__.log"]


def test_a_damaged_file_of_mgmpcs_own_is_still_its_own(tmp_path):
    """The ledger lists every name mgmpc wrote before the file appeared, so a file that a
    crash tore or a process killed mid-record left is removed and the run done again (resume's
    documented behaviour); a file of another name, or a ledger that is not one, is not."""
    run = tmp_path / "run"
    record(run, "h1")
    (run / STEPS).write_bytes(b"torn")
    assert completed(run, "h1", V) is None and not (run / STEPS).exists()
    (run / "steps.parquet.bak").write_bytes(b"mine")
    with pytest.raises(NotOwnedError, match=re.escape("holds steps.parquet.bak, which")):
        completed(run, "h1", V)
    (run / "steps.parquet.bak").unlink()
    record(run, "h1")
    (run / LEDGER).write_text("[" * 100_000)  # hostile: neither a ledger nor a RecursionError
    with pytest.raises(NotOwnedError, match=re.escape(f"it holds {LEDGER}, config.yaml, pred")):
        completed(run, "h1", V)


def test_a_record_of_an_mgmpc_without_ledgers_is_proven_by_its_checksums(tmp_path):
    run = tmp_path / "run"
    record(run, "h1", version="v0")
    (run / LEDGER).unlink()  # as an mgmpc before ledgers wrote it
    assert completed(run, "h1", V) is None  # another code version: proven, removed
    assert not (run / SUMMARY).exists() and not (run / STEPS).exists()
    record(run, "h1")
    (run / LEDGER).unlink()
    text = (run / SUMMARY).read_text()
    (run / SUMMARY).write_text(text.replace('"cost": 1.0', '"cost": 2.0'))  # checksum fails
    with pytest.raises(NotOwnedError, match=re.escape("it holds config.yaml, predictions.parquet")):
        completed(run, "h1", V)


def _signed(data: dict) -> str:
    from mgmpc.store.records import self_checksum

    return json.dumps({**data, "checksum": self_checksum(data)})


@pytest.mark.parametrize(
    "hostile, why",
    [
        ("[" * 100_000 + "]" * 100_000, "nested deeper than 64 levels"),
        ('{"a": "' + "x" * (17 * 2**20) + '"}', "larger than 16777216 bytes"),
        (_signed({"complete": True, "files": {"config.yaml": 3}}), "config.yaml not listed"),
    ],
    ids=["deep", "huge", "files-not-mappings"],
)
def test_a_hostile_summary_is_one_reason_and_the_record_is_redone(tmp_path, caplog, hostile, why):
    sweep = tmp_path
    record(sweep / "0", "h1")
    (sweep / "0" / SUMMARY).write_text(hostile)
    build_index(sweep)  # skips it
    assert kept(sweep) == (0, 0)
    with caplog.at_level(logging.WARNING, logger="mgmpc"):
        assert completed(sweep / "0", "h1", V, sweep) is None
    (line,) = [m for m in messages(caplog) if "rerunning" in m]
    assert why in line and not (sweep / "0" / SUMMARY).exists()


@pytest.mark.parametrize(
    "n, listed", [(5, "a0, a1, a2, a3, a4"), (7, "a0, a1, a2, a3, a4 and 2 more")]
)
def test_a_foreign_run_directory_is_refused_in_one_whole_line(tmp_path, n, listed):
    import errno

    from mgmpc.store.resume import check_run_dir

    for i in range(n):
        (tmp_path / f"a{i}").write_text("mine")
    with pytest.raises(NotOwnedError) as refused:
        check_run_dir(tmp_path)
    assert refused.value.errno == errno.EEXIST and refused.value.filename == str(tmp_path)
    assert str(refused.value) == (
        f"[Errno {errno.EEXIST}] not a run directory of mgmpc: it holds {listed}, which mgmpc "
        "did not write (a run never replaces or removes them); choose an empty directory or one "
        f"of mgmpc's: '{tmp_path}'"
    )

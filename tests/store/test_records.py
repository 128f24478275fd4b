"""Records are verified, written whole and durably, readable by others, and strict JSON."""

from __future__ import annotations

import errno
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, make_cfg, resign

from mgmpc import files
from mgmpc.files import DirLock, LockedError, remove_dead_temporaries, write_atomic
from mgmpc.pipeline import run
from mgmpc.store.records import (
    CONFIG,
    PREDICTIONS,
    RRD,
    STEPS,
    SUMMARY,
    loads,
    verify_record,
)

FAST = ("closed_loop.steps=2", "logging.rerun=true")


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """A complete record of two closed-loop steps with run.rrd, and its config."""
    cfg = make_cfg(*FAST)
    d = tmp_path_factory.mktemp("record")
    summary = run(cfg, d)
    return cfg, d, summary


def copy_of(record, tmp_path):
    cfg, d, _ = record
    shutil.copytree(d, tmp_path / "run")
    return cfg, tmp_path / "run"


def test_summary_lists_every_file_with_its_checksum_and_is_strict_json(record):
    _, d, _ = record
    data = loads((d / SUMMARY).read_text())  # refuses NaN/Infinity
    assert data["complete"] is True and data["status"] == "ok"
    assert set(data["files"]) == {STEPS, PREDICTIONS, RRD, CONFIG}
    for name, entry in data["files"].items():
        assert entry["bytes"] == (d / name).stat().st_size
        assert entry["sha256"] == files.sha256_file(d / name)
    assert verify_record(d) == (data, None)
    assert not list(d.glob(".*.tmp"))


def _truncate(d):
    p = d / STEPS
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    return "steps.parquet truncated"


def _corrupt(d):  # same size, one byte changed: only the checksum sees it
    p = d / PREDICTIONS
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0xFF
    p.write_bytes(bytes(data))
    return "predictions.parquet corrupt"


def _missing_rrd(d):
    (d / RRD).unlink()
    return "run.rrd missing"


def _edited_summary(d):  # a figure changed by hand
    p = d / SUMMARY
    data = json.loads(p.read_text())
    data["cost"] += 1.0
    p.write_text(json.dumps(data))
    return "changed after it was written"


def _cost_mismatch(d):  # a consistent-looking summary whose V* is not the steps' sum
    resign(d, lambda data: data.update(cost=0.5 * data["cost"]))
    return "is not the sum of the stage costs"


def _incomplete(d):
    p = d / SUMMARY
    data = json.loads(p.read_text())
    data["complete"] = False
    p.write_text(json.dumps(data))
    return "incomplete"


DAMAGE = [_truncate, _corrupt, _missing_rrd, _edited_summary, _cost_mismatch, _incomplete]


@pytest.mark.parametrize("damage", DAMAGE, ids=[d.__name__.strip("_") for d in DAMAGE])
def test_a_damaged_record_fails_verification_and_is_redone_on_resume(record, tmp_path, damage):
    cfg, d = copy_of(record, tmp_path)
    reason = damage(d)
    data, why = verify_record(d)
    assert data is None and reason in why
    again = run(cfg, d)
    assert "skipped" not in again  # solved again, not taken as complete
    assert verify_record(d)[0] is not None


def test_a_whole_record_is_reused_on_resume(record, tmp_path):
    cfg, d = copy_of(record, tmp_path)
    assert run(cfg, d)["skipped"] is True


def test_only_temporaries_of_dead_processes_of_this_host_are_removed(tmp_path):
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        pid = [sys.executable, "-c", "import os; print(os.getpid())"]
        dead = subprocess.run(pid, capture_output=True, text=True, check=True).stdout.strip()
        tag = files._HOST_TAG
        names = {
            "live": f".steps.parquet.{tag}.{sleeper.pid}.0.tmp",
            "dead": f".steps.parquet.{tag}.{dead}.0.tmp",
            "other_host": f".steps.parquet.elsewhere.{dead}.0.tmp",
            "not_ours": ".notes.tmp",
        }
        for n in names.values():
            (tmp_path / n).write_text("x")
        assert remove_dead_temporaries(tmp_path) == [names["dead"]]
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
            v for k, v in names.items() if k != "dead"
        )
    finally:
        sleeper.kill()
        sleeper.wait()


def test_a_full_disk_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "summary.json"
    target.write_text("old")
    real = os.write

    def full(fd, data):
        real(fd, bytes(data)[:10])
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(files.os, "write", full)
    with pytest.raises(OSError, match="No space"):
        write_atomic(target, b"x" * 1000)
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]


def test_a_run_that_hits_a_full_disk_leaves_no_complete_looking_record(tmp_path, monkeypatch):
    real = files.write_atomic

    def full(path, data, *args, **kw):
        if path.name == PREDICTIONS:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, data, *args, **kw)

    monkeypatch.setattr(files, "write_atomic", full)
    with pytest.raises(OSError):
        run(make_cfg(*FAST), tmp_path)
    assert not (tmp_path / SUMMARY).exists() and not (tmp_path / PREDICTIONS).exists()
    assert verify_record(tmp_path)[0] is None
    assert not list(tmp_path.glob(".*.tmp"))


def test_a_record_is_committed_by_flushing_its_summary_and_directory_only(tmp_path, monkeypatch):
    """The other files are not flushed one by one: summary.json, flushed last, lists their
    checksums, so one lost or torn by a crash of the machine fails verification."""
    real, flushed = os.fsync, []

    def fsync(fd):
        flushed.append(Path(os.readlink(f"/proc/self/fd/{fd}")))
        real(fd)

    monkeypatch.setattr(files.os, "fsync", fsync)
    run(make_cfg(*FAST, "logging.rerun=true"), tmp_path)
    summary = tmp_path / SUMMARY
    temporaries = [f for f in flushed if f.parent == tmp_path and f.name.startswith(".summary")]
    assert len(temporaries) == 1 and flushed[-1] == tmp_path  # then renamed to summary.json
    assert len(flushed) == 2, flushed
    assert verify_record(tmp_path)[0] is not None and summary.is_file()
    (tmp_path / RRD).write_bytes(b"")  # as a crash could leave a file the OS had not flushed
    assert verify_record(tmp_path) == (
        None,
        f"{RRD} truncated or changed (0 bytes, written "
        f"{json.loads(summary.read_text())['files'][RRD]['bytes']})",
    )


def test_record_files_get_the_permissions_of_hydras_own(tmp_path):
    """umask-respecting (0644 under the usual 022), not mkstemp's 0600."""
    d = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "mgmpc", *FAST, f"hydra.run.dir={d}"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        preexec_fn=lambda: os.umask(0o002),
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    hydra_mode = (d / ".hydra" / "config.yaml").stat().st_mode & 0o777
    assert hydra_mode == 0o664
    for name in (SUMMARY, STEPS, PREDICTIONS, RRD, CONFIG):
        assert (d / name).stat().st_mode & 0o777 == hydra_mode, name


@pytest.mark.filterwarnings("ignore:invalid value encountered")  # inf - inf: the point
def test_a_non_finite_cost_is_a_failed_record_in_strict_json(tmp_path, monkeypatch):
    from mgmpc.problem.models import LinearModel

    # no config in range gets there (Q <= 1e12, states <= 1e6): a plant that blows up does
    monkeypatch.setattr(LinearModel, "step", lambda self, x, u, dt: np.full(self.nx, np.inf))
    cfg = make_cfg("closed_loop.steps=2", "logging.rerun=false")
    s = run(cfg, tmp_path)
    data = loads((tmp_path / SUMMARY).read_text())
    assert s["status"] == data["status"] == "failed"
    assert "cost and cost_alt not finite (" in data["reason"]
    assert data["cost"] is None and "cost" in data["non_finite"]
    assert verify_record(tmp_path)[0] is not None  # a whole record of a failed run


def test_an_overflow_in_the_loop_is_one_line_and_no_record(tmp_path, monkeypatch):
    from mgmpc.config import ConfigError
    from mgmpc.problem.models import LinearModel

    monkeypatch.setattr(LinearModel, "step", lambda self, x, u, dt: np.full(self.nx, 1e308) * 10)
    with pytest.raises(ConfigError, match=r"^the closed loop overflowed \(overflow encount"):
        run(make_cfg("closed_loop.steps=2", "logging.rerun=false"), tmp_path)
    assert not (tmp_path / SUMMARY).exists()


def test_a_loop_whose_every_solve_failed_is_a_failed_record(tmp_path):
    """Every solve failing (here: IPOPT allowed no iteration) once made a record ``ok``: the
    plant got only fallback inputs, no MPC ran."""
    cfg = make_cfg("closed_loop.steps=3", "logging.rerun=false", "solver.options.max_iter=0")
    s = run(cfg, tmp_path)
    assert (s["status"], s["failures"], s["n_steps"]) == ("failed", 3, 3)
    assert s["reason"] == (
        "every solve failed (3 of 3 steps, the last with Maximum_Iterations_Exceeded)"
    )
    assert verify_record(tmp_path)[0]["status"] == "failed"  # a whole record, of a failure


def test_a_directory_lock_refuses_a_second_owner_and_survives_sigkill(tmp_path):
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time; from mgmpc.files import DirLock; "
         "DirLock(sys.argv[1], 'run').acquire(); print('held', flush=True); time.sleep(60)",
         str(tmp_path)],
        cwd=ROOT, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(LockedError, match=rf"in use by another process \(pid {holder.pid} "):
            DirLock(tmp_path, "run").acquire()
        holder.kill()  # SIGKILL: the kernel releases the lock
        holder.wait()
        deadline = time.monotonic() + 5
        while True:
            try:
                DirLock(tmp_path, "run").acquire().release()
                break
            except LockedError:
                assert time.monotonic() < deadline
                time.sleep(0.05)
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()


def test_strict_json_text_and_its_refusals():
    from mgmpc.store.records import dumps, finite

    assert dumps({"a": [1, 2], "b": {"c": None}}) == (
        '{\n  "a": [\n    1,\n    2\n  ],\n  "b": {\n    "c": null\n  }\n}\n'
    )
    for bad in (float("nan"), float("inf"), -float("inf")):
        with pytest.raises(ValueError):
            dumps({"x": bad})
    for text, name in (
        ("NaN", "NaN"),
        ('{"a": Infinity}', "Infinity"),
        ("[-Infinity]", "-Infinity"),
    ):
        with pytest.raises(ValueError, match=rf"^not strict JSON \({name}\)$"):
            loads(text)
    nan, inf = float("nan"), float("inf")
    data = {"a": 1.0, "b": [1.0, nan, {"c": inf}], "d": {"e": np.float64("nan")}, "f": (2.0, -inf)}
    clean, bad = finite(data)
    assert clean == {"a": 1.0, "b": [1.0, None, {"c": None}], "d": {"e": None}, "f": [2.0, None]}
    assert bad == ["b[1]", "b[2].c", "d.e", "f[1]"]


def test_summary_checksum_ignores_key_order_and_itself_and_refuses_non_finite_values():
    from mgmpc.store.records import self_checksum

    a = self_checksum({"cost": 1.5, "n_steps": 3})
    assert a == self_checksum({"n_steps": 3, "cost": 1.5})
    assert a == self_checksum({"n_steps": 3, "cost": 1.5, "checksum": "anything"})
    assert a != self_checksum({"n_steps": 3, "cost": 1.25})
    with pytest.raises(ValueError):
        self_checksum({"cost": float("nan")})


def test_summary_line_of_a_failed_and_a_rejected_run(tmp_path):
    from mgmpc.store.records import summary_line

    for status in ("failed", "rejected"):
        s = {"controller": "proposed", "guess": "hold", "status": status, "reason": "why"}
        assert summary_line(s, tmp_path) == f"proposed [hold]: {status}: why -> {tmp_path}"


def _steps(tmp_path, costs):
    import pandas as pd

    from mgmpc.store.records import write_parquet

    path = tmp_path / STEPS
    write_parquet(path, pd.DataFrame({"step": range(len(costs)), "stage_cost": costs}))
    return path


@pytest.mark.parametrize(
    ("costs", "cost", "problem"),
    [
        ([1.0, 2.0], 3.0, None),
        ([1.0, 2.0, 3.0], 6.0, "steps.parquet holds 3 steps, summary.json says 2"),
        ([1e-9, 0.0], 0.0, None),  # |total - cost| exactly the tolerance 1e-9 (|V*| < 1)
        ([1.5e-9, 0.0], 0.0, "is not the sum of the stage costs in steps.parquet (1.5e-09)"),
        ([1000.0, 0.0000005], 1000.0, None),  # relative for |V*| > 1: 1e-6 here
        ([1000.0, 0.000002], 1000.0, "V* 1000.0 in summary.json is not the sum"),
        ([1.0, 2.0], None, "summary.json has no V*, steps sum to 3.0"),
        ([1.0, float("nan")], None, None),  # a non-finite V* was written as null
    ],
)
def test_cross_check_of_the_step_count_and_v_star_by_hand(tmp_path, costs, cost, problem):
    from mgmpc.store.records import _cross_check

    n = 2 if len(costs) == 3 else len(costs)
    found = _cross_check(_steps(tmp_path, costs), {"n_steps": n, "cost": cost})
    assert found == problem if problem is None else problem in found


def test_read_json_names_the_file_and_what_is_wrong(tmp_path):
    from mgmpc.store.records import read_json

    (tmp_path / "a.json").write_text("{not json")
    (tmp_path / "b.json").write_text("[1, 2]")
    with pytest.raises(ValueError, match=r"a\.json: unreadable \(Expecting property name"):
        read_json(tmp_path / "a.json")
    with pytest.raises(ValueError, match=r"b\.json: not a JSON object$"):
        read_json(tmp_path / "b.json")


def _hand_record(d, status="ok", frames=True, complete=True):
    import pandas as pd

    from mgmpc.store.records import write_run

    steps = pd.DataFrame({"step": [0], "stage_cost": [1.0]}) if frames else None
    preds = pd.DataFrame({"step": [0], "p_x": [0.0]}) if frames else None
    summary = {"status": status, "n_steps": 1, "cost": 1.0}
    d.mkdir(parents=True, exist_ok=True)
    return write_run(d, summary, "a: 1\n", steps, preds, complete=complete)


def test_verify_record_says_what_is_wrong_in_one_phrase(tmp_path):
    d = tmp_path / "r"
    _hand_record(d, status="interrupted", complete=False)
    assert verify_record(d) == (None, "incomplete (interrupted)")
    (d / SUMMARY).write_text("{broken")  # damaged after mgmpc wrote it
    assert verify_record(d)[1].startswith("summary.json unreadable (Expecting property name")
    (d / SUMMARY).write_text('{"complete": false}')
    assert verify_record(d) == (None, "incomplete (unknown)")
    older = "no checksums (written by an older mgmpc)"
    for text in ('{"complete": true, "files": {}}', '{"complete": true, "checksum": "x"}'):
        (d / SUMMARY).write_text(text)
        assert verify_record(d) == (None, older)
    # a record of a run needs its frames; a rejected config's record only its config
    _hand_record(d, frames=False)
    assert verify_record(d) == (None, "predictions.parquet not listed in summary.json")
    rejected = _hand_record(tmp_path / "rejected", status="rejected", frames=False)
    assert verify_record(tmp_path / "rejected") == (rejected, None)
    data = _hand_record(d)
    size = (d / STEPS).stat().st_size
    (d / STEPS).write_bytes((d / STEPS).read_bytes()[:100])
    assert verify_record(d) == (
        None,
        f"steps.parquet truncated or changed (100 bytes, written {size})",
    )
    assert data["files"][STEPS]["bytes"] == size


def test_write_parquet_keeps_the_given_column_types_and_no_index(tmp_path):
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    from mgmpc.store.records import write_parquet

    df = pd.DataFrame({"lanes": [[], []], "x": [1.0, 2.0]}, index=[5, 7])
    schema = pa.schema([("lanes", pa.list_(pa.int64())), ("x", pa.float64())])
    write_parquet(tmp_path / "a.parquet", df, schema=schema)
    table = pq.read_table(tmp_path / "a.parquet")
    assert table.schema.field("lanes").type == pa.list_(pa.int64())  # inferred: list<null>
    assert table.column_names == ["lanes", "x"]  # the index 5, 7 is not written
    write_parquet(tmp_path / "b.parquet", df[["x"]])
    assert pq.read_table(tmp_path / "b.parquet").column_names == ["x"]  # without a schema too

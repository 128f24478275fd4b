"""Run directory I/O: ``steps.parquet``, ``predictions.parquet``, ``config.yaml``, ``summary.json``.

Every file is written atomically (:func:`mgmpc.files.write_atomic`), ``summary.json`` last and
durably (``fsync`` of it and of the run directory, whose entries then hold every file's name): it
lists the SHA-256 and size of every other file of the record and a checksum of its own content,
so a record is complete only when ``summary.json`` says ``complete: true`` *and*
:func:`verify_record` finds every file as written. The other files are left to the OS to flush
(two ``fsync`` calls a run instead of ten): one that a crash of the machine lost or tore fails
that verification, and the run is done again. ``summary.json`` is strict JSON: a value
that is not finite is stored as ``null`` and named in ``non_finite``; a run whose closed-loop
cost is not finite is recorded with ``status: failed`` and its reason. ``config.yaml`` is the
run's resolved config as plain data (what the report reads; Hydra's ``.hydra/`` may describe
another job when jobs share a directory). Everything is plain data (Parquet, JSON, YAML);
nothing here unpickles.
"""

from __future__ import annotations

import datetime as dt
import functools
import hashlib
import io
import json
import math
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from mgmpc.config import REPO, swept_values
from mgmpc.files import parse_json, sha256_file, write_atomic, write_owned
from mgmpc.files import read_json as read_data

SUMMARY = "summary.json"
STEPS = "steps.parquet"
PREDICTIONS = "predictions.parquet"
CONFIG = "config.yaml"
RRD = "run.rrd"
# Every file a record may hold; Hydra's own (.hydra/, the job log) are Hydra's.
RECORD_FILES = (STEPS, PREDICTIONS, RRD, CONFIG, SUMMARY)
PACKAGES = ("mgmpc", "casadi", "numpy", "pandas", "pyarrow", "hydra-core", "omegaconf", "rerun-sdk")
COST_RTOL = 1e-9  # V* in summary.json against the sum of steps.parquet's stage costs


def dumps(data: dict) -> str:
    """Strict JSON (no NaN/Infinity), as every JSON file of mgmpc is written."""
    return json.dumps(data, indent=2, allow_nan=False) + "\n"


def loads(text: str):
    """Parse strict JSON: ``NaN``/``Infinity`` are refused like any other syntax error, and so
    is nesting deeper than :data:`mgmpc.files.MAX_DEPTH` (``ValueError``)."""
    return parse_json(text)


def write_json(path: Path, data: dict) -> str:
    """Write ``data`` as strict JSON, durably and atomically; return its SHA-256."""
    return write_atomic(Path(path), dumps(data).encode())


def write_parquet(path: Path, df: pd.DataFrame, schema=None, durable: bool = True) -> str:
    """Write ``df`` as Parquet atomically (durably unless ``durable=False``, see
    :func:`mgmpc.files.write_atomic`); return its SHA-256. ``schema`` (a ``pyarrow.Schema``)
    fixes column types that inference cannot (a column of empty lists)."""
    return write_atomic(Path(path), parquet_bytes(df, schema), durable)


def parquet_bytes(df: pd.DataFrame, schema=None) -> bytes:
    """``df`` as a Parquet file's bytes."""
    buf = io.BytesIO()
    df.to_parquet(buf, index=False, schema=schema)
    return buf.getvalue()


def finite(data):
    """``(data with every non-finite float replaced by None, the dotted keys of those)``."""
    bad: list[str] = []

    def walk(v, key):
        if isinstance(v, dict):
            return {k: walk(x, f"{key}.{k}" if key else str(k)) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [walk(x, f"{key}[{i}]") for i, x in enumerate(v)]
        if isinstance(v, float | np.floating) and not math.isfinite(v):
            bad.append(key)
            return None
        return v

    return walk(data, ""), bad


def summary_line(s: dict, run_dir: Path, swept: list[str] | tuple = ()) -> str:
    """One line on a run's result, for the console (a run's own log, a sweep's bar): the
    controller, the initial guess and the run's value of every other key in ``swept`` (the keys
    its sweep varies, :func:`mgmpc.config.swept_values`), then its figures."""
    values = swept_values(s.get("overrides") or [], list(swept))
    who = f"{s.get('controller')} [{s.get('guess')}]" + "".join(f" {v}" for v in values)
    if s.get("skipped"):
        return f"{who}: complete record found, skipped -> {run_dir}"
    if s.get("status") in ("rejected", "failed"):
        return f"{who}: {s['status']}: {s.get('reason')} -> {run_dir}"
    return (
        f"{who}: V*={s['cost']:.1f} (alt {s['cost_alt']:.1f}) side={s['side']} "
        f"reached={s['reached']} solve median {s['solve_ms_median']:.1f} ms, "
        f"{s['failures']} failures -> {run_dir}"
    )


# What mgmpc itself writes into the repository (the committed reports, the README's Table I
# block): a change there after a sweep's report does not make the next run's code dirty
OUTPUTS = (":(exclude)reports", ":(exclude)README.md")


def _git_sha(root: Path = REPO) -> str:
    """The commit of the code at ``root``, with ``-dirty`` when a tracked file other than mgmpc's
    own outputs (:data:`OUTPUTS`) differs from it; ``unknown`` outside a git checkout."""
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(  # without the index lock: a killed run must not leave it behind
            [
                "git",
                "--no-optional-locks",
                "status",
                "--porcelain",
                "--untracked-files=no",
                "--",
                ".",
                *OUTPUTS,
            ],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        return sha + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


@functools.cache
def _package_versions(packages: tuple[str, ...]) -> dict:
    """Versions of ``packages`` as installed when this process first asked (the ones it has
    imported)."""
    versions = {}
    for pkg in packages:
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    return versions


@functools.cache
def _process_git_sha() -> str:
    """:func:`_git_sha` when this process first asked: the code it runs was imported then (and
    each run of a sweep's task would otherwise start git twice)."""
    return _git_sha()


def provenance() -> dict:
    """Where and with what a result was obtained."""
    return {
        "git_sha": _process_git_sha(),
        "packages": dict(_package_versions(tuple(PACKAGES))),
        "python": platform.python_version(),
        "host": platform.node(),
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "timestamp": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
    }


def self_checksum(data: dict) -> str:
    """The checksum ``summary.json`` holds of the rest of its content."""
    body = {k: v for k, v in data.items() if k != "checksum"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, allow_nan=False).encode()).hexdigest()


def write_summary(run_dir: Path, data: dict, files: dict[str, str]) -> dict:
    """Write ``summary.json`` (last file of a record) listing ``files`` (name -> SHA-256).

    Non-finite values become ``null`` (listed in ``non_finite``); returns what was written.
    """
    run_dir = Path(run_dir)
    data, bad = finite(data)
    if bad:
        data["non_finite"] = bad
    data["files"] = {
        name: {"sha256": sha, "bytes": (run_dir / name).stat().st_size}
        for name, sha in files.items()
    }
    data["checksum"] = self_checksum(data)
    write_owned(run_dir / SUMMARY, dumps(data).encode())
    return data


def write_run(
    run_dir: Path,
    summary: dict,
    config_text: str,
    steps: pd.DataFrame | None = None,
    predictions: pd.DataFrame | None = None,
    extra: dict[str, str | None] | None = None,
    complete: bool = True,
) -> dict:
    """Write a record: the frames given, ``config.yaml``, the files ``extra`` already written
    (``run.rrd`` -> its SHA-256, or None to read it), then ``summary.json`` with ``complete``
    and every file's checksum.

    An interrupted run is recorded with ``complete=False`` and the steps so far.
    """
    run_dir = Path(run_dir)
    # not flushed one by one: summary.json's fsync (and its checksums) is the commit point
    files = {CONFIG: write_owned(run_dir / CONFIG, config_text.encode(), durable=False)}
    for name, frame in ((STEPS, steps), (PREDICTIONS, predictions)):
        if frame is not None:
            files[name] = write_owned(run_dir / name, parquet_bytes(frame), durable=False)
    for name, sha in (extra or {}).items():
        files[name] = sha or sha256_file(run_dir / name)
    return write_summary(run_dir, {**summary, "complete": complete}, files)


def read_json(path: Path) -> dict:
    """A strict-JSON object (at most :data:`mgmpc.files.MAX_DATA_BYTES`, nested at most
    :data:`mgmpc.files.MAX_DEPTH` levels); ``ValueError`` naming the file otherwise."""
    try:
        data = read_data(path)
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: unreadable ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: not a JSON object")
    return data


def verify_record(run_dir: Path) -> tuple[dict | None, str | None]:
    """``(summary, None)`` for a complete record whose every file is as written, else
    ``(None, why)``: missing or unreadable summary, incomplete, a file missing, truncated or
    changed (size, SHA-256), V* not the sum of the stage costs, or no checksums (older mgmpc).
    """
    run_dir = Path(run_dir)
    path = run_dir / SUMMARY
    if not path.exists():
        return None, f"no {SUMMARY}"
    try:
        data = read_json(path)
    except ValueError as exc:
        return None, str(exc).replace(f"{path}: ", f"{SUMMARY} ")
    if data.get("complete") is not True:
        return None, f"incomplete ({data.get('status', 'unknown')})"
    files = data.get("files")
    if not isinstance(files, dict) or "checksum" not in data:
        return None, "no checksums (written by an older mgmpc)"
    if data["checksum"] != self_checksum(data):
        return None, f"{SUMMARY} was changed after it was written (checksum)"
    needed = {CONFIG} | ({STEPS, PREDICTIONS} if data.get("status") != "rejected" else set())
    for name in sorted(needed | set(files)):
        entry, file = files.get(name), run_dir / name
        if not isinstance(entry, dict) or "/" in name:
            return None, f"{name} not listed in {SUMMARY}"
        if not file.is_file():
            return None, f"{name} missing"
        if file.stat().st_size != entry.get("bytes"):
            return None, (
                f"{name} truncated or changed ({file.stat().st_size} bytes, "
                f"written {entry.get('bytes')})"
            )
        if sha256_file(file) != entry.get("sha256"):
            return None, f"{name} corrupt (SHA-256 differs from {SUMMARY})"
    if STEPS in files:
        problem = _cross_check(run_dir / STEPS, data)
        if problem:
            return None, problem
    return data, None


def _cross_check(steps_path: Path, data: dict) -> str | None:
    """V* and the step count of ``summary.json`` against ``steps.parquet``."""
    try:
        table = pq.read_table(steps_path, columns=["stage_cost"])
    except (OSError, pa.ArrowException) as exc:
        return f"{STEPS} unreadable ({exc})"
    if table.num_rows != data.get("n_steps"):
        return f"{STEPS} holds {table.num_rows} steps, {SUMMARY} says {data.get('n_steps')}"
    total = float(np.sum(table.column("stage_cost").to_numpy()))
    cost = data.get("cost")
    if cost is not None and not isinstance(cost, int | float):
        return f"V* in {SUMMARY} is not a number ({cost!r})"
    if cost is None:
        return None if not math.isfinite(total) else f"{SUMMARY} has no V*, steps sum to {total}"
    if not abs(total - cost) <= COST_RTOL * max(1.0, abs(cost)):
        return f"V* {cost} in {SUMMARY} is not the sum of the stage costs in {STEPS} ({total})"
    return None

"""Resumable, idempotent sweeps: skip a job whose complete record is already on disk.

A run is identified by its config hash (:func:`mgmpc.config.config_hash`, the resolved config
without logging/Hydra) and the code version (:func:`code_version`). Re-running a sweep with the
same ``hydra.sweep.dir`` gives every job the same directory (the sweep enumerates its jobs in a
fixed order, and the subdir is named from the job number and the config), so a job whose
directory holds a complete ``summary.json`` of the same identity returns it without solving.
Anything else in the directory (a run killed mid-way, a record of another config or code
version) is removed and the job runs again. ``summary.json`` is written last and atomically
(:mod:`mgmpc.records`), so a half-written run is never taken for a complete one.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
from importlib import metadata
from pathlib import Path

from mgmpc.records import PREDICTIONS, STEPS, SUMMARY

log = logging.getLogger("mgmpc")

# Files of a run's record; Hydra's own (.hydra/, the job log) are rewritten by Hydra itself.
RECORD_FILES = (SUMMARY, STEPS, PREDICTIONS, "run.rrd")
ENV = "MGMPC_CODE_VERSION"


def code_version() -> str:
    """The code version a record must match to be reused.

    The git commit (``HEAD``) without a dirty flag, so that a sweep resumed in a working tree
    with unrelated uncommitted edits still reuses its runs; outside a git checkout, the installed
    ``mgmpc`` version. The ``MGMPC_CODE_VERSION`` environment variable overrides both (e.g. to
    resume a long sweep across a commit known not to change results).
    """
    if os.environ.get(ENV):
        return os.environ[ENV]
    try:
        root = Path(__file__).resolve().parent.parent
        return subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return f"mgmpc-{metadata.version('mgmpc')}"


def completed(run_dir: Path, config_hash: str, version: str) -> dict | None:
    """The summary of a complete record of this identity in ``run_dir``, else ``None``.

    A record that exists but is incomplete, unreadable or of another identity is removed (with
    a log line saying why) so that the job starts from a clean directory.

    Parameters
    ----------
    run_dir : Path
        The job's output directory.
    config_hash : str
        :func:`mgmpc.config.config_hash` of the job's config.
    version : str
        :func:`code_version` of the running code.
    """
    run_dir = Path(run_dir)
    path = run_dir / SUMMARY
    if not path.exists():
        _clear(run_dir, None)
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        data = None
    if not isinstance(data, dict) or data.get("complete") is not True:
        _clear(run_dir, "incomplete record")
        return None
    if data.get("config_hash") != config_hash:
        _clear(run_dir, f"record of config {data.get('config_hash')}, job is {config_hash}")
        return None
    if data.get("code_version") != version:
        _clear(run_dir, f"record of code {data.get('code_version')}, running {version}")
        return None
    if data.get("status") != "rejected" and not (run_dir / STEPS).exists():
        _clear(run_dir, f"{STEPS} missing")
        return None
    return data


def _clear(run_dir: Path, why: str | None) -> None:
    present = [name for name in RECORD_FILES if (run_dir / name).exists()]
    present += [p.name for p in run_dir.glob(".*.tmp")]  # temporaries of a killed write
    if not present:
        return
    log.warning("%s: rerunning (%s); removing %s", run_dir, why or "no summary", present)
    for name in present:
        (run_dir / name).unlink(missing_ok=True)

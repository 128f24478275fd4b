"""Resumable, idempotent sweeps: a run's identity is its config, not its directory.

A run is identified by its config hash (:func:`mgmpc.config.config_hash`, the resolved config
without logging/Hydra) and the code version (:func:`code_version`). A job holds the lock of its
run directory (:class:`mgmpc.files.DirLock`) from before it looks at the directory until its
record is written, then:

1. its directory holds a verified complete record of its identity
   (:func:`mgmpc.store.records.verify_record`: every file present, whole and unchanged): returned as
   it is, nothing runs;
2. its directory holds a verified record of *another* config of the same code version (the
   sweep's parameters were given in another order, or ``hydra.sweep.subdir`` names several jobs
   alike): that record is moved, not deleted, into the sweep's pool
   ``<sweep>/.mgmpc/pool/<identity>/``, where the job it belongs to finds it;
3. anything else of mgmpc's there (a run killed mid-way, a damaged record, a record of another
   code version) is removed with a log line naming why, as are temporaries of processes of this
   host that no longer run; temporaries of live processes are never touched;
4. in a sweep, a verified record of its identity elsewhere in the sweep (the pool, or another
   run directory whose lock is free) is moved into its directory and returned.

Before any of this, :func:`check_run_dir` refuses a directory that holds anything but Hydra's
files (``.hydra/``, the job log), mgmpc's locks and temporaries, and record files that mgmpc
provably wrote: listed in the directory's ledger (:func:`mgmpc.files.write_owned`), or, for a
record of an mgmpc without ledgers, listed with their SHA-256 in a ``summary.json`` whose own
checksum holds. So a run never removes, moves or replaces a file it cannot prove it wrote.

Steps 2 and 4 run one job at a time (the sweep's index lock) over the index
``<sweep>/.mgmpc/index.json`` (identity -> directory) that the launching process builds when
the sweep starts (:func:`build_index`). Each identity's record therefore lives in exactly one
directory: re-running a sweep never redoes a finished run and never leaves two records of one
run for the report to count.
"""

from __future__ import annotations

import errno
import functools
import hashlib
import json
import logging
import os
import subprocess
from importlib import metadata
from pathlib import Path

from mgmpc.config import REPO
from mgmpc.files import (
    LEDGER,
    TEMPORARY,
    DirLock,
    NotOwnedError,
    adopt,
    ledger,
    move_owned,
    remove_dead_temporaries,
    remove_owned,
    sha256_file,
    write_atomic,
)
from mgmpc.store.records import (
    RECORD_FILES,
    SUMMARY,
    read_json,
    self_checksum,
    verify_record,
)

log = logging.getLogger("mgmpc")

ENV = "MGMPC_CODE_VERSION"
STATE = ".mgmpc"  # the sweep's index, index lock and pool of displaced records
INDEX = "index.json"


def code_version() -> str:
    """The code version a record must match to be reused.

    The git commit (``HEAD``, when this process first asked) without a dirty flag, so that a
    sweep resumed in a working tree with unrelated uncommitted edits still reuses its runs;
    outside a git checkout, the installed ``mgmpc`` version. The ``MGMPC_CODE_VERSION``
    environment variable overrides both (e.g. to resume a long sweep across a commit known not
    to change results).
    """
    if os.environ.get(ENV):
        return os.environ[ENV]
    return _installed_version()


@functools.cache
def _installed_version() -> str:
    """The commit of the code this process runs, looked up once: the code was imported then,
    and a sweep's task would otherwise start git for every run."""
    try:
        return subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return f"mgmpc-{metadata.version('mgmpc')}"


def identity_key(config_hash: str, version: str) -> str:
    """``<config hash>-<8 hex digits of the code version>``: a pool directory's name."""
    return f"{config_hash}-{hashlib.sha256(version.encode()).hexdigest()[:8]}"


def _key(summary: dict) -> str:
    return identity_key(str(summary.get("config_hash")), str(summary.get("code_version")))


def build_index(sweep_dir: Path) -> dict[str, str]:
    """Write ``<sweep>/.mgmpc/index.json``: identity -> directory (relative) of every record
    marked complete below ``sweep_dir``. Call it with the sweep's lock held, before any job runs.

    Records are only listed here; a job verifies one before it takes it.
    """
    sweep_dir = Path(sweep_dir)
    index: dict[str, str] = {}
    for path in sorted(sweep_dir.rglob(SUMMARY)):
        try:
            data = read_json(path)
        except ValueError:
            continue
        if isinstance(data, dict) and data.get("complete") is True and "config_hash" in data:
            index.setdefault(_key(data), str(path.parent.relative_to(sweep_dir)))
    _write_index(sweep_dir, index)
    return index


def _write_index(sweep_dir: Path, index: dict[str, str]) -> None:
    (sweep_dir / STATE).mkdir(parents=True, exist_ok=True)
    write_atomic(sweep_dir / STATE / INDEX, json.dumps(index, indent=1, sort_keys=True).encode())


def _read_index(sweep_dir: Path) -> dict[str, str]:
    try:
        data = read_json(sweep_dir / STATE / INDEX)
    except ValueError:
        return build_index(sweep_dir)
    return data if isinstance(data, dict) else build_index(sweep_dir)


def _adopt_unlisted(run_dir: Path) -> dict[str, str]:
    """The ledger of ``run_dir``, with the files of a record written before ledgers existed
    added: those that its ``summary.json`` lists with their SHA-256 (and itself), if that
    summary's own checksum holds."""
    files = ledger(run_dir)
    unlisted = [n for n in RECORD_FILES if n not in files and (run_dir / n).is_file()]
    if not unlisted or SUMMARY not in unlisted:
        return files
    try:
        data = read_json(run_dir / SUMMARY)
    except ValueError:
        return files
    listed = data.get("files")
    if not isinstance(listed, dict) or data.get("checksum") != self_checksum(data):
        return files
    proven = {SUMMARY: sha256_file(run_dir / SUMMARY)}
    for name in unlisted:
        entry = listed.get(name)
        if isinstance(entry, dict) and entry.get("sha256") == sha256_file(run_dir / name):
            proven[name] = entry["sha256"]
    return adopt(run_dir, proven)


def foreign_entries(run_dir: Path) -> list[str]:
    """What in ``run_dir`` is neither Hydra's (``.hydra/``, a job log ``*.log``), nor mgmpc's
    lock files, ledger and temporaries, nor a record file that mgmpc provably wrote (sorted;
    directories end with ``/``)."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        return []
    try:
        files, mine = _adopt_unlisted(run_dir), True
    except NotOwnedError:  # a file named like the ledger that is not one
        files, mine = {}, False
    return [
        entry.name + ("/" if entry.is_dir() else "")
        for entry in sorted(run_dir.iterdir())
        if not _expected(entry, files, mine)
    ]


def _expected(entry: Path, files: dict[str, str], ledger_is_mine: bool) -> bool:
    """Whether ``entry`` belongs in a run directory (see :func:`foreign_entries`)."""
    name = entry.name
    if entry.is_symlink():
        return False
    if entry.is_dir():
        return name == ".hydra"
    return (
        name.endswith(".log")
        or (name.startswith(".mgmpc-") and name.endswith(".lock"))
        or (name == LEDGER and ledger_is_mine)
        or TEMPORARY.match(name) is not None
        or (name in RECORD_FILES and name in files)
    )


def check_run_dir(run_dir: Path) -> None:
    """Refuse a run directory that holds anything mgmpc did not write (:func:`foreign_entries`).

    Raises
    ------
    NotOwnedError
        One line naming the directory and what it holds, before anything is written there.
    """
    foreign = foreign_entries(run_dir)
    if foreign:
        more = f" and {len(foreign) - 5} more" if len(foreign) > 5 else ""
        raise NotOwnedError(
            errno.EEXIST,
            f"not a run directory of mgmpc: it holds {', '.join(foreign[:5])}{more}, which "
            "mgmpc did not write (a run never replaces or removes them); choose an empty "
            "directory or one of mgmpc's",
            str(run_dir),
        )


def _move_record(src: Path, dst: Path) -> None:
    """Move the record files from ``src`` to ``dst``, ``summary.json`` last (renames)."""
    _adopt_unlisted(src)
    move_owned(src, dst, list(RECORD_FILES))  # SUMMARY is the last entry


def _clear(run_dir: Path, why: str | None) -> None:
    present = [name for name in RECORD_FILES if (run_dir / name).exists()]
    if present:
        log.warning("%s: rerunning (%s); removing %s", run_dir, why or "no summary", present)
        remove_owned(run_dir, present)
    stale = remove_dead_temporaries(run_dir)
    if stale:
        log.warning("%s: removed temporaries of processes that no longer run: %s", run_dir, stale)


def completed(
    run_dir: Path, config_hash: str, version: str, sweep_dir: Path | None = None
) -> dict | None:
    """The summary of a verified complete record of this identity, else ``None`` (see the
    module docstring); the caller holds ``run_dir``'s lock.

    Parameters
    ----------
    run_dir : Path
        The job's output directory.
    config_hash : str
        :func:`mgmpc.config.config_hash` of the job's config.
    version : str
        :func:`code_version` of the running code.
    sweep_dir : Path, optional
        The sweep the job belongs to: its other records are searched and its pool used.
    """
    run_dir = Path(run_dir)
    check_run_dir(run_dir)
    own, problem = verify_record(run_dir)
    if own is not None:
        if own.get("config_hash") == config_hash and own.get("code_version") == version:
            return own
        if own.get("code_version") != version:
            problem, own = f"record of code {own.get('code_version')}, running {version}", None
        elif sweep_dir is None:  # a single run directory reused for another config
            problem, own = f"record of config {own.get('config_hash')}, job is {config_hash}", None
    if sweep_dir is None:
        _clear(run_dir, problem)
        return None
    # own: None, or a verified record of another config of this code version
    sweep_dir, key = Path(sweep_dir), identity_key(config_hash, version)
    with DirLock(sweep_dir / STATE, "index", wait=True):
        index = _read_index(sweep_dir)
        if own is not None:
            pool = sweep_dir / STATE / "pool" / _key(own)
            log.info("%s: record of config %s moved to %s", run_dir, own["config_hash"], pool)
            _move_record(run_dir, pool)
            index[_key(own)] = str(pool.relative_to(sweep_dir))
        _clear(run_dir, problem)
        found = _take(sweep_dir, index.get(key), run_dir, key)
        if found is not None:
            index[key] = str(run_dir.relative_to(sweep_dir))
        if own is not None or found is not None:  # a fresh job changes nothing
            _write_index(sweep_dir, index)
    return found


def _take(sweep_dir: Path, where: str | None, run_dir: Path, key: str) -> dict | None:
    """Move the verified record of identity ``key`` from ``where`` into ``run_dir``."""
    if where is None:
        return None
    src = (sweep_dir / where).resolve()
    if src == run_dir.resolve() or not src.is_relative_to(sweep_dir.resolve()):
        return None  # the index is data: it never points outside its sweep
    pooled = src.parent == (sweep_dir / STATE / "pool").resolve()
    lock = None if pooled else DirLock(src, "run")
    try:
        if lock is not None:
            lock.acquire()
    except OSError:  # LockedError: a job is running there; this one runs again, never waits
        return None
    try:
        data, _ = verify_record(src)
        if data is None or _key(data) != key:
            return None
        _move_record(src, run_dir)
        log.info("%s: complete record of this config found in %s, moved here", run_dir, src)
        if pooled:
            try:
                src.rmdir()
            except OSError:
                pass
        return data
    finally:
        if lock is not None:
            lock.release()


def kept(sweep_dir: Path) -> tuple[int, int]:
    """What an interrupt kept below ``sweep_dir``: verified complete records, and records
    marked incomplete (interrupted runs, which a resumed sweep runs again)."""
    complete = incomplete = 0
    for path in Path(sweep_dir).rglob(SUMMARY):
        if verify_record(path.parent)[0] is not None:
            complete += 1
        else:
            try:
                incomplete += read_json(path).get("complete") is False
            except ValueError:
                pass
    return complete, incomplete

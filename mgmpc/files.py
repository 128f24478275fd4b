"""Durable files and directory ownership: what records, reports and sweeps are written with.

- :func:`write_atomic`: a file appears under its final name only after it was completely written
  (and, unless ``durable=False``, flushed to disk: ``fsync`` of the file, then of its directory
  after the rename). The
  temporary name carries this host and process id (:func:`temporary_path`), so a process removes
  only its own temporaries, and the file gets the permissions of any file the process creates
  (``0666`` less the umask, as Hydra's own files), not the ``0600`` of :mod:`tempfile`.
- :class:`DirLock`: an exclusive ``flock`` on ``<dir>/.mgmpc.lock`` naming its owner. The
  kernel releases it when its process ends in any way, SIGKILL included, so a lock is never
  stale; the owner line only explains a refusal.
- :func:`read_yaml`, :func:`read_json`: YAML and JSON as plain data, for files of run directories
  (which are data, see docs/faults.md's threat model): no interpolation is resolved, no tag
  constructs an object, aliases (the "billion laughs" expansion) are refused, and a file larger
  than :data:`MAX_DATA_BYTES` or nested deeper than :data:`MAX_DEPTH` is refused with one line.
- :func:`write_owned`: how mgmpc writes the files of a run directory. The file's name and SHA-256
  go into the directory's ledger (:data:`LEDGER`) *before* the file appears under its name, so
  every file mgmpc wrote there is listed, also when the process is killed in between; an existing
  file that the ledger does not list is never replaced (:class:`NotOwnedError`). mgmpc removes or
  replaces a file of a run directory only if the ledger lists it (:func:`owned`).
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import itertools
import json
import os
import re
import shutil
import socket
import time
from pathlib import Path
from typing import Any

import yaml

# Limits of the data files mgmpc reads (records, indexes, ledgers, configs of runs): a summary is
# a few kB with 4 levels of nesting; anything far beyond that is not one of mgmpc's files
MAX_DATA_BYTES = 16 * 2**20
MAX_DEPTH = 64
LEDGER = ".mgmpc-files.json"  # in a run directory: name -> SHA-256 of every file mgmpc wrote there

HOST = socket.gethostname()
_HOST_TAG = HOST.split(".", 1)[0] or "host"
# .<final name>.<host>.<pid>.<counter>.tmp; the host keeps processes of a shared file system apart
TEMPORARY = re.compile(r"^\.(?P<name>.+)\.(?P<host>[^.]+)\.(?P<pid>\d+)\.\d+\.tmp$")
_counter = itertools.count()


def temporary_path(path: Path) -> Path:
    """A name in ``path``'s directory that only this process uses, for writing ``path``."""
    return path.with_name(f".{path.name}.{_HOST_TAG}.{os.getpid()}.{next(_counter)}.tmp")


def _fsync_dir(directory: Path) -> None:
    fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_atomic(path: Path, data: bytes, durable: bool = True) -> str:
    """Write ``data`` to ``path`` atomically, and durably unless ``durable=False``; return its
    SHA-256 (hex).

    ``durable=False`` leaves the flush to the OS: for the files of a record, whose
    ``summary.json`` (written durably, last) lists every file's size and SHA-256, so that a file
    a machine crash lost or tore is found by :func:`mgmpc.store.records.verify_record` and the
    run is done again. A process that dies loses nothing either way (the page cache outlives it).

    Raises
    ------
    OSError
        As the OS reports it (e.g. ``ENOSPC``); ``path`` is then untouched and the temporary
        file removed.
    """
    path = Path(path)
    while True:  # a name left by a dead process that had this pid: take the next one
        tmp = temporary_path(path)
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666)
            break
        except FileExistsError:
            continue
        except OSError as exc:  # read-only, no permission, no inode left: name the file
            raise OSError(exc.errno, exc.strerror, str(path)) from None
    try:
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view) :]
            if durable:
                os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except OSError as exc:  # name the file being written, not the temporary
        tmp.unlink(missing_ok=True)
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if durable:
        _fsync_dir(path.parent)
    return hashlib.sha256(data).hexdigest()


class NotOwnedError(FileExistsError):
    """A file that mgmpc would remove or replace is not one it wrote; one line naming it."""


def read_limited(path: Path, max_bytes: int = MAX_DATA_BYTES) -> bytes:
    """The bytes of ``path``; ``ValueError`` if it holds more than ``max_bytes``."""
    with open(path, "rb") as fh:
        data = fh.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise ValueError(f"larger than {max_bytes} bytes")
    return data


def check_depth(data: Any, max_depth: int = MAX_DEPTH) -> Any:
    """``data`` (parsed JSON or YAML) if it nests at most ``max_depth`` levels, else
    ``ValueError``. Iterative: a hostile file must not exhaust the interpreter's stack."""
    stack = [(data, 1)] if isinstance(data, dict | list) else []
    while stack:
        node, depth = stack.pop()
        for child in node.values() if isinstance(node, dict) else node:
            if isinstance(child, dict | list):
                if depth + 1 > max_depth:
                    raise ValueError(f"nested deeper than {max_depth} levels")
                stack.append((child, depth + 1))
    return data


def _reject_constant(name: str):
    raise ValueError(f"not strict JSON ({name})")


def parse_json(text: str | bytes, max_depth: int = MAX_DEPTH) -> Any:
    """Strict JSON (``NaN``/``Infinity`` refused like any other syntax error) nested at most
    ``max_depth`` levels; ``ValueError`` otherwise."""
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except RecursionError:  # the C parser's own guard, far below the stack's end
        raise ValueError(f"nested deeper than {max_depth} levels") from None
    return check_depth(data, max_depth)


def read_json(path: Path, max_bytes: int = MAX_DATA_BYTES) -> Any:
    """A strict-JSON file of at most ``max_bytes`` (:func:`parse_json`).

    Raises
    ------
    OSError
        Unreadable.
    ValueError
        Too large, too deep, not UTF-8 or not strict JSON.
    """
    try:
        text = read_limited(path, max_bytes).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"not UTF-8 ({exc.reason})") from None
    return parse_json(text)


def ledger(directory: Path) -> dict[str, str]:
    """The ledger of ``directory``: name -> SHA-256 of every file :func:`write_owned` wrote
    there (``{}`` without one).

    Raises
    ------
    NotOwnedError
        If the ledger file is not one mgmpc wrote (unreadable, not a mapping of names).
    """
    path = Path(directory) / LEDGER
    try:
        data = read_json(path)
    except FileNotFoundError:
        return {}
    except (OSError, ValueError) as exc:
        raise NotOwnedError(errno.EEXIST, f"not a ledger of mgmpc ({exc})", str(path)) from None
    files = data.get("files") if isinstance(data, dict) else None
    if not isinstance(files, dict) or not all(
        isinstance(k, str) and "/" not in k and isinstance(v, str) for k, v in files.items()
    ):
        raise NotOwnedError(errno.EEXIST, "not a ledger of mgmpc", str(path))
    return files


def _write_ledger(directory: Path, files: dict[str, str]) -> None:
    path = Path(directory) / LEDGER
    if not files:
        path.unlink(missing_ok=True)
        return
    # left to the OS to flush, like the record's files it lists (summary.json's fsync of the
    # directory carries it to disk with them)
    write_atomic(path, json.dumps({"files": files}, indent=1, sort_keys=True).encode(), False)


def adopt(directory: Path, proven: dict[str, str]) -> dict[str, str]:
    """Add files of ``directory`` that mgmpc provably wrote before it kept ledgers (name ->
    SHA-256, e.g. as a record's checksummed ``summary.json`` lists them) to its ledger; return
    the ledger."""
    files = {**ledger(directory), **proven}
    _write_ledger(directory, files)
    return files


def owned(directory: Path, name: str) -> bool:
    """Whether mgmpc wrote the file ``name`` of ``directory`` (its ledger lists it)."""
    return name in ledger(directory)


def write_owned(path: Path, data: bytes, durable: bool = True) -> str:
    """:func:`write_atomic` for a file of a run directory, listed in the directory's ledger
    before it appears; return its SHA-256.

    Raises
    ------
    NotOwnedError
        If ``path`` exists and mgmpc did not write it (nothing is written then).
    OSError
        As :func:`write_atomic`.
    """
    path = Path(path)
    files = ledger(path.parent)
    if path.name not in files and (path.exists() or path.is_symlink()):
        raise NotOwnedError(
            errno.EEXIST, "exists and was not written by mgmpc: not replaced", str(path)
        )
    sha = hashlib.sha256(data).hexdigest()
    if files.get(path.name) != sha:
        path.parent.mkdir(parents=True, exist_ok=True)
        _write_ledger(path.parent, {**files, path.name: sha})
    write_atomic(path, data, durable)
    return sha


def remove_owned(directory: Path, names: list[str]) -> None:
    """Remove the files ``names`` of ``directory``, each of which its ledger must list.

    Raises
    ------
    NotOwnedError
        Before removing anything, if a file exists that the ledger does not list.
    """
    directory = Path(directory)
    files = ledger(directory)
    foreign = [n for n in names if n not in files and (directory / n).exists()]
    if foreign:
        raise NotOwnedError(
            errno.EEXIST, "not written by mgmpc: not removed", str(directory / foreign[0])
        )
    for name in names:
        (directory / name).unlink(missing_ok=True)
    _write_ledger(directory, {k: v for k, v in files.items() if k not in names})


def move_owned(src: Path, dst: Path, names: list[str]) -> None:
    """Move the files ``names`` from ``src`` to ``dst`` (renames, in the order given), the
    ledgers with them: ``dst``'s lists each file before it arrives, ``src``'s lets go after.

    Raises
    ------
    NotOwnedError
        Before moving anything, if ``src``'s ledger does not list a file of ``names`` that
        exists, or a file of ``names`` exists in ``dst`` that ``dst``'s ledger does not list.
    """
    src, dst = Path(src), Path(dst)
    dst.mkdir(parents=True, exist_ok=True)
    theirs, ours = ledger(src), ledger(dst)
    present = [n for n in names if (src / n).exists()]
    for directory, files in ((src, theirs), (dst, ours)):
        foreign = [n for n in present if n not in files and (directory / n).exists()]
        if foreign:
            raise NotOwnedError(
                errno.EEXIST, "not written by mgmpc: not moved", str(directory / foreign[0])
            )
    _write_ledger(dst, {**ours, **{n: theirs[n] for n in present}})
    for name in present:
        os.replace(src / name, dst / name)
    _write_ledger(src, {k: v for k, v in theirs.items() if k not in present})


def sha256_file(path: Path) -> str:
    """SHA-256 (hex) of a file's contents."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_dead_temporaries(directory: Path) -> list[str]:
    """Remove temporaries in ``directory`` left by processes of this host that no longer run.

    Call it only while holding the directory's :class:`DirLock`. Temporaries of live processes
    and of other hosts are left alone. Returns the removed names.
    """
    removed = []
    for p in Path(directory).glob(".*.tmp"):
        m = TEMPORARY.match(p.name)
        if m is None or m["host"] != _HOST_TAG:
            continue
        if int(m["pid"]) != os.getpid() and not _alive(int(m["pid"])):
            if p.is_dir():  # a report's staging directory
                shutil.rmtree(p, ignore_errors=True)
            else:
                p.unlink(missing_ok=True)
            removed.append(p.name)
    return removed


_HELD: dict[str, list[int]] = {}  # lock file -> [descriptor, holders] of this process


class LockedError(OSError):
    """The directory is locked by another process; the message is one line naming it."""


class DirLock:
    """Exclusive ownership of ``directory`` while held (``with DirLock(d, "sweep"): ...``).

    The lock file is ``<directory>/.mgmpc-<what>.lock``: a sweep and a run directory that are
    one and the same directory are two locks, so one process can hold both. A lock this process
    already holds is taken again at once (counted, released with the last holder): the run
    directory of a single run is locked before Hydra writes into it and again by the run.

    Parameters
    ----------
    directory : Path
        Created if missing.
    what : str
        What the lock guards ("sweep", "run", "index"): the lock file's name and the refusal's.
    wait : bool
        Block until the lock is free instead of raising :class:`LockedError`.
    """

    def __init__(self, directory: Path, what: str, wait: bool = False) -> None:
        self.directory, self.what, self.wait = Path(directory), what, wait
        self._fd: int | None = None

    @property
    def path(self) -> Path:
        return self.directory / f".mgmpc-{self.what}.lock"

    def owner(self) -> str:
        """The owner line written by the holder (``pid … on … since …``), or ``unknown``."""
        try:
            return self.path.read_text().strip() or "unknown"
        except OSError:
            return "unknown"

    def acquire(self) -> DirLock:
        key = str(self.path.absolute())
        if key in _HELD:
            _HELD[key][1] += 1
            self._fd = _HELD[key][0]
            return self
        self.directory.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if self.wait else fcntl.LOCK_NB))
        except BlockingIOError:
            os.close(fd)
            raise LockedError(
                errno.EBUSY,
                f"{self.directory}: {self.what} directory in use by another process "
                f"({self.owner()}); wait for it or choose another directory",
            ) from None
        except BaseException:
            os.close(fd)
            raise
        stamp = time.strftime("%Y-%m-%dT%H:%M:%S")
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()} on {HOST} since {stamp}\n".encode(), 0)
        self._fd = fd
        _HELD[key] = [fd, 1]
        return self

    def release(self) -> None:
        if self._fd is None:
            return
        key = str(self.path.absolute())
        self._fd = None
        held = _HELD.get(key)
        if held is None:
            return
        held[1] -= 1
        if held[1] == 0:
            del _HELD[key]
            os.ftruncate(held[0], 0)
            os.close(held[0])  # closing the descriptor releases the flock

    @property
    def held(self) -> bool:
        return self._fd is not None

    def __enter__(self) -> DirLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


class _PlainLoader(yaml.SafeLoader):
    """SafeLoader without aliases: Hydra never writes them, and they can expand exponentially."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(
                None, None, "YAML aliases are not accepted in run files", event.start_mark
            )
        return super().compose_node(parent, index)


# libyaml's parser with the same constructor and resolver (the same data): a report reads one
# config.yaml per run, and the pure-Python parser took 25 ms for each
_FAST = getattr(yaml, "CSafeLoader", None)


def read_yaml(path: Path) -> Any:
    """A YAML file of a run directory as plain data (see the module docstring).

    Parsed by libyaml when it is there and the file has no alias; any other file (an alias, a
    syntax error) goes through :class:`_PlainLoader`, which raises the error with its place.

    Raises
    ------
    OSError, yaml.YAMLError
        Unreadable or not plain YAML.
    """
    try:
        text = read_limited(path).decode("utf-8")
        return check_depth(_parse_yaml(text))
    except RecursionError:  # the composer and constructor recurse per level
        raise yaml.YAMLError(f"{path}: nested deeper than {MAX_DEPTH} levels") from None
    except (ValueError, UnicodeDecodeError) as exc:
        raise yaml.YAMLError(f"{path}: {exc}") from None


def _parse_yaml(text: str) -> Any:
    if _FAST is not None:
        try:
            if not any(isinstance(e, yaml.AliasEvent) for e in yaml.parse(text, Loader=_FAST)):
                return yaml.load(text, Loader=_FAST)
        except yaml.YAMLError:
            pass
    return yaml.load(text, Loader=_PlainLoader)


def os_error_line(exc: OSError) -> str:
    """``<file>: <reason>`` of an OS error, on one line."""
    if exc.filename is None:
        return exc.strerror or str(exc)
    name = str(exc.filename) + (f" -> {exc.filename2}" if exc.filename2 else "")
    if isinstance(exc, NotOwnedError):
        return f"{name}: {exc.strerror}"
    if exc.errno == errno.EEXIST and not Path(exc.filename).is_dir():  # mkdir of a file's path
        return f"{name}: Not a directory (a file of that name exists)"
    return f"{name}: {exc.strerror or exc}"


def yaml_error_line(exc: yaml.YAMLError, fallback: str = "") -> str:
    """``file:line:column: problem`` of a YAML error, on one line."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    if mark is None:
        return f"{fallback}: YAML error: {problem}"
    return f"{mark.name}:{mark.line + 1}:{mark.column + 1}: YAML syntax error: {problem}"

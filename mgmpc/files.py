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
- :func:`read_yaml`: YAML as plain data, for files of run directories (which are data, see the
  README's threat model): no interpolation is resolved, no tag constructs an object, and aliases
  (the "billion laughs" expansion) are refused.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import itertools
import os
import re
import shutil
import socket
import time
from pathlib import Path
from typing import Any

import yaml

HOST = socket.gethostname()
_HOST_TAG = HOST.split(".", 1)[0] or "host"
# .<final name>.<host>.<pid>.<counter>.tmp; the host keeps processes of a shared file system apart
_TEMPORARY = re.compile(r"^\.(?P<name>.+)\.(?P<host>[^.]+)\.(?P<pid>\d+)\.\d+\.tmp$")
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
        m = _TEMPORARY.match(p.name)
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
    text = Path(path).read_text(encoding="utf-8")
    if _FAST is not None:
        try:
            if not any(isinstance(e, yaml.AliasEvent) for e in yaml.parse(text, Loader=_FAST)):
                return yaml.load(text, Loader=_FAST)
        except yaml.YAMLError:
            pass
    with open(path, encoding="utf-8") as fh:
        return yaml.load(fh, Loader=_PlainLoader)


def os_error_line(exc: OSError) -> str:
    """``<file>: <reason>`` of an OS error, on one line."""
    if exc.filename is None:
        return exc.strerror or str(exc)
    name = str(exc.filename) + (f" -> {exc.filename2}" if exc.filename2 else "")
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

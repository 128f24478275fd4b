"""Signals: SIGINT (Ctrl-C) and SIGTERM end a run at the next step, in every process of a sweep.

In the process that runs a closed loop, :func:`handle` sets :data:`STOP` (CasADi swallows a
KeyboardInterrupt raised inside a solve; the loop checks the flag after it) and raises
KeyboardInterrupt, so the run records the steps so far and ``summary.json`` marked incomplete.

A worker process of a parallel launcher (joblib's loky workers, submitit's local jobs) is not
started through :func:`mgmpc.__main__.cli`, so its first job installs the same handlers
(:func:`guard_worker`), and a watchdog thread that ends the worker when the sweep process of
this host is gone (killed, even with SIGKILL): a run in progress is interrupted as by Ctrl-C
and the worker exits :data:`GRACE_S` seconds later at the latest; an idle worker exits at once.
Without it, loky workers outlive a killed sweep until their current run ends, minutes for a
long one.
"""

from __future__ import annotations

import logging
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

# Set by handle(). CasADi turns a KeyboardInterrupt raised during a solve into a stopped solve
# and swallows it, so the closed loop (mgmpc.closed_loop.loop) checks this flag after every solve.
STOP = threading.Event()
# "<pid>@<host>" of the process that launched the sweep, set by mgmpc.callbacks.DirectoryLock
# for the workers it starts
SWEEP_PID_ENV = "MGMPC_SWEEP_PID"
GRACE_S = 5.0
POLL_S = 0.5
_busy = threading.Event()  # a run is in progress in this process
_guarded = False


def handle(signum, frame) -> None:
    """SIGINT, and SIGTERM (a cluster's time limit, a killed sweep), end a run like Ctrl-C.

    In the process that launched a sweep, the worker processes are told first (SIGTERM) and
    given :data:`GRACE_S` seconds to record their runs, before the launcher ends them.
    """
    if STOP.is_set():
        return  # a second signal while the first is handled: never abort writing the record
    STOP.set()
    if os.environ.get(SWEEP_PID_ENV) == token():
        stop_children(GRACE_S)
    raise KeyboardInterrupt


def _children() -> list[int]:
    """Pids of this process's children that run jobs: Python processes (loky workers,
    submitit jobs), not the resource trackers of multiprocessing and loky (which ignore SIGTERM
    and end with their pipe) nor helpers such as git or a compiler. Linux ``/proc``; none
    elsewhere."""
    me, out = os.getpid(), []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            if ppid != me:
                continue
            argv = (stat.parent / "cmdline").read_bytes().split(b"\0")
        except (OSError, ValueError, IndexError):
            continue  # ended meanwhile
        python = b"python" in os.path.basename(argv[0])
        if python and not any(b"resource_tracker" in a for a in argv):
            out.append(int(stat.parent.name))
    return out


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")  # a zombie has exited; its parent has not reaped it yet


def stop_children(timeout: float) -> None:
    """SIGTERM to every child (the sweep's workers), then wait until they ended or ``timeout``."""
    children = _children()
    for pid in children:
        try:
            os.kill(pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    deadline = time.monotonic() + timeout
    while any(_running(p) for p in children) and time.monotonic() < deadline:
        time.sleep(0.05)


def requested() -> bool:
    """Whether this process was told to stop (a module function: the task function of
    ``python -m mgmpc`` travels to workers by value, and with it any global it names)."""
    return STOP.is_set()


def _unraisable(info) -> None:
    """Where :func:`handle`'s KeyboardInterrupt lands in a finalizer or weakref callback, Python
    cannot raise it and would print it as a traceback; :data:`STOP` is set already and the
    closed loop stops on it, so it is dropped. Anything else goes to Python's own hook."""
    if isinstance(info.exc_value, KeyboardInterrupt) and STOP.is_set():
        return
    sys.__unraisablehook__(info)


def install() -> None:
    """:func:`handle` for SIGINT and SIGTERM (main thread only)."""
    signal.signal(signal.SIGINT, handle)
    signal.signal(signal.SIGTERM, handle)
    sys.unraisablehook = _unraisable


def token() -> str:
    """``<pid>@<host>`` of this process (:data:`SWEEP_PID_ENV`)."""
    return f"{os.getpid()}@{socket.gethostname()}"


def in_worker() -> bool:
    """Whether this process runs jobs for a sweep started by another process."""
    sweep = os.environ.get(SWEEP_PID_ENV, "")
    return bool(sweep) and sweep != token()


def guard_worker() -> None:
    """In a sweep's worker process: the signal handlers and the sweep watchdog, once."""
    global _guarded
    if _guarded or not in_worker() or threading.current_thread() is not threading.main_thread():
        return
    _guarded = True
    install()
    pid, _, host = os.environ[SWEEP_PID_ENV].partition("@")
    # the sweep process on this host (joblib's workers are its children, submitit_local's jobs
    # its grandchildren); a SLURM job on another node is ended by SLURM
    if host == socket.gethostname() and pid.isdigit():
        threading.Thread(target=_watch, args=(int(pid),), daemon=True, name="mgmpc-sweep").start()


def _watch(sweep: int) -> None:
    while _running(sweep):
        time.sleep(POLL_S)
    if _busy.is_set():
        os.kill(os.getpid(), signal.SIGTERM)  # the run records its steps, then the worker exits
        time.sleep(GRACE_S)  # a solve that does not return in time: end the worker anyway
    exit_now(130)


@contextmanager
def running() -> Iterator[None]:
    """Mark a run in progress (what the watchdog interrupts instead of killing)."""
    _busy.set()
    try:
        yield
    finally:
        _busy.clear()


def exit_now(code: int) -> None:
    """End this (worker) process at once, logs flushed: nothing may pick up another job."""
    for handler in logging.getLogger().handlers:
        try:
            handler.flush()
        except Exception:  # a closed stream: nothing left to flush
            pass
    sys.stderr.flush()
    os._exit(code)

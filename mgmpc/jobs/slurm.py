"""Sweeps on a SLURM cluster: the submitting side (a launcher) and the task side (signals).

Submitting side: ``hydra_plugins.mgmpc_slurm.slurm_launcher.SlurmLauncher``
(``hydra/launcher=submitit_slurm``; Hydra takes launchers only from the ``hydra_plugins`` package)
is hydra-submitit-launcher's, except for how it waits (:func:`wait_for_tasks`). submitit asks
``sacct`` whether a task without a result has ended; without SLURM accounting that call fails
(submitit warns on every call) and the state reads UNKNOWN, "not finished", so a task that was
cancelled or killed keeps the sweep waiting for ever (seen with the plugin's own launcher on the
cluster of ``scripts/slurm-local``); with accounting, the sweep raises at the first such task while
the array's later tasks still run (submitit 1.5.4's ``Job.results``). Here the sweep waits until
every task has either written its result or left SLURM's queue (``squeue``), then raises
:class:`IncompleteSweep` naming the tasks without a result. Their runs are incomplete on disk
(:mod:`mgmpc.store.resume`): re-running the sweep with the same ``hydra.sweep.dir`` runs exactly
those.

Task side: :func:`task_signals`. submitit's job process bypasses SIGTERM (it logs it and goes on
until SLURM's SIGKILL) and answers its time-limit signal (``SUBMITIT_PREEMPT_SIGNAL``, SIGUSR2 by
default, sent ``signal_delay_s`` before the limit) by raising an exception from wherever the task
is, a solve included: the task ended with a traceback and no record at all. During a run, mgmpc
takes over SIGINT, SIGTERM and that signal: each ends the run like Ctrl-C (the steps so far and a
``summary.json`` marked incomplete), then the task exits with status 130 and no result, which the
submitting side counts as incomplete. mgmpc does not checkpoint a closed loop mid-way, so submitit's
requeueing is not used: resuming is re-running the sweep.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import subprocess
import time
from collections.abc import Iterator, Sequence

from hydra.errors import HydraException

from mgmpc.jobs.interrupt import STOP

log = logging.getLogger("mgmpc")


class IncompleteSweep(HydraException):
    """Some runs of a sweep ended without a result (cancelled, killed, failed, out of time)."""


class SubmitError(HydraException):
    """``sbatch`` could not submit the sweep (no SLURM here, or its controller unreachable): one
    line, sbatch's last, and where to look."""

    def __init__(self, stderr: str) -> None:
        lines = [ln.strip() for ln in str(stderr).splitlines() if ln.strip()]
        last = lines[-1] if lines else "no output"
        super().__init__(
            f"hydra/launcher=submitit_slurm: the sweep could not be submitted ({last}); is there a "
            "SLURM cluster here? (`make slurm-up` starts a local one, see docs/slurm.md)"
        )


def wait_for_tasks(jobs: Sequence, poll_s: float = 30.0, grace_s: float = 15.0) -> list:
    """Wait until every submitit job of ``jobs`` has a result file or has left SLURM's queue.

    Result files are looked for every second, the queue (``squeue``) every 2 s at first and at
    most every ``poll_s`` seconds later on. A task gone from the queue gets ``grace_s`` more
    seconds for its result to appear (a shared file system may show it late).

    Returns
    -------
    list
        The jobs that ended without a result, in submission order.
    """
    waiting = list(jobs)
    start = last_queue = time.monotonic()
    gone_since: float | None = None
    while True:
        waiting = [j for j in waiting if not j.paths.result_pickle.exists()]
        now = time.monotonic()
        if not waiting or (gone_since is not None and now - gone_since >= grace_s):
            return waiting
        if gone_since is None and now - last_queue >= min(poll_s, max(2.0, (now - start) / 10)):
            last_queue = now
            queued = _queued({j.job_id.split("_")[0] for j in waiting})
            if queued is not None and not queued & {j.job_id for j in waiting}:
                gone_since = now
        time.sleep(1.0)


def _queued(array_ids: set[str]) -> set[str] | None:
    """The task ids (``<array>_<index>``) of ``array_ids`` still pending or running; ``None``
    when ``squeue`` cannot tell (the controller unreachable: keep waiting)."""
    proc = subprocess.run(
        ["squeue", "--noheader", "--array", "--format=%i", f"--jobs={','.join(sorted(array_ids))}"],
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        if "Invalid job id" in proc.stderr:  # every array already purged from the controller
            return set()
        log.warning("squeue failed (%s); still waiting", proc.stderr.strip())
        return None
    return set(proc.stdout.split())


_RECEIVED: list[str] = []  # names of the signals that stopped the run


def _stop_run(signum, frame):
    """End the run like Ctrl-C (see :func:`mgmpc.__main__._interrupt`), noting the signal."""
    _RECEIVED.append(signal.Signals(signum).name)
    STOP.set()
    raise KeyboardInterrupt


@contextlib.contextmanager
def task_signals() -> Iterator[None]:
    """Inside a submitit job: SIGINT, SIGTERM and submitit's time-limit signal end the run.

    The run writes its incomplete record (:func:`mgmpc.pipeline.run`), then the job exits with
    status 130 and without a result. Outside a submitit job (``SUBMITIT_EXECUTOR`` unset) this
    does nothing. submitit's own handlers are restored afterwards.
    """
    if not os.environ.get("SUBMITIT_EXECUTOR"):
        yield
        return
    import submitit

    signums = {signal.SIGINT, signal.SIGTERM, submitit.JobEnvironment._usr_sig()}
    previous = {s: signal.signal(s, _stop_run) for s in signums}
    try:
        yield
    except KeyboardInterrupt as exc:
        log.warning(
            "%s by %s: the run's record is marked incomplete, the task ends without a result",
            exc or "interrupted before the first step",
            "+".join(_RECEIVED) or "a signal",
        )
        raise SystemExit(130) from None
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)

"""Progress bars (tqdm) for closed loops and sweeps, drawn only where a person watches.

A bar is drawn on stderr only when stderr is a terminal and the ``CI`` environment variable is
unset (``MGMPC_PROGRESS=on`` forces it, ``MGMPC_PROGRESS=off`` silences it): logs, CI output and
captured test output stay free of carriage returns. Lines printed while a bar is shown go through
:func:`tqdm.tqdm.write` (:class:`TqdmHandler` for logging), so they appear above the bar instead of
running into it.
"""

from __future__ import annotations

import logging
import os
import sys
from typing import TextIO

from tqdm import tqdm

# Set (to "1") by the sweep bar of the launching process for the jobs it launches: it prints one
# line per finished run above its bar, so a job's own console lines would only break the bar.
SWEEP_BAR_ENV = "MGMPC_SWEEP_BAR"


def wanted(stream: TextIO | None = None) -> bool:
    """Whether a progress bar should be drawn on ``stream`` (default: stderr)."""
    force = os.environ.get("MGMPC_PROGRESS", "").lower()
    if force in ("on", "1", "true"):
        return True
    if force in ("off", "0", "false") or os.environ.get("CI"):
        return False
    stream = stream or sys.stderr
    return bool(getattr(stream, "isatty", lambda: False)())


def bar(total: int | None, desc: str, enabled: bool | None = None, **kwargs) -> tqdm:
    """A tqdm bar on stderr over ``total`` units (steps, runs); disabled unless :func:`wanted`.

    ``enabled`` overrides :func:`wanted` (``False`` for a run inside a sweep, which has its own).
    """
    on = wanted() if enabled is None else enabled
    return tqdm(
        total=total,
        desc=desc,
        file=sys.stderr,
        disable=not on,
        dynamic_ncols=True,
        leave=True,
        **kwargs,
    )


def quiet_console_in_sweep_job() -> None:
    """In a job launched under a sweep bar (:data:`SWEEP_BAR_ENV`), keep the job's console
    handlers to warnings: the bar prints the job's result line itself. The job's log file is
    untouched."""
    if os.environ.get(SWEEP_BAR_ENV) != "1":
        return
    for handler in logging.getLogger().handlers:
        if isinstance(handler, logging.StreamHandler) and not isinstance(
            handler, logging.FileHandler
        ):
            handler.setLevel(max(handler.level, logging.WARNING))


class TqdmHandler(logging.StreamHandler):
    """A console handler whose lines go above any tqdm bar of this process
    (``conf/hydra/{job,hydra}_logging/mgmpc.yaml``)."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            tqdm.write(self.format(record), file=self.stream)
        except Exception:  # as logging.StreamHandler.emit: never raise from logging
            self.handleError(record)

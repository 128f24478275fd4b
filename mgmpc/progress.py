"""A dependency-free progress bar with ETA, for closed loops and sweeps.

It draws on stderr only when stderr is a terminal and the ``CI`` environment variable is unset
(or ``MGMPC_PROGRESS=on`` forces it; ``MGMPC_PROGRESS=off`` silences it): logs, CI output and
captured test output stay free of carriage returns.
"""

from __future__ import annotations

import os
import sys
import time
from typing import TextIO


def wanted(stream: TextIO | None = None) -> bool:
    """Whether a progress bar should be drawn on ``stream`` (default: stderr)."""
    force = os.environ.get("MGMPC_PROGRESS", "").lower()
    if force in ("on", "1", "true"):
        return True
    if force in ("off", "0", "false") or os.environ.get("CI"):
        return False
    stream = stream or sys.stderr
    return bool(getattr(stream, "isatty", lambda: False)())


def _clock(seconds: float) -> str:
    seconds = round(seconds)
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


class Progress:
    """``label [#####.....] done/total pct elapsed<ETA`` redrawn in place.

    Parameters
    ----------
    total : int
        Number of units (steps, jobs).
    label : str
        Shown before the bar.
    enabled : bool, optional
        Default :func:`wanted`.
    stream : TextIO, optional
        Default stderr.
    min_interval : float
        Seconds between redraws (the last unit always redraws).
    """

    def __init__(
        self,
        total: int,
        label: str = "",
        enabled: bool | None = None,
        stream: TextIO | None = None,
        min_interval: float = 0.2,
    ):
        self.total = max(int(total), 0)
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = wanted(self.stream) if enabled is None else enabled
        self.min_interval = min_interval
        self.done = 0
        self.start_done = 0  # units already done when the bar started (a resumed sweep)
        self.t0 = time.monotonic()
        self._last = -1.0

    def line(self, now: float | None = None) -> str:
        """The text of the bar (also used by tests)."""
        now = time.monotonic() if now is None else now
        elapsed = now - self.t0
        frac = self.done / self.total if self.total else 1.0
        width = 24
        bar = "#" * int(frac * width) + "." * (width - int(frac * width))
        new = self.done - self.start_done
        if 0 < new and self.done < self.total:
            eta = f"<{_clock(elapsed / new * (self.total - self.done))}"
        else:
            eta = ""
        return (
            f"{self.label} [{bar}] {self.done}/{self.total} {100 * frac:3.0f}% "
            f"{_clock(elapsed)}{eta}"
        )

    def update(self, done: int | None = None) -> None:
        """Set the count to ``done`` (default: one more) and redraw if due."""
        self.done = self.done + 1 if done is None else int(done)
        if not self.enabled:
            return
        now = time.monotonic()
        if now - self._last < self.min_interval and self.done < self.total:
            return
        self._last = now
        self.stream.write("\r" + self.line(now))
        self.stream.flush()

    def close(self) -> None:
        """End the bar's line."""
        if self.enabled and self._last >= 0:
            self.stream.write("\n")
            self.stream.flush()

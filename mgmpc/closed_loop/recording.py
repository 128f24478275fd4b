"""Whether a run records to Rerun, decided without importing Rerun (0.4 s of imports that a run
without a recording need not pay), and what such a run calls instead of a recording."""

from __future__ import annotations

import os
from pathlib import Path

from omegaconf import DictConfig

_OFF = {"0", "off", "false", "no"}


def enabled(cfg: DictConfig) -> bool:
    """Whether a run of ``cfg`` records: ``logging.rerun`` is true and ``RERUN`` is not ``off``.

    Parameters
    ----------
    cfg : DictConfig
        The run's composed config.

    Returns
    -------
    bool
    """
    return bool(cfg.logging.rerun) and os.environ.get("RERUN", "").strip().lower() not in _OFF


class NoRecording:
    """The calls of :class:`mgmpc.closed_loop.rerun_log.RunLog` for a run that does not record."""

    enabled = False

    def on_step(self, r) -> None:
        """Nothing to keep."""

    def discard(self) -> None:
        """Nothing to drop."""

    def finish(self) -> Path | None:
        """Nothing written: ``None``."""
        return None

"""Hydra callbacks registered in ``conf/config.yaml``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

# Sweeps that launched no job, read by mgmpc.__main__.cli after Hydra returns (Hydra turns an
# exception raised in a callback into a warning, so the exit status is decided there).
EMPTY_SWEEPS: list[str] = []


class SweepCheck(Callback):
    """Note a multirun that launched no job (e.g. a glob that matches no config)."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        if not any(sweep_dir.glob("*/.hydra")):
            overrides = " ".join(config.hydra.overrides.task) or "(none)"
            EMPTY_SWEEPS.append(f"empty sweep: overrides {overrides} launched no run")

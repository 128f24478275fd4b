"""Run a configuration from Python: ``mgmpc.run("controller=proposed", ...)``.

The same as ``python -m mgmpc <overrides>`` for one closed loop (the config is composed from
``conf/`` with Hydra's compose API, validated and run), returning what the run directory holds.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import pandas as pd

from mgmpc.config import (
    CONF,
    ConfigError,
    check_controller_scenario,
    composition_error_line,
    register_configs,
)


def compose(*overrides: str, config: str = "config", config_dir: str | Path | None = None):
    """The composed config of ``config`` (``conf/`` or ``config_dir``) with ``overrides``.

    Raises
    ------
    mgmpc.config.ConfigError
        One line, as ``python -m mgmpc`` prints it, for a bad override or config group.
        Also for a controller of another scenario's models (:func:`check_controller_scenario`).
    """
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import open_dict

    register_configs()
    with initialize_config_dir(config_dir=str(Path(config_dir or CONF).resolve()),
                               version_base="1.3"):  # fmt: skip
        try:
            cfg = hydra_compose(
                config, overrides=[str(o) for o in overrides], return_hydra_config=True
            )
        except Exception as exc:
            line = composition_error_line(exc)
            if line is None:
                raise
            raise ConfigError(line) from None
        check_controller_scenario(cfg.hydra.runtime.choices, GlobalHydra.instance().config_loader())
    with open_dict(cfg):
        del cfg["hydra"]  # what a run reads; Hydra's own node is Hydra's
    return cfg


def run(
    *overrides: str,
    config: str = "config",
    config_dir: str | Path | None = None,
    run_dir: str | Path | None = None,
) -> tuple[dict, pd.DataFrame]:
    """One closed loop of ``config`` with ``overrides``; returns (summary, steps).

    Parameters
    ----------
    *overrides : str
        Hydra overrides, e.g. ``"controller=proposed"``, ``"solver=fatrop"``.
    config, config_dir : str
        The primary config and its directory (default: mgmpc's ``conf/``).
    run_dir : path, optional
        Where the record is written (default: a temporary directory, removed afterwards).

    Returns
    -------
    summary : dict
        As ``summary.json``.
    steps : DataFrame
        As ``steps.parquet``: one row per closed-loop step.

    Raises
    ------
    mgmpc.config.ConfigError
        One line naming a bad value, before any work.
    """
    from mgmpc.pipeline import run as run_config
    from mgmpc.store.records import STEPS

    cfg = compose(*overrides, config=config, config_dir=config_dir)
    with tempfile.TemporaryDirectory(prefix="mgmpc-") as tmp:
        where = Path(run_dir) if run_dir is not None else Path(tmp)
        summary = run_config(cfg, where)
        steps = pd.read_parquet(where / STEPS) if (where / STEPS).exists() else pd.DataFrame()
    return summary, steps

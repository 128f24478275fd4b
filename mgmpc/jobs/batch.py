"""Batch mode of a sweep (``hydra/sweeper=batch``): many closed loops per Hydra task.

Hydra's own cost per job (composing its config twice, once when the sweeper checks it and once
in the launcher, ~0.1-0.4 s each, then setting up logging and writing ``.hydra/``) is several
times a fast closed loop. The batch sweeper (:mod:`hydra_plugins.mgmpc_batch`) expands the sweep
exactly as Hydra's basic sweeper does, into the same runs with the same job numbers, and hands
them to the configured launcher (basic, joblib, submitit, SLURM) in tasks of
``runs_per_task``. A task (:func:`run_task`) composes the config of each distinct *shape* of its
runs once, with Hydra (a shape: the config-group choices and the keys of the other overrides;
once per worker process and sweep),
and derives every other run of that shape by applying its overrides with Hydra's own
override code. Each run then goes through :func:`mgmpc.pipeline.run` as a job does: its own run
directory (``hydra.sweep.subdir`` resolved for its job number and config), lock, resume check,
verified record. The record is that of the same run in an ordinary sweep; what differs is where
Hydra's files go: ``.hydra/`` and the console log of a task are in
``<sweep dir>/.mgmpc/tasks/<task>/``, a run directory holds the record only.
"""

from __future__ import annotations

import copy
import json
import logging
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from omegaconf import DictConfig, open_dict, read_write

from mgmpc.config import ConfigError
from mgmpc.files import write_atomic

log = logging.getLogger("mgmpc")

TASKS = Path(".mgmpc") / "tasks"  # under the sweep directory: one <task>.json per task
SWEEPER_TARGET = "hydra_plugins.mgmpc_batch.batch_sweeper.BatchSweeper"


def structural(override, choices) -> bool:
    """Whether an override changes what Hydra composes (a config group, a package, an addition
    or deletion, a Hydra key) rather than one value of the composed config."""
    return (
        override.package is not None
        or override.key_or_group in choices
        or override.is_add()
        or override.is_force_add()
        or override.is_delete()
        or override.key_or_group.startswith("hydra")
    )


def shape(overrides, choices) -> tuple:
    """What the runs that one composition serves have in common: their structural overrides and
    the keys of their value overrides."""
    kept = tuple(o.input_line for o in overrides if structural(o, choices))
    keys = tuple(sorted(o.key_or_group for o in overrides if not structural(o, choices)))
    return kept, keys


def task_path(sweep_dir: Path, task: int) -> Path:
    return Path(sweep_dir) / TASKS / f"{task}.json"


def write_tasks(sweep_dir: Path, jobs: Sequence[Sequence[str]], size: int, subdir: str) -> int:
    """Split the sweep's jobs (override lists, job ``i`` the ``i``-th) into tasks of ``size``
    consecutive runs, write each to :func:`task_path`; return the number of tasks."""
    tasks = [list(range(i, min(i + size, len(jobs)))) for i in range(0, len(jobs), size)]
    for t, nums in enumerate(tasks):
        spec = {"subdir": subdir, "runs": [{"num": n, "overrides": list(jobs[n])} for n in nums]}
        path = task_path(sweep_dir, t)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, json.dumps(spec, indent=1).encode())
    return len(tasks)


def read_task(sweep_dir: Path, task: int) -> dict:
    """The runs of task ``task`` (written by the sweeper in the launching process)."""
    from mgmpc.store.records import read_json

    try:
        spec = read_json(task_path(sweep_dir, task))
    except ValueError as exc:
        raise ConfigError(f"batch task {task}: {exc}") from None
    runs = spec.get("runs")
    if not isinstance(spec.get("subdir"), str) or not isinstance(runs, list):
        raise ConfigError(f"batch task {task}: {task_path(sweep_dir, task)} is not a task file")
    return spec


# Configs composed by this process, by sweep and shape: a worker that runs several tasks of a
# sweep composes each shape once. Every run sets all value keys of its shape anew.
_COMPOSED: dict[tuple, tuple[DictConfig, DictConfig]] = {}


def one_run(run: Callable, cfg: DictConfig, run_dir: Path, overrides: list, sweep_dir: Path):
    """One closed loop of a task, as one job of an ordinary sweep runs it."""
    return run(cfg, run_dir, False, overrides, sweep_dir)


def run_task(task_cfg: DictConfig, hydra_cfg: DictConfig, sweep_dir: Path, run: Callable) -> None:
    """Run every closed loop of the task whose Hydra job this is (see the module docstring).

    Parameters
    ----------
    task_cfg : DictConfig
        The task's own composed config (Hydra's node apart).
    hydra_cfg : DictConfig
        Its Hydra node (``HydraConfig.get()``): the job number names the task.
    sweep_dir : Path
        The sweep directory (absolute).
    run : callable
        :func:`mgmpc.pipeline.run`.
    """
    from hydra._internal.config_loader_impl import ConfigLoaderImpl, get_overrides_dirname
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.hydra_config import HydraConfig
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from mgmpc.store.records import summary_line

    spec = read_task(sweep_dir, int(hydra_cfg.job.num))
    parser = OverridesParser.create()
    choices = set(hydra_cfg.runtime.choices)
    master = copy.deepcopy(task_cfg)  # the task's whole config: Hydra composes from it
    with open_dict(master):
        master.hydra = hydra_cfg
    loader = GlobalHydra.instance().config_loader()
    sweep_key = (str(sweep_dir), tuple(hydra_cfg.overrides.hydra))
    uses_hydra = "${hydra:" in spec["subdir"]  # the resolver reads HydraConfig: set per run
    dirname = hydra_cfg.job.config.override_dirname
    try:
        for item in spec["runs"]:
            num, overrides = int(item["num"]), [str(o) for o in item["overrides"]]
            parsed = parser.parse_overrides(overrides)
            key = shape(parsed, choices)
            if (*sweep_key, key) not in _COMPOSED:  # Hydra composes the first run of a shape
                full = loader.load_sweep_config(master, overrides)
                cfg = copy.deepcopy(full)
                with open_dict(cfg):
                    del cfg["hydra"]
                _COMPOSED[(*sweep_key, key)] = full, cfg
            full, cfg = _COMPOSED[(*sweep_key, key)]
            values = [o for o in parsed if not structural(o, choices)]
            for node in (full, cfg):  # every value key of the shape: nothing of another run stays
                ConfigLoaderImpl._apply_overrides_to_config(values, node)
            with read_write(full.hydra), open_dict(full.hydra):  # HydraConfig made it read-only
                full.hydra.overrides.task = overrides
                full.hydra.job.num = num
                full.hydra.job.id = f"{full.hydra.job.name}_{num}"
                full.hydra.job.override_dirname = get_overrides_dirname(
                    overrides=parsed,
                    kv_sep=dirname.kv_sep,
                    item_sep=dirname.item_sep,
                    exclude_keys=list(dirname.exclude_keys),
                )
                full.hydra.sweep.subdir = spec["subdir"]
            if uses_hydra:
                HydraConfig.instance().set_config(full)
            run_dir = sweep_dir / str(full.hydra.sweep.subdir)
            try:
                s = one_run(run, cfg, run_dir, overrides, sweep_dir)
            except KeyboardInterrupt as exc:
                if str(exc):  # mgmpc.closed_loop.loop.Interrupted: name the run, not the task
                    print(
                        f"mgmpc: {run_dir}: {exc}; its record is marked incomplete", file=sys.stderr
                    )
                raise KeyboardInterrupt from None
            log.info("%s", summary_line(s, run_dir))
    finally:
        if uses_hydra:
            HydraConfig.instance().set_config(master)

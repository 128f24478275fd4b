"""The batch sweeper (``hydra/sweeper=batch``): the basic sweeper's runs, many per Hydra task.

See :mod:`mgmpc.jobs.batch`. The sweep's runs, their order and job numbers are the basic sweeper's
(:meth:`BasicSweeper.split_arguments`); the first run of every distinct shape is composed here
before anything is launched, as the basic sweeper composes every job, so that a bad config group
or key stops the sweep before its first run.
"""

from __future__ import annotations

import logging
import math
import os
from pathlib import Path
from typing import Any

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

from mgmpc.jobs.batch import TASKS, shape, write_tasks

log = logging.getLogger("mgmpc")

TASKS_PER_WORKER = 4  # runs_per_task=auto: tasks of unequal length still end about together


def _n(count: int, noun: str) -> str:
    return f"{count} {noun}{'' if count == 1 else 's'}"


def launcher_workers(launcher) -> int:
    """How many tasks the launcher runs at once: joblib's ``n_jobs`` (negative: counted from
    the machine's cores, as joblib does), SLURM's ``array_parallelism``, the machine's cores for
    submitit_local (which starts every task at once), else 1 (the basic launcher)."""
    cores = os.cpu_count() or 1
    target = str(launcher.get("_target_", ""))
    if launcher.get("n_jobs") is not None:
        n = int(launcher.n_jobs)
        return max(1, n if n > 0 else cores + 1 + n)
    if launcher.get("array_parallelism") is not None:
        return max(1, int(launcher.array_parallelism))
    return cores if target.endswith("LocalLauncher") else 1


class BatchSweeper(BasicSweeper):
    """Hydra's basic sweeper, launching ``runs_per_task`` closed loops per job.

    Parameters
    ----------
    runs_per_task : int or "auto"
        Closed loops per Hydra task (a joblib job, a submitit or SLURM task). ``auto``: as
        many as make :data:`TASKS_PER_WORKER` tasks for each of the launcher's workers
        (:func:`launcher_workers`; one task for the basic launcher): few enough that Hydra's cost
        per task (composing, logging set-up, ``.hydra/``: about a second) is spread over many
        runs, enough that the workers finish together.
    params : dict, optional
        The sweep's parameters, as for the basic sweeper (``hydra.sweeper.params``).
    max_batch_size : int, optional
        Accepted for the basic sweeper's config; the batch sweeper launches all tasks at once.
    """

    def __init__(
        self,
        runs_per_task: int | str = "auto",
        params: dict | None = None,
        max_batch_size: int | None = None,
    ) -> None:
        super().__init__(max_batch_size=None, params=params)
        if runs_per_task != "auto" and (
            not isinstance(runs_per_task, int) or isinstance(runs_per_task, bool)
            or runs_per_task < 1
        ):  # fmt: skip
            from mgmpc.config import ConfigError

            raise ConfigError(
                "hydra.sweeper.runs_per_task: must be an integer >= 1 or 'auto', got "
                f"{runs_per_task!r}"
            )
        self.runs_per_task = runs_per_task

    def sweep(self, arguments: list[str]) -> Any:
        assert self.config is not None and self.launcher is not None
        assert self.hydra_context is not None
        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        overrides = parser.parse_overrides([*self._parse_config(), *arguments])
        jobs = [job for batch in self.split_arguments(overrides, None) for job in batch]
        sweep_dir = Path(self.config.hydra.sweep.dir)
        sweep_dir.mkdir(parents=True, exist_ok=True)
        OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
        choices = set(self.config.hydra.runtime.choices)
        first: dict[tuple, list[str]] = {}
        for job in jobs:
            first.setdefault(shape(parser.parse_overrides(job), choices), job)
        self.validate_batch_is_legal(list(first.values()))
        subdir = OmegaConf.to_container(self.config.hydra.sweep, resolve=False)["subdir"]
        size, why = self.runs_per_task, ""
        if size == "auto":
            workers = launcher_workers(self.config.hydra.launcher)
            tasks = TASKS_PER_WORKER * workers if workers > 1 else 1
            size = max(1, math.ceil(len(jobs) / tasks))
            why = f", runs_per_task=auto: {_n(tasks, 'task')} for {_n(workers, 'worker')}"
        n_tasks = write_tasks(sweep_dir, jobs, size, str(subdir))
        log.info(
            "batch sweep: %s in %s of up to %d (%d configs composed per task at most%s)",
            _n(len(jobs), "run"),
            _n(n_tasks, "task"),
            size,
            len(first),
            why,
        )
        tasks = [
            [*jobs[t * size], f"hydra.sweep.subdir={TASKS}/${{hydra.job.num}}"]
            for t in range(n_tasks)
        ]
        results = self.launcher.launch(tasks, initial_job_idx=0)
        for r in results:
            _ = r.return_value  # a task that failed raises here, as with the basic sweeper
        return [results]

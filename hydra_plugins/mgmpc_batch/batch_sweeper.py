"""The batch sweeper (``hydra/sweeper=batch``): the basic sweeper's runs, many per Hydra task.

See :mod:`mgmpc.batch`. The sweep's runs, their order and job numbers are the basic sweeper's
(:meth:`BasicSweeper.split_arguments`); the first run of every distinct shape is composed here
before anything is launched, as the basic sweeper composes every job, so that a bad config group
or key stops the sweep before its first run.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

from mgmpc.batch import TASKS, shape, write_tasks

log = logging.getLogger("mgmpc")


class BatchSweeper(BasicSweeper):
    """Hydra's basic sweeper, launching ``runs_per_task`` closed loops per job.

    Parameters
    ----------
    runs_per_task : int
        Closed loops per Hydra task (a joblib job, a submitit or SLURM task).
    params : dict, optional
        The sweep's parameters, as for the basic sweeper (``hydra.sweeper.params``).
    max_batch_size : int, optional
        Accepted for the basic sweeper's config; the batch sweeper launches all tasks at once.
    """

    def __init__(
        self,
        runs_per_task: int = 25,
        params: dict | None = None,
        max_batch_size: int | None = None,
    ) -> None:
        super().__init__(max_batch_size=None, params=params)
        if not isinstance(runs_per_task, int) or runs_per_task < 1:
            from mgmpc.config import ConfigError

            raise ConfigError(
                f"hydra.sweeper.runs_per_task: must be an integer >= 1, got {runs_per_task!r}"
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
        n_tasks = write_tasks(sweep_dir, jobs, self.runs_per_task, str(subdir))
        log.info(
            "batch sweep: %d runs in %d tasks of up to %d (%d configs composed per task at most)",
            len(jobs),
            n_tasks,
            self.runs_per_task,
            len(first),
        )
        tasks = [
            [*jobs[t * self.runs_per_task], f"hydra.sweep.subdir={TASKS}/${{hydra.job.num}}"]
            for t in range(n_tasks)
        ]
        results = self.launcher.launch(tasks, initial_job_idx=0)
        for r in results:
            _ = r.return_value  # a task that failed raises here, as with the basic sweeper
        return [results]

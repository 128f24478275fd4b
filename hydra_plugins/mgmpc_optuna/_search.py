"""The horizon-search sweeper (``hydra/sweeper=optuna``): Optuna's ask-and-tell over designs.

Hydra imports every module of ``hydra_plugins`` at every start but those whose name begins with
``_``: the plugin (``optuna_sweeper.py``) imports this module, and with it Optuna, only when a
search is composed.

See :mod:`mgmpc.search`. ``hydra-optuna-sweeper`` pins optuna < 3 and tells each trial what its
job returned; this one asks Optuna 5 for horizon designs, prunes those that cannot be solved
before launching anything, and launches the rest through the configured Hydra launcher as jobs
of ``python -m mgmpc`` (:func:`mgmpc.search.trials.run_task`), which tell each trial what its
verified record says. Two ways to launch (``hydra.sweeper.workers``):

- ``batch``: this process asks ``n_jobs`` trials at a time and launches one job per trial, waits
  for the batch, asks the next. The trials depend on the seed only, for any ``n_jobs``.
- ``workers``: ``n_jobs`` jobs each ask the shared storage for trials until the study is done
  (SLURM array tasks; ``auto`` takes this for a SLURM launcher).

Then the front's designs are run again with ``solver=global`` (``global_front``). A search
resumes from its storage and study name: trials whose runs were interrupted are redone.
"""

from __future__ import annotations

import copy
import json
import logging
import math
from pathlib import Path
from typing import Any

from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.plugins.sweeper import Sweeper
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf, open_dict
from optuna.trial import TrialState

from mgmpc.config import ConfigError, SegmentConf
from mgmpc.files import write_atomic
from mgmpc.search import study as st
from mgmpc.search.space import SearchSpace
from mgmpc.search.trials import ask_design, write_task

log = logging.getLogger("mgmpc")

TASK_DIRS = ".mgmpc/tasks/search-"  # + job number: the Hydra jobs' own directories (.hydra/, log)
# What the study remembers of the search that made it: a resumed search must be the same one.
IDENTITY = ("space", "compute", "budget", "obstacle_tol", "sampler")


def validate_base(cfg: DictConfig):
    """Validate the search's base config (all but the controller's segments, which every design
    replaces): the scenario, solver, guess, loop; return the built scenario. Checked with one
    segment of the plant's model, so that the default controller need not fit the scenario."""
    from mgmpc.pipeline import validate

    cfg = copy.deepcopy(cfg)
    with open_dict(cfg):
        if "hydra" in cfg:
            del cfg["hydra"]
    plant = str(cfg.scenario.plant_model)
    cfg.controller.segments = [SegmentConf(model=plant, dt=float(cfg.closed_loop.dt), steps=1)]
    return validate(cfg)


class OptunaSearch(Sweeper):
    """Ask-and-tell over horizon designs; parameters as in ``conf/hydra/sweeper/optuna.yaml``
    (checked by :class:`mgmpc.search.study.Settings` when the sweep starts)."""

    def __init__(self, **params: Any) -> None:
        self.params = params
        self.config: DictConfig | None = None
        self.launcher = None
        self.hydra_context: HydraContext | None = None

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction,
              config: DictConfig) -> None:  # fmt: skip
        from hydra.core.plugins import Plugins

        self.hydra_context, self.config = hydra_context, config
        self.launcher = Plugins.instance().instantiate_launcher(
            hydra_context=hydra_context, task_function=task_function, config=config
        )

    def _launch(self, specs: list[dict], arguments: list[str], first: int) -> int:
        """Launch one Hydra job per task spec (numbered from ``first``); return the next number."""
        sweep_dir = Path(self.config.hydra.sweep.dir).absolute()
        jobs = []
        for i, spec in enumerate(specs):
            write_task(sweep_dir, first + i, {**spec, "overrides": arguments})
            jobs.append([*arguments, f"hydra.sweep.subdir={TASK_DIRS}${{hydra.job.num}}"])
        for r in self.launcher.launch(jobs, initial_job_idx=first):
            _ = r.return_value  # a job that failed raises here, as with the basic sweeper
        return first + len(specs)

    def sweep(self, arguments: list[str]) -> Any:
        assert self.config is not None and self.launcher is not None
        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        for o in parser.parse_overrides(arguments):
            if o.is_sweep_override():
                raise ConfigError(
                    f"{o.input_line}: a horizon search chooses its runs itself; give every key "
                    "one value (the designs' choices are hydra.sweeper.space)"
                )
        if self.params.get("params"):
            raise ConfigError("hydra.sweeper.params: the optuna sweeper takes no grid parameters")
        sweep_dir = Path(self.config.hydra.sweep.dir).absolute()
        sweep_dir.mkdir(parents=True, exist_ok=True)
        OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
        settings = st.Settings.from_config(
            OmegaConf.to_container(self.config.hydra.sweeper, resolve=True), sweep_dir
        )
        job_cfg = copy.deepcopy(self.config)
        with open_dict(job_cfg):
            del job_cfg["hydra"]
        scenario = validate_base(job_cfg)  # the run config but its segments, before any work
        space = SearchSpace.from_config(settings.space, scenario)
        transcription = str(job_cfg.controller.transcription)
        study = st.open_study(settings, create=True)
        info = {
            "storage": settings.storage, "study_name": settings.study_name,
            "n_trials": settings.n_trials, "compute": settings.compute,
            "obstacle_tol": settings.obstacle_tol, "scenario": str(job_cfg.scenario.name),
            "solver": str(job_cfg.solver.name), "guess": str(job_cfg.guess.strategy),
            "steps": int(job_cfg.closed_loop.steps),
        }  # fmt: skip
        self._check_identity(study, settings, str(job_cfg.scenario.name))
        write_atomic(sweep_dir / st.INFO, json.dumps(info, indent=1).encode())  # for the report
        stale = st.fail_stale(study)
        before = st.counted(study.get_trials(deepcopy=False))
        mode = settings.mode(str(self.config.hydra.launcher._target_))
        log.info(
            "horizon search: study '%s' in %s, %d of %d trials done%s; %s mode, %d jobs",
            settings.study_name, st.redacted(settings.storage), before, settings.n_trials,
            f", {len(stale)} interrupted trials enqueued again" if stale else "", mode,
            settings.n_jobs,
        )  # fmt: skip
        job = 0
        if mode == "workers":
            if before < settings.n_trials:
                specs = [{"kind": "worker", "index": i} for i in range(settings.n_jobs)]
                job = self._launch(specs, arguments, job)
        else:
            job = self._batches(study, space, scenario, settings, transcription, arguments)
        self._log_progress(study, settings)
        if settings.global_front:
            self._global(study, settings, arguments, job)
        return []

    def _batches(self, study, space, scenario, settings, transcription, arguments) -> int:
        """Batch mode: ask ``n_jobs`` runnable trials, launch them, repeat until done."""
        job = 0
        while True:
            batch = []
            while len(batch) < settings.n_jobs:
                if st.counted(study.get_trials(deepcopy=False)) + len(batch) >= settings.n_trials:
                    break
                asked = ask_design(study, space, scenario, settings, transcription)
                if asked is not None:
                    batch.append(asked[0].number)
            if not batch:
                return job
            specs = [{"kind": "trials", "trials": [n]} for n in batch]
            try:
                job = self._launch(specs, arguments, job)
            except KeyboardInterrupt:  # Ctrl-C: the batch's untold trials are redone on resume
                self._end_untold(study, batch, "the search was interrupted")
                raise
            self._end_untold(study, batch, "its job ended without telling it")
            self._log_progress(study, settings)

    @staticmethod
    def _end_untold(study, batch: list[int], why: str) -> None:
        """End the trials of ``batch`` that are still running as interrupted (enqueued again)."""
        for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            if t.number in batch:
                st.end_interrupted(study, t, why)

    def _global(self, study, settings, arguments, job: int) -> None:
        """Run the front's designs not yet run with the global backend, in up to n_jobs jobs."""
        done = study.user_attrs
        keys = [t.user_attrs[st.KEY_ATTR] for t in st.front(study)
                if st.GLOBAL + t.user_attrs[st.KEY_ATTR] not in done]  # fmt: skip
        if not keys:
            return
        n = min(settings.n_jobs, len(keys))
        size = math.ceil(len(keys) / n)
        chunks = [keys[i : i + size] for i in range(0, len(keys), size)]
        log.info("horizon search: the front's %d designs with solver=global", len(keys))
        self._launch([{"kind": "global", "designs": c} for c in chunks], arguments, job)

    @staticmethod
    def _check_identity(study, settings: st.Settings, scenario: str) -> None:
        """Record what the search is on a new study; refuse to resume another search's."""
        identity = {"scenario": scenario, **{k: getattr(settings, k) for k in IDENTITY}}
        stored = study.user_attrs.get("search")
        if stored is None:
            study.set_user_attr("search", identity)
            return
        for k, v in identity.items():
            if stored.get(k) != v:
                raise ConfigError(
                    f"hydra.sweeper.study_name: study '{settings.study_name}' was made by a "
                    f"search of another {k} ({stored.get(k)!r}, this one {v!r}); give another "
                    "study_name or storage"
                )

    @staticmethod
    def _log_progress(study, settings: st.Settings) -> None:
        trials = study.get_trials(deepcopy=False)
        states = [t.state for t in trials]
        log.info(
            "horizon search: %d of %d trials counted (%d complete, %d pruned, %d failed, %d "
            "interrupted and redone), front %d designs",
            min(st.counted(trials), settings.n_trials), settings.n_trials,
            states.count(TrialState.COMPLETE), states.count(TrialState.PRUNED),
            sum(t.state == TrialState.FAIL and not st.interrupted(t) for t in trials),
            sum(st.interrupted(t) for t in trials), len(st.front(study)),
        )  # fmt: skip

"""Trials inside a Hydra job of the search (``python -m mgmpc`` hands the job here).

The sweeper (``hydra_plugins/mgmpc_optuna``) writes one task file per Hydra job it launches,
``<sweep>/.mgmpc/search/<job>.json``, of one of three kinds:

- ``trials``: the trials the sweeper asked (batch mode): run each, tell it;
- ``worker``: ask the shared storage for trials and run them until the study has ``n_trials``
  (workers mode: SLURM array tasks, each a worker of the standard Optuna pattern);
- ``global``: run designs of the front with ``solver=global`` into ``global/<design>``, and note
  each run, or the backend's one-line refusal, as a study attribute.

Each design is composed from the job's config with Hydra (the sweep's own overrides and the
design's, :func:`mgmpc.search.space.design_overrides`) and run by :func:`mgmpc.pipeline.run`
into ``<sweep>/<design key>``: its own lock, resume check and verified record, as any
job of a sweep. A trial is told what its record says (:func:`tell_record`), never what the run
returned, so a trial whose run happened in another process or on another node is told the same.
"""

from __future__ import annotations

import contextlib
import copy
import json
import logging
import sys
import threading
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

import optuna
from omegaconf import DictConfig, OmegaConf, open_dict
from optuna.trial import TrialState

from mgmpc.config import ConfigError
from mgmpc.files import write_atomic
from mgmpc.problem.scenario import build_scenario
from mgmpc.search import study as st
from mgmpc.search.objectives import CONSTRAINTS, constraints, objectives
from mgmpc.search.prune import prune_reason
from mgmpc.search.space import Design, SearchSpace, design_from_config, design_key, design_overrides

log = logging.getLogger("mgmpc")

TASKS = Path(".mgmpc") / "search"
GLOBAL_RUNS = "global"  # <sweep>/global/<design key>: the front's designs, solver=global
# the record's figures kept on a trial (the report reads the records themselves)
MEASURES = (
    "cost", "n_vars", "iters_mean", "solve_ms_mean", "func_count_mean", "failures", "side",
    "reached", "final_distance", "min_clearance", "max_penetration_m", "certificate_held",
    "certificate_checked", "status",
)  # fmt: skip


def task_path(sweep_dir: Path, num: int) -> Path:
    return Path(sweep_dir) / TASKS / f"{num}.json"


def write_task(sweep_dir: Path, num: int, spec: dict) -> None:
    path = task_path(sweep_dir, num)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, json.dumps(spec, indent=1).encode())


def read_task(sweep_dir: Path, num: int) -> dict:
    from mgmpc.store.records import read_json

    try:
        spec = read_json(task_path(sweep_dir, num))
    except ValueError as exc:
        raise ConfigError(f"search task {num}: {exc}") from None
    if spec.get("kind") not in ("trials", "worker", "global"):
        raise ConfigError(f"search task {num}: {task_path(sweep_dir, num)} is not a task file")
    return spec


def ask_design(study: optuna.Study, space: SearchSpace, scenario, settings: st.Settings,
               transcription: str) -> tuple[optuna.Trial, Design] | None:  # fmt: skip
    """Ask one trial: its design, or ``None`` if it was pruned (told, with its reason)."""
    with warnings.catch_warnings():  # heartbeats are recorded by mgmpc (:func:`heartbeat`)
        warnings.filterwarnings("ignore", "Heartbeat of storage", UserWarning)
        trial = study.ask()
    trial.set_user_attr(st.WORKER, st.worker_id())
    design = space.suggest(trial)
    trial.set_user_attr(st.DESIGN, [s.as_config() for s in design])
    trial.set_user_attr(st.KEY_ATTR, design_key(design))
    reason = prune_reason(design, scenario, settings.budget, transcription)
    if reason is None:
        return trial, design
    trial.set_user_attr(st.PRUNED, reason)
    study.tell(trial, state=TrialState.PRUNED)
    log.info("trial %d pruned: %s: %s", trial.number, design_key(design), reason)
    return None


@contextlib.contextmanager
def heartbeat(study: optuna.Study, trial_id: int, interval_s: int) -> Iterator[None]:
    """Record the trial's heartbeat every ``interval_s`` while the block runs (RDB storage with
    heartbeats; other storages rely on the worker's process id: :func:`.study.fail_stale`)."""
    storage = study._storage
    if not hasattr(storage, "record_heartbeat") or storage.get_heartbeat_interval() is None:
        yield
        return
    stop = threading.Event()

    def beat() -> None:
        while True:
            storage.record_heartbeat(trial_id)
            if stop.wait(interval_s):
                return

    thread = threading.Thread(target=beat, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join(timeout=interval_s)


def tell_record(study: optuna.Study, trial: optuna.Trial, summary: dict, settings: st.Settings,
                reach_tol: float, run_dir: str) -> None:  # fmt: skip
    """Tell ``trial`` its objectives and constraints as its verified record ``summary`` says."""
    measures = {k: summary.get(k) for k in MEASURES if k in summary}
    trial.set_user_attr(st.RUN_DIR, run_dir)
    trial.set_user_attr(st.MEASURES, measures)
    values = objectives(summary, settings.compute)
    if values is None:
        trial.set_user_attr(st.FAILURE, f"run failed: {summary.get('reason', 'V* not finite')}")
        study.tell(trial, state=TrialState.FAIL)
        return
    for name, value in zip(
        CONSTRAINTS, constraints(summary, reach_tol, settings.obstacle_tol), strict=True
    ):
        trial.set_constraint(name, value)
    study.tell(trial, values=list(values))


class Runner:
    """Runs designs in this Hydra job (see the module docstring).

    Parameters
    ----------
    task_cfg, hydra_cfg : DictConfig
        The job's config and its Hydra node.
    sweep_dir : Path
        The sweep directory (absolute).
    run : callable
        :func:`mgmpc.pipeline.run`.
    overrides : list of str
        The sweep's own overrides (the command line's), applied before a design's.
    """

    def __init__(self, task_cfg: DictConfig, hydra_cfg: DictConfig, sweep_dir: Path,
                 run: Callable, overrides: list[str]) -> None:  # fmt: skip
        from hydra.core.global_hydra import GlobalHydra

        self.cfg = task_cfg
        self.master = copy.deepcopy(task_cfg)
        with open_dict(self.master):
            self.master.hydra = hydra_cfg
        self.loader = GlobalHydra.instance().config_loader()
        self.sweep_dir, self.run_fn, self.overrides = Path(sweep_dir), run, list(overrides)

    def config(self, extra: list[str]) -> DictConfig:
        full = self.loader.load_sweep_config(self.master, [*self.overrides, *extra])
        cfg = copy.deepcopy(full)
        with open_dict(cfg):
            del cfg["hydra"]
        return cfg

    def run(self, design: Design, extra: tuple[str, ...] = (), where: str = ""):
        """Run ``design`` (with ``extra`` overrides) into ``<sweep>/<where>/<design key>``
        (trials directly in the sweep directory, as a sweep's jobs).

        Returns
        -------
        run_dir : Path
        summary : dict or None
            The verified record's summary (``None`` if the run could not be made).
        error : str or None
            The one-line :class:`ConfigError` that stopped it (e.g. a backend refusing the
            problem), else ``None``.
        """
        from mgmpc.store.records import verify_record

        overrides = [*design_overrides(design), *extra]
        run_dir = self.sweep_dir / where / design_key(design)
        try:
            cfg = self.config(overrides)
            self.run_fn(cfg, run_dir, False, [*self.overrides, *overrides], self.sweep_dir)
        except ConfigError as exc:
            return run_dir, None, str(exc)
        summary, why = verify_record(run_dir)
        if summary is None:
            return run_dir, None, f"record not verified: {why}"
        return run_dir, summary, None

    def reach_tol(self) -> float:
        return float(self.master.scenario.reach_tol)


def run_trial(study: optuna.Study, trial: optuna.Trial, design: Design, runner: Runner,
              settings: st.Settings) -> None:  # fmt: skip
    """Run one asked trial and tell it; an interrupt ends it as interrupted (enqueued again)."""
    trial.set_user_attr(st.WORKER, st.worker_id())
    key = design_key(design)
    with heartbeat(study, trial._trial_id, settings.heartbeat_s):
        try:
            run_dir, summary, error = runner.run(design)
        except KeyboardInterrupt as exc:
            frozen = study._storage.get_trial(trial._trial_id)
            st.end_interrupted(study, frozen, "its run was interrupted")
            if str(exc):  # closed_loop.loop.Interrupted: name the run, not the task (as batch)
                where = runner.sweep_dir / key
                print(f"mgmpc: {where}: {exc}; its record is marked incomplete", file=sys.stderr)
            raise KeyboardInterrupt from None
        except BaseException as exc:  # a bug: the trial must not stay RUNNING
            trial.set_user_attr(st.FAILURE, f"error: {type(exc).__name__}: {exc}")
            study.tell(trial, state=TrialState.FAIL)
            raise
    rel = str(run_dir.relative_to(runner.sweep_dir))
    if summary is None:
        trial.set_user_attr(st.RUN_DIR, rel)
        trial.set_user_attr(st.FAILURE, error)
        study.tell(trial, state=TrialState.FAIL)
        log.info("trial %d failed: %s: %s", trial.number, key, error)
        return
    tell_record(study, trial, summary, settings, runner.reach_tol(), rel)
    frozen = study._storage.get_trial(trial._trial_id)
    log.info(
        "trial %d %s: %s V* %.1f, compute %.4g, %s", trial.number, frozen.state.name.lower(),
        key, summary["cost"], frozen.values[1] if frozen.values else float("nan"),
        "feasible" if st.feasible(frozen) else "infeasible",
    )  # fmt: skip


def _trial(study: optuna.Study, number: int) -> optuna.Trial:
    trial_id = study._storage.get_trial_id_from_study_id_trial_number(study._study_id, number)
    return optuna.trial.Trial(study, trial_id)


def run_global(study: optuna.Study, keys: list[str], runner: Runner) -> None:
    """Run each design of ``keys`` (designs of the front) with the certified global backend;
    note the run directory, or the backend's refusal, as the study attribute ``global:<key>``."""
    designs = {t.user_attrs.get(st.KEY_ATTR): t.user_attrs.get(st.DESIGN)
               for t in study.get_trials(deepcopy=False)}  # fmt: skip
    for key in keys:
        run_dir, summary, error = runner.run(
            design_from_config(designs[key]), ("solver=global",), GLOBAL_RUNS
        )
        note = {"run_dir": str(run_dir.relative_to(runner.sweep_dir))}
        if summary is None:
            note = {"refused": error}
            log.info("global optimum of %s: %s", key, error)
        else:
            log.info("global optimum of %s: V* %.1f, side %s", key, summary["cost"],
                     summary["side"])  # fmt: skip
        study.set_user_attr(st.GLOBAL + key, note)


def run_task(task_cfg: DictConfig, hydra_cfg: DictConfig, sweep_dir: Path, run: Callable) -> None:
    """The Hydra job ``hydra_cfg.job.num`` of a search: its task file's work (module docstring)."""
    spec = read_task(sweep_dir, int(hydra_cfg.job.num))
    settings = st.Settings.from_config(
        OmegaConf.to_container(hydra_cfg.sweeper, resolve=True), sweep_dir
    )
    runner = Runner(task_cfg, hydra_cfg, sweep_dir, run, spec.get("overrides", []))
    if spec["kind"] == "worker":
        work(runner, settings, int(spec.get("index", 0)))
        return
    study = st.open_study(settings)
    if spec["kind"] == "global":
        run_global(study, list(spec["designs"]), runner)
        return
    for number in spec["trials"]:
        trial = _trial(study, int(number))
        design = design_from_config(study._storage.get_trial(trial._trial_id).user_attrs[st.DESIGN])
        run_trial(study, trial, design, runner, settings)


def work(runner: Runner, settings: st.Settings, index: int) -> int:
    """A worker: ask the study for trials and run them until ``n_trials`` count; return how many
    this worker ran or pruned."""
    study = st.open_study(settings, worker=index)
    scenario = build_scenario(runner.cfg.scenario)  # the config was validated by the sweeper
    space = SearchSpace.from_config(settings.space, scenario)
    transcription = str(runner.master.controller.transcription)
    done = 0
    while True:
        st.fail_stale(study)
        trials = study.get_trials(deepcopy=False)
        running = sum(t.state == TrialState.RUNNING for t in trials)
        if st.counted(trials) + running >= settings.n_trials:
            return done
        asked = ask_design(study, space, scenario, settings, transcription)
        done += 1
        if asked is not None:
            run_trial(study, *asked, runner, settings)

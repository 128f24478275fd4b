"""Hydra callbacks registered in ``conf/config.yaml`` (the only ``_target_`` a config may name
besides the launchers: :data:`mgmpc.config.CALLBACK_NAMES`, checked by
:func:`mgmpc.config.check_targets`)."""

from __future__ import annotations

import json
import logging
import os
import threading
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf, open_dict, read_write

from mgmpc.config import SWEPT_ENV, count_jobs, register_resolvers, swept_from_env, swept_keys
from mgmpc.files import DirLock, os_error_line
from mgmpc.jobs.batch import TASKS
from mgmpc.jobs.interrupt import SWEEP_PID_ENV, token
from mgmpc.jobs.progress import SWEEP_BAR_ENV, bar, wanted

# Unpickling the callbacks is the first mgmpc import of a joblib/submitit worker (see
# register_resolvers): the controller configs' resolver and the launcher-name warning filter.
register_resolvers()
log = logging.getLogger("mgmpc")

# Sweeps that launched no job, read by mgmpc.__main__.cli after Hydra returns (Hydra turns an
# exception raised in a callback into a warning, so the exit status is decided there).
EMPTY_SWEEPS: list[str] = []
# Sweeps whose runs finished but whose aggregation failed, read there too (exit status 1).
FAILED_REPORTS: list[str] = []
# The sweep this process launches (dir, total), for mgmpc.__main__.cli's interrupt message.
SWEEP: dict[str, Any] = {}


class DirectoryLock(Callback):
    """Own the sweep directory for the whole sweep (and index its records for resuming), or
    the run directory of a single run, from before Hydra writes anything there.

    A second sweep or run into a directory in use is refused with one line
    (:class:`mgmpc.files.DirLock`, released by the kernel however this process ends), and so is
    a run into a directory that holds files mgmpc did not write
    (:func:`mgmpc.store.resume.check_run_dir`).
    Registered first, so that its ``on_multirun_end`` runs last. Exits the process
    (``SystemExit``): Hydra turns a callback's exception into a warning.
    """

    def __init__(self) -> None:
        self._lock: DirLock | None = None

    def __getstate__(self) -> dict:
        return {}  # the launchers serialise the callbacks: the lock stays in this process

    def __setstate__(self, state: dict) -> None:
        self.__init__()

    def _acquire(self, directory: str, what: str) -> Path:
        import sys

        from mgmpc.store.resume import check_run_dir

        path = Path(os.path.abspath(directory))
        try:
            if path.exists() and not path.is_dir():
                raise NotADirectoryError(20, "Not a directory", str(path))
            if what == "run":  # before the lock file or Hydra's files are written there
                check_run_dir(path)
            self._lock = DirLock(path, what).acquire()
        except OSError as exc:
            print(f"mgmpc: error: {os_error_line(exc)}", file=sys.stderr)
            raise SystemExit(2) from None
        return path

    def _release(self) -> None:
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        self._acquire(str(config.hydra.run.dir), "run")

    def on_run_end(self, config: DictConfig, **kwargs: Any) -> None:
        self._release()

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        import sys

        from mgmpc.store.resume import build_index

        sweep_dir = self._acquire(str(config.hydra.sweep.dir), "sweep")
        try:
            build_index(sweep_dir)
        except OSError as exc:
            print(f"mgmpc: error: {os_error_line(exc)}", file=sys.stderr)
            raise SystemExit(2) from None
        SWEEP.update(dir=sweep_dir, total=sweep_size(config))
        os.environ[SWEEP_PID_ENV] = token()  # inherited by the workers started later

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:

        os.environ.pop(SWEEP_PID_ENV, None)
        SWEEP.clear()
        self._release()


class SweepCheck(Callback):
    """Announce a multirun, check its first job's config before any job is launched, and note
    a multirun that launched no job (e.g. a glob that matches no config).

    Each job checks its values as it starts (:func:`mgmpc.pipeline.validate`), so a bad value
    that every job shares (one given on the command line) would be refused once by every job a
    parallel launcher had already started. The first job of the basic sweeper is composed and
    validated here as its run will be, so such a value ends the sweep with its one line before
    any job starts; a bad value of a swept key is refused by its own jobs. (Composing is about
    0.2 s a job, which the basic sweeper spends on every job already: once more for one job.)
    The batch sweeper checks the first run of each shape itself; a search asks its trials as
    it goes.
    """

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        import sys

        from mgmpc.config import ConfigError

        total = sweep_size(config)
        launcher = str(config.hydra.launcher._target_).rsplit(".", 1)[-1]
        jobs = config.hydra.launcher.get("n_jobs")
        log.info(
            "sweep of %s runs into %s (%s%s): checking the runs' configs, then launching",
            total if total is not None else "?",
            Path(config.hydra.sweep.dir),
            launcher,
            f", {jobs} jobs" if jobs is not None else "",
        )
        if config.hydra.sweeper.get("_target_") != BASIC_SWEEPER:
            return
        try:
            check_first_job(config)
        except ConfigError as exc:
            print(f"mgmpc: error: {exc}", file=sys.stderr)
            raise SystemExit(2) from None

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)

        if not any(sweep_dir.glob("*/.hydra")) and not any(sweep_dir.glob(f"{TASKS}/*/.hydra")):
            overrides = " ".join(config.hydra.overrides.task) or "(none)"
            EMPTY_SWEEPS.append(f"empty sweep: overrides {overrides} launched no run")


def _sweep_arguments(config: DictConfig) -> tuple[dict, list]:
    """The sweeper's ``params`` and the command line's overrides of a multirun, as plain data."""
    params = config.hydra.sweeper.get("params")
    params = {} if params is None else OmegaConf.to_container(params, resolve=False)
    return params, OmegaConf.to_container(config.hydra.overrides.task, resolve=False)


BASIC_SWEEPER = "hydra._internal.core_plugins.basic_sweeper.BasicSweeper"


def check_first_job(config: DictConfig) -> None:
    """Compose the first job of the basic sweeper's multirun ``config`` and validate it as its
    run will (:func:`mgmpc.config.check_controller_scenario`, :func:`mgmpc.pipeline.validate`).

    A sweep whose jobs do not compose is left to the sweeper, which refuses it with its line.

    Raises
    ------
    ConfigError
        The first bad value of the first job.
    """
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from mgmpc.config import check_controller_scenario
    from mgmpc.pipeline import validate  # CasADi: once Hydra has composed the sweep

    loader = GlobalHydra.instance().config_loader()
    params, task = _sweep_arguments(config)
    args = [f"{k}={v}" for k, v in params.items()] + [str(t) for t in task]
    try:
        overrides = OverridesParser.create(config_loader=loader).parse_overrides(args)
        first = BasicSweeper.split_arguments(overrides, None)[0][0]
        job = loader.load_sweep_config(master_config=config, sweep_overrides=list(first))
    except Exception:  # e.g. an empty glob, an unknown group: the sweeper's own line
        return
    check_controller_scenario(job.hydra.runtime.choices, loader)
    with read_write(job), open_dict(job):
        del job["hydra"]  # what the job's run gets (Hydra's run_job does the same)
    validate(job)


def sweep_size(config: DictConfig) -> int | None:
    """Number of jobs of the multirun described by ``config`` (basic sweeper), or ``None``
    (a search: its trials are asked as it goes)."""
    if "n_trials" in config.hydra.sweeper:
        return None
    return count_jobs(*_sweep_arguments(config))


class SweepProgress(Callback):
    """A progress bar with ETA over the runs of a sweep, and one result line per finished run.

    A thread of the launching process counts the complete ``summary.json`` files below the sweep
    directory, so it works for every launcher (jobs in this process, in joblib workers, or in
    submitit/SLURM jobs writing to a shared file system), and prints each new run's result line
    above the bar; the jobs keep their own console lines to warnings meanwhile
    (:data:`mgmpc.jobs.progress.SWEEP_BAR_ENV`). Quiet when stderr is no terminal or ``CI`` is set.

    Launchers serialise the callbacks to send them to their workers: only ``interval`` travels,
    never the thread, its stop event or the bar (:meth:`__getstate__`).
    """

    def __init__(self, interval: float = 1.0) -> None:
        self.interval = interval
        self._stop: threading.Event | None = None
        self._thread: threading.Thread | None = None

    def __getstate__(self) -> dict:
        return {"interval": self.interval}

    def __setstate__(self, state: dict) -> None:
        self.__init__(**state)

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        # the swept keys, for the jobs' run directories and result lines (inherited by the
        # workers launched after this; read by mgmpc.config.run_name and swept_from_env)
        os.environ[SWEPT_ENV] = json.dumps(swept_keys(*_sweep_arguments(config)))
        total = sweep_size(config)
        sweep_dir = Path(config.hydra.sweep.dir)
        if not total or not wanted():
            return
        label = config.hydra.runtime.choices.get("experiment") or "sweep"
        seen = set(_complete_summaries(sweep_dir))
        progress = bar(total, label, enabled=True, unit="run", initial=min(len(seen), total))
        if seen:
            progress.write(f"{len(seen)} complete records found in {sweep_dir}")
        stop = threading.Event()

        def poll() -> None:
            for path in sorted(set(_complete_summaries(sweep_dir)) - seen):
                seen.add(path)
                progress.write(_result_line(path))
                progress.update(1)

        def loop() -> None:
            while not stop.wait(self.interval):
                poll()
            poll()
            progress.close()

        os.environ[SWEEP_BAR_ENV] = "1"  # inherited by the workers launched after this
        self._stop, self._thread = stop, threading.Thread(target=loop, daemon=True)
        self._thread.start()

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:

        os.environ.pop(SWEEP_BAR_ENV, None)
        os.environ.pop(SWEPT_ENV, None)
        if self._thread is not None:
            self._stop.set()
            self._thread.join(timeout=5)
            self._thread = None


def _complete_summaries(sweep_dir: Path) -> list[Path]:
    """The ``summary.json`` files of the sweep's runs that are marked complete."""
    from mgmpc.store.records import SUMMARY, read_json

    out = []
    for path in sweep_dir.glob(f"*/{SUMMARY}"):
        try:
            if read_json(path).get("complete") is True:
                out.append(path)
        except ValueError:
            continue  # being replaced, or not ours: counted once it is whole
    return out


def _result_line(path: Path) -> str:
    from mgmpc.store.records import read_json, summary_line

    try:
        return summary_line(read_json(path), path.parent, swept_from_env())
    except (ValueError, KeyError, TypeError):  # not a summary mgmpc wrote
        return f"{path.parent}: finished"


class Aggregate(Callback):
    """After a sweep, aggregate it (``python -m mgmpc.report``) into ``out``.

    ``out`` defaults to ``<sweep dir>/report``. ``reference`` (``make sweep`` passes
    ``reports/<preset>``) is written instead only when the sweep is the whole preset, unchanged
    and with every run verified (:func:`mgmpc.report.__main__.reference_refusal`); otherwise the
    report goes to ``out`` and a line says why the reference was left alone. A failed
    aggregation leaves the runs as they are and is noted in :data:`FAILED_REPORTS` (the sweep
    then exits 1 with a line saying how to rerun the report); an unexpected error's traceback
    is logged first. Hydra would turn an exception raised here into a warning and exit 0.
    """

    def __init__(self, enabled: bool = True, out: str | None = None, reference: str | None = None):
        self.enabled = enabled
        self.out = out
        self.reference = reference

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        if not self.enabled:
            return
        sweep_dir = Path(config.hydra.sweep.dir)
        if not any(sweep_dir.glob("*/summary.json")):
            return  # nothing ran (SweepCheck reports it)
        from mgmpc.report.__main__ import report_sweep

        # the primary config's guess (Table I's main rows); composing conf/ again is not
        # possible inside a running Hydra app
        guess = str(config.guess.strategy)
        out = Path(self.out) if self.out else sweep_dir / "report"
        reference = Path(self.reference) if self.reference else None
        try:
            report_sweep(sweep_dir, out, guess=guess, reference=reference)
        except Exception as exc:
            from mgmpc.report.sweep.tables import ReportError

            if not isinstance(exc, ReportError | OSError):
                log.exception("aggregating %s failed", sweep_dir)
            why = os_error_line(exc) if isinstance(exc, OSError) else f"{exc}"
            again = f"python -m mgmpc.report {sweep_dir}" + (f" --out {out}" if self.out else "")
            FAILED_REPORTS.append(
                f"{sweep_dir}: the sweep's runs are kept, but its report failed "
                f"({type(exc).__name__}: {why}); rerun it with {again}"
            )

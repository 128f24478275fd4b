"""Hydra callbacks registered in ``conf/config.yaml``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from mgmpc.config import register_resolvers

# Unpickling the callbacks is the first mgmpc import of a joblib/submitit worker (see
# register_resolvers): the controller configs' resolver and the launcher-name warning filter.
register_resolvers()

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


def sweep_size(config: DictConfig) -> int | None:
    """Number of jobs of the multirun described by ``config`` (basic sweeper), or ``None``."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    params = config.hydra.sweeper.get("params") or {}
    args = [f"{k}={v}" for k, v in params.items()] + list(config.hydra.overrides.task)
    try:
        overrides = OverridesParser.create().parse_overrides(args)
        return len(BasicSweeper.split_arguments(overrides, None)[0])
    except Exception:  # glob() needs the config loader, another sweeper other grammar: no bar
        return None


class SweepProgress(Callback):
    """A progress bar with ETA over the jobs of a sweep (:mod:`mgmpc.progress`).

    A thread of the launching process counts the ``summary.json`` files below the sweep
    directory, so it works for every launcher (jobs in this process, in joblib workers, or in
    submitit/SLURM jobs writing to a shared file system). Quiet when stderr is no terminal or
    ``CI`` is set.
    """

    def __init__(self, interval: float = 1.0) -> None:
        self.interval = interval
        self._stop = None
        self._thread = None

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        import threading

        from mgmpc.progress import Progress, wanted
        from mgmpc.records import SUMMARY

        total = sweep_size(config)
        if not total or not wanted():
            return
        sweep_dir = Path(config.hydra.sweep.dir)
        label = config.hydra.runtime.choices.get("experiment") or "sweep"
        bar = Progress(total, label, min_interval=0.0)

        def count() -> int:
            return min(sum(1 for _ in sweep_dir.glob(f"*/{SUMMARY}")), total)

        bar.start_done = bar.done = count()  # a resumed sweep starts with its complete runs
        stop = threading.Event()

        def loop() -> None:
            while not stop.wait(self.interval):
                bar.update(count())
            bar.update(count())
            bar.close()

        self._stop, self._thread = stop, threading.Thread(target=loop, daemon=True)
        self._thread.start()

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join(timeout=5)
            self._thread = None


class Aggregate(Callback):
    """After a sweep, aggregate it (``python -m mgmpc.report``) into ``out``.

    ``out`` defaults to ``<sweep dir>/report``. Hydra turns an exception raised here into a
    warning, so a failed aggregation never fails the sweep; rerun the report by hand.
    """

    def __init__(self, enabled: bool = True, out: str | None = None) -> None:
        self.enabled = enabled
        self.out = out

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
        report_sweep(sweep_dir, Path(self.out) if self.out else sweep_dir / "report", guess=guess)

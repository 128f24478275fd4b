"""``python -m mgmpc``: one closed loop per (multi)run job, recorded in Hydra's output directory."""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path

import hydra
import yaml
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from mgmpc import search
from mgmpc.callbacks import EMPTY_SWEEPS, FAILED_REPORTS, SWEEP
from mgmpc.config import (
    ConfigError,
    check_controller_scenario,
    check_targets,
    composition_error_line,
    override_error,
    register_configs,
    swept_from_env,
)
from mgmpc.files import os_error_line, yaml_error_line
from mgmpc.jobs import batch, interrupt
from mgmpc.jobs.progress import quiet_console_in_sweep_job
from mgmpc.jobs.slurm import IncompleteSweep, task_signals

log = logging.getLogger("mgmpc")
register_configs()
# Whether the user asked for Hydra's own error reporting (HYDRA_FULL_ERROR=1, which cli() sets for
# itself either way)
FULL_ERROR = "MGMPC_FULL_ERROR"


def _sweep_dir(hc, run_dir: Path) -> Path:
    """The absolute sweep directory of a multirun job; its run directory must lie inside."""
    sweep_dir = Path(os.path.abspath(str(hc.sweep.dir)))
    if run_dir == sweep_dir or not run_dir.is_relative_to(sweep_dir):
        raise ConfigError(
            f"hydra.sweep.subdir: '{hc.sweep.subdir}' must name a directory inside "
            f"hydra.sweep.dir ({sweep_dir}), got {run_dir}"
        )
    return sweep_dir


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    # the pipeline's modules (CasADi, SciPy: seconds of imports) after Hydra has composed, so
    # that a bad override or config group is refused in a fraction of that
    from mgmpc.pipeline import run

    hc = HydraConfig.get()
    run_dir = Path(hc.runtime.output_dir)
    quiet_console_in_sweep_job()
    multirun = hc.mode == RunMode.MULTIRUN
    if multirun:
        interrupt.guard_worker()
    try:
        from hydra.core.global_hydra import GlobalHydra

        check_controller_scenario(hc.runtime.choices, GlobalHydra.instance().config_loader())
        sweep_dir = _sweep_dir(hc, run_dir) if multirun else None
        # the bar of a single run only: a sweep has its own (mgmpc.callbacks.SweepProgress)
        with task_signals():  # in a SLURM/submitit task: its time limit ends the run like Ctrl-C
            if multirun and hc.sweeper.get("_target_") == batch.SWEEPER_TARGET:
                batch.run_task(cfg, hc, sweep_dir, run)  # many closed loops, each its own record
                return
            if multirun and hc.sweeper.get("_target_") == search.SWEEPER_TARGET:
                from mgmpc.search.trials import run_task  # Optuna: imported by searches only

                run_task(cfg, hc, sweep_dir, run)  # trials of a horizon search, each a record
                return
            # the overrides as given: ${...} in one is text, never resolved here
            overrides = [str(o) for o in OmegaConf.to_container(hc.overrides.task)]
            s = run(cfg, run_dir, not multirun, overrides, sweep_dir)
    except Exception as exc:
        # Exit here rather than in cli(): Hydra would first print its "Error executing job" line.
        line = None if os.environ.get(FULL_ERROR) == "1" else _error_line(exc)
        if line is None:
            raise
        if interrupt.requested():  # what failed was stopped by Ctrl-C (or SIGTERM)
            _interrupted(KeyboardInterrupt(), run_dir)
        print(f"mgmpc: error: {line}", file=sys.stderr)
        raise SystemExit(2) from None
    except KeyboardInterrupt as exc:
        _interrupted(exc, run_dir)
    from mgmpc.store.records import summary_line

    log.info("%s", summary_line(s, run_dir, swept_from_env() if multirun else ()))
    if s.get("status") == "failed" and not multirun:  # a sweep goes on; its report counts it
        print(f"mgmpc: error: {run_dir}: the run failed ({s.get('reason')}), recorded with "
              "status: failed", file=sys.stderr)  # fmt: skip
        raise SystemExit(1)


def _interrupted(exc: KeyboardInterrupt, run_dir: Path) -> None:
    """A job stopped by Ctrl-C or SIGTERM: raised on to cli() in the sweep's own process; a
    worker says which run it recorded as incomplete and ends, taking no further job."""
    if not interrupt.in_worker():
        raise exc from None
    if str(exc):  # mgmpc.closed_loop.loop.Interrupted: "interrupted after k steps"
        print(f"mgmpc: {run_dir}: {exc}; its record is marked incomplete", file=sys.stderr)
    interrupt.exit_now(130)


def _guard_instantiation() -> None:
    """Check every ``_target_`` of the composed config before Hydra instantiates any.

    Hydra builds its callbacks (``hydra.callbacks``) right after composing, before the launcher
    and any job; :func:`mgmpc.config.check_targets` runs first (hydra-core is pinned to 1.3.8,
    whose ``Hydra.run``/``multirun`` create ``Callbacks(cfg)`` from this module attribute).
    """
    import hydra._internal.hydra as internal

    base = internal.Callbacks
    if getattr(base, "mgmpc_checked", False):
        return

    class CheckedCallbacks(base):
        mgmpc_checked = True

        def __init__(self, config: DictConfig | None = None) -> None:
            if config is not None:
                check_targets(config)
            super().__init__(config)

    internal.Callbacks = CheckedCallbacks


def _interrupted_line(exc: BaseException) -> str:
    """What an interrupt kept: the run's steps, or the sweep's complete records."""
    if not SWEEP.get("dir"):
        if not str(exc):  # before a closed loop began (or a sweep its first job): no record
            return "mgmpc: interrupted before the closed loop began; nothing was recorded"
        return f"mgmpc: {exc}; the run's record is marked incomplete"
    here = f" (the run in this process {exc})" if str(exc) else ""
    return f"mgmpc: sweep interrupted{here}: {_kept_line()}"


def _kept_line() -> str:
    from mgmpc.store.resume import kept

    (done, stopped), total = kept(SWEEP["dir"]), SWEEP.get("total")
    of = f" of {total}" if total else ""
    return (
        f"{done}{of} runs complete and kept in {SWEEP['dir']}, {stopped} stopped mid-run and "
        "recorded as incomplete; the same command with hydra.sweep.dir="
        f"{SWEEP['dir']} runs only what is missing"
    )


def _cause(exc: BaseException, kind: type) -> BaseException | None:
    while exc is not None:
        if isinstance(exc, kind):
            return exc
        exc = exc.__cause__ or exc.__context__
    return None


def cli() -> None:
    """``python -m mgmpc``: Hydra's app, every failure a one-line error and exit status 2.

    Set ``HYDRA_FULL_ERROR=1`` for Hydra's own reporting with a traceback.
    """
    full_error = os.environ.get("HYDRA_FULL_ERROR") == "1"
    os.environ[FULL_ERROR] = "1" if full_error else "0"  # for the jobs (main), also in workers
    os.environ["HYDRA_FULL_ERROR"] = "1"  # Hydra raises instead of printing; formatted below
    # loky's semaphores are released by the workers we end on an interrupt, after the stdlib's
    # resource tracker has counted them: its "leaked semaphore" warning is noise then
    os.environ.setdefault("PYTHONWARNINGS", "ignore:resource_tracker:UserWarning")
    interrupt.install()
    _guard_instantiation()
    try:
        main()
        if EMPTY_SWEEPS:
            raise HydraException(EMPTY_SWEEPS[0])
        if FAILED_REPORTS:
            print(f"mgmpc: error: {FAILED_REPORTS[0]}", file=sys.stderr)
            raise SystemExit(1)
    except KeyboardInterrupt as exc:
        print(_interrupted_line(exc), file=sys.stderr)
        raise SystemExit(130) from None
    except IncompleteSweep as exc:  # tasks of a SLURM array cancelled, killed or out of time
        print(f"mgmpc: {exc}", file=sys.stderr)
        raise SystemExit(1) from None
    except Exception as exc:
        if full_error:
            raise
        if interrupt.requested():  # what failed was cut short by Ctrl-C (or SIGTERM): e.g.
            # OmegaConf interrupted while composing the sweep's next job fails on its own state
            print(_interrupted_line(KeyboardInterrupt()), file=sys.stderr)
            raise SystemExit(130) from None
        line = _error_line(exc)
        if line is None:
            raise
        print(f"mgmpc: error: {line}", file=sys.stderr)
        raise SystemExit(2) from None


def _error_line(exc: Exception) -> str | None:
    """One line for an expected failure, ``None`` for a bug (whose traceback is shown)."""
    if isinstance(exc, ConfigError):
        return str(exc)
    if isinstance(exc, ValueError) and str(exc).startswith("Only one of --run, --multirun"):
        return (
            "--cfg (and --info) print the config of one run and cannot be combined with "
            "-m/--multirun: give every key one value"
        )
    if isinstance(exc, HydraException | OmegaConfBaseException):
        multirun = any(a in ("-m", "--multirun") or a.startswith("experiment=") for a in sys.argv)
        overriding = override_error(exc, multirun)
        if overriding is not None:
            return overriding
    composing = composition_error_line(exc)  # (some of Hydra's are IOErrors too)
    if composing is not None:
        return composing
    yaml_exc = _cause(exc, yaml.YAMLError)
    if yaml_exc is not None:
        return yaml_error_line(yaml_exc)
    os_exc = _cause(exc, OSError)
    if os_exc is not None:  # also Hydra's logging set-up failing on an unwritable directory
        return os_error_line(os_exc)
    if type(exc).__name__ in ("TerminatedWorkerError", "BrokenProcessPool"):
        kept_runs = f": {_kept_line()}" if SWEEP else ""
        return f"a worker process of the sweep was interrupted or killed{kept_runs}"
    return None


if __name__ == "__main__":
    cli()

"""``python -m mgmpc``: one closed loop per (multi)run job, recorded in Hydra's output directory."""

from __future__ import annotations

import logging
import math
import os
import re
import sys
import time
from pathlib import Path

import hydra
import yaml
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from mgmpc import batch, interrupt, search
from mgmpc.callbacks import EMPTY_SWEEPS, FAILED_REPORTS, SWEEP
from mgmpc.config import (
    ConfigError,
    check_targets,
    config_hash,
    ocp_key,
    register_configs,
    validate,
)
from mgmpc.files import DirLock, os_error_line, yaml_error_line
from mgmpc.progress import bar, quiet_console_in_sweep_job
from mgmpc.slurm import IncompleteSweep, task_signals

# The modules of a run (CasADi, pandas, Rerun: two seconds of imports) are imported by the
# functions that run it, so that a bad input is refused in a fraction of that.

log = logging.getLogger("mgmpc")
register_configs()
SAFE_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def run(
    cfg: DictConfig,
    run_dir: Path,
    progress: bool = False,
    overrides: list[str] | None = None,
    sweep_dir: Path | None = None,
) -> dict:
    """Validate ``cfg``, run its closed loop, write the record to ``run_dir``; return the summary.

    ``run_dir`` is locked for the whole call (:class:`mgmpc.files.DirLock`): another process
    using it is refused, a job of the same sweep ``sweep_dir`` waits its turn. A verified record
    of the same config hash and code version is returned as it is (``skipped: true``), also
    when found elsewhere in ``sweep_dir`` (:mod:`mgmpc.resume`). With
    ``scenario.perturbation.enabled``, a draw that fails validation is recorded as
    ``status: rejected`` with its reason instead of raising; a closed loop whose cost is not
    finite as ``status: failed``. ``progress`` draws a bar over the closed-loop steps.

    Raises
    ------
    ConfigError
        Before any work, if a value is invalid.
    OSError
        The run directory cannot be locked or written (e.g. in use, read-only, disk full); a
        record is never left looking complete.
    Interrupted
        On SIGINT/SIGTERM, after writing the steps so far with ``summary.json`` marked incomplete.
    """
    scenario = validate(cfg)
    from mgmpc.resume import code_version, completed

    resolved = OmegaConf.to_container(cfg, resolve=True)  # once: hash, config.yaml, Rerun
    identity = {
        "controller": cfg.controller.name,
        "guess": cfg.guess.strategy,
        "config_hash": config_hash(resolved),
        "code_version": code_version(),
        "overrides": list(overrides or []),
    }
    with DirLock(run_dir, "run", wait=sweep_dir is not None):
        done = completed(run_dir, identity["config_hash"], identity["code_version"], sweep_dir)
        if done is not None:
            return {**done, "skipped": True}
        if interrupt.requested():  # a worker interrupted in an earlier job takes no new one
            raise KeyboardInterrupt
        with interrupt.running():
            return _run_locked(cfg, resolved, scenario, run_dir, progress, identity)


def _run_locked(
    cfg: DictConfig, resolved: dict, scenario, run_dir: Path, progress: bool, identity: dict
) -> dict:
    import pandas as pd

    from mgmpc import ground_truth
    from mgmpc.certificate import certify_closed_loop
    from mgmpc.horizon import build_horizon
    from mgmpc.loop import Interrupted, run_closed_loop
    from mgmpc.ocp import build_ocp, shared_ocp
    from mgmpc.perturb import perturb
    from mgmpc.records import RRD, predictions_frame, provenance, steps_frame, summarize, write_run
    from mgmpc.rerun_log import RunLog

    # libyaml's emitter (as yaml.safe_dump's, byte for byte) when PyYAML has it: ~10x faster
    config_text = yaml.dump(resolved, Dumper=SAFE_DUMPER, sort_keys=False)
    cfg, drawn = perturb(cfg)
    if drawn is not None:
        identity["perturbation"] = drawn
        try:
            scenario = validate(cfg)
        except ConfigError as exc:  # e.g. the target drawn inside an obstacle: counted, not run
            rejected = {**identity, "status": "rejected", "reason": str(exc), "n_steps": 0}
            write_run(run_dir, {**rejected, "provenance": provenance()}, config_text)
            return rejected
    data = resolved if drawn is None else OmegaConf.to_container(cfg, resolve=True)
    wall0 = time.perf_counter()
    horizon = build_horizon(cfg.controller, scenario)
    ocp = shared_ocp(ocp_key(data), horizon, scenario, lambda: build_ocp(
        horizon, scenario, cfg.solver, cfg.controller.scenario_parameters,
        cfg.controller.transcription,
    ))  # fmt: skip
    build_s = time.perf_counter() - wall0
    rlog = RunLog(  # no-op if disabled; a Monte-Carlo draw's own config in its properties
        cfg, scenario, horizon, run_dir, cfg.closed_loop.dt, identity["config_hash"], data
    )
    steps_bar = bar(
        cfg.closed_loop.steps, cfg.controller.name, enabled=None if progress else False, unit="step"
    )

    def on_step(rec):
        rlog.on_step(rec)
        steps_bar.update()

    try:
        cl = run_closed_loop(
            ocp,
            scenario,
            steps=cfg.closed_loop.steps,
            dt=cfg.closed_loop.dt,
            guess=cfg.guess.strategy,
            fallback=cfg.closed_loop.fallback,
            guess_speed=cfg.guess.speed,
            first_guess=cfg.guess.first,
            hold_mode=cfg.guess.hold,
            jitter=cfg.guess.jitter,
            jitter_seed=cfg.guess.jitter_seed,
            on_step=on_step,
        )
    except Interrupted as exc:
        steps_bar.close()
        rlog.discard()
        certify_closed_loop(ocp, exc.partial, cfg.closed_loop.dt, cfg.closed_loop.certificate_tol)
        steps = steps_frame(exc.partial, scenario) if exc.partial.records else None
        info = {**identity, "status": "interrupted", "n_steps": len(exc.partial.records)}
        write_run(run_dir, {**info, "provenance": provenance()}, config_text, steps, complete=False)
        raise
    steps_bar.close()
    certify_closed_loop(ocp, cl, cfg.closed_loop.dt, cfg.closed_loop.certificate_tol)
    steps = steps_frame(cl, scenario)
    analysis = {}
    if cfg.analysis.global_reference:
        t0 = time.perf_counter()
        gt, analysis = ground_truth.analyse(
            ocp, horizon, scenario, cl, cfg.analysis.solver, cfg.closed_loop.dt,
            fallback=cfg.closed_loop.fallback,
        )  # fmt: skip
        steps = pd.concat([steps, gt], axis=1)
        analysis["analysis_s"] = time.perf_counter() - t0
    written = rlog.finish()  # run.rrd before summary.json, which marks the record complete
    figures = summarize(cl, scenario, horizon, cfg.closed_loop.dt)
    bad = [k for k in ("cost", "cost_alt") if not math.isfinite(figures[k])]
    verdict = {"status": "ok"}
    if bad:  # a record of a meaningless result, named as such, instead of non-strict JSON
        verdict = {
            "status": "failed",
            "reason": f"closed-loop {' and '.join(bad)} not finite ({figures[bad[0]]})",
        }
    summary = {
        **identity,
        **verdict,
        "label": cfg.controller.label,
        "scenario": cfg.scenario.name,
        "solver": cfg.solver.name,
        "transcription": cfg.controller.transcription,
        "n_vars": ocp.n_vars,
        "n_constraints": ocp.n_constraints,
        "plant_dt": cfg.closed_loop.dt,
        **figures,
        **analysis,
        "build_s": build_s,
        "wall_s": time.perf_counter() - wall0,
        "provenance": provenance(),
    }
    return write_run(
        run_dir,
        summary,
        config_text,
        steps,
        predictions_frame(cl, horizon),
        extra={RRD: rlog.sha256} if written else None,
    )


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
    hc = HydraConfig.get()
    run_dir = Path(hc.runtime.output_dir)
    quiet_console_in_sweep_job()
    multirun = hc.mode == RunMode.MULTIRUN
    if multirun:
        interrupt.guard_worker()
    try:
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
            s = run(cfg, run_dir, not multirun, list(hc.overrides.task), sweep_dir)
    except (ConfigError, OSError) as exc:
        # Exit here rather than in cli(): Hydra would first print its "Error executing job" line.
        line = str(exc) if isinstance(exc, ConfigError) else os_error_line(exc)
        print(f"mgmpc: error: {line}", file=sys.stderr)
        raise SystemExit(2) from None
    except KeyboardInterrupt as exc:
        if not interrupt.in_worker():
            raise
        if str(exc):  # mgmpc.loop.Interrupted: "interrupted after k steps"
            print(f"mgmpc: {run_dir}: {exc}; its record is marked incomplete", file=sys.stderr)
        interrupt.exit_now(130)  # a worker: take no further job
    from mgmpc.records import summary_line

    log.info("%s", summary_line(s, run_dir))


def one_line(exc: BaseException) -> str:
    """Hydra's/OmegaConf's multi-line error text as one line: message, key, available options."""
    parts = [str(exc)]
    if exc.__cause__ is not None and str(exc.__cause__) not in parts[0]:
        parts.append(str(exc.__cause__))
    kept_lines, options = [], []
    for line in "\n".join(parts).splitlines():
        text = line.strip()
        if not text or text.startswith(("reference_type=", "object_type=", "provider=")):
            continue
        if text.startswith("Config search path"):
            continue
        if line.startswith("\t") and kept_lines and kept_lines[-1].startswith("Available options"):
            options.append(text)
            continue
        if options:
            kept_lines[-1] += " " + ", ".join(options)
            options = []
        kept_lines.append(re.sub(r"^full_key: (.*)$", r"(key: \1)", text))
    if options:
        kept_lines[-1] += " " + ", ".join(options)
    return " ".join(kept_lines)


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
        what = str(exc) or "interrupted before the first step"
        return f"mgmpc: {what}; the run's record is marked incomplete"
    here = f" (the run in this process {exc})" if str(exc) else ""
    return f"mgmpc: sweep interrupted{here}: {_kept_line()}"


def _kept_line() -> str:
    from mgmpc.resume import kept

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
        line = _error_line(exc)
        if line is None:
            raise
        print(f"mgmpc: error: {line}", file=sys.stderr)
        raise SystemExit(2) from None


def _error_line(exc: Exception) -> str | None:
    """One line for an expected failure, ``None`` for a bug (whose traceback is shown)."""
    if isinstance(exc, ConfigError):
        return str(exc)
    if isinstance(exc, HydraException | OmegaConfBaseException):  # (some are IOErrors too)
        return one_line(exc)
    yaml_exc = _cause(exc, yaml.YAMLError)
    if yaml_exc is not None:
        return yaml_error_line(yaml_exc)
    os_exc = _cause(exc, OSError)
    if os_exc is not None:  # also Hydra's logging set-up failing on an unwritable directory
        return os_error_line(os_exc)
    if isinstance(exc, ValueError) and str(exc).startswith("Only one of --run, --multirun"):
        return (
            "--cfg (and --info) print the config of one run and cannot be combined with "
            "-m/--multirun: give every key one value"
        )
    if type(exc).__name__ in ("TerminatedWorkerError", "BrokenProcessPool"):
        kept_runs = f": {_kept_line()}" if SWEEP else ""
        return f"a worker process of the sweep was interrupted or killed{kept_runs}"
    return None


if __name__ == "__main__":
    cli()

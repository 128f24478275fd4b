"""``python -m mgmpc``: one closed loop per (multi)run job, recorded in Hydra's output directory."""

from __future__ import annotations

import logging
import os
import re
import signal
import sys
import time
from pathlib import Path

import hydra
import pandas as pd
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from hydra.types import RunMode
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from mgmpc import ground_truth
from mgmpc.callbacks import EMPTY_SWEEPS
from mgmpc.certificate import certify_closed_loop
from mgmpc.config import ConfigError, config_hash, register_configs, validate
from mgmpc.horizon import build_horizon
from mgmpc.loop import STOP, Interrupted, run_closed_loop
from mgmpc.ocp import build_ocp
from mgmpc.perturb import perturb
from mgmpc.progress import bar, quiet_console_in_sweep_job
from mgmpc.records import SUMMARY as SUMMARY_FILE
from mgmpc.records import (
    predictions_frame,
    provenance,
    steps_frame,
    summarize,
    summary_line,
    write_incomplete,
    write_json,
    write_run,
)
from mgmpc.rerun_log import RunLog
from mgmpc.resume import code_version, completed
from mgmpc.scenario import build_scenario

log = logging.getLogger("mgmpc")
register_configs()


def run(cfg: DictConfig, run_dir: Path, progress: bool = False) -> dict:
    """Validate ``cfg``, run its closed loop, write the record to ``run_dir``; return the summary.

    A complete record of the same config hash and code version already in ``run_dir`` is
    returned as it is (``skipped: true``), anything else there is removed first
    (:mod:`mgmpc.resume`). With ``scenario.perturbation.enabled``, a draw that fails validation
    is recorded as ``status: rejected`` with its reason instead of raising. ``progress`` draws a
    bar over the closed-loop steps (:mod:`mgmpc.progress`).

    Raises
    ------
    ConfigError
        Before any work, if a value is invalid.
    Interrupted
        On SIGINT/SIGTERM, after writing the steps so far with ``summary.json`` marked incomplete.
    """
    validate(cfg)
    identity = {
        "controller": cfg.controller.name,
        "guess": cfg.guess.strategy,
        "config_hash": config_hash(cfg),
        "code_version": code_version(),
    }
    done = completed(run_dir, identity["config_hash"], identity["code_version"])
    if done is not None:
        return {**done, "skipped": True}
    cfg, drawn = perturb(cfg)
    if drawn is not None:
        identity["perturbation"] = drawn
        try:
            validate(cfg)
        except ConfigError as exc:  # e.g. the target drawn inside an obstacle: counted, not run
            rejected = {**identity, "status": "rejected", "reason": str(exc), "n_steps": 0}
            write_json(
                run_dir / SUMMARY_FILE, {**rejected, "provenance": provenance(), "complete": True}
            )
            return rejected
    wall0 = time.perf_counter()
    scenario = build_scenario(cfg.scenario)
    horizon = build_horizon(cfg.controller, scenario)
    ocp = build_ocp(horizon, scenario, cfg.solver, cfg.controller.transcription)
    build_s = time.perf_counter() - wall0
    rlog = RunLog(cfg, scenario, horizon, run_dir, cfg.closed_loop.dt)  # no-op if disabled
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
        certify_closed_loop(ocp, exc.partial, cfg.closed_loop.dt, cfg.closed_loop.certificate_tol)
        steps = steps_frame(exc.partial, scenario) if exc.partial.records else None
        info = {**identity, "status": "interrupted", "n_steps": len(exc.partial.records)}
        write_incomplete(run_dir, steps, {**info, "provenance": provenance()})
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
    rlog.finish()  # run.rrd before summary.json, which marks the record complete
    summary = {
        **identity,
        "label": cfg.controller.label,
        "scenario": cfg.scenario.name,
        "solver": cfg.solver.name,
        "transcription": cfg.controller.transcription,
        "n_vars": ocp.n_vars,
        "n_constraints": ocp.n_constraints,
        "plant_dt": cfg.closed_loop.dt,
        **summarize(cl, scenario, horizon, cfg.closed_loop.dt),
        **analysis,
        "build_s": build_s,
        "wall_s": time.perf_counter() - wall0,
        "provenance": provenance(),
    }
    write_run(run_dir, steps, predictions_frame(cl, horizon), summary)
    return summary


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    hc = HydraConfig.get()
    run_dir = Path(hc.runtime.output_dir)
    quiet_console_in_sweep_job()
    try:
        # the bar of a single run only: a sweep has its own (mgmpc.callbacks.SweepProgress)
        s = run(cfg, run_dir, progress=hc.mode == RunMode.RUN)
    except ConfigError as exc:
        # Exit here rather than in cli(): Hydra would first print its "Error executing job" line.
        print(f"mgmpc: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    log.info("%s", summary_line(s, run_dir))


def one_line(exc: BaseException) -> str:
    """Hydra's/OmegaConf's multi-line error text as one line: message, key, available options."""
    parts = [str(exc)]
    if exc.__cause__ is not None and str(exc.__cause__) not in parts[0]:
        parts.append(str(exc.__cause__))
    kept, options = [], []
    for line in "\n".join(parts).splitlines():
        text = line.strip()
        if not text or text.startswith(("reference_type=", "object_type=", "provider=")):
            continue
        if text.startswith("Config search path"):
            continue
        if line.startswith("\t") and kept and kept[-1].startswith("Available options"):
            options.append(text)
            continue
        if options:
            kept[-1] += " " + ", ".join(options)
            options = []
        kept.append(re.sub(r"^full_key: (.*)$", r"(key: \1)", text))
    if options:
        kept[-1] += " " + ", ".join(options)
    return " ".join(kept)


def _interrupt(signum, frame):
    """SIGINT, and SIGTERM (e.g. a cluster's time limit), end a run like Ctrl-C."""
    STOP.set()
    raise KeyboardInterrupt


def cli() -> None:
    """``python -m mgmpc``: Hydra's app, every failure a one-line error and exit status 2.

    Set ``HYDRA_FULL_ERROR=1`` for Hydra's own reporting with a traceback.
    """
    full_error = os.environ.get("HYDRA_FULL_ERROR") == "1"
    os.environ["HYDRA_FULL_ERROR"] = "1"  # Hydra raises instead of printing; formatted below
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        main()
        if EMPTY_SWEEPS:
            raise HydraException(EMPTY_SWEEPS[0])
    except KeyboardInterrupt as exc:
        what = str(exc) or "interrupted before the first step"
        print(f"mgmpc: {what}; the run's record is marked incomplete", file=sys.stderr)
        raise SystemExit(130) from None
    except (HydraException, OmegaConfBaseException) as exc:
        if full_error:
            raise
        print(f"mgmpc: error: {one_line(exc)}", file=sys.stderr)
        raise SystemExit(2) from None


if __name__ == "__main__":
    cli()

"""The pipeline of one run, written once: validate -> perturb -> horizon -> OCP -> closed loop ->
certificate -> ground truth -> record.

:func:`run` is what every entry point calls: ``python -m mgmpc`` for a run or a job of a sweep
(:mod:`mgmpc.__main__`), a batch task's runs (:mod:`mgmpc.jobs.batch`), SLURM tasks, and the
Python API (:func:`mgmpc.api.run`). :func:`validate` is its first step, also called alone by
whoever needs a config checked before anything is built.
"""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path

import numpy as np
import yaml
from omegaconf import DictConfig, OmegaConf

from mgmpc.checks import check_settings, validate_perturbation
from mgmpc.config import (
    ConfigError,
    check_keys,
    check_resolvable,
    check_targets,
    config_hash,
    ocp_key,
)
from mgmpc.files import DirLock
from mgmpc.jobs import interrupt
from mgmpc.jobs.progress import bar
from mgmpc.mpc.horizon import build_horizon, validate_controller, variable_count
from mgmpc.problem.perturb import perturb
from mgmpc.problem.scenario import Scenario, build_scenario
from mgmpc.solvers import check_options, check_size, check_transcription

# The modules that run a closed loop and record it (the OCP, pandas, Rerun: about two seconds of
# imports) are imported by the function that runs it, so that a bad input is refused in a
# fraction of that.

log = logging.getLogger("mgmpc")
SAFE_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def validate(cfg: DictConfig) -> Scenario:
    """Check every value of ``cfg`` that a type alone cannot; raise on the first bad one.

    Every value given and every interpolation resolvable, the schema (unknown keys, what may be
    instantiated, the perturbation's ranges), the scenario (its models and
    projections check themselves as they are built), the horizon against the scenario, then the
    backend, the guess and the closed loop (:func:`mgmpc.checks.check_settings`), the backend's
    options against its schema (:func:`mgmpc.solvers.check_options`), the OCP's size against
    what the backend takes (:func:`mgmpc.solvers.check_size`), and whether the backend takes the
    transcription.

    Parameters
    ----------
    cfg : DictConfig
        The composed configuration (schema :class:`mgmpc.config.Config`).

    Returns
    -------
    Scenario
        The scenario of ``cfg``, built to check it.

    Raises
    ------
    ConfigError
        One line naming the offending key and what was expected.
    """
    check_resolvable(cfg)
    check_keys(cfg)
    check_targets(cfg)
    validate_perturbation(cfg.scenario.perturbation)
    scenario = build_scenario(cfg.scenario)
    validate_controller(cfg.controller, scenario)
    check_settings(cfg)
    check_options(cfg.solver.name, cfg.solver.options)
    n_vars = variable_count(cfg.controller, scenario)
    check_size(cfg.solver.name, n_vars)
    if cfg.analysis.global_reference:
        check_options(cfg.analysis.solver.name, cfg.analysis.solver.options,
                      "analysis.solver.options")  # fmt: skip
        check_size(cfg.analysis.solver.name, n_vars)
    check_transcription(cfg.solver.name, cfg.solver.options, cfg.controller.transcription)
    return scenario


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
    when found elsewhere in ``sweep_dir`` (:mod:`mgmpc.store.resume`). With
    ``scenario.perturbation.enabled``, a draw that fails validation is recorded as
    ``status: rejected`` with its reason instead of raising; a closed loop whose every solve
    failed, or whose cost is not finite, as ``status: failed`` with its reason
    (:func:`_verdict`). ``progress`` draws a bar over the closed-loop steps.

    Raises
    ------
    ConfigError
        Before any work, if a value is invalid.
    OSError
        The run directory cannot be locked or written (e.g. in use, read-only, disk full); a
        record is never left looking complete.
    Interrupted
        On SIGINT/SIGTERM, after writing the steps so far with ``summary.json`` marked incomplete.
    ConfigError
        Also if the closed loop overflows (NumPy's overflow is an error here, not a warning);
        nothing is recorded then.
    """
    scenario = validate(cfg)
    from mgmpc.store.resume import code_version, completed  # pandas, pyarrow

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
            try:
                with np.errstate(over="raise"):  # an overflow is an error, never a warning
                    return _run_locked(cfg, resolved, scenario, run_dir, progress, identity)
            except FloatingPointError as exc:  # in range, so far never seen: a guard
                raise ConfigError(
                    f"the closed loop overflowed ({exc}); no record was written: a value of the "
                    "config is too large for double precision"
                ) from None


def _verdict(figures: dict, cl) -> dict:
    """``status: ok``, or ``failed`` with its reason: a closed loop whose every solve failed
    (the plant only ever got fallback inputs: no MPC ran), or whose cost is not finite (a
    meaningless result, named as such instead of written as non-strict JSON)."""
    bad = [k for k in ("cost", "cost_alt") if not math.isfinite(figures[k])]
    if bad:
        return {
            "status": "failed",
            "reason": f"closed-loop {' and '.join(bad)} not finite ({figures[bad[0]]})",
        }
    if figures["n_steps"] and figures["failures"] == figures["n_steps"]:
        last = cl.records[-1].result
        return {
            "status": "failed",
            "reason": f"every solve failed ({figures['failures']} of {figures['n_steps']} steps, "
            f"the last with {last.status or last.return_code or 'no status'})",
        }
    return {"status": "ok"}


def _run_locked(
    cfg: DictConfig, resolved: dict, scenario, run_dir: Path, progress: bool, identity: dict
) -> dict:
    import pandas as pd

    from mgmpc.closed_loop import ground_truth
    from mgmpc.closed_loop.certificate import certify_closed_loop
    from mgmpc.closed_loop.feasibility import check_closed_loop
    from mgmpc.closed_loop.loop import Interrupted, run_closed_loop
    from mgmpc.closed_loop.recording import NoRecording
    from mgmpc.closed_loop.recording import enabled as records
    from mgmpc.closed_loop.summary import predictions_frame, steps_frame, summarize
    from mgmpc.mpc.ocp import build_ocp, shared_ocp
    from mgmpc.store.records import RRD, provenance, write_run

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
    if records(cfg):  # a Monte-Carlo draw's own config in its properties
        from mgmpc.closed_loop.rerun_log import RunLog  # Rerun only for a run that records

        rlog = RunLog(
            cfg, scenario, horizon, run_dir, cfg.closed_loop.dt, identity["config_hash"], data
        )
    else:
        rlog = NoRecording()
    steps_bar = bar(
        cfg.closed_loop.steps, cfg.controller.name, enabled=None if progress else False, unit="step"
    )

    def on_step(rec):
        rlog.on_step(rec)
        steps_bar.update()
        if rec.step == 0:  # the log says once the closed loop is under way: supervisors wait for it
            log.info(
                "%s [%s]: closed loop under way, step 1 of %d done (OCP built in %.2f s) -> %s",
                cfg.controller.name, cfg.guess.strategy, cfg.closed_loop.steps, build_s, run_dir,
            )  # fmt: skip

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
            stop=interrupt.requested,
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
    exact = cfg.analysis.exact_feasibility
    certify_closed_loop(ocp, cl, cfg.closed_loop.dt, cfg.closed_loop.certificate_tol, exact)
    t0 = time.perf_counter()
    if exact:  # before the frame: steps.parquet records the answers
        check_closed_loop(ocp, cl, cfg.analysis.solver.options)
    steps = steps_frame(cl, scenario)
    analysis = {}
    if cfg.analysis.global_reference:
        gt, analysis = ground_truth.analyse(
            ocp, horizon, scenario, cl, cfg.analysis.solver, cfg.closed_loop.dt,
            cfg.closed_loop.certificate_tol, exact,
            fallback=cfg.closed_loop.fallback, stop=interrupt.requested,
        )  # fmt: skip
        steps = pd.concat([steps, gt], axis=1)
    if cfg.analysis.global_reference or exact:
        analysis["analysis_s"] = time.perf_counter() - t0
    written = rlog.finish()  # run.rrd before summary.json, which marks the record complete
    figures = summarize(cl, scenario, horizon, cfg.closed_loop.dt)
    summary = {
        **identity,
        **_verdict(figures, cl),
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

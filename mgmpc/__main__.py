"""``python -m mgmpc``: one closed loop per (multi)run job, recorded in Hydra's output directory."""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from mgmpc.config import ConfigError, config_hash, register_configs, validate
from mgmpc.horizon import build_horizon
from mgmpc.loop import run_closed_loop
from mgmpc.ocp import build_ocp
from mgmpc.records import predictions_frame, provenance, steps_frame, summarize, write_run
from mgmpc.rerun_log import RunLog
from mgmpc.scenario import build_scenario

log = logging.getLogger("mgmpc")
register_configs()


def run(cfg: DictConfig, run_dir: Path) -> dict:
    """Validate ``cfg``, run its closed loop, write the record to ``run_dir``; return the summary.

    Raises
    ------
    ConfigError
        Before any work, if a value is invalid.
    """
    validate(cfg)
    wall0 = time.perf_counter()
    scenario = build_scenario(cfg.scenario)
    horizon = build_horizon(cfg.controller, scenario)
    ocp = build_ocp(horizon, scenario, cfg.solver)
    build_s = time.perf_counter() - wall0
    rlog = RunLog(cfg, scenario, horizon, run_dir, cfg.closed_loop.dt)  # no-op if disabled
    cl = run_closed_loop(
        ocp,
        scenario,
        steps=cfg.closed_loop.steps,
        dt=cfg.closed_loop.dt,
        guess=cfg.guess.strategy,
        fallback=cfg.closed_loop.fallback,
        guess_speed=cfg.guess.speed,
        on_step=rlog.on_step,
    )
    rlog.finish()  # run.rrd before summary.json, which marks the record complete
    summary = {
        "controller": cfg.controller.name,
        "label": cfg.controller.label,
        "scenario": cfg.scenario.name,
        "solver": cfg.solver.name,
        "guess": cfg.guess.strategy,
        "config_hash": config_hash(cfg),
        "n_vars": ocp.n_vars,
        "n_constraints": ocp.n_constraints,
        "plant_dt": cfg.closed_loop.dt,
        **summarize(cl, scenario, horizon),
        "build_s": build_s,
        "wall_s": time.perf_counter() - wall0,
        "provenance": provenance(),
    }
    write_run(run_dir, steps_frame(cl, scenario), predictions_frame(cl, horizon), summary)
    return summary


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        s = run(cfg, run_dir)
    except ConfigError as exc:
        print(f"mgmpc: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    log.info(
        "%s [%s]: V*=%.1f (alt %.1f) side=%s reached=%s solve median %.1f ms, %d failures -> %s",
        s["controller"],
        s["guess"],
        s["cost"],
        s["cost_alt"],
        s["side"],
        s["reached"],
        s["solve_ms_median"],
        s["failures"],
        run_dir,
    )


if __name__ == "__main__":
    main()

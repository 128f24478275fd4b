"""Run directory I/O: ``steps.parquet``, ``predictions.parquet``, ``summary.json``.

Files are written to a temporary name and renamed, ``summary.json`` last: a run directory with a
``summary.json`` whose ``complete`` is true holds a whole record; anything else is incomplete.
Everything is plain data (Parquet, JSON); nothing here unpickles.
"""

from __future__ import annotations

import datetime as dt
import json
import os
import platform
import subprocess
import tempfile
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from mgmpc.horizon import Horizon
from mgmpc.loop import ClosedLoop
from mgmpc.metrics import min_clearance, penetration, side_passed, stage_costs
from mgmpc.scenario import Scenario

SUMMARY = "summary.json"
STEPS = "steps.parquet"
PREDICTIONS = "predictions.parquet"
PACKAGES = ("mgmpc", "casadi", "numpy", "pandas", "pyarrow", "hydra-core", "omegaconf", "rerun-sdk")


def _atomic(path: Path, write) -> None:
    """Call ``write(tmp_path)`` and rename the result onto ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: Path, data: dict) -> None:
    _atomic(Path(path), lambda p: p.write_text(json.dumps(data, indent=2, allow_nan=True) + "\n"))


def write_parquet(path: Path, df: pd.DataFrame, schema=None) -> None:
    """Write ``df`` atomically; ``schema`` (a ``pyarrow.Schema``) fixes column types that
    inference cannot (a column of empty lists)."""
    _atomic(Path(path), lambda p: df.to_parquet(p, index=False, schema=schema))


def steps_frame(cl: ClosedLoop, scenario: Scenario) -> pd.DataFrame:
    """One row per closed-loop step: state before and after, input, solver figures, costs."""
    plant = scenario.plant
    printed, alternative = stage_costs(cl.X, cl.U, plant, scenario.x_ref)
    rows = []
    for r in cl.records:
        res = r.result
        row = {"step": r.step, "t": r.t}
        row |= {f"x_{n}": v for n, v in zip(plant.state_names, r.x, strict=True)}
        row |= {f"u_{n}": v for n, v in zip(plant.input_names, r.u, strict=True)}
        row |= {f"x_next_{n}": v for n, v in zip(plant.state_names, r.x_next, strict=True)}
        row |= {
            "success": res.success,
            "status": res.status,
            "return_code": res.return_code,
            "iterations": res.iterations,
            "solve_time_s": res.solve_time,
            "t_wall_total_s": res.t_wall_total,
            "objective": res.objective,
            "max_violation": res.max_violation,
            "fallback": r.fallback,
            "stage_cost": printed[r.step],
            "stage_cost_alt": alternative[r.step],
        }
        c = r.certificate
        row |= {
            "candidate_feasible": None if c is None else c.feasible,
            "candidate_violation": np.nan if c is None else c.violation,
            "candidate_cost": np.nan if c is None else c.cost,
            "candidate_worst": None if c is None else c.worst,
        }
        row |= {f"objective_segment_{j}": c for j, c in enumerate(r.cost_terms)}
        rows.append(row)
    return pd.DataFrame(rows)


def predictions_frame(cl: ClosedLoop, horizon: Horizon) -> pd.DataFrame:
    """Long format: one row per (step, segment, node) of every predicted trajectory."""
    frames = []
    for r in cl.records:
        for j, seg in enumerate(horizon.segments):
            m = seg.model
            xs, us = r.plan.states[j], r.plan.inputs[j]
            n = len(xs)
            frame = {
                "step": np.full(n, r.step),
                "segment": np.full(n, j),
                "node": np.arange(n),
                "model": np.full(n, m.name),
                "t": r.t + r.plan.times[j],
                "p_x": xs[:, m.position[0]],
                "p_y": xs[:, m.position[1]],
                "state": list(xs),
                "input": [*list(us), np.full(m.nu, np.nan)],  # no input at a segment's last node
            }
            frames.append(pd.DataFrame(frame))
    return pd.concat(frames, ignore_index=True)


def summarize(cl: ClosedLoop, scenario: Scenario, horizon: Horizon, plant_dt: float) -> dict:
    """Closed-loop figures of one run (V*, both bookkeepings, timing, failures, path)."""
    plant = scenario.plant
    printed, alternative = stage_costs(cl.X, cl.U, plant, scenario.x_ref)
    solve_ms = 1e3 * np.array([r.result.solve_time for r in cl.records])
    wall_ms = 1e3 * np.array([r.result.t_wall_total for r in cl.records])
    iters = np.array([r.result.iterations for r in cl.records])
    positions = cl.X[:, list(plant.position)]
    target = scenario.x_ref[list(plant.position)]
    final_distance = float(np.linalg.norm(positions[-1] - target))
    depth, inside = penetration(positions, scenario.obstacles, plant_dt)
    certs = [(r.certificate, r.result) for r in cl.records if r.certificate is not None]
    side = (
        side_passed(positions, scenario.obstacles[scenario.side_obstacle])
        if scenario.obstacles
        else "none"
    )
    return {
        "cost": float(printed.sum()),
        "cost_alt": float(alternative.sum()),
        "solve_ms_mean": float(solve_ms.mean()),
        "solve_ms_median": float(np.median(solve_ms)),
        "solve_ms_p95": float(np.percentile(solve_ms, 95)),
        "solve_ms_max": float(solve_ms.max()),
        "solver_ms_mean": float(wall_ms.mean()),
        "solver_ms_median": float(np.median(wall_ms)),
        "iters_mean": float(iters.mean()),
        "iters_max": int(iters.max()),
        "failures": int(sum(not r.result.success for r in cl.records)),
        # failed solves of an OCP that Theorem 1's candidate shows feasible: solver failures
        "failures_feasible": int(
            sum(
                not r.result.success and r.certificate is not None and r.certificate.feasible
                for r in cl.records
            )
        ),
        "failed_steps": [r.step for r in cl.records if not r.result.success],
        "fallbacks": int(sum(r.fallback != "none" for r in cl.records)),
        "side": side,
        "reached": final_distance <= scenario.reach_tol,
        "final_distance": final_distance,
        "min_clearance": min_clearance(positions, scenario.obstacles),
        "max_penetration_m": depth,
        "time_inside_s": inside,
        # Theorem 1: steps whose candidate (from the previous successful solve) was feasible
        "certificate_held": int(sum(c.feasible for c, _ in certs)),
        "certificate_checked": len(certs),
        "certificate_max_violation": float(max((c.violation for c, _ in certs), default=0.0)),
        # a feasible candidate should never beat a successful solve's (local) optimum
        "candidate_below_optimum": int(
            sum(
                c.feasible
                and r.success
                and c.cost < r.objective - 1e-6 * max(1.0, abs(r.objective))
                for c, r in certs
            )
        ),
        "n_steps": len(cl.records),
        **horizon.describe(),
    }


def summary_line(s: dict, run_dir: Path) -> str:
    """One line on a run's result, for the console (a run's own log, a sweep's bar)."""
    who = f"{s.get('controller')} [{s.get('guess')}]"
    if s.get("skipped"):
        return f"{who}: complete record found, skipped -> {run_dir}"
    if s.get("status") == "rejected":
        return f"{who}: rejected: {s.get('reason')} -> {run_dir}"
    return (
        f"{who}: V*={s['cost']:.1f} (alt {s['cost_alt']:.1f}) side={s['side']} "
        f"reached={s['reached']} solve median {s['solve_ms_median']:.1f} ms, "
        f"{s['failures']} failures -> {run_dir}"
    )


def _git_sha() -> str:
    try:
        root = Path(__file__).resolve().parent.parent
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        return sha + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def provenance() -> dict:
    """Where and with what a result was obtained."""
    versions = {}
    for pkg in PACKAGES:
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    return {
        "git_sha": _git_sha(),
        "packages": versions,
        "python": platform.python_version(),
        "host": platform.node(),
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "timestamp": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
    }


def write_run(run_dir: Path, steps: pd.DataFrame, predictions: pd.DataFrame, summary: dict) -> None:
    """Write a whole record; ``summary.json`` (marked complete) goes last."""
    run_dir = Path(run_dir)
    write_parquet(run_dir / STEPS, steps)
    write_parquet(run_dir / PREDICTIONS, predictions)
    write_json(run_dir / SUMMARY, {**summary, "complete": True})


def write_incomplete(run_dir: Path, steps: pd.DataFrame | None, info: dict) -> None:
    """Record an interrupted run: the steps so far and a ``summary.json`` marked incomplete."""
    run_dir = Path(run_dir)
    if steps is not None:
        write_parquet(run_dir / STEPS, steps)
    write_json(run_dir / SUMMARY, {**info, "complete": False})


def read_summary(run_dir: Path) -> dict:
    """The summary of a complete run; ``ValueError`` naming the file otherwise."""
    path = Path(run_dir) / SUMMARY
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: unreadable summary ({exc})") from exc
    if not isinstance(data, dict) or data.get("complete") is not True:
        raise ValueError(f"{path}: run is not marked complete")
    steps = Path(run_dir) / STEPS
    try:
        rows = pq.read_metadata(steps).num_rows
    except (OSError, pa.ArrowException) as exc:
        raise ValueError(f"{steps}: unreadable steps ({exc})") from exc
    if rows != data.get("n_steps"):
        raise ValueError(f"{steps}: holds {rows} steps, summary says {data.get('n_steps')}")
    return data

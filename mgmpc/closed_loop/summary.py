"""What a closed loop becomes in its record: ``steps.parquet``'s rows, ``predictions.parquet``'s
plans and ``summary.json``'s figures (:func:`steps_frame`, :func:`predictions_frame`,
:func:`summarize`). Writing them is :mod:`mgmpc.store.records`' business.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from mgmpc.closed_loop.decision import decision_steps
from mgmpc.closed_loop.loop import ClosedLoop
from mgmpc.closed_loop.metrics import (
    lanes_visited,
    min_clearance,
    penetration,
    side_passed,
    stage_costs,
)
from mgmpc.mpc.horizon import Horizon
from mgmpc.problem.scenario import Scenario
from mgmpc.solvers.common import EFFORT_INFO


def steps_frame(cl: ClosedLoop, scenario: Scenario) -> pd.DataFrame:
    """One row per closed-loop step: state before and after, input, solver figures, costs."""
    plant = scenario.plant
    printed, alternative = stage_costs(cl.X, cl.U, plant, scenario.x_ref, scenario.u_ref)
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
            **{f"solver_{key}": value for key, value in res.info.items()},
            "stage_cost": printed[r.step],
            "stage_cost_alt": alternative[r.step],
        }
        c = r.certificate
        row |= {
            "candidate_feasible": None if c is None else c.feasible,
            "candidate_violation": np.nan if c is None else c.violation,
            "candidate_cost": np.nan if c is None else c.cost,
            "candidate_worst": None if c is None else c.worst,
            **{f"candidate_feasible_{name}": a.feasible for name, a in r.alternatives.items()},
            "ocp_feasibility": r.feasibility,
            "ocp_feasibility_violation": r.feasibility_violation,
        }
        row |= {f"objective_segment_{j}": c for j, c in enumerate(r.cost_terms)}
        rows.append(row)
    return pd.DataFrame(rows)


def predictions_frame(cl: ClosedLoop, horizon: Horizon) -> pd.DataFrame:
    """Long format: one row per (step, segment, node) of every predicted trajectory.

    Built column by column over all steps at once (one frame per step and segment, concatenated,
    took 70 ms of a 50-step run; the frame is the same).
    """
    cols: dict[str, list] = {k: [] for k in ("step", "segment", "node", "model", "t", "p_x", "p_y")}
    states, inputs = [], []
    for r in cl.records:
        for j, seg in enumerate(horizon.segments):
            m = seg.model
            xs, us = r.plan.states[j], r.plan.inputs[j]
            n = len(xs)
            cols["step"].append(np.full(n, r.step))
            cols["segment"].append(np.full(n, j))
            cols["node"].append(np.arange(n))
            cols["model"].append(np.full(n, m.name))
            cols["t"].append(r.t + r.plan.times[j])
            cols["p_x"].append(xs[:, m.position[0]])
            cols["p_y"].append(xs[:, m.position[1]])
            states.extend(xs)
            inputs.extend([*us, np.full(m.nu, np.nan)])  # no input at a segment's last node
    frame = {k: np.concatenate(v) for k, v in cols.items()}
    return pd.DataFrame({**frame, "state": states, "input": inputs})


def summarize(cl: ClosedLoop, scenario: Scenario, horizon: Horizon, plant_dt: float) -> dict:
    """Closed-loop figures of one run (V*, both bookkeepings, timing, failures, path)."""
    plant = scenario.plant
    printed, alternative = stage_costs(cl.X, cl.U, plant, scenario.x_ref, scenario.u_ref)
    solve_ms = 1e3 * np.array([r.result.solve_time for r in cl.records])
    wall_ms = 1e3 * np.array([r.result.t_wall_total for r in cl.records])
    iters = np.array([r.result.iterations for r in cl.records])
    positions = cl.X[:, list(plant.position)]
    times = plant_dt * np.arange(len(positions))
    goal = list(scenario.goal)
    final_distance = float(np.linalg.norm(cl.X[-1, goal] - scenario.x_ref[goal]))
    depth, inside = penetration(positions, scenario.obstacles, plant_dt)
    checked = [r for r in cl.records if r.certificate is not None]
    certs = [(r.certificate, r.result) for r in checked]
    side = (
        side_passed(positions, scenario.obstacles[scenario.side_obstacle], times)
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
        # e.g. func_count_mean: evaluations of objective and constraints per step (fmincon_like)
        **{
            f"{key}_mean": float(np.mean([r.result.info[key] for r in cl.records]))
            for key in EFFORT_INFO
            if key in cl.records[0].result.info
        },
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
        "min_clearance": min_clearance(positions, scenario.obstacles, times),
        "max_penetration_m": depth,
        "time_inside_s": inside,
        # Theorem 1: steps whose candidate (from the previous successful solve) was feasible
        "certificate_held": int(sum(c.feasible for c, _ in certs)),
        "certificate_checked": len(certs),
        "certificate_max_violation": float(max((c.violation for c, _ in certs), default=0.0)),
        # the alternative candidates on the same steps (mgmpc.closed_loop.certificate)
        **{
            f"certificate_held_{name}": int(sum(r.alternatives[name].feasible for r in checked))
            for name in (checked[0].alternatives if checked else ())
        },
        # exactly: is the OCP at the state after a successful solve feasible at all
        # (analysis.exact_feasibility; mgmpc.closed_loop.feasibility)
        **_feasibility_counts(cl),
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
        # when the plans first see the other obstacles, and from when they keep the loop's side
        **(
            decision_steps(
                cl.records[0].ocp,
                [r.result.w if r.result.success else None for r in cl.records],
                scenario.obstacles,
                scenario.side_obstacle,
                side,
            )
            if scenario.obstacles and not any(o.moving for o in scenario.obstacles)
            else {}  # a moving obstacle's extent moves along the plan: no static "level"
        ),
        **(
            {"lanes_visited": lanes_visited(positions[:, 1], scenario.lanes)}
            if scenario.lanes
            else {}
        ),
        **horizon.describe(),
    }


def _feasibility_counts(cl: ClosedLoop) -> dict:
    """``next_ocp_checked`` (steps after a successful solve whose OCP was checked),
    ``next_ocp_feasible``, ``next_ocp_infeasible`` (certified either way) and
    ``next_ocp_undecided``; nothing when no step was checked."""
    found = [r.feasibility for r in cl.records if r.feasibility is not None]
    if not found:
        return {}
    feasible, infeasible = found.count("feasible"), found.count("infeasible")
    return {
        "next_ocp_checked": len(found),
        "next_ocp_feasible": feasible,
        "next_ocp_infeasible": infeasible,
        "next_ocp_undecided": len(found) - feasible - infeasible,
        "next_ocp_infeasible_steps": [r.step for r in cl.records if r.feasibility == "infeasible"],
        # the largest violation of a feasible point found, in the OCP's own terms
        "next_ocp_max_violation": max(
            (r.feasibility_violation for r in cl.records if r.feasibility == "feasible"),
            default=0.0,
        ),
    }

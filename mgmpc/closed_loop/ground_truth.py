"""Ground truth along a closed loop: the certified global optimum of every OCP the loop solved.

At every step the loop's OCP (same horizon, same measured state) is solved three more times by
the ``global`` backend (:mod:`mgmpc.solvers.gurobi`): unconstrained, and forced past the side
obstacle (the circle) above and below. A plan passes the obstacle *above* when none of its nodes
level with the obstacle (strictly inside its x-extent) lies below the obstacle's centre, and
*below* in the mirrored case (:func:`plan_side`); the forced optima add exactly this as a
disjunction per node (:class:`~mgmpc.solvers.gurobi.Disjunction`). With the obstacle
constraint, a node level with the obstacle is outside the ellipse, so "below the centre" means
below the obstacle.

Per step this gives the local solve's suboptimality against the global optimum, whether the local
plan passes the other side than the global one, and the margin between the sides,
(J_above - J_below) / |J*| in percent: positive when passing below is cheaper. Where the horizon
does not reach the obstacle both forced optima equal J* and the margin is 0: the decision is not
yet in view.

:func:`analyse` adds the *globally optimal MPC* of the same configuration: the closed loop whose
every OCP is solved by the ``global`` backend, from the same start (its V*, side and path).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd

from mgmpc.closed_loop.certificate import DEFAULT_TOL, certify_closed_loop
from mgmpc.closed_loop.decision import node_positions, plan_side
from mgmpc.closed_loop.feasibility import check_closed_loop
from mgmpc.closed_loop.loop import ClosedLoop, run_closed_loop
from mgmpc.closed_loop.metrics import side_passed, stage_costs
from mgmpc.closed_loop.summary import summarize as summarize_loop
from mgmpc.config import ConfigError
from mgmpc.mpc.horizon import Horizon
from mgmpc.mpc.ocp import OCP, build_ocp
from mgmpc.problem.scenario import Obstacle, Scenario
from mgmpc.solvers.common import plain
from mgmpc.solvers.gurobi import Disjunction, GlobalQCQP

SIDES = {"above": 1.0, "below": -1.0}
# relative objective difference below which two optima count as equal (the global gap is 1e-6)
TIE = 1e-6


def side_disjunction(ocp: OCP, obstacle: Obstacle, side: str) -> Disjunction:
    """The constraint that forces every plan of ``ocp`` past ``obstacle`` on ``side``."""
    return Disjunction(
        nodes=node_positions(ocp),
        x_lo=obstacle.x - obstacle.a,
        x_hi=obstacle.x + obstacle.a,
        y=obstacle.y,
        side=SIDES[side],
    )


class GroundTruth:
    """Global, forced-above and forced-below optima of one OCP at any measured state.

    Parameters
    ----------
    ocp : OCP
        The OCP of the closed loop (any backend): its NLP and bounds are solved again.
    scenario : Scenario
        Its ``side_obstacle`` is the obstacle whose side is forced.
    solver_options : mapping
        Options of the ``global`` backend (``params``; ``use_start`` is ignored).
    """

    def __init__(self, ocp: OCP, scenario: Scenario, solver_options=None):
        options = plain(solver_options or {})
        self.ocp = ocp
        self.obstacle = scenario.obstacles[scenario.side_obstacle]
        if self.obstacle.moving:
            raise ConfigError(
                "analysis.global_reference: the side of a moving obstacle is not defined; the "
                "ground truth needs a static scenario.side_obstacle"
            )
        params = dict(options.get("params") or {})
        backend = GlobalQCQP(ocp.nlp, params, ocp.g_labels, polish=False)  # objectives only
        bounds = (ocp.lbx, ocp.ubx, ocp.lbg, ocp.ubg)
        self.models = {"global": backend.model(*bounds)}
        for side in SIDES:
            dj = side_disjunction(ocp, self.obstacle, side)
            self.models[side] = backend.model(*bounds, disjunction=dj)

    def at(self, x: np.ndarray, local: np.ndarray | None = None, t: float = 0.0) -> dict:
        """The three optima (``global``, ``above``, ``below``) at measured state ``x``.

        A forced optimum is solved only where it can differ from the global one: a global plan
        that passes on one side (or level with the obstacle nowhere) satisfies that side's
        constraint, so it is that side's optimum too. ``local``, a plan of the local solver, is
        given to Gurobi as a MIP start where it fits (speed only).
        """
        p = self.ocp.parameter(x, t)
        local_side = plan_side(self.ocp, local, self.obstacle) if local is not None else "none"
        best = self.models["global"].solve(p, start=local)
        out = {"global": best}
        side = plan_side(self.ocp, best.x, self.obstacle) if best.success else "mixed"
        for name in SIDES:
            if side in (name, "none"):
                out[name] = best
            else:
                start = local if local_side == name else None
                out[name] = self.models[name].solve(p, start=start)
        return out

    def along(self, cl) -> pd.DataFrame:
        """One row per step of the closed loop ``cl``: the ``gt_*`` columns of steps.parquet."""
        rows = []
        for r in cl.records:
            opt = self.at(r.x, r.result.w if r.result.success else None, r.t)
            best = opt["global"]
            local_side = plan_side(self.ocp, r.result.w, self.obstacle)
            ref = abs(best.f) if best.success and best.f != 0 else math.nan
            local = r.result.objective if r.result.success else math.nan
            row = {
                "gt_objective": best.f,
                "gt_status": best.status,
                "gt_gap": best.info["mip_gap"],
                "gt_side": plan_side(self.ocp, best.x, self.obstacle),
                "gt_time_s": sum({id(o): o.runtime for o in opt.values()}.values()),
                "local_side": local_side,
                "gt_suboptimality_pct": 100.0 * (local - best.f) / ref,
            }
            for side in SIDES:
                row[f"gt_{side}_objective"] = opt[side].f
                row[f"gt_{side}_status"] = opt[side].status
            row["gt_margin_pct"] = (
                100.0 * (opt["above"].f - opt["below"].f) / ref
                if opt["above"].success and opt["below"].success
                else math.nan
            )
            row["gt_preferred"] = preferred_side(opt["above"], opt["below"])
            row["gt_other_side"] = bool(
                local_side in SIDES and row["gt_side"] in SIDES and local_side != row["gt_side"]
            )
            rows.append(row)
        return pd.DataFrame(rows)


def preferred_side(above, below) -> str:
    """The side whose forced optimum is lower: a side whose forced problem is infeasible loses;
    'none' for a tie (relative :data:`TIE`) or when neither is known."""
    if above.success and below.success:
        if abs(above.f - below.f) <= TIE * max(abs(above.f), abs(below.f)):
            return "none"
        return "below" if below.f < above.f else "above"
    if above.success and below.status == "INFEASIBLE":
        return "above"
    if below.success and above.status == "INFEASIBLE":
        return "below"
    return "none"


def summarize(gt: pd.DataFrame) -> dict:
    """Summary figures of the ground-truth columns (summary.json keys ``gt_*``; None where a
    figure does not exist, e.g. no suboptimality without a successful local solve).

    The *deciding step* is the first step whose local plan passes the side obstacle on a definite
    side (the decision comes into view); ``gt_flips`` counts the steps where the preferred side
    (``gt_preferred``: the lower forced optimum) changes from one definite side to the other.
    """
    definite = gt.index[gt["local_side"].isin(list(SIDES))]
    decide = int(definite[0]) if len(definite) else None
    preferred = list(gt["gt_preferred"])
    seen = [p for p in preferred if p != "none"]
    flips = sum(a != b for a, b in itertools.pairwise(seen))
    sub = gt["gt_suboptimality_pct"]
    forced = gt[["gt_above_status", "gt_below_status"]]
    failed = gt["gt_status"] != "OPTIMAL"
    # a forced side may be out of reach (INFEASIBLE: the robot is already past on the other
    # side); anything else but OPTIMAL is a solve that certified nothing
    forced_failed = ~forced.isin(["OPTIMAL", "INFEASIBLE"]).all(axis=1)
    return {
        "gt_max_suboptimality_pct": float(sub.max()) if sub.notna().any() else None,
        "gt_steps_other_side": int(gt["gt_other_side"].sum()),
        "gt_steps_not_optimal": int(failed.sum()),
        "gt_not_optimal_status": sorted(set(gt.loc[failed, "gt_status"])),
        "gt_steps_forced_not_certified": int(forced_failed.sum()),
        "gt_steps_side_out_of_reach": int((forced == "INFEASIBLE").any(axis=1).sum()),
        "gt_max_gap": _finite_or_none(gt["gt_gap"].max()),
        "gt_deciding_step": decide,
        "gt_margin_at_decision_pct": (
            _finite_or_none(gt["gt_margin_pct"].iloc[decide]) if decide is not None else None
        ),
        "gt_preferred_at_decision": preferred[decide] if decide is not None else "none",
        "gt_first_preferred": seen[0] if seen else "none",
        "gt_flips": int(flips),
        "gt_time_s": float(gt["gt_time_s"].sum()),
    }


def _finite_or_none(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


# Figures of the globally optimal loop's summary kept as gt_loop_<figure> (prefixes)
LOOP_FIGURES = (
    "certificate_", "next_ocp_", "commitment_step", "detection_step", "iters_mean", "reached"
)  # fmt: skip


def analyse(
    ocp: OCP,
    horizon: Horizon,
    scenario: Scenario,
    cl: ClosedLoop,
    solver_cfg,
    dt: float,
    tol: float = DEFAULT_TOL,
    exact_feasibility: bool = False,
    **loop,
) -> tuple[pd.DataFrame, dict]:
    """The ground truth of the closed loop ``cl`` of ``ocp``: per-step columns and summary.

    Parameters
    ----------
    ocp, horizon, scenario, cl
        The loop that was run and what it was built from.
    solver_cfg : mapping
        The ``global`` backend's config (``analysis.solver``).
    dt : float
        Plant step (s).
    tol : float
        The certificate's tolerance (``closed_loop.certificate_tol``).
    exact_feasibility : bool
        Also check the exact feasibility along the optimal loop
        (:func:`~mgmpc.closed_loop.feasibility.check_closed_loop`), and the alternative
        candidates.
    **loop
        Further arguments of :func:`~mgmpc.closed_loop.loop.run_closed_loop` for the globally
        optimal loop (fallback).

    Returns
    -------
    steps : DataFrame
        The ``gt_*`` columns per step (:meth:`GroundTruth.along`) and the globally optimal
        loop's positions ``gt_loop_p_x``, ``gt_loop_p_y`` after each step.
    summary : dict
        :func:`summarize` and ``gt_loop_cost``, ``gt_loop_side``, ``gt_loop_failures``, and
        the optimal loop's :data:`LOOP_FIGURES` prefixed ``gt_loop_`` (its certificates, exact
        feasibility, commitment and detection steps).
    """
    steps = GroundTruth(ocp, scenario, solver_cfg.get("options")).along(cl)
    global_ocp = build_ocp(horizon, scenario, solver_cfg, ocp.layout.scenario)
    best = run_closed_loop(global_ocp, scenario, len(cl.records), dt, **loop)
    plant = scenario.plant
    positions = best.X[:, list(plant.position)]
    steps["gt_loop_p_x"], steps["gt_loop_p_y"] = positions[1:, 0], positions[1:, 1]
    printed, _ = stage_costs(best.X, best.U, plant, scenario.x_ref, scenario.u_ref)
    # Theorem 1's candidates, the exact feasibility and the decision along the optimal loop too
    certify_closed_loop(global_ocp, best, dt, tol, alternatives=exact_feasibility)
    if exact_feasibility:
        check_closed_loop(global_ocp, best, solver_cfg.get("options"))
    figures = summarize_loop(best, scenario, horizon, dt)
    summary = {
        **summarize(steps),
        "gt_loop_cost": float(printed.sum()),
        "gt_loop_side": side_passed(positions, scenario.obstacles[scenario.side_obstacle]),
        "gt_loop_failures": int(sum(not r.result.success for r in best.records)),
        **{f"gt_loop_{k}": v for k, v in figures.items() if k.startswith(LOOP_FIGURES)},
    }
    return steps, summary

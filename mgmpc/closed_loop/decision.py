"""Where plans pass an obstacle, and when a closed loop decides its path.

The paper's Section V explains the path choice by what the horizon sees: the standard MPC
"detects" the ellipse "only later" and keeps the longer path; gran and the proposed scheme
"detect the ellipsoidal obstacle before deciding on a path". Both moments are read off the plans
of a closed loop:

- a plan passes an obstacle *above* when none of its nodes level with the obstacle (strictly
  inside its x-extent) lies below the obstacle's centre, *below* in the mirrored case
  (:func:`plan_side`); an obstacle is *in view* of a plan when some node is level with it
  (:func:`in_view`);
- the *detection step* is the first step whose plan has an obstacle other than the side obstacle
  in view (:func:`detection_step`); the *commitment step* the first step from which no plan
  passes the side obstacle on another side than the closed loop finally does
  (:func:`commitment_step`).

"Detected before deciding" is then: detection step <= commitment step.
"""

from __future__ import annotations

import numpy as np

from mgmpc.mpc.ocp import OCP
from mgmpc.problem.scenario import Obstacle

DEFINITE = ("above", "below")


def node_positions(ocp: OCP) -> tuple[tuple[int, int], ...]:
    """Indices in w of (p_x, p_y) of every node, each in its own segment's model."""
    out = []
    for k, idx in enumerate(ocp.x_index):
        m = ocp.horizon.segments[ocp.horizon.segment_of_node(k)].model
        out.append((int(idx[m.position[0]]), int(idx[m.position[1]])))
    return tuple(out)


def _level(ocp: OCP, w: np.ndarray, obstacle: Obstacle) -> tuple[np.ndarray, np.ndarray] | None:
    """The nodes' positions and which of them are level with ``obstacle`` (None for a plan that
    is not finite: a failed solve's)."""
    w = np.asarray(w, float)
    if not np.isfinite(w).all():
        return None
    pos = np.array([(w[ix], w[iy]) for ix, iy in node_positions(ocp)])
    return pos, np.abs(pos[:, 0] - obstacle.x) < obstacle.a - 1e-9


def plan_side(ocp: OCP, w: np.ndarray, obstacle: Obstacle) -> str:
    """'above', 'below', 'none' (no node level with the obstacle) or 'mixed' for the plan w."""
    found = _level(ocp, w, obstacle)
    if found is None or not found[1].any():
        return "none"
    pos, level = found
    up = pos[level, 1] >= obstacle.y
    return "above" if up.all() else "below" if not up.any() else "mixed"


def in_view(ocp: OCP, w: np.ndarray, obstacle: Obstacle) -> bool:
    """Whether some node of the plan w is level with ``obstacle``."""
    found = _level(ocp, w, obstacle)
    return found is not None and bool(found[1].any())


def detection_step(views: list[bool]) -> int | None:
    """The first step whose plan has the other obstacle in view (``views[t]``), or None."""
    return next((t for t, seen in enumerate(views) if seen), None)


def commitment_step(sides: list[str], final: str) -> int | None:
    """The first step from which every plan that passes the side obstacle on a definite side
    passes it on ``final`` (the closed loop's side) and no plan is 'mixed', that step's own plan
    passing on ``final``; None when the loop passes on no definite side or never commits."""
    if final not in DEFINITE:
        return None
    other = {"mixed", *(s for s in DEFINITE if s != final)}
    last_other = max((t for t, s in enumerate(sides) if s in other), default=-1)
    return next((t for t, s in enumerate(sides) if t > last_other and s == final), None)


def decision_steps(ocp: OCP, plans: list[np.ndarray | None], obstacles, side_obstacle: int,
                   final: str) -> dict:  # fmt: skip
    """``commitment_step`` and ``detection_step`` of a closed loop whose successive plans are
    ``plans`` (None for a failed solve: no plan the loop follows) and whose side of obstacle
    ``side_obstacle`` is ``final``; the other obstacles are the ones to detect."""
    side = obstacles[side_obstacle]
    others = [o for i, o in enumerate(obstacles) if i != side_obstacle]
    sides = ["none" if w is None else plan_side(ocp, w, side) for w in plans]
    views = [w is not None and any(in_view(ocp, w, o) for o in others) for w in plans]
    return {
        "commitment_step": commitment_step(sides, final),
        "detection_step": detection_step(views) if others else None,
    }

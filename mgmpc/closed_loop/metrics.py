"""Closed-loop figures: V* (both bookkeepings), side passed, target reached, clearance.

Obstacles may move: every figure compares the path's sample at time t with the obstacle where it
is at t (``times``, default: the samples at 0, dt, 2 dt, ... of the plant step ``dt``).
"""

from __future__ import annotations

import numpy as np

from mgmpc.problem.models import Model
from mgmpc.problem.scenario import Obstacle


def stage_costs(X: np.ndarray, U: np.ndarray, model: Model, ref: np.ndarray, u_ref=0.0):
    """Per-step l_s(x_{t+1}, u_t) (the paper's V* terms) and l_s(x_t, u_t) (the alternative).

    Uses the plant model's base weights Q_s, R_s (paper eq. cost_s), unscaled; ``u_ref`` is the
    input reference (zero in the paper).
    """
    e_next, e_now = X[1:] - ref, X[:-1] - ref
    du = U - u_ref
    u_cost = np.einsum("ti,i,ti->t", du, model.R, du)
    printed = np.einsum("ti,i,ti->t", e_next, model.Q, e_next) + u_cost
    alternative = np.einsum("ti,i,ti->t", e_now, model.Q, e_now) + u_cost
    return printed, alternative


def _relative(positions: np.ndarray, obstacle: Obstacle, times) -> np.ndarray:
    """The path relative to the obstacle's centre at each sample's time."""
    if not obstacle.moving:
        return positions - np.array([obstacle.x, obstacle.y])
    cx, cy = obstacle.centre(np.asarray(times, float))
    return positions - np.column_stack([cx, cy])


def side_passed(positions: np.ndarray, obstacle: Obstacle, times=None) -> str:
    """'above'/'below' the obstacle centre where the path first draws level with it (crosses its
    centre's x, relative to the obstacle when it moves); else 'none'."""
    if not obstacle.moving:
        px, py = positions[:, 0], positions[:, 1]
        crossing = np.flatnonzero((px[:-1] < obstacle.x) & (px[1:] >= obstacle.x))
        if crossing.size == 0:
            return "none"
        i = int(crossing[0])
        frac = (obstacle.x - px[i]) / (px[i + 1] - px[i])
        y = py[i] + frac * (py[i + 1] - py[i])
        return "above" if y > obstacle.y else "below"
    rel = _relative(positions, obstacle, times)
    crossing = np.flatnonzero((rel[:-1, 0] < 0) & (rel[1:, 0] >= 0))
    if crossing.size == 0:
        return "none"
    i = int(crossing[0])
    frac = -rel[i, 0] / (rel[i + 1, 0] - rel[i, 0])
    return "above" if rel[i, 1] + frac * (rel[i + 1, 1] - rel[i, 1]) > 0 else "below"


def lanes_visited(p_y: np.ndarray, lanes) -> list[int]:
    """The lanes (indices of the nearest lane centre) the path drives in, in order, each change
    counted once."""
    nearest = np.abs(np.asarray(p_y, float)[:, None] - np.asarray(lanes, float)[None]).argmin(1)
    keep = np.concatenate([[True], nearest[1:] != nearest[:-1]])
    return [int(v) for v in nearest[keep]]


def min_clearance(positions: np.ndarray, obstacles, times=None) -> float:
    """Smallest ellipse level over all samples and obstacles (< 1 means a sample is inside)."""
    if not obstacles:
        return float("inf")
    t = 0.0 if times is None else np.asarray(times, float)
    return float(min(np.min(o.level(positions[:, 0], positions[:, 1], t)) for o in obstacles))


def penetration(positions: np.ndarray, obstacles, dt: float, substeps: int = 20):
    """Obstacle penetration of the closed loop between samples.

    The plant's positions move on a straight line within a step (x+ = A x + B u moves p by
    dt v), so each step is checked at ``substeps`` evenly spaced points. Depth is radial, in
    metres: the distance from a point inside to the outline along the ray from the centre (at the
    centre itself, the smaller semi-axis).

    Returns
    -------
    max_depth : float
        Deepest penetration (m), 0 if the path stays outside.
    time_inside : float
        Time spent inside any obstacle (s), counted in sub-steps.
    """
    if not obstacles or len(positions) < 2:
        return 0.0, 0.0
    s = np.linspace(0.0, 1.0, substeps, endpoint=False)
    pts = positions[:-1, None, :] + s[None, :, None] * np.diff(positions, axis=0)[:, None, :]
    pts = np.vstack([pts.reshape(-1, 2), positions[-1:]])
    times = dt * np.arange(len(pts)) / substeps
    depth, inside = np.zeros(len(pts)), np.zeros(len(pts), bool)
    for o in obstacles:
        t = times if o.moving else 0.0
        level = o.level(pts[:, 0], pts[:, 1], t)
        cx, cy = o.centre(t)
        radius = np.hypot(pts[:, 0] - cx, pts[:, 1] - cy)
        hit = level < 1.0
        d = np.zeros(len(pts))
        r, lv = radius[hit], level[hit]
        # at the centre every ray is a way out: the depth is the nearest outline, the minor axis
        centre = r == 0.0
        out = r * (1.0 / np.sqrt(np.where(centre, 1.0, lv)) - 1.0)
        d[hit] = np.where(centre, min(o.a, o.b), out)
        depth, inside = np.maximum(depth, d), inside | hit
    return float(depth.max()), float(inside[:-1].sum() * dt / substeps)

"""Closed-loop figures: V* (both bookkeepings), side passed, target reached, clearance."""

from __future__ import annotations

import numpy as np

from mgmpc.models import LinearModel
from mgmpc.scenario import Obstacle


def stage_costs(X: np.ndarray, U: np.ndarray, model: LinearModel, ref: np.ndarray):
    """Per-step l_s(x_{t+1}, u_t) (the paper's V* terms) and l_s(x_t, u_t) (the alternative).

    Uses the plant model's base weights Q_s, R_s (paper eq. cost_s), unscaled.
    """
    e_next, e_now = X[1:] - ref, X[:-1] - ref
    u_cost = np.einsum("ti,i,ti->t", U, model.R, U)
    printed = np.einsum("ti,i,ti->t", e_next, model.Q, e_next) + u_cost
    alternative = np.einsum("ti,i,ti->t", e_now, model.Q, e_now) + u_cost
    return printed, alternative


def side_passed(positions: np.ndarray, obstacle: Obstacle) -> str:
    """'above'/'below' the obstacle centre where the path first crosses its x; else 'none'."""
    px, py = positions[:, 0], positions[:, 1]
    crossing = np.flatnonzero((px[:-1] < obstacle.x) & (px[1:] >= obstacle.x))
    if crossing.size == 0:
        return "none"
    i = int(crossing[0])
    frac = (obstacle.x - px[i]) / (px[i + 1] - px[i])
    y = py[i] + frac * (py[i + 1] - py[i])
    return "above" if y > obstacle.y else "below"


def min_clearance(positions: np.ndarray, obstacles) -> float:
    """Smallest ellipse level over all samples and obstacles (< 1 means a sample is inside)."""
    if not obstacles:
        return float("inf")
    return float(min(np.min(o.level(positions[:, 0], positions[:, 1])) for o in obstacles))

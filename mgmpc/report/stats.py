"""Statistics shared by the reports: bootstrap intervals (scipy) and the Pareto front."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy import stats

LEVEL = 0.95


def bootstrap_ci(
    samples: Sequence,
    statistic: Callable = np.mean,
    *,
    paired: bool = False,
    n_resamples: int = 2000,
    seed: int = 0,
    level: float = LEVEL,
) -> tuple[float, float, float]:
    """``(statistic(*samples), low, high)``: a percentile bootstrap interval by
    :func:`scipy.stats.bootstrap`.

    Parameters
    ----------
    samples : sequence of array_like
        One array per argument of ``statistic``; non-finite values are dropped (pairs with a
        non-finite member when ``paired``).
    statistic : callable
        ``statistic(*samples, axis=-1)``, vectorised over ``axis`` (``np.mean``, ``np.median``,
        :func:`ratio_of_means`).
    paired : bool
        Resample the samples' elements jointly (they are paired: the same round, the same
        scenario) instead of each sample independently.
    n_resamples : int
        Bootstrap resamples.
    seed : int
        Seed of the resampling, so reports are reproducible.
    level : float
        Confidence level.

    Returns
    -------
    tuple of float
        The statistic of the samples and the interval; the interval is NaN when a sample has
        fewer than two values.
    """
    arrays = [np.asarray(s, float) for s in samples]
    if paired:
        keep = np.logical_and.reduce([np.isfinite(a) for a in arrays])
        arrays = [a[keep] for a in arrays]
    else:
        arrays = [a[np.isfinite(a)] for a in arrays]
    if any(a.size == 0 for a in arrays):
        return math.nan, math.nan, math.nan
    value = float(statistic(*arrays, axis=-1))
    if any(a.size < 2 for a in arrays):
        return value, math.nan, math.nan
    res = stats.bootstrap(
        arrays,
        statistic,
        paired=paired,
        vectorized=True,
        n_resamples=n_resamples,
        confidence_level=level,
        method="percentile",
        rng=np.random.default_rng(seed),
    )
    ci = res.confidence_interval
    return value, float(ci.low), float(ci.high)


def ratio_of_means(a: np.ndarray, b: np.ndarray, axis: int = -1) -> np.ndarray:
    """mean(a) / mean(b) along ``axis`` (a statistic for :func:`bootstrap_ci`)."""
    return np.mean(a, axis=axis) / np.mean(b, axis=axis)


def pareto_front(cost, effort) -> np.ndarray:
    """Boolean mask of the points that no other point beats in both cost and effort.

    A point is beaten when another is at least as good in both and strictly better in one.
    """
    c, e = np.asarray(cost, float), np.asarray(effort, float)
    # beats[i, j]: point j beats point i
    beats = (
        (c[None, :] <= c[:, None])
        & (e[None, :] <= e[:, None])
        & ((c[None, :] < c[:, None]) | (e[None, :] < e[:, None]))
    )
    return ~beats.any(axis=1)

"""Placing what a figure shows so that nothing hides anything: numbers beside points that never
overprint each other, and a V* axis broken in two where two clusters of values would squeeze
each other into lines."""

from __future__ import annotations

import numpy as np

# Offsets (points) of a point's number from the point, nearest first: beside it, then further
# up or down; the last ones get a leader line.
OFFSETS = [
    (5, 4), (5, -11), (-12, 4), (-12, -11), (9, -4), (-16, -4),
    (5, 14), (5, -21), (-12, 14), (-12, -21), (5, 24), (5, -31), (-12, 24), (-12, -31),
    (18, 14), (18, -21), (-25, 14), (-25, -21), (5, 36), (5, -43), (-12, 36), (-12, -43),
]  # fmt: skip
LEADER = 3  # from this distance (multiples of a label's height) on, a line joins number and point
MARKER_PT = 5.0  # half the size of a scatter marker (s=46), in points


def number_points(ax, points: list[tuple[float, float, str]], fontsize: float = 8) -> list:
    """Label each ``(x, y, text)`` of ``ax`` beside its point, where the label overlaps no label
    placed before it and no other labelled point (tried in :data:`OFFSETS` order; the least
    crowded one when none is free). Returns the annotations.

    The figure's layout is done first (``draw_without_rendering``), so that the labels are
    placed where they will be drawn; they take no part in the layout afterwards.
    """
    fig = ax.figure
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    px = fig.dpi / 72.0
    centres = [ax.transData.transform((x, y)) for x, y, _ in points]
    markers = [(cx - MARKER_PT * px, cy - MARKER_PT * px, cx + MARKER_PT * px, cy + MARKER_PT * px)
               for cx, cy in centres]  # fmt: skip
    placed: list[tuple[float, float, float, float]] = []
    out = []
    for x, y, text in points:
        best, best_hits = None, None
        for dx, dy in OFFSETS:
            note = ax.annotate(text, (x, y), xytext=(dx, dy), textcoords="offset points",
                               fontsize=fontsize, annotation_clip=False)  # fmt: skip
            box = note.get_window_extent(renderer)
            rect = (box.x0, box.y0, box.x1, box.y1)
            hits = sum(_overlap(rect, other) for other in placed + markers)
            if best_hits is None or hits < best_hits:
                if best is not None:
                    best[0].remove()
                best, best_hits = (note, rect, (dx, dy)), hits
            else:
                note.remove()
            if hits == 0:
                break
        note, rect, (dx, dy) = best
        if max(abs(dx), abs(dy)) >= LEADER * fontsize:
            note.remove()
            note = ax.annotate(text, (x, y), xytext=(dx, dy), textcoords="offset points",
                               fontsize=fontsize, annotation_clip=False,
                               arrowprops={"arrowstyle": "-", "color": "0.5", "lw": 0.6,
                                           "shrinkA": 1, "shrinkB": 4})  # fmt: skip
        note.set_in_layout(False)
        placed.append(rect)
        out.append(note)
    return out


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def value_bands(values, gap_factor: float = 4.0) -> list[tuple[float, float]]:
    """The ranges of an axis to draw: one, or two (top first: a broken axis) when the values
    fall into two clusters whose gap is more than ``gap_factor`` times the wider cluster's
    spread, where a single axis would squeeze each cluster into a line.

    Parameters
    ----------
    values : array_like
        The values to show (non-finite ones are ignored).
    gap_factor : float
        How much larger than the clusters' spread the gap must be.

    Returns
    -------
    list of (low, high)
        One range, or the upper and the lower cluster's.
    """
    v = np.sort(np.asarray(values, float))
    v = v[np.isfinite(v)]
    if v.size < 3:
        return [(float(v.min()), float(v.max()))] if v.size else [(0.0, 1.0)]
    gaps = np.diff(v)
    cut = int(np.argmax(gaps))
    lower, upper = v[: cut + 1], v[cut + 1 :]
    spread = max(np.ptp(lower), np.ptp(upper))
    if gaps[cut] > gap_factor * spread and gaps[cut] > 0:
        return [(float(upper[0]), float(upper[-1])), (float(lower[0]), float(lower[-1]))]
    return [(float(v[0]), float(v[-1]))]


def padded(low: float, high: float, fraction: float = 0.06) -> tuple[float, float]:
    """``(low, high)`` widened by ``fraction`` of its span on both sides (by a small part of
    its magnitude when it has none), so that markers on the edge stay whole."""
    pad = fraction * (high - low) or max(abs(high), 1.0) * 2e-3
    return low - pad, high + pad


def break_marks(upper, lower) -> None:
    """The strokes of a broken axis between ``upper`` and ``lower`` (stacked axes sharing x),
    the spines between them hidden (matplotlib's broken-axis example)."""
    upper.spines["bottom"].set_visible(False)
    lower.spines["top"].set_visible(False)
    upper.tick_params(axis="x", which="both", bottom=False, labelbottom=False)
    stroke = {"marker": [(-1, -0.5), (1, 0.5)], "markersize": 9, "linestyle": "none",
              "color": "k", "mec": "k", "mew": 0.8, "clip_on": False}  # fmt: skip
    upper.plot([0, 1], [0, 0], transform=upper.transAxes, **stroke)
    lower.plot([0, 1], [1, 1], transform=lower.transAxes, **stroke)

"""Every figure of the reports: Fig. 2 of the paper (closed-loop paths around the obstacles),
paths per initial guess, and the Pareto plots, heatmaps and Monte-Carlo histograms of a sweep.

Each function saves a PNG and returns the closed Figure (tests inspect its axes); colours and
markers come from :mod:`mgmpc.report.style`.
"""

from __future__ import annotations

import math
from itertools import combinations
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.cm import ScalarMappable
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Ellipse, Rectangle
from matplotlib.ticker import LogFormatter

from mgmpc.report.stats import pareto_front
from mgmpc.report.style import (
    MARKERS,
    NEUTRAL,
    log_axis,
    plain_numbers,
    robust_upper,
    row_color,
    short_labels,
)
from mgmpc.report.sweep.layout import break_marks, number_points, padded, value_bands
from mgmpc.store.records import STEPS

FIG2_ROWS = ("standard_n10", "gran", "proposed")
# Paths that coincide stay visible: the first drawn is the widest, each next one narrower.
WIDTHS = (5.0, 3.0, 1.3)
MARGIN = 0.8  # m around the corridor and the start/target


def load_path(run_dir: Path) -> np.ndarray:
    """Closed-loop positions (p_x, p_y) of a run: x_0 ... x_N."""
    df = pd.read_parquet(
        Path(run_dir) / STEPS, columns=["x_p_x", "x_p_y", "x_next_p_x", "x_next_p_y"]
    )
    first = df[["x_p_x", "x_p_y"]].to_numpy()[:1]
    return np.vstack([first, df[["x_next_p_x", "x_next_p_y"]].to_numpy()])


def _scene(ax, obstacles, start, target, y_bound, labels: bool = True) -> None:
    """Obstacles, the corridor |p_y| <= y_bound (outside shaded), start and target."""
    for ob in obstacles:
        ax.add_patch(
            Ellipse(
                (ob["x"], ob["y"]),
                2 * ob["a"],
                2 * ob["b"],
                facecolor="0.85",
                edgecolor="0.3",
                zorder=1,
            )
        )
    x_lo, x_hi = min(start[0], target[0]) - MARGIN, max(start[0], target[0]) + 2 * MARGIN
    for sign in (1, -1):
        ax.axhspan(sign * y_bound, sign * (y_bound + MARGIN), color="0.92", zorder=0)
        ax.axhline(sign * y_bound, color="0.5", lw=0.8, zorder=1)
    ax.plot(*start, marker="o", mfc="w", mec="k", ms=7, ls="none", zorder=5)
    ax.plot(*target, marker="*", color="k", ms=11, ls="none", zorder=5)
    if labels:
        ax.annotate("start", start, xytext=(0, -12), textcoords="offset points", ha="center")
        ax.annotate("target", target, xytext=(0, -14), textcoords="offset points", ha="center")
        ax.text(
            x_lo + 0.2, y_bound - 0.15, f"corridor $p_y = \\pm{y_bound:g}$", va="top", fontsize=7
        )
    ax.set_xlabel("$p_x$ (m)")
    ax.set_ylabel("$p_y$ (m)")
    ax.set_aspect("equal")
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(-y_bound - MARGIN, y_bound + MARGIN)


def _overlay(ax, paths: dict[str, np.ndarray]) -> list[Line2D]:
    """Paths of several rows in one panel, widest first so that coinciding ones stay visible."""
    handles = []
    for (row, p), lw in zip(paths.items(), WIDTHS, strict=False):
        color = row_color(row)
        (h,) = ax.plot(p[:, 0], p[:, 1], "-", lw=lw, color=color, alpha=0.85, label=row, zorder=3)
        handles.append(h)
    return handles


def _paths(run_of: dict, rows) -> dict[str, np.ndarray]:
    return {row: load_path(run_of[row]) for row in rows if row in run_of}


def _start(paths: dict[str, np.ndarray]) -> np.ndarray:
    return next(iter(paths.values()))[0]


def trajectories(
    table: pd.DataFrame, runs: pd.DataFrame, obstacles, target, y_bound, path: Path, title: str
) -> Figure:
    """Fig. 2 (its three rows overlaid) above one small panel per Table I row, the other rows in
    grey behind it; saved to ``path``.

    Returns
    -------
    Figure
        The (closed) figure, for inspection.
    """
    run_of = dict(zip(runs["controller"], runs["run_dir"], strict=True))
    rows = [r for r in table["controller"] if r in run_of]
    paths = _paths(run_of, rows)
    start = _start(paths)
    ncols = 4
    nrows = -(-len(rows) // ncols)
    fig = plt.figure(figsize=(12, 4.6 + 1.9 * nrows), layout="constrained")
    grid = fig.add_gridspec(nrows + 1, ncols, height_ratios=[2.6] + [1] * nrows)
    top = fig.add_subplot(grid[0, :])
    _scene(top, obstacles, start, target, y_bound)
    _overlay(top, {r: paths[r] for r in FIG2_ROWS if r in paths})
    top.legend(loc="lower right", fontsize=8, title="widest drawn first")
    top.set_title(f"Fig. 2 rows, {title}")
    cost = dict(zip(table["controller"], table["cost"], strict=True))
    side = dict(zip(table["controller"], table["side"], strict=True))
    for i, row in enumerate(rows):
        ax = fig.add_subplot(grid[1 + i // ncols, i % ncols])
        _scene(ax, obstacles, start, target, y_bound, labels=False)
        for other in rows:
            if other != row:
                ax.plot(*paths[other].T, color="0.7", lw=0.8, zorder=2)
        ax.plot(*paths[row].T, ".-", ms=2.5, lw=1.4, color=row_color(row), zorder=3)
        ax.set_title(f"{row}: {side[row]}, V* {cost[row]:.0f}", color=row_color(row), fontsize=9)
        ax.tick_params(labelsize=7)
    fig.suptitle("Closed-loop paths (50 steps of 0.2 s); small panels: each row, others grey")
    fig.savefig(path)
    plt.close(fig)
    return fig


def guess_paths(runs: pd.DataFrame, obstacles, target, y_bound, path: Path) -> Figure:
    """One panel per initial-guess strategy with the paths of the paper's Fig. 2 rows; saved to
    ``path``.

    Returns
    -------
    Figure
        The (closed) figure, for inspection.
    """
    strategies = sorted(set(runs["method"]))  # the globally optimal MPC is one more
    ncols = min(2, len(strategies))
    nrows = -(-len(strategies) // ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(5.4 * ncols, 0.9 + 3.0 * nrows), layout="compressed", squeeze=False
    )
    handles: list[Line2D] = []
    for ax, guess in zip(axes.ravel(), strategies, strict=False):
        sel = runs[runs["method"] == guess].drop_duplicates("controller", keep="last")
        paths = _paths(dict(zip(sel["controller"], sel["run_dir"], strict=True)), FIG2_ROWS)
        if not paths:
            ax.set_axis_off()
            continue
        _scene(ax, obstacles, _start(paths), target, y_bound, labels=False)
        drawn = _overlay(ax, paths)
        handles = drawn if len(drawn) > len(handles) else handles
        ax.set_title("globally optimal MPC" if guess == "global" else f"initial guess '{guess}'")
    for ax in axes.ravel()[len(strategies) :]:
        ax.set_axis_off()
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8)
    fig.suptitle("Paths of the Fig. 2 rows per initial-guess strategy (widest drawn first)")
    fig.savefig(path)
    plt.close(fig)
    return fig


# --- sweeps ------------------------------------------------------------------------------------

# Heatmap metrics: title and format of a cell.
METRICS = {
    "cost": ("V* (closed-loop cost)", "{:.0f}"),
    "solve_ms_mean": ("mean solve time per step (ms, timing)", "{:.1f}"),
}
MAX_MARKERS = len(MARKERS)


def _text(values):
    """Values as text, a missing one as "–" (pandas' ``astype(str)`` keeps NaN as NaN), a
    number as it reads (8, 0.4)."""
    return values.astype(object).map(_cell)


def _cell(v) -> str:
    if v is None or (isinstance(v, float) and np.isnan(v)):
        return "–"
    return f"{v:g}" if isinstance(v, float) else str(v)  # k_s 8, not 8.0


def _variants(table: pd.DataFrame, keys: list[str]) -> tuple[pd.Series, str]:
    """A marker class per group: the combination of ``keys`` when few, else the first key."""
    labels = short_labels(keys)
    if not keys:
        return pd.Series([""] * len(table), index=table.index), ""
    combo = _text(table[keys]).agg(" / ".join, axis=1)
    if combo.nunique() <= MAX_MARKERS:
        return combo, " / ".join(labels[k] for k in keys)
    first = _text(table[keys[0]])
    if first.nunique() <= MAX_MARKERS:
        return first, labels[keys[0]]
    return pd.Series([""] * len(table), index=table.index), ""


def plot_pareto(table: pd.DataFrame, keys: list[str], path: Path, note: str) -> Figure:
    """V* against mean solve time, one point per group (colour: the controller, marker: the
    other swept keys); Pareto-efficient groups filled, numbered and listed beside the plot.

    The front is taken among the groups whose every loop reached the target without entering
    an obstacle (``reached_pct``, ``collisions`` where the table has them): the V* of a loop
    that stopped short is not the cost of the task, however low. The others are drawn hollow
    and counted in the title.

    Parameters
    ----------
    table : DataFrame
        One row per group (:func:`mgmpc.report.sweep.aggregate.group_table`).
    keys : list of str
        The group keys, the controller first if it was swept.
    path : Path
        Where the PNG goes.
    note : str
        Appended to the x label (e.g. "contended cores").

    Returns
    -------
    Figure
        The (closed) figure, for inspection.
    """
    x, y = table["solve_ms_mean"].to_numpy(float), table["cost_mean"].to_numpy(float)
    done = np.ones(len(table), bool)
    if "reached_pct" in table:
        done &= table["reached_pct"].to_numpy(float) == 100
    if "collisions" in table:
        done &= table["collisions"].to_numpy(float) == 0
    front = np.zeros(len(table), bool)
    front[done] = pareto_front(y[done], x[done])
    by_ctrl = bool(keys) and keys[0] == "controller"
    variant_keys = keys[1:] if by_ctrl else list(keys)
    variant, variant_title = _variants(table, variant_keys)
    ctrl = _text(table["controller"]) if by_ctrl else pd.Series([""] * len(table))
    others: list[str] = []
    colour = {c: (row_color(c, others) if c else NEUTRAL) for c in dict.fromkeys(ctrl)}
    marker = {v: MARKERS[i % MAX_MARKERS] for i, v in enumerate(dict.fromkeys(variant))}
    fig = plt.figure(figsize=(11, 6), layout="constrained")
    grid = fig.add_gridspec(1, 2, width_ratios=[2.2, 1])
    bands = value_bands(y)  # two: a broken V* axis, each cluster of values readable
    if len(bands) == 2:
        n_upper, n_lower = (int(((y >= lo) & (y <= hi)).sum()) for lo, hi in bands)
        cells = grid[0].subgridspec(2, 1, height_ratios=[1, 3 if n_lower >= n_upper else 1],
                                    hspace=0.04)  # fmt: skip
        upper = fig.add_subplot(cells[0])
        ax = fig.add_subplot(cells[1], sharex=upper)
        axes = [upper, ax]
    else:
        ax = fig.add_subplot(grid[0])
        axes = [ax]
    side = fig.add_subplot(grid[1])
    for panel in axes:
        for c, v in dict.fromkeys(zip(ctrl, variant, strict=True)):
            sel = ((ctrl == c) & (variant == v)).to_numpy()
            for on_front in (False, True):
                pick = sel & (front == on_front)
                panel.scatter(
                    x[pick],
                    y[pick],
                    marker=marker[v],
                    s=46,
                    facecolors=colour[c] if on_front else "none",
                    edgecolors=colour[c],
                    linewidths=1.2,
                    zorder=3 if on_front else 2,
                )
    top = robust_upper(y) if len(bands) == 1 else y.max()
    above = y > top
    # named in the title, not over the markers it would hide
    above_note = (
        f"\n▲ on the top edge: {above.sum()} group{'s' if above.sum() != 1 else ''} above the "
        f"plot (V* up to {y.max():.0f})"
    )
    if above.any():  # outliers would squeeze the rest into a line: drawn on the top edge
        pad = 0.04 * (top - y.min())
        ax.set_ylim(y.min() - pad, top + 2 * pad)
        ax.scatter(x[above], np.full(above.sum(), top + 1.6 * pad), marker="^", s=30,
                   color=[colour[c] for c in ctrl[above]], zorder=3)  # fmt: skip
    elif len(bands) == 2:
        for panel, band in zip(axes, bands, strict=True):
            panel.set_ylim(*padded(*band, fraction=0.15))
        break_marks(*axes)
    order = np.flatnonzero(front)[np.argsort(x[front])]
    listing = []
    numbers: dict = {id(panel): [] for panel in axes}
    for panel in axes:
        panel.plot(x[order], y[order], color="0.4", lw=0.8, ls="--", zorder=1)
    for n, i in enumerate(order, 1):
        where = next((p for p, b in zip(axes, bands, strict=True) if b[0] <= y[i] <= b[1]), ax)
        numbers[id(where)].append((x[i], y[i], str(n)))
        row = table.iloc[i]
        what = " / ".join(_text(pd.Series([row[k] for k in variant_keys])))
        who = ": ".join(p for p in (row["controller"] if by_ctrl else "", what) if p) or "all"
        listing.append(f"{n}. {who}\n    {x[i]:.3g} ms, V* {y[i]:.0f}")
    log_x = x.min() > 0 and x.max() / x.min() > 5
    for panel in axes:
        if log_x:
            log_axis(panel)
        else:
            plain_numbers(panel.xaxis)
        plain_numbers(panel.yaxis)
        panel.grid(True, which="both", alpha=0.25)
    ax.set_xlabel(
        "mean solve time per step (ms" + (", log scale" if log_x else "") + "; timing, varies "
        "between runs" + (f"; {note}" if note else "") + ")"
    )
    ax.set_ylabel("V* (closed-loop cost, mean over the group)")
    short = int((~done).sum())
    short_note = (
        f"\n{short} group{'s' if short != 1 else ''} off the front (hollow): a loop missed the "
        "target or entered an obstacle"
    )
    axes[0].set_title(
        "Cost against computational effort (filled: Pareto-efficient, dashed: front)"
        + (short_note if short else "")
        + (above_note if above.any() else "")
        + ("\nV* axis broken: two clusters of values" if len(axes) == 2 else "")
    )
    if len(axes) == 2:
        axes[0].set_ylabel("V*")
        axes[0].set_xlabel(" ")  # the shared x axis is labelled below
    side.set_axis_off()
    handles = [Line2D([], [], ls="none", marker="o", color=colour[c], label=c) for c in colour if c]
    if handles:
        first = side.legend(
            handles=handles, loc="upper left", title="controller", fontsize=8, frameon=False
        )
        side.add_artist(first)
    shapes = [
        Line2D([], [], ls="none", marker=marker[v], mfc="none", mec="0.2", label=v)
        for v in marker
        if v
    ]
    if shapes:
        side.legend(
            handles=shapes,
            loc="center left",
            title=variant_title,
            fontsize=7,
            frameon=False,
            bbox_to_anchor=(0, 0.45),
        )
    side.text(
        0,
        0.22,
        "Pareto front (numbers in the plot)"
        + (f"\n({' / '.join(short_labels(variant_keys).values())})" if variant_keys else "")
        + ":\n"
        + ("\n".join(listing[:12]) or "none: no group's loops all reached the target"),
        va="top",
        fontsize=7,
        family="monospace",
        transform=side.transAxes,
    )
    for panel in axes:  # last: placed where the finished layout puts the points
        number_points(panel, numbers[id(panel)])
    fig.savefig(path)
    plt.close(fig)
    return fig


def _order(values) -> list:
    """Numbers in numeric order, anything else as given."""
    try:
        return sorted(values, key=float)
    except (TypeError, ValueError):
        return list(values)


def _text_colour(rgba) -> str:
    """Black on light cells, white on dark ones (relative luminance)."""
    r, g, b = rgba[:3]
    return "k" if 0.2126 * r + 0.7152 * g + 0.0722 * b > 0.5 else "w"


# The stripes of a heatmap cell whose runs pass the side obstacle on different sides, top down.
SIDES = ("above", "none", "below")


def median_run(values) -> float:
    """The median of ``values`` that one of them is: of an even count the lower middle one (the
    mean of the two middle values would be a V* no closed loop had)."""
    v = np.sort(np.asarray(values, float))
    v = v[np.isfinite(v)]
    return float(v[(v.size - 1) // 2]) if v.size else math.nan


def _cell_values(sub: pd.DataFrame, a: str, b: str, metric: str) -> dict:
    """``(value of a, value of b) -> [(side, median run), ...]``: one entry per side the cell's
    runs passed (one entry, side ``""``, when they agree or no side is recorded)."""
    cells = {}
    for (va, vb), grp in sub.groupby([f"ov.{a}", f"ov.{b}"], sort=False, dropna=False):
        sides = grp["side"].astype(str) if "side" in grp else pd.Series("", index=grp.index)
        if sides.nunique() == 1:
            cells[va, vb] = [("", median_run(grp[metric]))]
        else:
            order = [s for s in SIDES if s in set(sides)] + sorted(set(sides) - set(SIDES))
            cells[va, vb] = [(s, median_run(grp.loc[sides == s, metric])) for s in order]
    return cells


def _draw_cells(ax, cells: dict, rows: list, cols: list, cmap, norm, fmt: str) -> None:
    """Each cell as a coloured square with its value, split into one stripe per side when its
    runs passed the side obstacle on different sides."""
    for (va, vb), parts in cells.items():
        r, q = rows.index(va), cols.index(vb)
        height = 1.0 / len(parts)
        for n, (side, v) in enumerate(parts):
            if not np.isfinite(v):
                continue
            top = r - 0.5 + n * height
            colour = cmap(norm(v))
            ax.add_patch(Rectangle((q - 0.5, top), 1.0, height, facecolor=colour, lw=0))
            text = f"{side} {fmt.format(v)}" if side else fmt.format(v)
            if n:  # a white line between the stripes of a split cell
                ax.plot([q - 0.5, q + 0.5], [top, top], color="w", lw=1.5)
            ax.text(q, top + height / 2, text, ha="center", va="center", fontsize=7,
                    color=_text_colour(colour))  # fmt: skip
    ax.set_xlim(-0.5, len(cols) - 0.5)
    ax.set_ylim(len(rows) - 0.5, -0.5)  # the first row on top, as in a table


def heatmaps(runs: pd.DataFrame, keys: list[str]) -> dict[str, Figure]:
    """Per metric one figure of the median run over every pair of swept keys besides the
    controller (up to three pairs), one panel per controller and pair, one colour scale for all
    panels of a figure.

    A cell shows the median run of its runs (:func:`median_run`: a value some run had); where
    they passed the side obstacle on different sides, the cell is split into one stripe per
    side, each with the median run of that side, never a value between two paths.

    Parameters
    ----------
    runs : DataFrame
        The runs (:func:`mgmpc.report.sweep.aggregate.load_runs`).
    keys : list of str
        Swept keys; replicate keys (Monte-Carlo index, seeds) must be left out by the caller.

    Returns
    -------
    dict
        Metric -> open Figure (empty when fewer than two keys besides the controller were
        swept).
    """
    ok = runs[runs["status"] != "rejected"]
    others = [k for k in keys if k != "controller"]
    pairs = list(combinations(others, 2))[:3]
    if not pairs:
        return {}
    labels = short_labels(others)
    ctrls = list(dict.fromkeys(ok["ov.controller"])) if "ov.controller" in ok else ["all"]
    panels = [(c, p) for c in ctrls for p in pairs]
    ncols = len(pairs) if len(pairs) > 1 else min(4, len(panels))
    nrows = -(-len(panels) // ncols)
    # every value of a key on every panel's axis, also where a controller's runs lack one
    values_of = {k: _order(dict.fromkeys(ok[f"ov.{k}"])) for k in others}
    out = {}
    for metric, (title, fmt) in METRICS.items():
        panel_cells = []
        for c, (a, b) in panels:
            sub = ok if c == "all" else ok[ok["ov.controller"] == c]
            panel_cells.append(_cell_values(sub, a, b, metric))
        values = np.array([v for cells in panel_cells for parts in cells.values()
                           for _, v in parts], float)  # fmt: skip
        values = values[np.isfinite(values)]
        lo, hi = float(values.min()), robust_upper(values)
        clipped = bool((values > hi).any())
        norm = (
            LogNorm(lo, hi) if lo > 0 and hi / lo > 10 else Normalize(lo, hi if hi > lo else lo + 1)
        )
        cmap = plt.get_cmap("viridis")
        fig, axes = plt.subplots(
            nrows,
            ncols,
            figsize=(3.6 * ncols + 1.2, 2.9 * nrows + 0.8),
            squeeze=False,
            layout="constrained",
        )
        split = False
        for ax, (c, (a, b)), cells in zip(axes.ravel(), panels, panel_cells, strict=False):
            rows, cols = values_of[a], values_of[b]
            _draw_cells(ax, cells, rows, cols, cmap, norm, fmt)
            split = split or any(len(parts) > 1 for parts in cells.values())
            ticks = [_cell(v) for v in cols]
            crowded = sum(len(t) for t in ticks) > 30  # long names (readings) would overlap
            ax.set_xticks(
                range(len(cols)), ticks, fontsize=7,
                rotation=25 if crowded else 0, ha="right" if crowded else "center",
            )  # fmt: skip
            ax.set_yticks(range(len(rows)), [_cell(v) for v in rows], fontsize=7)
            ax.set_xlabel(labels[b], fontsize=8)
            ax.set_ylabel(labels[a], fontsize=8)
            ax.set_title(c, fontsize=9, color=row_color(c) if c != "all" else "k")
        for ax in axes.ravel()[len(panels) :]:
            ax.set_axis_off()
        bar = fig.colorbar(
            ScalarMappable(norm, cmap),
            ax=axes,
            shrink=0.7,
            extend="max" if clipped else "neither",
            label=title + (f" (cells above {fmt.format(hi)}: top colour)" if clipped else ""),
        )
        if isinstance(norm, LogNorm):
            bar.ax.yaxis.set_major_formatter(LogFormatter(labelOnlyBase=False))
        else:
            plain_numbers(bar.ax.yaxis)
        fig.suptitle(
            f"{title}: the median run per cell, one colour scale for every panel"
            + ("\ncells split by the side their runs passed the side obstacle" if split else "")
        )
        out[metric] = fig
    return out


def plot_heatmaps(runs: pd.DataFrame, keys: list[str], out: Path) -> list[Path]:
    """Save :func:`heatmaps` as ``out/heatmap_<metric>.png``; return the files written."""
    paths = []
    for metric, fig in heatmaps(runs, keys).items():
        paths.append(out / f"heatmap_{metric}.png")
        fig.savefig(paths[-1])
        plt.close(fig)
    return paths


def _mc_title(name: str, pairs: dict) -> tuple[str, str, str]:
    """Title of a Monte-Carlo ratio and its pair of rows (the bars take the first's colour, their
    edges the second's)."""
    if name not in pairs:
        return name.replace("_", " "), "", ""
    a, b = pairs[name]
    if name.startswith("time_"):
        return f"solve time {a} / {b} (timing)", a, b
    return f"V*({a}) / V*({b})", a, b


def plot_montecarlo(mc: dict, path: Path) -> Figure:
    """Histograms of the per-scenario ratios (mean and bootstrap 95 % CI), and the shares of
    scenarios where two controllers pass the circle on different sides; saved to ``path``.

    Returns
    -------
    Figure
        The (closed) figure, for inspection.
    """
    frame, stats = mc["per_scenario"], mc["stats"].set_index("quantity")
    ratios = [c for c in frame.columns if "ratio" in c]
    # the share panels: the side of the side obstacle where it can be passed on either side,
    # the lanes driven where the scenario has lanes
    panels = [
        (family, title, ylabel)
        for family, title, ylabel, shown in (
            ("path_changed_", "passed the side obstacle on different sides",
             "% of scenarios (both passed it)", mc.get("two_sided", True)),
            ("lanes_differ_", "drove different sequences of lanes", "% of scenarios", True),
        )
        if shown and any(c.startswith(family) for c in frame.columns)
    ]  # fmt: skip
    n = len(ratios) + len(panels)
    ncols = min(3, max(n, 1))
    nrows = max(1, math.ceil(n / ncols))
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(4.6 * ncols, 3.6 * nrows), squeeze=False, layout="constrained"
    )
    flat = list(axes.ravel())
    for ax, name in zip(flat, ratios, strict=False):
        col = frame[name].dropna()
        col = col[col > 0]
        title, row, other = _mc_title(name, mc.get("pairs", {}))
        if col.empty:
            ax.set_title(title, fontsize=9)
            ax.text(0.5, 0.5, "no scenario with this ratio", ha="center", transform=ax.transAxes)
            ax.set_axis_off()
            continue
        # solve-time ratios are skewed by a few slow runs, V* ratios where the other's V* is small
        spread = col.max() > col.min()
        log_x = spread and (name.startswith("time_") or col.max() > 10 * col.min())
        # np.unique: geomspace of nearly equal ends can round to edges that step backwards
        bins = np.unique(np.geomspace(col.min(), col.max(), 30)) if log_x else 30
        ax.hist(col, bins=bins, color=row_color(row) if row else NEUTRAL, alpha=0.75,
                edgecolor=row_color(other) if other else "none", linewidth=1.0)  # fmt: skip
        if log_x:
            log_axis(ax)
        else:
            plain_numbers(ax.xaxis)
        s = stats.loc[name]
        ax.axvspan(s["mean_ci_low"], s["mean_ci_high"], color="k", alpha=0.2, label="95 % CI")
        ax.axvline(s["mean"], color="k", lw=1.2, label=f"mean {s['mean']:.3f}")
        ax.axvline(s["median"], color="k", ls="--", lw=1, label=f"median {s['median']:.3f}")
        ax.axvline(1.0, color="0.3", ls=":", lw=1, label="1 (equal)")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("ratio per scenario" + (" (log scale)" if log_x else ""))
        ax.set_ylabel("scenarios")
        ax.legend(fontsize=7)
    for ax, (family, title, ylabel) in zip(flat[len(ratios) :], panels, strict=False):
        shares = [c for c in frame.columns if c.startswith(family)]
        st = stats.loc[shares]
        err = np.vstack([st["mean"] - st["mean_ci_low"], st["mean_ci_high"] - st["mean"]])
        ax.bar(range(len(shares)), 100 * st["mean"], yerr=100 * err, color=NEUTRAL, capsize=4)
        labels = [c.removeprefix(family).replace("_vs_", " vs ") for c in shares]
        ax.set_xticks(range(len(shares)), labels, fontsize=7, rotation=15, ha="right")
        ax.set_ylim(bottom=0, top=max(5.0, 1.15 * float(100 * st["mean_ci_high"].max())))
        ax.set_xlabel("pair of controllers")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{title} (bars: 95 % CI)", fontsize=9)
    for ax in flat[n:]:
        ax.set_axis_off()
    fig.suptitle(
        f"Monte-Carlo: {len(frame)} scenarios solved by every controller, "
        f"{mc['rejected']} draws rejected; a ratio's bars in the first controller's colour, "
        "edged in the second's"
    )
    fig.savefig(path)
    plt.close(fig)
    return fig

"""Report sections on the path claim: the ground truth per run, the margin between the sides
over the closed loop, and how robust each row's side is to the local solver's details.

The inputs are the ``results.parquet`` rows of a sweep
(:func:`mgmpc.report.sweep.aggregate.load_runs`) and, for the figure, each run's ``steps.parquet``
with the ``gt_*`` columns written by :mod:`mgmpc.closed_loop.ground_truth`.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from scipy.stats import binomtest

from mgmpc.store.records import STEPS

DEFAULT_READING = "default"
SIDE_COLOURS = {"above": "tab:red", "below": "tab:blue", "none": "0.6", "mixed": "tab:purple"}
GT_COLUMNS = [
    "controller",
    "reading",
    "covered_s",
    "side",
    "cost",
    "gt_loop_side",
    "gt_loop_cost",
    "gt_deciding_step",
    "gt_preferred_at_decision",
    "gt_margin_at_decision_pct",
    "gt_flips",
    "gt_steps_other_side",
    "gt_max_suboptimality_pct",
    "gt_steps_not_optimal",
    "gt_max_gap",
]


def has_ground_truth(runs: pd.DataFrame) -> bool:
    """Whether the sweep's runs carry the ground truth (``analysis.global_reference``)."""
    return "gt_loop_side" in runs and runs["gt_loop_side"].notna().any()


def readings(runs: pd.DataFrame) -> pd.Series:
    """The reading of every run (``reading=<name>`` override), ``default`` where none was set."""
    if "ov.reading" not in runs:
        return pd.Series(DEFAULT_READING, index=runs.index)
    return runs["ov.reading"].fillna(DEFAULT_READING).astype(str)


def ground_truth_table(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per run with a ground truth: the local loop's side and V* beside the globally
    optimal loop's, and the figures of the decision (see
    :func:`mgmpc.closed_loop.ground_truth.summarize`)."""
    sel = runs[runs["gt_loop_side"].notna()].assign(reading=readings(runs))
    return sel[[c for c in GT_COLUMNS if c in sel]].reset_index(drop=True)


def side_shares(runs: pd.DataFrame, side: str = "below", by: str | None = None) -> pd.DataFrame:
    """Per controller (and per value of the column ``by``): closed loops that pass the side
    obstacle on ``side``, with an exact (Clopper-Pearson) 95 % interval of the share."""
    out = []
    ok = runs[runs["status"] != "rejected"]
    keys = ["controller"] + ([by] if by else [])
    for vals, grp in ok.groupby(keys, sort=False):
        vals = vals if isinstance(vals, tuple) else (vals,)
        counts = grp["side"].value_counts()
        n, k = len(grp), int(counts.get(side, 0))
        ci = binomtest(k, n).proportion_ci(0.95, method="exact")
        out.append(
            {
                **dict(zip(keys, vals, strict=True)),
                "loops": n,
                "above": int(counts.get("above", 0)),
                "below": int(counts.get("below", 0)),
                "none": int(counts.get("none", 0)),
                f"share_{side}_pct": 100.0 * k / n,
                "ci_low_pct": 100.0 * ci.low,
                "ci_high_pct": 100.0 * ci.high,
            }
        )
    return pd.DataFrame(out)


def plot_margins(runs: pd.DataFrame, path: Path, reading: str = DEFAULT_READING) -> bool:
    """One panel per controller (runs of ``reading``): the margin between the sides over the
    closed loop, each step marked with the side of the local plan. False if nothing to plot."""
    sel = runs[(readings(runs) == reading) & runs["gt_loop_side"].notna()]
    sel = sel.drop_duplicates("controller", keep="last")
    if sel.empty:
        return False
    n = len(sel)
    ncols = 2
    nrows = math.ceil(n / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(11, 2.6 * nrows), squeeze=False, sharex=True, layout="constrained"
    )
    for ax, (_, run) in zip(axes.ravel(), sel.iterrows(), strict=False):
        steps = pd.read_parquet(Path(run["run_dir"]) / STEPS)
        margin = steps["gt_margin_pct"].to_numpy(float)
        ax.axhline(0.0, color="0.3", lw=0.8)
        ax.plot(steps["step"], margin, color="0.5", lw=1.0, zorder=1)
        for side, colour in SIDE_COLOURS.items():
            pick = (steps["local_side"] == side).to_numpy() & np.isfinite(margin)
            if pick.any():
                ax.scatter(steps["step"][pick], margin[pick], s=14, color=colour, zorder=2,
                           label=f"local plan {side}")  # fmt: skip
        out_of_reach = ~np.isfinite(margin) & (steps["gt_status"] == "OPTIMAL").to_numpy()
        if out_of_reach.any():
            ax.scatter(steps["step"][out_of_reach], np.zeros(out_of_reach.sum()), marker="|",
                       color="0.2", s=40, zorder=2, label="one side out of reach")  # fmt: skip
        decide = run.get("gt_deciding_step")
        if decide is not None and np.isfinite(decide):
            ax.axvline(decide, color="k", ls=":", lw=1)
        ax.set_yscale("symlog", linthresh=0.1)
        ax.set_title(
            f"{run['controller']}: local loop {run['side']} (V* {run['cost']:.0f}),\n"
            f"global loop {run['gt_loop_side']} (V* {run['gt_loop_cost']:.0f})",
            fontsize=9,
        )
        ax.set_ylabel("margin J_above - J_below\n(% of J*; > 0: below cheaper)", fontsize=7)
        ax.margins(y=0.08)  # the last finite margin stays inside the frame
        ax.tick_params(labelsize=7)
    for i, ax in enumerate(axes.ravel()):
        if i >= n:
            ax.axis("off")
        elif i + ncols >= n:  # no panel below it: the shared step axis is labelled here
            ax.set_xlabel("closed-loop step")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    for ax in axes.ravel()[1:n]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize=8)
    fig.suptitle(
        f"Margin between passing the circle above and below, per step (reading '{reading}'); "
        "dotted: the step the local plan first passes it",
        fontsize=10,
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True

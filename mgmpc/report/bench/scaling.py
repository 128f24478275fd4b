"""The horizon-scaling study (benchmarks/test_bench_scaling.py): time per step against n_vars per
backend, fitted exponents with intervals, and its figure reports/scaling_<first>.png.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from mgmpc.report.bench.common import BACKENDS, FIRST_GUESS, ci_text, fit_exponent, in_order
from mgmpc.report.stats import bootstrap_ci


def scaling(scal: dict) -> tuple[pd.DataFrame, dict]:
    recs = [
        {
            "backend": be,
            "k_s": k,
            "n_vars": s["n_vars"],
            "median_ms": 1e3 * s["median_solve_s"],
            "iters_mean": s["iterations_mean"],
            # the first step's multi-start sums the iterations of all starts: use the median
            "iters_median": s.get("iterations_median", s["iterations_mean"]),
            "failures": s["failures"],
            "cost": s["cost"],
        }
        for (be, k), s in scal.items()
    ]
    df = pd.DataFrame(recs).sort_values(["backend", "k_s"])
    df["ms_per_iter"] = df["median_ms"] / df["iters_median"]
    exps = {
        be: fit_exponent(g["n_vars"].to_numpy(float), g["median_ms"].to_numpy(float))
        for be, g in df.groupby("backend")
        if len(g) >= 2
    }
    return df, exps


def exponent_intervals(scal: dict, seed: int = 0, n: int = 2000) -> dict:
    """95 % bootstrap interval of each backend's fitted exponent: the per-step solve times at
    every k_s resampled independently, their medians refitted."""
    out = {}
    for be in {b for b, _ in scal}:
        pts = sorted(
            (s["n_vars"], np.asarray(s.get("solve_s", []))) for (b, _), s in scal.items() if b == be
        )
        if len(pts) < 2 or any(t.size == 0 for _, t in pts):
            continue
        x = np.log([p[0] for p in pts])

        def slope(*times, axis=-1, x=x):
            logs = np.log(np.stack([np.median(t, axis=axis) for t in times]))  # (points, ...)
            return np.polyfit(x, logs.reshape(len(x), -1), 1)[0].reshape(logs.shape[1:])

        _, lo, hi = bootstrap_ci([t for _, t in pts], slope, n_resamples=n, seed=seed)
        out[be] = (lo, hi)
    return out


def per_iteration_exponents(df: pd.DataFrame) -> dict:
    """Fitted exponent of the time per iteration (median per-step time / mean iterations)."""
    return {
        be: fit_exponent(g["n_vars"].to_numpy(float), g["ms_per_iter"].to_numpy(float))
        for be, g in df.groupby("backend")
        if len(g) >= 2
    }


def scaling_plot(df: pd.DataFrame, exps: dict, out: Path, protocol: str) -> plt.Figure:
    """Median solve time over decision variables per backend (log-log); saved to ``out``."""
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for be in in_order(df["backend"].unique(), BACKENDS):
        g = df[df["backend"] == be]
        ax.loglog(
            g["n_vars"], g["median_ms"], "o-", label=f"{be} (slope {exps.get(be, math.nan):.2f})"
        )
    n = np.array([df["n_vars"].min(), df["n_vars"].max()], float)
    base = df[df["n_vars"] == df["n_vars"].min()]["median_ms"].min()
    ax.loglog(n, base * n / n[0], "k:", lw=1, label="linear reference")
    ax.set_xlabel("decision variables")
    ax.set_ylabel("median solve time per step (ms)")
    ax.set_title(f"proposed row, k_s = 10 ... 160, coarse tail 0.3 k_s\n{protocol}", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return fig


def scaling_section(scal_by_first: dict, out_dir: Path) -> list[str]:
    first_scal = next(iter(next(iter(scal_by_first.values())).values()))
    L = [
        "## Horizon scaling",
        "",
        "proposed row with k_s ∈ {10, 20, 40, 80, 160} detailed steps and 0.3·k_s coarse steps "
        f"of 0.4 s; median per-step solve time (ms) over {first_scal['rounds']} closed loops of "
        f"{first_scal['steps']} steps per backend, the backends interleaved in a rotated order "
        "within each round. `n_vars` is per k_s (same layout for every backend). Fitted "
        "exponent: slope of log(time) over log(n_vars), 95 % bootstrap interval over the "
        "per-step times. Two protocols for the first step (the only one without a previous "
        "solution to shift): from `hold`, on long horizons fatrop's first solve ends in a poor "
        "local optimum (a detour back around the circle) that the shifted guesses then carry "
        "into every later plan; from the best homotopy guess every backend follows IPOPT's "
        "plans, so the second protocol compares the backends on the same problems.",
        "",
    ]
    for first, scal in scal_by_first.items():
        df, exps = scaling(scal)
        ex_ci = exponent_intervals(scal)
        it_exps = per_iteration_exponents(df)
        wide = df.pivot(index=["k_s", "n_vars"], columns="backend", values="median_ms")
        wide = wide[in_order(wide.columns, BACKENDS)].reset_index()
        wide[["k_s", "n_vars"]] = wide[["k_s", "n_vars"]].astype(int).astype(str)
        iters = df.pivot(index=["k_s"], columns="backend", values="iters_median")
        iters = iters[in_order(iters.columns, BACKENDS)].reset_index()
        iters["k_s"] = iters["k_s"].astype(int).astype(str)
        ref = df[df["backend"] == "ipopt"].set_index("k_s")["cost"]
        dev = df.assign(d=100 * (df["cost"] / df["k_s"].map(ref) - 1))
        dev = dev.pivot(index="k_s", columns="backend", values="d")
        dev = dev[in_order(dev.columns, BACKENDS)].reset_index()
        dev["k_s"] = dev["k_s"].astype(int).astype(str)
        png = f"scaling_{first}.png"
        scaling_plot(df, exps, out_dir / png, FIRST_GUESS.get(first, first))
        L += [
            f"### {FIRST_GUESS.get(first, first)}",
            "",
            wide.to_markdown(index=False, floatfmt=".3g"),
            "",
            "Median iterations per step (time per iteration below: median time / median "
            "iterations):",
            "",
            iters.to_markdown(index=False, floatfmt=".1f"),
            "",
            "Closed-loop cost of the 10 steps relative to IPOPT's (%; 0: the same plans applied):",
            "",
            dev.to_markdown(index=False, floatfmt=".2f"),
            "",
            "| backend | fitted exponent, time per step [95 % CI] | time per iteration | "
            "failed solves |",
            "|:--|--:|--:|--:|",
            *[
                f"| {be} | {exps[be]:.2f} {ci_text(ex_ci.get(be))} | {it_exps[be]:.2f} | "
                f"{int(df[df['backend'] == be]['failures'].sum())} |"
                for be in in_order(exps, BACKENDS)
            ],
            "",
            f"![scaling]({png})",
            "",
        ]
    return L

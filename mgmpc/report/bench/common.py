"""Loading a pytest-benchmark run of ``benchmarks/``, and what the sections of reports/bench.md
share: rows and backends in order, per-loop statistics, ratio intervals, number formats.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from mgmpc.config import REPO, SOLVER_NAMES
from mgmpc.report.stats import bootstrap_ci, ratio_of_means
from mgmpc.report.sweep.tables import TABLE1_ROWS, load_paper

DEFAULT_JSON = REPO / "reports" / "bench" / "latest.json"


ROWS = list(TABLE1_ROWS)


BACKENDS = list(SOLVER_NAMES)


# Backends that exploit the stage structure, whose per-step time should grow linearly
STRUCTURED = ("fatrop", "codegen", "fatrop_c", "sqp_hpipm")


# First-step protocols of the scaling study (benchmarks/test_bench_scaling.py)
FIRST_GUESS = {
    "hold": "first step from `hold` (the default, as Table I)",
    "multistart": "first step from the best homotopy guess (`guess.first=multistart`)",
}


# The paper's effort figures come from its one data file, never from code.
PAPER_EFFORT = {
    row: float(ref["effort_pct"])
    for row, ref in load_paper(REPO / "conf" / "paper" / "table1.yaml").items()
    if "effort_pct" in ref
}


PAPER_RATIO = PAPER_EFFORT["proposed"] / PAPER_EFFORT["gran"]


AGREE_REL = 5e-3  # V* within 0.5 %


N_BOOT = 4000


def load(path: Path) -> dict:
    data = json.loads(Path(path).read_text())
    out: dict = {
        "solve": {},
        "loop": {},
        "scaling": {},
        "peers": {},
        "effort": {},
        "versus": {},
        "effort_tr": {},
        "candidates": {},
        "vehicle": {},
        "overhead": {},
        "meta": {},
    }
    for b in data["benchmarks"]:
        info, group = b["extra_info"], b["group"] or ""
        kind = group.split(":", 1)[0]
        if kind == "solve":
            out["solve"][(info["row"], info["backend"])] = {**info, "stats": b["stats"]}
        elif kind == "loop":
            out["loop"][(info["row"], info["backend"])] = info
        elif kind == "scaling":
            for be, res in info["backends"].items():
                out["scaling"].setdefault(info["first"], {})[(be, info["k_s"])] = {
                    **res,
                    "rounds": info["rounds"],
                    "steps": info["steps"],
                }
        elif kind == "versus":
            out["versus"][info["row"]] = info
        elif kind == "effort":
            out["effort"][info["backend"]] = info
        elif kind == "effort_tr":
            out["effort_tr"][(info["backend"], info["transcription"])] = info
        elif kind == "candidates":
            out["candidates"][(info["row"], info["transcription"])] = info
        elif kind == "peers":
            out["peers"][info["name"]] = {**info, "stats": b["stats"]}
        elif kind == "vehicle":
            out["vehicle"][info["scenario"]] = {**info, "datetime": data.get("datetime", "")}
        elif kind == "overhead":
            out["overhead"][info["mode"]] = info
    mi = data.get("machine_info", {})
    out["meta"] = {
        "datetime": data.get("datetime", ""),
        "commit": (data.get("commit_info") or {}).get("id", "")[:10],
        "dirty": (data.get("commit_info") or {}).get("dirty", False),
        "cpu": (mi.get("cpu") or {}).get("brand_raw", mi.get("processor", "")),
        "cores": (mi.get("cpu") or {}).get("count", ""),
        "python": mi.get("python_version", ""),
        "load": (data.get("run_conditions") or {}).get("loadavg_1_5_15"),
        "threads": (data.get("run_conditions") or {}).get("threads_env") or {},
    }
    return out


def in_order(keys, order) -> list[str]:
    have = set(keys)
    return [k for k in order if k in have] + sorted(have - set(order))


def loop_stats(info: dict) -> dict:
    """Per-step figures of the repeated closed loops of one row x backend."""
    rounds = info["rounds"]
    solve = np.concatenate([r["solve_s"] for r in rounds])
    t_wall = sum(r["sum_t_wall_total_s"] for r in rounds)
    iters = sum(r["iterations_sum"] for r in rounds)
    wall = sum(r["wall_s"] for r in rounds)
    return {
        "median_ms": 1e3 * float(np.median(solve)),
        "mean_ms": 1e3 * float(np.mean(solve)),
        "per_round_mean": np.array([np.mean(r["solve_s"]) for r in rounds]),
        "iters": iters / solve.size,
        "ms_per_iter": 1e3 * float(np.sum(solve) / max(iters, 1)),
        "overhead_call": float(1 - t_wall / np.sum(solve)),
        "overhead_loop": float(1 - t_wall / wall),
        "loop_ms_per_step": 1e3 * wall / solve.size,
        "cost": float(np.median([r["cost"] for r in rounds])),
        "side": rounds[0]["side"],
        "failures": int(rounds[0]["failures"]),
        "n_vars": int(info["n_vars"]),
        "rounds": len(rounds),
    }


def fit_exponent(n_vars, times) -> float:
    """Slope of log(time) over log(n_vars) (least squares)."""
    return float(np.polyfit(np.log(n_vars), np.log(times), 1)[0])


def markdown(df: pd.DataFrame, floatfmt: str = ".3g") -> str:
    return df.to_markdown(floatfmt=floatfmt)


def pct(v: float) -> str:
    return "– (no significant saving)" if math.isnan(v) else f"{round(100 * v):d} %"


def share(part: float, total: float) -> float:
    """Share of log(total) explained by log(part): the split of a multiplicative ratio."""
    return (
        math.log(part) / math.log(total) if total > 0 and abs(math.log(total)) > 1e-12 else math.nan
    )


def change(ratio: float, less: str, more: str) -> str:
    return f"{100 * abs(1 - ratio):.0f} % {less if ratio < 1 else more}"


def ci_text(ci) -> str:
    return f"[{ci[0]:.2f}, {ci[1]:.2f}]" if ci else ""


def yes(ok: bool, ci: tuple[float, float] | None = None, threshold: float | None = None) -> str:
    verdict = "**yes**" if ok else "**no**"
    if ci is not None and threshold is not None and ci[0] <= threshold <= ci[1]:
        verdict += " (the interval straddles the threshold: either way from run to run)"
    return verdict


def ratio_ci(a: np.ndarray, b: np.ndarray, paired: bool, seed: int = 0) -> tuple[float, float]:
    """95 % percentile interval of mean(a)/mean(b): rounds resampled jointly when ``paired``
    (the rows of a round ran back to back), else the loops of each independently."""
    _, lo, hi = bootstrap_ci((a, b), ratio_of_means, paired=paired, n_resamples=N_BOOT, seed=seed)
    return lo, hi


def against(stats: dict, rows, names, reference: str):
    """(row, name, figures, relative V* difference, reference figures) of every row x name
    present in ``stats``, against ``reference`` of the same row (NaN, None without)."""
    for row in rows:
        ref = stats.get((row, reference))
        for name in names:
            s = stats.get((row, name))
            if s is not None:
                d = (s["cost"] - ref["cost"]) / ref["cost"] if ref else math.nan
                yield row, name, s, d, ref

"""``python -m mgmpc.report.bench.core [bench.json]``: reports/bench.md and reports/scaling_*.png.

Reads one pytest-benchmark JSON file of the suite in ``benchmarks/`` (``make bench`` writes
``reports/bench/latest.json``) and renders, per solver backend: per-step solve times of every
Table I row, agreement with IPOPT, the paper's computational comparison (effort relative to
standard_n10 with bootstrap 95 % intervals over the repeated closed loops, proposed/gran ratio),
its split into fewer variables and fewer iterations, the same claim with the fmincon-class
backends in both transcriptions (time and evaluations per step, time per iteration against
n_vars, solution quality, the two stand-in candidates), the vehicle scenario against the paper's,
the speed targets, and the horizon-scaling study.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from mgmpc.config import REPO, SOLVER_NAMES
from mgmpc.report.stats import bootstrap_ci, ratio_of_means
from mgmpc.report.sweep.tables import TABLE1_ROWS, commit_note, load_paper

ROOT = REPO
DEFAULT_JSON = ROOT / "reports" / "bench" / "latest.json"
# The overhead benchmark run at the start commit of issue 18, against which reports/bench.md
# shows the per-run overhead (benchmarks/test_bench_overhead.py, MGMPC_BENCH_ROOT)
OVERHEAD_BEFORE = ROOT / "reports" / "bench" / "overhead_before.json"
# ... and its latest run alone, shown when the benchmark file has no overhead benchmark (a run of
# benchmarks/test_bench_overhead.py by itself, --benchmark-json=reports/bench/overhead.json)
OVERHEAD_NOW = ROOT / "reports" / "bench" / "overhead.json"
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
    for row, ref in load_paper(ROOT / "conf" / "paper" / "table1.yaml").items()
    if "effort_pct" in ref
}
PAPER_RATIO = PAPER_EFFORT["proposed"] / PAPER_EFFORT["gran"]
AGREE_REL = 5e-3  # V* within 0.5 %
N_BOOT = 4000


# --- loading -------------------------------------------------------------------------------------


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


def _present(keys, order) -> list[str]:
    have = set(keys)
    return [k for k in order if k in have] + sorted(have - set(order))


# --- statistics ----------------------------------------------------------------------------------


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


# --- tables --------------------------------------------------------------------------------------


def _md(df: pd.DataFrame, floatfmt: str = ".3g") -> str:
    return df.to_markdown(floatfmt=floatfmt)


def per_step_table(stats: dict, rows, backends) -> pd.DataFrame:
    t = pd.DataFrame(index=rows, columns=backends, dtype=float)
    for (row, be), s in stats.items():
        t.loc[row, be] = s["median_ms"]
    t.index.name = "median solve ms / step"
    return t


def _against(stats: dict, rows, names, reference: str):
    """(row, name, figures, relative V* difference, reference figures) of every row x name
    present in ``stats``, against ``reference`` of the same row (NaN, None without)."""
    for row in rows:
        ref = stats.get((row, reference))
        for name in names:
            s = stats.get((row, name))
            if s is not None:
                d = (s["cost"] - ref["cost"]) / ref["cost"] if ref else math.nan
                yield row, name, s, d, ref


def agreement_table(stats: dict, rows, backends) -> pd.DataFrame:
    recs = []
    for row, be, s, d, ref in _against(stats, rows, backends, "ipopt"):
        same = ref is not None and s["side"] == ref["side"]
        recs.append(
            {
                "row": row,
                "backend": be,
                "n_vars": s["n_vars"],
                "V*": f"{s['cost']:.1f}",
                "dV_vs_ipopt_pct": f"{100 * d:+.3f}",
                "side": s["side"],
                "agrees": bool(same and abs(d) <= AGREE_REL),
                "iters_mean": s["iters"],
                "ms_per_iter": s["ms_per_iter"],
                "failures": s["failures"],
                "overhead_call_pct": 100 * s["overhead_call"],
                "overhead_loop_pct": 100 * s["overhead_loop"],
            }
        )
    return pd.DataFrame(recs)


def single_solve_table(solve: dict, rows, backends) -> tuple[pd.DataFrame, pd.DataFrame]:
    t = pd.DataFrame(index=rows, columns=backends, dtype=float)
    agree = pd.DataFrame(index=rows, columns=backends, dtype=object)
    for (row, be), s in solve.items():
        t.loc[row, be] = 1e3 * s["stats"]["median"] / s["n_cases"]
        ref = solve.get((row, "ipopt"))
        if ref is None:
            continue
        obj, ref_obj = np.array(s["objective"]), np.array(ref["objective"])
        both = np.array(s["success"]) & np.array(ref["success"])
        rel = np.abs(obj - ref_obj) / np.maximum(np.abs(ref_obj), 1e-9)
        same = int(np.sum(rel[both] <= AGREE_REL))
        agree.loc[row, be] = (
            f"{same}/{int(both.sum())} ({int(np.sum(~np.array(s['success'])))} failed)"
        )
    t.index.name = "median ms / solve"
    agree.index.name = "same optimum as IPOPT"
    return t, agree


def effort_inputs(data: dict, stats: dict) -> tuple[dict, bool]:
    """Per (row, backend): per-round mean solve time per step, iterations, n_vars.

    From the interleaved effort benchmark when present (rounds paired across rows), else from
    the per-row closed-loop benchmarks (rounds independent).
    """
    if data["effort"]:
        out = {}
        for be, info in data["effort"].items():
            for row, n in info["n_vars"].items():
                per_round = np.array([r[row]["mean_solve_s"] for r in info["rounds"]])
                iters = float(np.mean([r[row]["iterations_mean"] for r in info["rounds"]]))
                out[(row, be)] = {"per_round_mean": per_round, "iters": iters, "n_vars": n}
        return out, True
    return stats, False


def _ratio_ci(a: np.ndarray, b: np.ndarray, paired: bool, seed: int = 0) -> tuple[float, float]:
    """95 % percentile interval of mean(a)/mean(b): rounds resampled jointly when ``paired``
    (the rows of a round ran back to back), else the loops of each independently."""
    _, lo, hi = bootstrap_ci((a, b), ratio_of_means, paired=paired, n_resamples=N_BOOT, seed=seed)
    return lo, hi


def effort_intervals(
    src: dict, rows, backend: str, paired: bool, seed: int = 0
) -> dict[str, tuple[float, float, float]]:
    """Per row: mean solve time relative to standard_n10 of ``backend``, with its 95 % interval
    (``(ratio, low, high)``; rows without data left out)."""
    ref = src.get(("standard_n10", backend))
    out = {}
    for row in rows if ref is not None else ():
        s = src.get((row, backend))
        if s is not None:
            r = s["per_round_mean"].mean() / ref["per_round_mean"].mean()
            out[row] = (r, *_ratio_ci(s["per_round_mean"], ref["per_round_mean"], paired, seed))
    return out


def effort(src: dict, rows, backends, paired: bool, seed: int = 0) -> tuple[pd.DataFrame, dict]:
    table = pd.DataFrame(index=rows, columns=backends, dtype=object)
    ratios = {}
    for be in backends:
        for row, (r, lo, hi) in effort_intervals(src, rows, be, paired, seed).items():
            table.loc[row, be] = f"{100 * r:.0f} [{100 * lo:.0f}, {100 * hi:.0f}]"
        p, g = src.get(("proposed", be)), src.get(("gran", be))
        if p and g:
            r = p["per_round_mean"].mean() / g["per_round_mean"].mean()
            lo, hi = _ratio_ci(p["per_round_mean"], g["per_round_mean"], paired, seed)
            iter_ratio = p["iters"] / g["iters"]
            ms_iter = tuple(1e3 * x["per_round_mean"].mean() / x["iters"] for x in (p, g))
            ratios[be] = {
                "fevals": (p.get("fevals", math.nan), g.get("fevals", math.nan)),
                "ratio": r,
                "ci": (lo, hi),
                "iter_ratio": iter_ratio,
                "per_iter_ratio": r / iter_ratio,
                "var_ratio": p["n_vars"] / g["n_vars"],
                "iters": (p["iters"], g["iters"]),
                "ms_per_iter": ms_iter,
                "n_vars": (p["n_vars"], g["n_vars"]),
            }
    table["paper (fmincon)"] = [f"{PAPER_EFFORT[r]:.0f}" if r in PAPER_EFFORT else "" for r in rows]
    table.index.name = "effort % of standard_n10 [95 % CI]"
    return table, ratios


def table1_effort(path: Path = DEFAULT_JSON, backend: str = "ipopt") -> dict | None:
    """The paper's computational comparison from a saved ``make bench`` run, for Table I.

    Parameters
    ----------
    path : Path
        pytest-benchmark JSON (``reports/bench/latest.json``).
    backend : str
        The backend of the Table I sweep.

    Returns
    -------
    dict or None
        ``rows`` (row -> effort % of standard_n10 with its 95 % interval), ``ratio``
        (proposed/gran with its interval, or None), ``rounds``, ``paired``, ``commit``, ``date``;
        None when the file is missing or holds no closed loops of ``backend``.
    """
    if not Path(path).is_file():
        return None
    data = load(path)
    stats = {k: loop_stats(v) for k, v in data["loop"].items()}
    src, paired = effort_inputs(data, stats)
    rows = effort_intervals(src, ROWS, backend, paired)
    if not rows:
        return None
    pct = {row: tuple(100 * float(v) for v in vals) for row, vals in rows.items()}
    p, g = src.get(("proposed", backend)), src.get(("gran", backend))
    ratio = None
    if p and g:
        r = p["per_round_mean"].mean() / g["per_round_mean"].mean()
        ratio = (float(r), *_ratio_ci(p["per_round_mean"], g["per_round_mean"], paired))
    m = data["meta"]
    return {
        "rows": pct,
        "ratio": ratio,
        "rounds": len(src[("standard_n10", backend)]["per_round_mean"]),
        "paired": paired,
        "commit": m["commit"] + ("-dirty" if m["dirty"] else ""),
        "date": m["datetime"][:10],
    }


def _pct(v: float) -> str:
    return "– (no significant saving)" if math.isnan(v) else f"{round(100 * v):d} %"


def _share(part: float, total: float) -> float:
    """Share of log(total) explained by log(part): the split of a multiplicative ratio."""
    return (
        math.log(part) / math.log(total) if total > 0 and abs(math.log(total)) > 1e-12 else math.nan
    )


def _change(ratio: float, less: str, more: str) -> str:
    return f"{100 * abs(1 - ratio):.0f} % {less if ratio < 1 else more}"


def ratio_table(ratios: dict) -> list[str]:
    """proposed/gran per backend with its split into fewer iterations and cheaper iterations
    (and the evaluations per step where the backend counts them), and how to read it."""
    evals = any(math.isfinite(r["fevals"][0]) for r in ratios.values())
    L = [
        "| backend | proposed / gran | 95 % CI | paper | iterations / step (proposed, gran) | "
        + ("evaluations / step (proposed, gran) | " if evals else "")
        + "ms / iteration (proposed, gran) | n_vars (proposed, gran) | "
        "share of the log-ratio from fewer iterations | from cheaper iterations |",
        "|:--|--:|:--|--:|:--|" + (":--|" if evals else "") + ":--|:--|--:|--:|",
    ]
    for be, r in ratios.items():
        s_it = _share(r["iter_ratio"], r["ratio"])
        s_var = _share(r["per_iter_ratio"], r["ratio"])
        if r["ci"][0] <= 1.0 <= r["ci"][1]:  # no saving to split
            s_it = s_var = math.nan
        counted = all(math.isfinite(v) for v in r["fevals"])
        fe = (
            ""
            if not evals
            else f"{r['fevals'][0]:.0f}, {r['fevals'][1]:.0f} | "
            if counted
            else "– | "
        )
        L.append(
            f"| {be} | {r['ratio']:.2f} | [{r['ci'][0]:.2f}, {r['ci'][1]:.2f}] | "
            f"{PAPER_RATIO:.2f} | {r['iters'][0]:.1f}, {r['iters'][1]:.1f} | {fe}"
            f"{r['ms_per_iter'][0]:.3f}, {r['ms_per_iter'][1]:.3f} | "
            f"{r['n_vars'][0]}, {r['n_vars'][1]} | {_pct(s_it)} | {_pct(s_var)} |"
        )
    return [
        *L,
        "",
        "Reading: proposed/gran time = (iterations ratio) × (time-per-iteration ratio). The "
        "time-per-iteration ratio is what fewer decision variables (and constraints) buy; the "
        "iterations ratio is what a better-conditioned problem buys. The last two columns "
        "split log(time ratio) between the two (they add up to 100 %; a negative share means "
        "that factor works against the saving).",
    ]


def explain(ratios: dict) -> list[str]:
    """The proposed/gran ratio in words: how much fewer variables and iterations each buy."""
    if not ratios:
        return []
    any_r = next(iter(ratios.values()))
    nv, vr = any_r["n_vars"], any_r["var_ratio"]
    L = [
        f"**Where the saving comes from.** proposed has {nv[0]} decision variables, gran "
        f"{nv[1]} ({100 * (1 - vr):.0f} % fewer; the coarse tail covers 1.2 s in 3 steps of "
        "0.4 s instead of 6 of 0.2 s, and has half the obstacle constraints).",
        "",
    ]
    for be, r in ratios.items():
        it, per = r["iter_ratio"], r["per_iter_ratio"]
        L.append(
            f"- {be}: {r['ratio']:.2f} [{r['ci'][0]:.2f}, {r['ci'][1]:.2f}] = iterations "
            f"{r['iters'][0]:.1f} / {r['iters'][1]:.1f} ({_change(it, 'fewer', 'more')}) × "
            f"time per iteration ({_change(per, 'less', 'more')})."
        )
    fewer_it = [be for be, r in ratios.items() if r["iter_ratio"] < 1]
    cheaper = [be for be, r in ratios.items() if r["per_iter_ratio"] < 1]
    best = min(r["ratio"] for r in ratios.values())
    L += [
        "",
        "Measured: the smaller problem makes an iteration cheaper with "
        + (", ".join(cheaper) or "no backend")
        + "; proposed needs fewer iterations than gran with "
        + (", ".join(fewer_it) or "no backend")
        + f". So the saving here (at most {100 * (1 - best):.0f} %, the paper: 33 %) comes mostly "
        "from the smaller problem. A hypothesis, not measured: if fmincon's cost per iteration "
        "grew with the cube of the problem size (dense quasi-Newton Hessian, dense factorisation), "
        f"the size alone would give {vr:.2f}³ = {vr**3:.2f}, close to the paper's "
        f"{PAPER_RATIO:.2f}; the sparse, structure-exploiting solvers here grow about linearly "
        "per iteration (see the scaling study) and pay a fixed cost per iteration on top.",
    ]
    return L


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
    for be in _present(df["backend"].unique(), BACKENDS):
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


# --- the fmincon class (benchmarks/test_bench_fmincon.py) ---------------------------------------

TRANSCRIPTION_SHORT = {"multiple_shooting": "MS", "single_shooting": "SS"}
DENSE_ORDER = ("ipopt", "slsqp", "fmincon_like")  # the sparse reference first


def fmincon_inputs(data: dict) -> tuple[dict, list[str]]:
    """Per (row, label) of the interleaved fmincon-class loops (label: backend and MS/SS): the
    per-round mean solve time and iterations, the evaluations per step, n_vars, and the loop's
    V*, side and failures (the same in every round: the loops are deterministic)."""
    out = {}
    for (be, tr), info in data["effort_tr"].items():
        label = f"{be} {TRANSCRIPTION_SHORT.get(tr, tr)}"
        for row, n in info["n_vars"].items():
            rs = [r[row] for r in info["rounds"]]
            out[(row, label)] = {
                "per_round_mean": np.array([r["mean_solve_s"] for r in rs]),
                "per_round_iters": np.array([r["iterations_mean"] for r in rs]),
                "iters": float(np.mean([r["iterations_mean"] for r in rs])),
                "fevals": float(np.mean([r["func_count_mean"] for r in rs])),
                "n_vars": int(n),
                "cost": float(rs[0]["cost"]),
                "side": rs[0]["side"],
                "failures": int(rs[0]["failures"]),
                "rounds": len(rs),
            }
    order = [f"{be} {t}" for be in DENSE_ORDER for t in ("MS", "SS")]
    labels = _present({lab for _, lab in out}, order)
    return out, labels


def per_iteration_fits(src: dict, labels, rows, seed: int = 0, n: int = 2000) -> dict:
    """Fitted exponent of the time per iteration over n_vars across the rows, per label and per
    backend (both transcriptions pooled), with a 95 % bootstrap interval over rounds (resampled
    jointly for all rows: they ran in the same rounds)."""
    rng = np.random.default_rng(seed)
    groups = {lab: [lab] for lab in labels}
    for be in {lab.rsplit(" ", 1)[0] for lab in labels}:
        both = [lab for lab in labels if lab.rsplit(" ", 1)[0] == be]
        if len(both) > 1:
            groups[f"{be} (MS and SS)"] = both
    out = {}
    for name, labs in groups.items():
        pts = [src[(row, lab)] for lab in labs for row in rows if (row, lab) in src]
        if len(pts) < 2:
            continue
        nv = np.array([p["n_vars"] for p in pts], float)
        per_iter = [1e3 * p["per_round_mean"] / p["per_round_iters"] for p in pts]
        k = min(v.size for v in per_iter)
        est = fit_exponent(nv, [float(np.mean(v)) for v in per_iter])
        idx = rng.integers(0, k, (n, k))
        boot = np.array([[np.mean(v[:k][i]) for v in per_iter] for i in idx])
        slopes = np.polyfit(np.log(nv), np.log(boot.T), 1)[0]
        lo, hi = np.percentile(slopes, [2.5, 97.5])
        evals = [p["fevals"] / p["iters"] for p in pts if math.isfinite(p["fevals"])]
        out[name] = {
            "exponent": est,
            "ci": (float(lo), float(hi)),
            "n_vars": (int(nv.min()), int(nv.max())),
            "evals_per_iter": (min(evals), max(evals)) if evals else None,
        }
    return out


def quality_table(src: dict, labels, rows) -> pd.DataFrame:
    """V*, its difference from IPOPT's (multiple shooting, the Table I runs), side and failed
    solves of every row's 50-step closed loop per label."""
    t = pd.DataFrame(index=rows, columns=labels, dtype=object)
    for row, lab, s, d, _ in _against(src, rows, labels, "ipopt MS"):
        vs = f" ({100 * d:+.2f} %)" if math.isfinite(d) else ""
        t.loc[row, lab] = f"{s['cost']:.0f}{vs} {s['side']}, {s['failures']} failed"
    t.index.name = "V* (vs ipopt MS), side, failed solves"
    return t


def candidates_table(cands: dict) -> pd.DataFrame:
    """The two fmincon_like methods on the same replayed OCPs."""
    recs = []
    for (row, tr), info in sorted(cands.items()):
        for method, r in info["methods"].items():
            ok = np.array(r["success"])
            rel = np.abs(np.array(r["objective_rel"]))[ok]
            stops = sorted({st for st, good in zip(r["status"], ok, strict=True) if not good})
            recs.append(
                {
                    "row": row,
                    "transcription": TRANSCRIPTION_SHORT.get(tr, tr),
                    "n_vars": info["n_vars"],
                    "method": method,
                    "converged": f"{int(ok.sum())}/{ok.size}",
                    "iterations (median)": float(np.median(r["iterations"])),
                    "evaluations (median)": float(np.median(r["evaluations"])),
                    "max |V/V_ipopt - 1| (converged)": f"{rel.max():.1e}" if rel.size else "–",
                    "median ms / solve": 1e3 * float(np.median(r["solve_s"])),
                    "stopped by": ", ".join(stops) or "–",
                }
            )
    return pd.DataFrame(recs)


def work_table(src: dict, labels, rows) -> pd.DataFrame:
    """Iterations and evaluations per closed-loop step of every row and label."""
    t = pd.DataFrame(index=rows, columns=labels, dtype=object)
    for (row, lab), s in src.items():
        fe = f" / {s['fevals']:.0f}" if math.isfinite(s["fevals"]) else ""
        t.loc[row, lab] = f"{s['iters']:.1f}{fe}"
    t.index.name = "iterations / evaluations per step"
    return t


def evaluation_effort(src: dict, labels, rows) -> tuple[pd.DataFrame, list[str]]:
    """Evaluations of objective and constraints per step relative to standard_n10 (the work
    fmincon's time follows when a function call dominates an iteration; machine-independent:
    the loops are deterministic), and proposed/gran split into fewer iterations and fewer
    evaluations per iteration."""
    counted = [
        lab for lab in labels if math.isfinite(src.get((rows[0], lab), {}).get("fevals", math.nan))
    ]
    t = pd.DataFrame(index=rows, columns=counted, dtype=object)
    lines = [
        "| backend | proposed / standard_n10 | gran / standard_n10 | proposed / gran | paper | "
        "iterations / step (proposed, gran) | evaluations / iteration (proposed, gran) | share "
        "of the log-ratio from fewer iterations | from fewer evaluations per iteration |",
        "|:--|--:|--:|--:|:--|:--|:--|--:|--:|",
    ]
    for lab in counted:
        ref = src.get(("standard_n10", lab))
        for row in rows:
            if (row, lab) in src and ref:
                t.loc[row, lab] = f"{100 * src[(row, lab)]['fevals'] / ref['fevals']:.0f}"
        p, g = src.get(("proposed", lab)), src.get(("gran", lab))
        if not (p and g and ref):
            continue
        ratio, it = p["fevals"] / g["fevals"], p["iters"] / g["iters"]
        per = (p["fevals"] / p["iters"], g["fevals"] / g["iters"])
        lines.append(
            f"| {lab} | {p['fevals'] / ref['fevals']:.2f} | {g['fevals'] / ref['fevals']:.2f} | "
            f"{ratio:.2f} | {PAPER_EFFORT['proposed'] / 100:.2f}, "
            f"{PAPER_EFFORT['gran'] / 100:.2f}, {PAPER_RATIO:.2f} | {p['iters']:.1f}, "
            f"{g['iters']:.1f} | {per[0]:.1f}, {per[1]:.1f} | {_pct(_share(it, ratio))} | "
            f"{_pct(_share(per[0] / per[1], ratio))} |"
        )
    t["paper (fmincon, time)"] = [
        f"{PAPER_EFFORT[r]:.0f}" if r in PAPER_EFFORT else "" for r in rows
    ]
    t.index.name = "evaluations per step, % of standard_n10"
    return t, lines


def _against_paper(r: float, ci: tuple[float, float], paper: float) -> str:
    if ci[0] <= paper <= ci[1]:
        return "the paper's value lies in the interval"
    return f"{round(100 * (r / paper - 1)):+d} % from the paper's"


def fmincon_verdict(src: dict, ratios: dict, labels, seed: int = 0) -> list[str]:
    """The paper's 151 % / 226 % / 0.67 against each fmincon-class label, in words."""
    p151, p226 = PAPER_EFFORT["proposed"] / 100, PAPER_EFFORT["gran"] / 100
    L = ["**Is the paper's effort claim reproduced by this solver class?**", ""]
    closest = None
    for lab in labels:
        keys = [(row, lab) for row in ("proposed", "gran", "standard_n10")]
        if lab not in ratios or not all(k in src for k in keys):
            continue
        p, g, s10 = (src[k]["per_round_mean"] for k in keys)
        rp, rg = p.mean() / s10.mean(), g.mean() / s10.mean()
        cp, cg = _ratio_ci(p, s10, True, seed), _ratio_ci(g, s10, True, seed + 1)
        r = ratios[lab]
        L.append(
            f"- {lab}: proposed {100 * rp:.0f} % [{100 * cp[0]:.0f}, {100 * cp[1]:.0f}] of "
            f"standard_n10 (paper {100 * p151:.0f} %: {_against_paper(rp, cp, p151)}), gran "
            f"{100 * rg:.0f} % [{100 * cg[0]:.0f}, {100 * cg[1]:.0f}] (paper {100 * p226:.0f} %: "
            f"{_against_paper(rg, cg, p226)}), proposed/gran {r['ratio']:.2f} "
            f"[{r['ci'][0]:.2f}, {r['ci'][1]:.2f}] (paper {PAPER_RATIO:.2f}: "
            f"{_against_paper(r['ratio'], r['ci'], PAPER_RATIO)})."
        )
        if lab.split(" ")[0] != "ipopt":
            dist = abs(math.log(r["ratio"] / PAPER_RATIO)) + abs(math.log(rg / p226))
            if closest is None or dist < closest[0]:
                closest = (dist, lab, r)
    if closest is not None:
        _, lab, r = closest
        s_it, s_var = _share(r["iter_ratio"], r["ratio"]), _share(r["per_iter_ratio"], r["ratio"])
        saving = r["ci"][1] < 1.0
        L += [
            "",
            f"Closest to the paper's pattern (proposed/gran and gran/standard_n10 together): "
            f"**{lab}**. Its proposed/gran ratio {r['ratio']:.2f} is iterations "
            f"{r['iters'][0]:.1f} / {r['iters'][1]:.1f} per step × time per iteration "
            f"{r['ms_per_iter'][0]:.1f} / {r['ms_per_iter'][1]:.1f} ms"
            + (
                f": {_pct(s_var)} of the log-ratio comes from the cheaper iteration of the "
                f"smaller problem ({r['n_vars'][0]} against {r['n_vars'][1]} variables, "
                f"{r['fevals'][0]:.0f} against {r['fevals'][1]:.0f} evaluations per step) and "
                f"{_pct(s_it)} from fewer iterations."
                if saving
                else "; the interval reaches 1: no saving to split."
            ),
        ]
    by_evals = []
    for lab in labels:
        keys = [(row, lab) for row in ("proposed", "gran", "standard_n10")]
        if all(k in src and math.isfinite(src[k]["fevals"]) for k in keys):
            p, g, s10 = (src[k]["fevals"] for k in keys)
            dist = abs(math.log(p / g / PAPER_RATIO)) + abs(math.log(g / s10 / p226))
            by_evals.append((dist, lab, p / s10, g / s10, p / g))
    if by_evals:
        _, lab, rp, rg, rpg = min(by_evals)
        L += [
            "",
            f"In evaluations per step (below) the closest is **{lab}**: proposed "
            f"{100 * rp:.0f} %, gran {100 * rg:.0f} % of standard_n10, proposed/gran {rpg:.2f} "
            f"(paper, in time: {100 * p151:.0f} %, {100 * p226:.0f} %, {PAPER_RATIO:.2f}).",
        ]
    return L


def fmincon_section(data: dict) -> list[str]:
    """The paper's effort claim with the fmincon-class backends, both transcriptions."""
    src, labels = fmincon_inputs(data)
    rows = _present({r for r, _ in src}, ROWS)
    eff, ratios = effort(src, rows, labels, paired=True)
    fits = per_iteration_fits(src, labels, rows)
    eval_table, eval_lines = evaluation_effort(src, labels, rows)
    rounds = {lab: src[(rows[0], lab)]["rounds"] for lab in labels}
    L = [
        "## The effort claim with an fmincon-class solver",
        "",
        "The paper timed fmincon with its defaults: interior point, dense BFGS Hessian, "
        "forward-difference gradients, its decision vector the inputs only (single shooting). "
        "`solver=fmincon_like` is a stand-in of that algorithm class, **not fmincon** "
        "(`mgmpc/solvers/fmincon_like.py`: IPOPT's direct-step barrier method with a full-memory "
        "BFGS on a black box that gives only values of objective and constraints, derivatives "
        "by forward differences with fmincon's step, every evaluation counted as fmincon's "
        "funcCount, fmincon's tolerances and limits); `solver=slsqp` is SciPy's dense SQP on the "
        "same black box; IPOPT (exact Hessian, sparse) is the reference. MS: multiple shooting "
        "(states and inputs as variables), SS: single shooting (`controller.transcription="
        "single_shooting`). Every round runs every row's 50-step closed loop in a rotated order "
        "(`benchmarks/test_bench_fmincon.py`; rounds: "
        + ", ".join(f"{lab} {k}" for lab, k in rounds.items())
        + f"); intervals: paired bootstrap over rounds, {N_BOOT} resamples. Times are "
        "Python's and IPOPT's, not MATLAB's: ratios, iterations and evaluations are what carry "
        "over.",
        "",
        "Effort % of standard_n10 of the same backend and transcription, [95 % CI]:",
        "",
        _md(eff.fillna("")),
        "",
        *ratio_table(ratios),
        "",
        "Iterations and evaluations of objective and constraints (finite differences included) "
        "per step, every row:",
        "",
        _md(work_table(src, labels, rows).loc[rows].fillna("")),
        "",
        "Time per iteration against n_vars (over the seven rows; fitted exponent of ms per "
        "iteration, 95 % bootstrap interval over rounds; with forward differences an iteration "
        "costs about n_vars + 1 evaluations):",
        "",
        "| backend | n_vars | exponent [95 % CI] | evaluations per iteration |",
        "|:--|:--|:--|:--|",
        *[
            f"| {name} | {f['n_vars'][0]}-{f['n_vars'][1]} | {f['exponent']:.2f} "
            f"{_ci(f['ci'])} | "
            + (
                f"{f['evals_per_iter'][0]:.0f}-{f['evals_per_iter'][1]:.0f}"
                if f["evals_per_iter"]
                else "– (exact derivatives)"
            )
            + " |"
            for name, f in fits.items()
        ],
        "",
        *fmincon_verdict(src, ratios, labels),
        "",
        "The same comparison in evaluations of objective and constraints per step (the finite "
        "differences included, as fmincon's funcCount): machine-independent, and what fmincon's "
        "time follows where calling the user's MATLAB function dominates an iteration (a "
        "hypothesis about the paper's set-up, not measured here). An evaluation costs more on a "
        "longer horizon (one simulation of every node), which this count leaves out:",
        "",
        _md(eval_table.fillna("")),
        "",
        *eval_lines,
        "",
        "Solution quality, every row's closed loop beside IPOPT's: a cheaper effort that came "
        "with another path would show here (standard_n8_dt04's failed solves are OCPs without "
        "a feasible point, the same for every solver):",
        "",
        _md(quality_table(src, labels, rows).fillna("")),
        "",
    ]
    if data["candidates"]:
        L += [
            "**Which stand-in.** Two maintained open implementations of fmincon's class were "
            "measured on the same OCPs (state and initial guess of every 5th solve of the IPOPT "
            "reference loop), both on the same finite-difference black box with fmincon's "
            "tolerances and limits: `method=ipopt` (the default) and `method=trust-constr` "
            "(SciPy's Byrd-Hribar-Nocedal trust-region barrier SQP, the method MathWorks cites "
            "for fmincon's interior point, with one damped BFGS of the Lagrangian). fmincon's "
            "interior point takes a direct, factorised step with a line search whenever its "
            "local model is convex, which a BFGS Hessian always is; trust-constr always takes a "
            "projected-CG trust-region step, IPOPT a direct step. The measurement:",
            "",
            candidates_table(data["candidates"]).to_markdown(index=False, floatfmt=".3g"),
            "",
        ]
    return L


# --- rendering -----------------------------------------------------------------------------------


def render(data: dict, json_name: str, out_dir: Path) -> str:
    stats = {k: loop_stats(v) for k, v in data["loop"].items()}
    rows = _present({r for r, _ in stats} | {r for r, _ in data["solve"]}, ROWS)
    backends = _present({b for _, b in stats} | {b for _, b in data["solve"]}, BACKENDS)
    m = data["meta"]
    dirty = " + local changes" if m["dirty"] else ""
    _, warning = commit_note([m["commit"] + ("-dirty" if m["dirty"] else "")])
    L = [
        "# Solver backends and benchmarks",
        "",
        f"Generated by `make bench` (`python -m mgmpc.report.bench.core {json_name}`) from "
        f"pytest-benchmark data of {m['datetime'][:19]} (commit {m['commit']}{dirty}) "
        f"on {m['cpu']} ({m['cores']} cores), Python {m['python']}. Other processes shared the "
        "machine"
        + (
            f" (load average {m['load'][0]:.1f} / {m['load'][1]:.1f} / {m['load'][2]:.1f} over "
            "1 / 5 / 15 min at the end of the run)"
            if m.get("load")
            else ""
        )
        + ": absolute times are noisy, ratios within one run are what to compare. "
        + (
            "Thread settings: "
            + ", ".join(f"{k}={v or 'unset'}" for k, v in m["threads"].items())
            + " (IPOPT's OpenBLAS is the only multi-threaded library involved)."
            if m["threads"]
            else ""
        ),
        "",
        *([warning, ""] if warning else []),
        "Per-step figures come from the closed-loop benchmark (every row × backend: "
        f"{next(iter(stats.values()))['rounds'] if stats else 0} repeated 50-step closed loops, "
        "default initial guess). *Solve time* is `perf_counter` around the solver call "
        "(copying the initial guess and state in, and the solve); `t_wall_total` is the solver's "
        "own time: `perf_counter` around the bare C++ evaluation of CasADi's `FunctionBuffer` "
        "(what CasADi's own `t_wall_total` brackets, which the buffer path does not record), "
        "for `fatrop_c` `clock_gettime` inside the compiled C.",
        "",
    ]
    if stats:
        L += [
            "## Per-step solve time (closed loop)",
            "",
            _md(per_step_table(stats, rows, backends)),
            "",
        ]
        ag = agreement_table(stats, rows, backends)
        n_bad = int((~ag["agrees"]).sum())
        verdict = (
            "Every backend agrees with IPOPT on every row."
            if n_bad == 0
            else f"{n_bad} row × backend pairs do NOT agree (see the table)."
        )
        L += [
            "## Agreement with IPOPT",
            "",
            "`agrees`: same side of the circular obstacle and V* within 0.5 % of IPOPT's. "
            + verdict
            + " "
            "`overhead_call_pct` = 1 − Σ t_wall_total / Σ solve time (Python and CasADi call "
            "overhead around the solver); `overhead_loop_pct` = 1 − Σ t_wall_total / loop wall "
            "time (also initial guess, input, plant step, record; the Theorem 1 check runs after "
            "the loop).",
            "",
            ag.to_markdown(index=False, floatfmt=".3g"),
            "",
        ]
    if data["solve"]:
        t, agree = single_solve_table(data["solve"], rows, backends)
        n = next(iter(data["solve"].values()))["n_cases"]
        L += [
            "## Single OCP solve on identical problems",
            "",
            f"{n} OCPs per row (state and initial guess of every 5th solve of the IPOPT reference "
            "closed loop), each solved by every backend; pytest-benchmark median of the batch / "
            f"{n}. Second table: problems where the backend's optimum equals IPOPT's within 0.5 % "
            "(of those both solved).",
            "",
            _md(t),
            "",
            _md(agree),
            "",
        ]
    if stats or data["effort"]:
        src, paired = effort_inputs(data, stats)
        n_rounds = len(next(iter(src.values()))["per_round_mean"])
        eff, ratios = effort(src, rows, backends, paired)
        how = (
            f"{n_rounds} rounds per backend, each running every row's 50-step closed loop in a "
            "rotated order; the bootstrap resamples rounds, keeping the rows of a round paired"
            if paired
            else f"{n_rounds} closed loops per row, resampled independently"
        )
        L += [
            "## The paper's computational comparison",
            "",
            "Mean solve time per closed-loop step relative to standard_n10 of the same backend, %, "
            f"with a bootstrap 95 % interval ({how}; {N_BOOT} resamples; the interval reflects "
            "run-to-run timing noise on this machine, not a population of machines). "
            f"Paper (fmincon): {PAPER_EFFORT['proposed']:.0f} % / {PAPER_EFFORT['gran']:.0f} %, "
            f"ratio {PAPER_RATIO:.2f}. Between runs the ratios moved by more "
            "than these intervals (proposed/gran over four `make bench` runs on 2026-12-14: "
            "IPOPT 0.86-1.00, fatrop 0.88-1.15, sqp 0.72-0.83, codegen 1.06-1.14).",
            "",
            _md(eff.fillna("")),
            "",
            *ratio_table(ratios),
            "",
            *explain(ratios),
            "",
        ]
    if data["effort_tr"]:
        L += fmincon_section(data)
    L += vehicle_section(data)
    L += _targets(stats, data)
    if data["scaling"]:
        L += _scaling_section(data["scaling"], out_dir)
    overhead = data["overhead"] or (load(OVERHEAD_NOW)["overhead"] if OVERHEAD_NOW.exists() else {})
    if overhead:
        before = load(OVERHEAD_BEFORE)["overhead"] if OVERHEAD_BEFORE.exists() else {}
        L += ["", *overhead_section(overhead, before, separate=not data["overhead"])]
    return "\n".join(L) + "\n"


VEHICLE_TARGET = 3.0  # the vehicle's per-step time may be at most 3x the paper scenario's


def vehicle_section(data: dict) -> list[str]:
    """The vehicle scenario's closed loop against the paper scenario's at the same horizon
    (``benchmarks/test_bench_vehicle.py``): per-step figures and their ratio with an interval."""
    runs = data["vehicle"]
    if not {"paper", "vehicle"} <= set(runs):
        return []
    st = {name: loop_stats(runs[name]) for name in ("paper", "vehicle")}
    backend = runs["vehicle"].get("backend", "")
    rows = [
        {
            "scenario": name,
            "n_vars": s["n_vars"],
            "median ms/step": s["median_ms"],
            "mean ms/step": s["mean_ms"],
            "iterations/step": s["iters"],
            "ms/iteration": s["ms_per_iter"],
            "failed solves": s["failures"],
            "rounds": s["rounds"],
        }
        for name, s in st.items()
    ]
    r = st["vehicle"]["mean_ms"] / st["paper"]["mean_ms"]
    lo, hi = _ratio_ci(st["vehicle"]["per_round_mean"], st["paper"]["per_round_mean"], False)
    stamp = runs["vehicle"]["datetime"][:19]
    return [
        "## The vehicle scenario against the paper's",
        "",
        f"The proposed scheme's Table I horizon (10 x 0.2 s with X_CI at k_s, then 3 x 0.4 s) "
        f"with {backend} on both scenarios: the nonlinear kinematic bicycle (RK4) with its "
        "function projection to a point mass and moving obstacles as parameters, against the "
        "double and single integrator with the matrix projection "
        f"(`benchmarks/test_bench_vehicle.py`, run of {stamp}; rounds of a 50-step closed loop "
        "each).",
        "",
        _md(pd.DataFrame(rows).set_index("scenario")),
        "",
        f"Vehicle / paper mean time per step: **{r:.2f}** [{lo:.2f}, {hi:.2f}] (bootstrap 95 %, "
        f"rounds resampled independently); target ≤ {VEHICLE_TARGET:g}: "
        f"{_yes(r <= VEHICLE_TARGET, (lo, hi), VEHICLE_TARGET)}.",
        "",
    ]


# Phases of a run in benchmarks/overhead/phases.py, as the report names them
PHASES = {
    "compose": "Hydra: compose the job's config (sweeper check + launcher)",
    "hydra_job": "Hydra: the job around the task (logging, `.hydra/`)",
    "validate": "validate the config",
    "resume": "identity and resume check (code version, record lookup)",
    "perturb": "Monte-Carlo draw",
    "build": "build scenario, horizon, OCP",
    "loop": "closed loop without its solves",
    "certificate": "Theorem 1 certificate",
    "records": "records (frames, summary, files)",
    "rerun": "Rerun logging",
    "other": "rest of the run",
}
MODES = {
    "basic": "basic",
    "joblib": "joblib (2 jobs)",
    "batch_basic": "batch, basic",
    "batch_joblib": "batch, joblib (2 jobs)",
}


def overhead_table(runs: dict, before: dict) -> pd.DataFrame:
    """Median / p95 over a sweep's runs of every phase (ms), per mode, before and now."""
    cols = {}
    for label, src in (("before", before), ("now", runs)):
        for mode in _present(src, list(MODES)):
            info = src[mode]
            per_run = {**info["per_run"], "total overhead": info["overhead_per_run"]}
            per_run["solves (not overhead)"] = info["solve_per_run"]
            cols[f"{MODES.get(mode, mode)}, {label}"] = {
                PHASES.get(k, k): f"{1e3 * np.median(v):.0f} / {1e3 * np.percentile(v, 95):.0f}"
                for k, v in per_run.items()
            }
    return pd.DataFrame(cols)


def overhead_section(runs: dict, before: dict, separate: bool = False) -> list[str]:
    """Per-run overhead of a sweep by phase (benchmarks/test_bench_overhead.py); ``separate``:
    from its own run (``reports/bench/overhead.json``), not the run of this report."""
    some = next(iter(runs.values()))
    sweeps = {}
    for label, src in (("before", before), ("now", runs)):
        for mode in _present(src, list(MODES)):
            i = src[mode]
            sweeps[f"{MODES.get(mode, mode)}, {label}"] = {
                "commit": i.get("commit", ""),
                "runs": i["n_runs"],
                "wall (s)": f"{i['wall_s']:.1f}",
                "wall per run without its solves (s)": f"{i['wall_minus_solve_per_run']:.3f}",
                "command start to first job (s)": f"{i['first_job_s']:.1f}",
                "aggregation (s)": f"{i['aggregation_s']:.1f}",
                "load average at the end (1 min)": f"{i['load'][0]:.1f}",
            }
    return [
        "## Per-run overhead of a sweep",
        "",
        f"`benchmarks/test_bench_overhead.py`: one real sweep of {some['n_runs']} closed loops "
        "(draws 0-7 of the `montecarlo` preset x its three rows, IPOPT, Rerun logging on) per "
        "launcher, every phase of every run timed in every process of the sweep by "
        "`benchmarks/overhead/sitecustomize.py` (the same timer for any commit; 'before' is the "
        "start commit of issue 18, `reports/bench/overhead_before.json`). Overhead: a run's wall "
        "time without its solves. Median / p95 over the runs, ms; Hydra's composition is the "
        "sweep's total divided by its runs. One sweep each on the shared 2-core machine: the load "
        "average beside each shows how contended it was; differences of a few ms mean nothing."
        + (
            " These figures come from a run of the overhead benchmark by itself "
            "(`reports/bench/overhead.json`, commit in the second table), not from the run above."
            if separate
            else ""
        ),
        "",
        _md(overhead_table(runs, before).fillna("")),
        "",
        "Per sweep (launch and aggregation are paid once):",
        "",
        _md(pd.DataFrame(sweeps).fillna("")),
        "",
    ]


def _scaling_section(scal_by_first: dict, out_dir: Path) -> list[str]:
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
        wide = wide[_present(wide.columns, BACKENDS)].reset_index()
        wide[["k_s", "n_vars"]] = wide[["k_s", "n_vars"]].astype(int).astype(str)
        iters = df.pivot(index=["k_s"], columns="backend", values="iters_median")
        iters = iters[_present(iters.columns, BACKENDS)].reset_index()
        iters["k_s"] = iters["k_s"].astype(int).astype(str)
        ref = df[df["backend"] == "ipopt"].set_index("k_s")["cost"]
        dev = df.assign(d=100 * (df["cost"] / df["k_s"].map(ref) - 1))
        dev = dev.pivot(index="k_s", columns="backend", values="d")
        dev = dev[_present(dev.columns, BACKENDS)].reset_index()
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
                f"| {be} | {exps[be]:.2f} {_ci(ex_ci.get(be))} | {it_exps[be]:.2f} | "
                f"{int(df[df['backend'] == be]['failures'].sum())} |"
                for be in _present(exps, BACKENDS)
            ],
            "",
            f"![scaling]({png})",
            "",
        ]
    return L


def versus(info: dict, seed: int = 0) -> dict:
    """Paired per-round figures of one row: median per-step solve of every runner, the fastest
    mgmpc backend, its ratio to IPOPT and to do-mpc with bootstrap intervals, its overheads."""
    names = info["names"]
    med = {n: np.array([r[n]["median_solve_s"] for r in info["rounds"]]) for n in names}
    ours = [n for n in names if n in BACKENDS or "wall_s" in info["rounds"][0][n]]
    fast = min(ours, key=lambda n: float(np.mean(med[n])))
    out = {"median_ms": {n: 1e3 * float(np.median(v)) for n, v in med.items()}, "fastest": fast}
    for other in ("ipopt", "do-mpc"):
        if other in med:
            r = float(np.mean(med[fast]) / np.mean(med[other]))
            out[f"vs_{other}"] = (r, _ratio_ci(med[fast], med[other], paired=True, seed=seed))
    rounds = [r[fast] for r in info["rounds"]]
    solve = sum(r["sum_solve_s"] for r in rounds)
    t_wall = sum(r["sum_t_wall_total_s"] for r in rounds)
    wall = sum(r["wall_s"] for r in rounds)
    out["overhead_call"] = 1 - t_wall / solve
    out["overhead_loop"] = 1 - t_wall / wall
    out["rounds"] = len(info["rounds"])
    return out


def _ci(ci) -> str:
    return f"[{ci[0]:.2f}, {ci[1]:.2f}]" if ci else ""


def _yes(ok: bool, ci: tuple[float, float] | None = None, threshold: float | None = None) -> str:
    verdict = "**yes**" if ok else "**no**"
    if ci is not None and threshold is not None and ci[0] <= threshold <= ci[1]:
        verdict += " (the interval straddles the threshold: either way from run to run)"
    return verdict


def _targets(stats: dict, data: dict) -> list[str]:
    L = [
        "## Speed targets",
        "",
        "Speed-ups come from the interleaved comparison (`benchmarks/test_bench_versus.py`: "
        "every round runs the row's 50-step closed loop with each backend, and do-mpc on "
        "standard_n10, in a rotated order); ratios are of the mean of the per-round medians of "
        "the per-step solve time, with a paired bootstrap 95 % interval over rounds.",
        "",
        "| target | measured | met |",
        "|:--|:--|:--|",
    ]
    vp, vs = data["versus"].get("proposed"), data["versus"].get("standard_n10")
    if vp:
        v = versus(vp)
        r, (lo, hi) = v["vs_ipopt"]
        fast = v["fastest"]
        L.append(
            f"| fastest backend per-step median ≤ 0.15 × IPOPT's on proposed | {fast}: "
            f"{v['median_ms'][fast]:.3f} ms vs IPOPT {v['median_ms']['ipopt']:.3f} ms: "
            f"{r:.3f} × [{lo:.3f}, {hi:.3f}] ({v['rounds']} rounds) | "
            f"{_yes(r <= 0.15, (lo, hi), 0.15)} |"
        )
        L.append(
            f"| Python overhead per step < 10 % for the fastest ({fast}, proposed) | "
            f"around the solver call (solve time − t_wall_total): {100 * v['overhead_call']:.1f} %"
            f"; whole closed-loop step (initial guess, solve call, input, plant step, record): "
            f"{100 * v['overhead_loop']:.1f} % | {_yes(v['overhead_call'] < 0.10)} (solver call)"
            f", {_yes(v['overhead_loop'] < 0.10)} (whole step) |"
        )
    if vs and "vs_do-mpc" in versus(vs):
        v = versus(vs)
        r, (lo, hi) = v["vs_do-mpc"]
        fast = v["fastest"]
        peer = data["peers"].get("do-mpc", {})
        L.append(
            f"| fastest on standard_n10 ≤ 0.10 × do-mpc {peer.get('version', '5.x')} (defaults) "
            f"solving the same OCP | {fast}: {v['median_ms'][fast]:.3f} ms vs do-mpc "
            f"`make_step` {v['median_ms']['do-mpc']:.3f} ms: {r:.3f} × [{lo:.3f}, {hi:.3f}] | "
            f"{_yes(r <= 0.10, (lo, hi), 0.10)} |"
        )
    else:
        L.append(
            "| fastest on standard_n10 ≤ 0.10 × do-mpc | not measured (install the `peers` "
            "extra; the comparison is skipped without do-mpc) | – |"
        )
    peer = data["peers"].get("do-mpc")
    if peer and ("standard_n10", "ipopt") in stats:
        ref = stats[("standard_n10", "ipopt")]
        L.append(
            f"| (do-mpc poses the same OCP?) | do-mpc V* {peer['cost']:.1f}, side {peer['side']}, "
            f"{peer.get('iterations_mean', math.nan):.1f} IPOPT iterations per step; mgmpc "
            f"(IPOPT) V* {ref['cost']:.1f}, side {ref['side']}, {ref['iters']:.1f} iterations "
            "per step (do-mpc's obstacle constraints act on x_0..x_{N-1}, mgmpc's on x_1..x_N) "
            "| – |"
        )
    for first, scal in data["scaling"].items():
        _, exps = scaling(scal)
        ex_ci = exponent_intervals(scal)
        for be in [b for b in STRUCTURED if b in exps]:
            L.append(
                f"| structured backend ({be}) per-step time grows at most linearly up to "
                f"k_s = 160 (fitted exponent ≤ 1.2), {FIRST_GUESS.get(first, first)} | "
                f"{exps[be]:.2f} {_ci(ex_ci.get(be))} | "
                f"{_yes(exps[be] <= 1.2, ex_ci.get(be), 1.2)} |"
            )
    return [*L, "", *TRIED]


# What was measured for the speed targets besides the suite (interleaved 50-step closed loops of
# the proposed row in one process, rotated order, 2026-12-14); kept only what helped.
TRIED = [
    "**What was tried for the speed targets** (besides this suite: interleaved 50-step closed "
    "loops of the proposed row in one process, rotated order, 4-6 rounds, 2026-12-14):",
    "",
    "- kept: `fatrop_c`, the whole fatrop `nlpsol` generated to C by CasADi (NLP functions and "
    "the stage-wise interface to fatrop), compiled once and called through ctypes: 0.62 ms per "
    "step against codegen 0.80 ms and fatrop 1.00 ms in the same run, identical iteration "
    "counts and iterates (to 1e-9, `tests/test_solvers.py`). Of codegen's ~1 ms solve the NLP "
    "functions take ~0.11 ms; the rest is fatrop's own work (0.82 ms by its timer, search "
    "directions 0.24 ms of it) and CasADi's C++ plumbing around it, which the generated C drops.",
    "- kept: `OCP.solve` through CasADi's `FunctionBuffer` (fixed NumPy arrays, no argument "
    "conversion) instead of the positional `Function.call`: codegen 0.711 ms against 0.784 ms "
    "per step (-9 %); the call's overhead over the solver's own time fell from 8.7 % to 0.2 %. "
    "CasADi keeps no `t_wall_total` on this path, so the solver's own time is now `perf_counter` "
    "around the bare evaluation (for fatrop_c, `clock_gettime` inside the C); before, it was "
    "CasADi's timer inside `Function.call`.",
    "- the per-step table at the top runs backend after backend (fatrop_c last, minutes "
    "after codegen), so load drift enters it: in the run of 2026-12-14 17:55 it showed fatrop_c "
    "no faster than codegen on four rows (proposed 0.815 against 0.774 ms), while interleaved "
    "fatrop_c was 19-25 % faster on every row tried: proposed 0.537 against 0.690 ms and "
    "standard_n10 0.423 against 0.560 (that run's interleaved benchmark), standard_n16 0.738 "
    "against 0.909 and gran 0.664 against 0.820 (4 interleaved rounds each, right after).",
    "- kept: a lean closed-loop step. Around a 0.5 ms fatrop_c solve the loop spent ~1.3 ms "
    "in Python (shifted guess built node by node 0.7 ms, the Theorem 1 candidate and its check "
    "1 ms, unpacking, CasADi call overhead; 55-66 % of the step in the run of 2026-12-14 "
    "17:56). Now the hold and shifted guesses are matrices built once per OCP and applied as "
    "one product, plan, segment costs and the solver output's violation are derived when first "
    "read (after the loop), and the Theorem 1 check, which does not choose the input, runs "
    "after the loop as one CasADi function mapped over all steps (~29 us a step for proposed, "
    "which would add ~5 % if it ran between the solves). Measured after the change (10 loops "
    "of 50 steps, fatrop_c): 25-50 us of Python a step, 6.5-6.9 % of the step on proposed, "
    "standard_n10 and gran.",
    "- the regression gate (`make bench-compare`): pytest-benchmark's raw-median comparison "
    "failed 36 of 103 benchmarks of an unchanged tree right after `make bench` (up to +70 %; a "
    "fixed pure-Python workload's 2-second medians moved between 8.4 and 13.9 ms on this "
    "machine with nothing else running). Kept: every round is bracketed by a ~1.5 ms "
    "calibration workload; a benchmark regresses when both its median round time and its "
    "median round time / calibration grew by more than 10 %, and a re-run confirms it. Gated "
    "are the 84 single-solve and closed-loop benchmarks, run first in a fresh process in `make "
    "bench` as in the gate (sqp's single solves ran 11-19 % slower in a fresh process than "
    "after the scaling study's long-horizon solves). Calibrated medians alone flagged 4-5 of 84 "
    "per check of an unchanged tree, 1 confirmed each time (sqp_hpipm single solves whose "
    "baseline calibration had run 25 % slow while the solves had not); with both required, "
    "three checks flagged none, and an injected 25 % slowdown of `OCP.solve` was flagged on 42 "
    "of 42 single solves (41 confirmed).",
    "- not kept (within ±3 % of the defaults, the noise here): fatrop `mu_init` 1e-2 (13.6 "
    "instead of 14.5 iterations per step, not faster), 1e-3, `linsol_it_ref: false`, "
    "`max_soc: 0`, `linsol_increased_accuracy: false`, `bound_push`/`bound_frac` 1e-4, "
    "`mu_linear_decrease_factor` 0.1; `-O3 -march=native` for the compiled code (the functions "
    "are ~10 % of the solve). fatrop 1.1.8 rejects `warm_start_init_point`; a dual warm start "
    "was not tried (the closed loop's initial guesses carry no multipliers).",
    "- not kept: the whole `sqpmethod` + `qrqp` generated to C: 1.05 ms against 1.11 ms for the "
    "plugin on the first proposed OCP (qrqp's active-set work dominates; 7 SQP iterations).",
    "- target 3 (exponent ≤ 1.2): fatrop's per-step time grew faster than linearly because "
    "its iteration count did (13.7 → 77.4 mean iterations per step from k_s = 10 to 160), not "
    "its cost per iteration (exponent ~0.95 per step). The cause is the first step: from "
    "`hold`, fatrop needs 57 / 269 / 484 iterations at k_s = 20 / 80 / 160 and ends in a plan "
    "that reaches the target, then loops back around the circle (p_x back to 8.5) and returns "
    "(cost 9357.5 against IPOPT's 5482.8 at k_s = 80); the shifted guesses carry that loop into "
    "every later plan, which then takes 17-46 iterations a step. IPOPT with `mu_strategy: "
    "monotone` lands in such solutions too (k_s = 160: +5609), its default adaptive barrier "
    "does not. Started at IPOPT's optimum, fatrop converges in 13-14 iterations at every k_s; "
    "from IPOPT's shifted plans, 13-15. No fatrop option moved the first solve to the good "
    "optimum (`mu_init` 0.01 / 1 / 10, `bound_push`, `bound_frac`, "
    "`mu_linear_decrease_factor` 0.5, `mu_allow_fast_monotone_decrease: false`, `max_soc: 0`). "
    "Kept: `guess.first: multistart` (the best homotopy guess at the first step, then shifted "
    "guesses as before; default stays `hold`, as Table I) and the second scaling protocol "
    "above, where every backend solves the same problems; and the `sqp_hpipm` backend "
    "(sqpmethod with hpipm given the OCP's stage sizes: a Riccati-based QP whose cost grows "
    "linearly, and 1-5 SQP iterations a step from the shifted plan). sqp_hpipm converges to "
    "another local solution than IPOPT on the proposed Table I row (V* +0.56 %, from step 7; "
    "fatrop reaches it too from the same guess) and, in 50-step loops of the scaling rows from "
    "`hold`, passes the circle above where IPOPT passes below for k_s ≥ 20.",
    "",
]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m mgmpc.report.bench.core", description=__doc__)
    ap.add_argument("json", nargs="?", type=Path, default=DEFAULT_JSON)
    ap.add_argument("--out", type=Path, default=ROOT / "reports")
    ap.add_argument(
        "--extra",
        type=Path,
        action="append",
        default=[],
        help="benchmarks of another run to add (each section names the run it comes from)",
    )
    args = ap.parse_args(argv)
    for path in (args.json, *args.extra):
        if not path.exists():
            print(
                f"mgmpc.report.bench.core: error: {path} not found (run `make bench`)",
                file=sys.stderr,
            )
            return 2
    data = load(args.json)
    for path in args.extra:
        for kind, entries in load(path).items():
            if kind != "meta":
                data[kind].update(entries)
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        name = args.json.resolve().relative_to(ROOT)
    except ValueError:
        name = args.json
    text = render(data, str(name), args.out)
    (args.out / "bench.md").write_text(text)
    print(f"wrote {args.out / 'bench.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The paper's computational comparison per backend: per-step times, agreement with IPOPT, effort
relative to standard_n10 with bootstrap intervals, the proposed/gran ratio and its split into fewer
variables and fewer iterations.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from mgmpc.report.bench.common import (
    AGREE_REL,
    DEFAULT_JSON,
    PAPER_EFFORT,
    PAPER_RATIO,
    ROWS,
    against,
    change,
    load,
    loop_stats,
    pct,
    ratio_ci,
    share,
)


def per_step_table(stats: dict, rows, backends) -> pd.DataFrame:
    t = pd.DataFrame(index=rows, columns=backends, dtype=float)
    for (row, be), s in stats.items():
        t.loc[row, be] = s["median_ms"]
    t.index.name = "median solve ms / step"
    return t


def agreement_table(stats: dict, rows, backends) -> pd.DataFrame:
    recs = []
    for row, be, s, d, ref in against(stats, rows, backends, "ipopt"):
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
            out[row] = (r, *ratio_ci(s["per_round_mean"], ref["per_round_mean"], paired, seed))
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
            lo, hi = ratio_ci(p["per_round_mean"], g["per_round_mean"], paired, seed)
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
        ratio = (float(r), *ratio_ci(p["per_round_mean"], g["per_round_mean"], paired))
    m = data["meta"]
    return {
        "rows": pct,
        "ratio": ratio,
        "rounds": len(src[("standard_n10", backend)]["per_round_mean"]),
        "paired": paired,
        "commit": m["commit"] + ("-dirty" if m["dirty"] else ""),
        "date": m["datetime"][:10],
    }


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
        s_it = share(r["iter_ratio"], r["ratio"])
        s_var = share(r["per_iter_ratio"], r["ratio"])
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
            f"{r['n_vars'][0]}, {r['n_vars'][1]} | {pct(s_it)} | {pct(s_var)} |"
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


def explain(ratios: dict, elsewhere: dict | None = None) -> list[str]:
    """The proposed/gran ratio in words: how much fewer variables and iterations each buy.

    ``elsewhere``: label -> proposed/gran ratio of the backends of the fmincon-class section, so
    that the largest saving stated here says where a larger one is measured."""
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
            f"{r['iters'][0]:.1f} / {r['iters'][1]:.1f} ({change(it, 'fewer', 'more')}) × "
            f"time per iteration ({change(per, 'less', 'more')})."
        )
    fewer_it = [be for be, r in ratios.items() if r["iter_ratio"] < 1]
    cheaper = [be for be, r in ratios.items() if r["per_iter_ratio"] < 1]
    best = min(ratios, key=lambda be: ratios[be]["ratio"])
    more = {lab: r for lab, r in (elsewhere or {}).items() if r < ratios[best]["ratio"]}
    beyond = (
        "; the fmincon-class section's loops that converged save more: "
        + ", ".join(f"{lab} {100 * (1 - r):.0f} %" for lab, r in more.items())
        if more
        else ""
    )
    L += [
        "",
        "Measured: the smaller problem makes an iteration cheaper with "
        + (", ".join(cheaper) or "no backend")
        + "; proposed needs fewer iterations than gran with "
        + (", ".join(fewer_it) or "no backend")
        + f". So the largest saving of these backends ({best}: "
        f"{100 * (1 - ratios[best]['ratio']):.0f} %, the paper: 33 %{beyond}) comes mostly "
        "from the smaller problem. A hypothesis, not measured: if fmincon's cost per iteration "
        "grew with the cube of the problem size (dense quasi-Newton Hessian, dense factorisation), "
        f"the size alone would give {vr:.2f}³ = {vr**3:.2f}, close to the paper's "
        f"{PAPER_RATIO:.2f}; the sparse, structure-exploiting solvers here grow about linearly "
        "per iteration (see the scaling study) and pay a fixed cost per iteration on top.",
    ]
    return L

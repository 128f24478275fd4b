"""The effort claim with the fmincon-class backends (benchmarks/test_bench_fmincon.py) in both
transcriptions: time and evaluations per step, time per iteration against n_vars, solution
quality, and what the stand-in shows about the paper's 33 %.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from mgmpc.report.bench.common import (
    DEFAULT_JSON,
    N_BOOT,
    PAPER_EFFORT,
    PAPER_RATIO,
    ROWS,
    against,
    ci_text,
    fit_exponent,
    in_order,
    load,
    loop_stats,
    markdown,
    pct,
    ratio_ci,
    share,
)
from mgmpc.report.bench.effort import effort, effort_inputs, ratio_table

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
                "limited": rs[0].get("limited") or {},  # runs of make bench since 2026-12-23
                "rounds": len(rs),
            }
    order = [f"{be} {t}" for be in DENSE_ORDER for t in ("MS", "SS")]
    labels = in_order({lab for _, lab in out}, order)
    return out, labels


def per_iteration_fits(src: dict, labels, rows, seed: int = 0, n: int = 2000) -> dict:
    """Fitted exponent of the time per iteration over n_vars across the rows, per label and per
    backend (both transcriptions pooled), with a 95 % bootstrap interval over rounds (resampled
    jointly for all rows: they ran in the same rounds)."""
    rng = np.random.default_rng(seed)
    groups = {lab: [lab] for lab in labels}
    for be in dict.fromkeys(lab.rsplit(" ", 1)[0] for lab in labels):  # in the labels' order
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
    for row, lab, s, d, _ in against(src, rows, labels, "ipopt MS"):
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
            f"{g['iters']:.1f} | {per[0]:.1f}, {per[1]:.1f} | {pct(share(it, ratio))} | "
            f"{pct(share(per[0] / per[1], ratio))} |"
        )
    t["paper (fmincon, time)"] = [
        f"{PAPER_EFFORT[r]:.0f}" if r in PAPER_EFFORT else "" for r in rows
    ]
    t.index.name = "evaluations per step, % of standard_n10"
    return t, lines


def against_paper(r: float, ci: tuple[float, float], paper: float) -> str:
    if ci[0] <= paper <= ci[1]:
        return "the paper's value lies in the interval"
    return f"{round(100 * (r / paper - 1)):+d} % from the paper's"


def fmincon_verdict(
    src: dict, ratios: dict, labels, seed: int = 0, capped: dict | None = None
) -> list[str]:
    """The paper's 151 % / 226 % / 0.67 against each fmincon-class label, in words; a label with
    a loop that did not converge (``capped``: label -> its rows) is flagged and never the
    closest."""
    capped = capped or {}
    p151, p226 = PAPER_EFFORT["proposed"] / 100, PAPER_EFFORT["gran"] / 100
    L = ["**Is the paper's effort claim reproduced by this solver class?**", ""]
    closest = None
    for lab in labels:
        keys = [(row, lab) for row in ("proposed", "gran", "standard_n10")]
        if lab not in ratios or not all(k in src for k in keys):
            continue
        p, g, s10 = (src[k]["per_round_mean"] for k in keys)
        rp, rg = p.mean() / s10.mean(), g.mean() / s10.mean()
        cp, cg = ratio_ci(p, s10, True, seed), ratio_ci(g, s10, True, seed + 1)
        r = ratios[lab]
        L.append(
            f"- {lab}: proposed {100 * rp:.0f} % [{100 * cp[0]:.0f}, {100 * cp[1]:.0f}] of "
            f"standard_n10 (paper {100 * p151:.0f} %: {against_paper(rp, cp, p151)}), gran "
            f"{100 * rg:.0f} % [{100 * cg[0]:.0f}, {100 * cg[1]:.0f}] (paper {100 * p226:.0f} %: "
            f"{against_paper(rg, cg, p226)}), proposed/gran {r['ratio']:.2f} "
            f"[{r['ci'][0]:.2f}, {r['ci'][1]:.2f}] (paper {PAPER_RATIO:.2f}: "
            f"{against_paper(r['ratio'], r['ci'], PAPER_RATIO)})"
            + (
                f"; **not converged**: {', '.join(capped[lab])}, so these figures are not the "
                "method's."
                if lab in capped
                else "."
            )
        )
        if lab.split(" ")[0] != "ipopt" and lab not in capped:
            dist = abs(math.log(r["ratio"] / PAPER_RATIO)) + abs(math.log(rg / p226))
            if closest is None or dist < closest[0]:
                closest = (dist, lab, r)
    if closest is not None:
        _, lab, r = closest
        s_it, s_var = share(r["iter_ratio"], r["ratio"]), share(r["per_iter_ratio"], r["ratio"])
        saving = r["ci"][1] < 1.0
        L += [
            "",
            "Closest to the paper's pattern (proposed/gran and gran/standard_n10 together; of "
            "the loops that converged): "
            f"**{lab}**. Its proposed/gran ratio {r['ratio']:.2f} is iterations "
            f"{r['iters'][0]:.1f} / {r['iters'][1]:.1f} per step × time per iteration "
            f"{r['ms_per_iter'][0]:.1f} / {r['ms_per_iter'][1]:.1f} ms"
            + (
                f": {pct(s_var)} of the log-ratio comes from the cheaper iteration of the "
                f"smaller problem ({r['n_vars'][0]} against {r['n_vars'][1]} variables, "
                f"{r['fevals'][0]:.0f} against {r['fevals'][1]:.0f} evaluations per step) and "
                f"{pct(s_it)} from fewer iterations."
                if saving
                else "; the interval reaches 1: no saving to split."
            ),
        ]
    by_evals = []
    for lab in (lab for lab in labels if lab not in capped):
        keys = [(row, lab) for row in ("proposed", "gran", "standard_n10")]
        if all(k in src and math.isfinite(src[k]["fevals"]) for k in keys):
            p, g, s10 = (src[k]["fevals"] for k in keys)
            dist = abs(math.log(p / g / PAPER_RATIO)) + abs(math.log(g / s10 / p226))
            by_evals.append((dist, lab, p / s10, g / s10, p / g))
    if by_evals:
        _, lab, rp, rg, rpg = min(by_evals)
        L += [
            "",
            f"In evaluations per step (below; of the loops that converged) the closest is "
            f"**{lab}**: proposed "
            f"{100 * rp:.0f} %, gran {100 * rg:.0f} % of standard_n10, proposed/gran {rpg:.2f} "
            f"(paper, in time: {100 * p151:.0f} %, {100 * p226:.0f} %, {PAPER_RATIO:.2f}).",
        ]
    return L


def fmincon_ratios(data: dict) -> dict[str, float]:
    """label -> proposed/gran mean solve time of the fmincon-class section's loops that
    converged (:func:`unconverged`)."""
    src, labels = fmincon_inputs(data)
    capped = unconverged(src, labels, VERDICT_ROWS)
    return {
        lab: float(src[("proposed", lab)]["per_round_mean"].mean()
                   / src[("gran", lab)]["per_round_mean"].mean())
        for lab in labels
        if ("proposed", lab) in src and ("gran", lab) in src and lab not in capped
    }  # fmt: skip


STEPS = 50  # closed-loop steps of every benchmark loop
# A loop that failed on more than this share of its steps beyond IPOPT's loop of the same row
# (standard_n8_dt04's OCPs without a feasible point fail for every solver) did not converge: its
# effort is that of a limit (fmincon's MaxFunctionEvaluations), not of the method
NOT_CONVERGED = 0.1
REFERENCE = "ipopt MS"
VERDICT_ROWS = ("proposed", "gran", "standard_n10")  # the rows of the effort verdicts


def unconverged(src: dict, labels, rows) -> dict[str, list[str]]:
    """label -> the rows whose loop failed on more than :data:`NOT_CONVERGED` of its steps
    beyond :data:`REFERENCE`'s loop of the same row."""
    out: dict[str, list[str]] = {}
    for lab in labels:
        for row in rows:
            s, ref = src.get((row, lab)), src.get((row, REFERENCE))
            excess = s["failures"] - (ref["failures"] if ref else 0) if s else 0
            if excess > NOT_CONVERGED * STEPS:
                why = ", ".join(f"{n} stopped by {st}" for st, n in s.get("limited", {}).items())
                out.setdefault(lab, []).append(
                    f"{row} ({s['failures']} of {STEPS} failed{': ' + why if why else ''})"
                )
    return out


def fmincon_section(data: dict) -> list[str]:
    """The paper's effort claim with the fmincon-class backends, both transcriptions."""
    src, labels = fmincon_inputs(data)
    rows = in_order({r for r, _ in src}, ROWS)
    eff, ratios = effort(src, rows, labels, paired=True)
    fits = per_iteration_fits(src, labels, rows)
    eval_table, eval_lines = evaluation_effort(src, labels, rows)
    rounds = {lab: src[(rows[0], lab)]["rounds"] for lab in labels}
    capped = unconverged(src, labels, rows)
    capped_verdict = unconverged(src, labels, [r for r in rows if r in VERDICT_ROWS])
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
        markdown(eff.fillna("")),
        "",
        *ratio_table(ratios),
        "",
        *(
            [
                "**Loops that did not converge** (failed solves on more than "
                f"{100 * NOT_CONVERGED:.0f} % of the steps beyond IPOPT's loop of the same row, "
                "whose failures on standard_n8_dt04 are OCPs without a feasible point; with "
                "fmincon_like these stop at "
                "MaxFunctionEvaluations, fmincon's 3000: `make sweep EXP=verdicts` counts them, "
                "and runs the same loops with 100000 as the reading `fmincon_budget_1e5`): "
                + "; ".join(f"{lab}: {', '.join(rs)}" for lab, rs in capped.items())
                + ". Every ratio above and below that involves such a loop is that of a budget, "
                "not of a converged solve.",
                "",
            ]
            if capped
            else []
        ),
        "Iterations and evaluations of objective and constraints (finite differences included) "
        "per step, every row:",
        "",
        markdown(work_table(src, labels, rows).loc[rows].fillna("")),
        "",
        "Time per iteration against n_vars (over the seven rows; fitted exponent of ms per "
        "iteration, 95 % bootstrap interval over rounds; with forward differences an iteration "
        "costs about n_vars + 1 evaluations):",
        "",
        "| backend | n_vars | exponent [95 % CI] | evaluations per iteration |",
        "|:--|:--|:--|:--|",
        *[
            f"| {name} | {f['n_vars'][0]}-{f['n_vars'][1]} | {f['exponent']:.2f} "
            f"{ci_text(f['ci'])} | "
            + (
                f"{f['evals_per_iter'][0]:.0f}-{f['evals_per_iter'][1]:.0f}"
                if f["evals_per_iter"]
                else "– (exact derivatives)"
            )
            + " |"
            for name, f in fits.items()
        ],
        "",
        *fmincon_verdict(src, ratios, labels, capped=capped_verdict),
        "",
        "The same comparison in evaluations of objective and constraints per step (the finite "
        "differences included, as fmincon's funcCount): machine-independent, and what fmincon's "
        "time follows where calling the user's MATLAB function dominates an iteration (a "
        "hypothesis about the paper's set-up, not measured here). An evaluation costs more on a "
        "longer horizon (one simulation of every node), which this count leaves out:",
        "",
        markdown(eval_table.fillna("")),
        "",
        *eval_lines,
        "",
        "Solution quality, every row's closed loop beside IPOPT's: a cheaper effort that came "
        "with another path would show here (standard_n8_dt04's failed solves are OCPs without "
        "a feasible point, the same for every solver):",
        "",
        markdown(quality_table(src, labels, rows).fillna("")),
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


def class_ratios(path: Path = DEFAULT_JSON) -> list[dict]:
    """proposed/gran mean solve time per step of every backend (and transcription) of a saved
    ``make bench`` run, with its paired 95 % interval and the failed solves of each loop: the
    timed lines of the verdict table's effort section. Empty without the file.

    Each: ``label`` (``ipopt MS``, ``fmincon_like SS``, ``fatrop``, ...), ``ratio``, ``ci``,
    ``rounds``, ``failures`` (row -> failed solves of its loop, for proposed, gran and
    standard_n10).
    """
    if not Path(path).is_file():
        return []
    data = load(path)
    src, _ = fmincon_inputs(data)
    stats = {k: loop_stats(v) for k, v in data["loop"].items()}
    sparse, paired = effort_inputs(data, stats)
    out = []
    for inputs, is_paired, fails, suffix in (
        (src, True, src, ""),
        (sparse, paired, stats, " MS (effort benchmark)"),
    ):
        for label in dict.fromkeys(lab for _, lab in inputs):
            p, g = inputs.get(("proposed", label)), inputs.get(("gran", label))
            if not (p and g):
                continue
            ci = ratio_ci(p["per_round_mean"], g["per_round_mean"], is_paired)
            out.append(
                {
                    "label": label + suffix,
                    "ratio": float(p["per_round_mean"].mean() / g["per_round_mean"].mean()),
                    "ci": (float(ci[0]), float(ci[1])),
                    "rounds": len(p["per_round_mean"]),
                    "failures": {
                        row: int(fails[(row, label)]["failures"])
                        for row in ("proposed", "gran", "standard_n10")
                        if (row, label) in fails
                    },
                }
            )
    return out

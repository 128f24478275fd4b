"""``reports/README.md``: the reference report, its figures read from the data it describes."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from mgmpc.report.sweep.tables import (
    INSIDE_TOL,
    TABLE1_COLUMNS,
    commit_note,
    results_view,
    to_markdown,
)

# Table I in the README: every column but the detail kept in table1.* (timings: results_view)
SUMMARY_COLUMNS = [
    c for c in TABLE1_COLUMNS if c not in {"reached", "min_clearance", "time_inside_s"}
]


def timing_note(contended: bool) -> str:
    """Where this sweep's own solve times are, and why they are no result."""
    how = " measured while other runs shared the cores," if contended else ""
    return (
        "Timing: this sweep's own solve times (`solve_ms_mean/median/p95`, and `effort_pct` "
        "made from them) are in [table1.csv](table1.csv) and [runs.csv](runs.csv) only, and the "
        f"x axis of [pareto.png](pareto.png) is one: one closed loop per row,{how} so they move "
        "by tens of percent between identical runs. Everything else here is the same, bit for "
        "bit, on every run of the same commit on this machine."
    )


def bench_note(bench: dict | None, reports: str = "") -> str:
    """What the ``effort_bench`` column is and where it comes from (``reports``: the path of
    reports/ from the Markdown file that links to bench.md)."""
    if bench is None:
        return (
            "`effort_bench`: no saved `make bench` run for this solver "
            f"(`{reports}bench/latest.json`); run `make bench`."
        )
    how = "interleaved" if bench["paired"] else "repeated"
    return (
        "`effort_bench` is the mean solve time relative to standard_n10 (%, as the paper's "
        "`paper_effort_pct`) with its bootstrap 95 % interval, from `make bench` "
        f"({bench['rounds']} {how} rounds of every row's closed loop, "
        f"commit `{bench['commit']}`, {bench['date']}; "
        f"[{reports}bench.md]({reports}bench.md)), not from this sweep's single loops."
    )


def _row(t: pd.DataFrame, name: str, col: str):
    sel = t.loc[t["controller"] == name, col]
    return sel.iloc[0] if len(sel) else math.nan


def _certificate_finding(t1) -> str:
    held = [f"{c} {h}" for c, h in zip(t1["controller"], t1["certificate"], strict=True)]
    return (
        "Measured: " + ", ".join(held) + ". The theory expects the proposed scheme (X_CI at "
        "k_s) to hold at every checked step and gives no guarantee for the rows whose CI set "
        "sits elsewhere (NUSH, gran); standard rows with Δt equal to the plant step hold by the "
        "textbook shifted-sequence argument, standard_n8_dt04 does not (its step is 0.4 s). The "
        "candidate describes itself, not the scheme: whether the next OCP is feasible at all is "
        "in [Theorem 1, measured exactly](#theorem-1-measured-exactly)."
    )


def _dt04_finding(t1) -> str:
    row = "standard_n8_dt04"
    if row not in set(t1["controller"]):
        return f"({row} is not in this sweep.)"
    fails, level = int(_row(t1, row, "failures")), float(_row(t1, row, "min_clearance"))
    inside = level < 1 - INSIDE_TOL
    text = (
        f"Measured: {row} has {fails} failed solves with the default guess; its smallest "
        f"ellipse level at a closed-loop sample is {level:.3f}"
        + (" (< 1: inside an obstacle)." if inside else " (outside both obstacles).")
    )
    if inside:
        text += (
            " Its OCP constrains positions only every 0.4 s, so the plant, which moves on "
            "at 0.2 s with the first 0.4 s input, is not held to its predicted path and can "
            "cut into an obstacle, after which the OCP is infeasible."
        )
    return text + " The paper reports 6.0e3 for this row and no failures."


def _solver_failures(runs) -> str:
    """Failed solves on OCPs that Theorem 1's candidate shows feasible, over all runs."""
    if "failures_feasible" not in runs:
        return ""
    n = int(runs["failures_feasible"].fillna(0).sum())
    total = int(runs["failures"].sum())
    if not total:
        return ""
    return (
        f"{n} of the {total} failed solves in this sweep had a feasible Theorem 1 candidate: "
        "there the OCP was feasible and the solver stopped short of a solution (a solver "
        "failure, not infeasibility; IPOPT's status there: `Infeasible_Problem_Detected`). "
        "Such a solve can be fragile: `make sweep EXP=jitter` replays every row 16 times with "
        "the initial guesses multiplied by 1 + 1e-13 N(0, 1) ([jitter/sweep.md](jitter/sweep.md)); "
        "proposed's solve at step 24 failed in all 16 (2026-12-14), and the code before commit "
        "7b2e5fe, whose shifted guess differed from today's by rounding only, passed it (in 51 "
        "iterations, ~13 elsewhere) but failed it in 7 of 8 such replays: whether this row shows "
        "0 or 1 failure is a matter of rounding; its path and V* are the same either way. "
    )


def render_readme(
    t1,
    guesses,
    patterns,
    runs,
    guess: str,
    sweep_dir: Path,
    verdict: str = "",
    bench: dict | None = None,
    contended: bool = False,
    claims: tuple[str, str] = ("", ""),
) -> str:
    """The Markdown text of ``reports/README.md`` (``contended``: the sweep's jobs shared the
    cores, :func:`mgmpc.report.sweep.aggregate.sweep_meta`; ``verdict``: the path choice per row;
    ``claims``: the verdict table of the first screen and the sections below it,
    :func:`mgmpc.report.sweep.verdict.render`).

    Only reproducible figures and the saved bench run's effort appear in it, so it changes only
    when a result does (the sweep's path and times are in report.json).
    """
    commit, dirty = commit_note(runs["git_sha"])
    solver = ", ".join(sorted(set(runs["solver"])))
    mean_abs = lambda col: float(t1[col].abs().mean())  # noqa: E731
    flagged = t1[t1["failures"] > 0]
    inside = t1[t1["min_clearance"] < 1 - INSIDE_TOL]
    local = patterns[patterns["guess"] != "global"]
    full = local[local["matching"] == local["rows"]]["guess"].tolist()
    deepest = t1.loc[t1["max_penetration_m"].idxmax()]
    paper_ratio = _row(t1, "proposed", "paper_effort_pct") / _row(t1, "gran", "paper_effort_pct")
    ratio = (bench or {}).get("ratio")
    n_runs, n_fail_runs = len(runs), int((runs["failures"] > 0).sum())
    lines = [
        "# mgmpc reference report",
        "",
        f"Generated by `make reproduce` (`python -m mgmpc.report <sweep dir>`; which sweep, "
        f"and when: [report.json](report.json)) from {n_runs} closed loops of {commit} "
        f"(solver {solver}, host {runs['host'].iloc[0]}). `make reproduce` regenerates every "
        "file here. Column meanings: [docs/reading-the-report.md](../docs/reading-the-report.md).",
        "",
        *([dirty, ""] if dirty else []),
        claims[0],
        f"## Table I (initial guess `{guess}`, the configured default)",
        "",
        to_markdown(results_view(t1, SUMMARY_COLUMNS)),
        "",
        "`cost` is V* = Σ_{k=0}^{49} l_s(x_{k+1}, u_k) as printed; `cost_alt` is "
        "Σ_{k=0}^{49} l_s(x_k, u_k). " + bench_note(bench) + " All columns and clearances: "
        "[table1.md](table1.md), [table1.csv](table1.csv), [table1.tex](table1.tex) (the "
        "paper's columns beside ours, for LaTeX with booktabs).",
        "",
        timing_note(contended),
        "",
        "![closed-loop paths](trajectories.png)",
        "",
        "## Path choice and V* per initial-guess strategy",
        "",
        "Each cell: side of the circular obstacle passed, V*, and failed solves if any. "
        "Paths per strategy: [guesses.png](guesses.png).",
        "",
        to_markdown(guesses),
        "",
        to_markdown(patterns),
        "",
        "Strategies that reproduce the paper's side for every row: "
        + (", ".join(f"`{g}`" for g in full) if full else "**none**")
        + ". The paper's pattern: standard rows and NUSH pass above the circle, gran and "
        "proposed below (Fig. 2 shows standard_n10, gran and proposed; the other rows' sides are "
        "inferred from their costs).",
        "",
        verdict,
        claims[1],
        "## Deviations from the paper",
        "",
        "Each point the paper leaves open, the reading mgmpc uses by default, the config key "
        "that changes it, and what the data above show.",
        "",
        "1. **Z_CI of the coarse model** (`scenario.models.coarse.ci_input_zero`, default "
        "`false` = *positions only*). Assumption 3 needs P_z(X_CI) ⊆ Z_CI; the smallest such set "
        "is P_z(X_CI) = {|p_y| ≤ 5}, which v = 0 keeps invariant, so it is the literal reading "
        "of a state set for z. It adds nothing beyond Z, so gran has no CI constraint at all. "
        "The *standstill* reading (last coarse input v_{k_f−1} = 0) is `ci_input_zero=true`; "
        "both readings are compared by `make sweep EXP=weights` "
        "([weights/sweep.md](weights/sweep.md)), and the verdict table's reading "
        "`zci_standstill` is the second.",
        "2. **A prediction step other than the plant's** (standard_n8_dt04, NUSH's second "
        "segment): the first input is applied for one 0.2 s plant step and the loop always has "
        "50 steps. " + _dt04_finding(t1),
        f"3. **Initial guess** (`guess.strategy`, default `{guess}`): the paper does not state "
        "fmincon's. The default is the previous solution advanced by one plant step and "
        "interpolated on the non-uniform grid: it is the candidate of the paper's own "
        "recursive-feasibility proof and the textbook MPC warm start; it was not chosen by "
        "comparing with the paper's numbers. `hold`, `previous` and `multistart` (one start "
        "per homotopy class, above/below each obstacle, plus the shifted solution; the "
        "successful solve of least objective wins, solve time summed over starts) are reported "
        "beside it above. The path choice of gran, proposed and the long standard rows depends "
        "on the guess: these OCPs are non-convex and IPOPT returns the local optimum of the "
        "guess's homotopy class.",
        "4. **Cost bookkeeping**: with the default guess the printed V* differs from the paper "
        f"by {mean_abs('cost_delta_pct'):.1f} % on average (absolute), the alternative "
        f"Σ l_s(x_k, u_k) by {mean_abs('cost_alt_delta_pct'):.1f} %. The two differ by "
        "l_s(x_0) − l_s(x_50) ≈ 400 (x_0 is 20 m from the target); the paper's 5.9e3 for "
        "standard MPC is closer to the alternative, which suggests its table counts l_s(x_0, u_0).",
        "5. **Boundary cost** (`controller.boundary_stage_cost`, default `true`): the printed "
        "objective counts both V_s(x_{k_s}) and l_f(z_{k_s}, v_{k_s}); mgmpc does the same.",
        "",
        "## Theorem 1 in the loop",
        "",
        "At every step after a successful solve mgmpc builds the candidate of the proof of "
        "Theorem 1 from the previous solution (detailed inputs shifted one plant step, then "
        "inputs that keep or drive the state into the CI set, u_{k_s} = 0, coarse inputs that "
        "stay in Z_CI, states rolled out from the measured state) and checks every OCP "
        "constraint on it (tolerance `closed_loop.certificate_tol`). `certificate` counts the "
        "steps where it was feasible out of those checked (the CI placements are compared by "
        "`make sweep EXP=ci_placement`, [ci_placement/sweep.md](ci_placement/sweep.md)). "
        + _certificate_finding(t1),
        "",
        "`max_penetration_m` is the deepest radial penetration of an obstacle by the applied "
        "closed-loop path between samples (each 0.2 s step checked at 20 points on the straight "
        "line the plant's position follows); the OCP only constrains the samples, which lie on "
        "the outlines, so chords cut slightly into the convex obstacles. Largest: "
        f"{deepest['max_penetration_m']:.3f} m ({deepest['controller']}).",
        "",
        "Further readings that the paper leaves implicit:",
        "",
        "- **Projection at k_s.** (z, v)_{k_s} = P (x, u)_{k_s} takes v_{k_s} from the velocities "
        "of x_{k_s}. With X_CI at k_s (proposed) those are zero, so the first coarse step is a "
        "standstill and only n_long − 1 coarse steps move. u_{k_s} enters nothing but its bounds "
        "and is kept as a decision variable, as in the paper. The other reading, v_{k_s} a "
        "decision variable of its own in V (the paper's decision vector lists it), is "
        "`reading=vks_free`; the verdict table above says which claims it flips.",
        "- **NUSH** is one non-uniform horizon of the detailed model: no terminal cost at k_s, "
        "V_s at k_f, weights of the 0.4 s steps doubled (eq. qadapt).",
        "- **Terminal weights** are the models' base Q_s, Q_f, unscaled, as printed; stage "
        "weights are scaled by Δt_j/Δt_1 unless given (proposed: Q̃_f, R̃_f as printed, equal "
        "to the scaling).",
        "- **Solver and times.** IPOPT through CasADi, not fmincon: absolute times (ms here, "
        "tenths of a second in the paper) are not comparable; only ratios are. This sweep's "
        "own times come from one closed loop of 50 solves per row and vary by tens of percent "
        "between runs, so the effort figures here are the bench's, from repeated, interleaved "
        "closed loops ([bench.md](bench.md), every backend). "
        + (
            f"proposed/gran mean solve time: {ratio[0]:.2f} [{ratio[1]:.2f}, {ratio[2]:.2f}] "
            f"(paper: {paper_ratio:.2f})."
            if ratio
            else "proposed/gran: no saved bench run with both."
        )
        + " The verdict per solver class: [The effort claim per solver class]"
        "(#the-effort-claim-per-solver-class). Whether the paper's effort figures come from its "
        "solver class: [bench.md, "
        "The effort claim with an fmincon-class solver](bench.md#the-effort-claim-with-an-"
        "fmincon-class-solver) (`solver=fmincon_like`, a dense quasi-Newton interior point on "
        "forward-difference gradients: a stand-in of fmincon, not fmincon; with the paper's "
        "single shooting and with multiple shooting); those loops' side and V* beside IPOPT's: "
        "`make sweep EXP=effort` ([effort/sweep.md](effort/sweep.md)).",
        f"- **Failures.** {n_fail_runs} of {n_runs} runs had failed solves; in Table I: "
        + (
            ", ".join(
                f"{c} ({n})"
                for c, n in zip(flagged["controller"], flagged["failures"], strict=True)
            )
            or "none"
        )
        + ". A failed solve is recorded and the loop applies the last successful plan "
        "(`closed_loop.fallback`). "
        + _solver_failures(runs)
        + "Rows whose closed loop entered an obstacle at a sample: "
        + (", ".join(inside["controller"]) or "none")
        + ".",
        "",
    ]
    return "\n".join(lines)

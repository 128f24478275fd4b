"""Tables of a sweep: Table I beside the paper's values, and path choice per initial guess.

The report only reads verified run records (:mod:`mgmpc.report.sweep.scan`) and the paper's
reference data file.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import pandas as pd
import yaml

log = logging.getLogger("mgmpc.report")

BASELINE = "standard_n10"
GLOBAL = "global"  # the backend of the globally optimal MPC (experiment=table1_global)
# The seven rows of the paper's Table I, in its order (conf/controller/<row>.yaml).
TABLE1_ROWS = (
    "standard_n10",
    "standard_n13",
    "standard_n16",
    "standard_n8_dt04",
    "nush",
    "gran",
    "proposed",
)
TABLE1_COLUMNS = [
    "controller",
    "k_s",
    "dt1",
    "n_long",
    "dt2",
    "long_model",
    "n_vars",
    "cost",
    "paper_cost",
    "cost_delta_pct",
    "cost_alt",
    "cost_alt_delta_pct",
    "solve_ms_mean",
    "solve_ms_median",
    "solve_ms_p95",
    "effort_pct",
    "paper_effort_pct",
    "iters_mean",
    "failures",
    "side",
    "paper_side",
    "global_cost",
    "global_side",
    "reached",
    "min_clearance",
    "max_penetration_m",
    "time_inside_s",
    "certificate",
    "flags",
]
INSIDE_TOL = 1e-6  # an ellipse level below 1 - tol at a closed-loop sample is inside
# Single-loop timings: they move by tens of percent between identical runs, so they stay in the
# CSV files and out of the committed Markdown, where the bench's intervals stand instead.
TIMING_COLUMNS = ("solve_ms_mean", "solve_ms_median", "solve_ms_p95", "effort_pct")
BENCH_COLUMNS = ("effort_bench_pct", "effort_bench_low", "effort_bench_high")


class ReportError(ValueError):
    """The sweep cannot be reported; the message is one line."""


def load_paper(path: Path) -> dict:
    """The paper's reference values: ``{row: {cost, side, effort_pct, ...}}``."""
    try:
        data = yaml.safe_load(Path(path).read_text())
        return dict(data["rows"])
    except (OSError, yaml.YAMLError, KeyError, TypeError) as exc:
        raise ReportError(f"{path}: cannot read the paper's reference table ({exc})") from exc


def collect(records: list[tuple[Path, dict]]) -> pd.DataFrame:
    """One row per solved run of ``records`` (``(run dir, summary)``, :func:`scan.scan_sweep`)."""
    rows = []
    for run_dir, summary in records:
        if summary.get("status", "ok") != "ok":
            continue
        s = {k: v for k, v in summary.items() if k not in ("files", "checksum", "overrides")}
        prov = s.pop("provenance", {}) or {}
        s["git_sha"] = prov.get("git_sha")
        s["timestamp"] = prov.get("timestamp")
        s["host"] = prov.get("host")
        s["run_dir"] = str(run_dir)
        # how each OCP was solved: the local solver from an initial-guess strategy, or globally
        s["method"] = GLOBAL if s.get("solver") == GLOBAL else s.get("guess")
        rows.append(s)
    if not rows:
        raise ReportError("the sweep holds no solved run")
    return pd.DataFrame(rows)


def commit_note(shas) -> tuple[str, str]:
    """What produced a report: ``"commit `abc…`"`` (every distinct commit of its runs), and a
    loud Markdown warning when any of them ran in a working tree with uncommitted changes
    (``-dirty``), else ``""``."""
    shas = sorted({str(s) for s in shas if isinstance(s, str) and s})
    short = [s.removesuffix("-dirty")[:12] + s[len(s.removesuffix("-dirty")) :] for s in shas]
    text = ("commit " if len(short) == 1 else "commits ") + ", ".join(f"`{s}`" for s in short)
    dirty = [s for s in short if s.endswith("-dirty")]
    warning = (
        f"**Warning: produced from a working tree with uncommitted changes ({', '.join(dirty)}): "
        "the commit alone may not give these numbers. Commit, then run again.**"
        if dirty
        else ""
    )
    return (text if shas else "an unknown commit"), warning


def _pct(ours: float, ref: float | None) -> float:
    if ref is None or not math.isfinite(ref) or ref == 0:
        return math.nan
    return 100.0 * (ours - ref) / ref


def table1(runs: pd.DataFrame, paper: dict, guess: str) -> pd.DataFrame:
    """Table I for the runs with initial-guess strategy ``guess``, in the paper's row order.

    ``effort_pct`` is the mean solve time relative to ``standard_n10`` of the same strategy, as the
    paper's 100 % / 151 % / 226 %; ``cost_delta_pct`` is (ours - paper) / paper. ``global_cost``
    and ``global_side`` are those of the globally optimal MPC of the row (runs with
    ``solver=global``), when the sweep holds them.
    """
    sel = runs[runs["method"] == guess].drop_duplicates("controller", keep="last")
    if sel.empty:
        raise ReportError(f"no runs with guess.strategy={guess} in the sweep")
    order = [r for r in paper if r in set(sel["controller"])]
    order += sorted(set(sel["controller"]) - set(order))
    t = sel.set_index("controller").loc[order].reset_index()
    ref = lambda key: [paper.get(c, {}).get(key) for c in t["controller"]]  # noqa: E731
    t["paper_cost"] = ref("cost")
    t["paper_side"] = ref("side")
    t["paper_effort_pct"] = ref("effort_pct")
    t["cost_delta_pct"] = [_pct(a, b) for a, b in zip(t["cost"], t["paper_cost"], strict=True)]
    t["cost_alt_delta_pct"] = [
        _pct(a, b) for a, b in zip(t["cost_alt"], t["paper_cost"], strict=True)
    ]
    t["flags"] = [flags(row) for _, row in t.iterrows()]
    t["certificate"] = [
        f"{h}/{c}" for h, c in zip(t["certificate_held"], t["certificate_checked"], strict=True)
    ]
    best = runs[runs["method"] == GLOBAL].drop_duplicates("controller", keep="last")
    best = best.set_index("controller")
    t["global_cost"] = [best["cost"].get(c, math.nan) for c in t["controller"]]
    t["global_side"] = [best["side"].get(c) for c in t["controller"]]
    base = t.loc[t["controller"] == BASELINE, "solve_ms_mean"]
    t["effort_pct"] = 100.0 * t["solve_ms_mean"] / base.iloc[0] if len(base) else math.nan
    return t[TABLE1_COLUMNS]


def with_bench_effort(t: pd.DataFrame, bench: dict | None) -> pd.DataFrame:
    """``t`` with the effort of every row from ``make bench`` (% of standard_n10 and its 95 %
    interval, :func:`mgmpc.report.bench.effort.table1_effort`; NaN without a bench run)."""
    rows = (bench or {}).get("rows", {})
    t = t.copy()
    for i, col in enumerate(BENCH_COLUMNS):
        t[col] = [rows[c][i] if c in rows else math.nan for c in t["controller"]]
    return t


def effort_cells(t: pd.DataFrame) -> list[str]:
    """``"128 [127, 130]"`` per row: the bench's effort % and its 95 % interval."""
    return [
        f"{m:.0f} [{lo:.0f}, {hi:.0f}]" if math.isfinite(m) else "–"
        for m, lo, hi in zip(*(t[c] for c in BENCH_COLUMNS), strict=True)
    ]


def results_view(t: pd.DataFrame, columns: list[str] | None = None) -> pd.DataFrame:
    """The reproducible columns of Table I for Markdown: no single-loop timing, the bench's
    effort as one ``effort_bench`` cell before ``paper_effort_pct``."""
    cols = [c for c in (columns or list(t.columns)) if c not in TIMING_COLUMNS + BENCH_COLUMNS]
    out = t[cols].copy()
    where = cols.index("paper_effort_pct") if "paper_effort_pct" in cols else len(cols)
    out.insert(where, "effort_bench", effort_cells(t))
    return out


def flags(run) -> str:
    """What a reader must know before trusting a row: failures, fallbacks, collisions, misses."""
    out = []
    if run["failures"]:
        text = f"{run['failures']} failed solves ({run['fallbacks']} fallbacks)"
        steps = run.get("failed_steps")
        if isinstance(steps, list) and len(steps) <= 3:
            text += " at step " + ", ".join(str(k) for k in steps)
        feasible = run.get("failures_feasible", 0)
        if pd.notna(feasible) and int(feasible):
            text += f", {int(feasible)} of them on an OCP that Theorem 1's candidate shows feasible"
        out.append(text)
    if run["min_clearance"] < 1 - INSIDE_TOL:
        out.append("entered an obstacle")
    if not run["reached"]:
        out.append(f"target missed by {run['final_distance']:.2f} m")
    return "; ".join(out)


def guess_table(runs: pd.DataFrame, paper: dict) -> pd.DataFrame:
    """Side passed and V* per row (rows) and initial-guess strategy or ``global`` (columns)."""
    runs = runs.drop_duplicates(["controller", "method"], keep="last")
    side = runs.pivot(index="controller", columns="method", values="side")
    cost = runs.pivot(index="controller", columns="method", values="cost")
    fails = runs.pivot(index="controller", columns="method", values="failures")
    order = [r for r in paper if r in side.index] + sorted(set(side.index) - set(paper))
    cells = side.copy()
    for g in side.columns:
        cells[g] = [
            f"{side.loc[c, g]} {cost.loc[c, g]:.0f}"
            + (f" ({fails.loc[c, g]} fail)" if fails.loc[c, g] else "")
            if isinstance(side.loc[c, g], str)
            else ""
            for c in side.index
        ]
    cells = cells.loc[order]
    cells.insert(
        0,
        "paper",
        [f"{paper[c]['side']} {paper[c]['cost']:.0f}" if c in paper else "" for c in order],
    )
    cells.columns.name = None
    return cells.reset_index()


def pattern_matches(runs: pd.DataFrame, paper: dict) -> pd.DataFrame:
    """Per strategy (and ``global``): how many rows pass the side the paper reports, and which
    do not."""
    out = []
    for g, grp in runs.drop_duplicates(["controller", "method"], keep="last").groupby("method"):
        rows = {c: s for c, s in zip(grp["controller"], grp["side"], strict=True) if c in paper}
        wrong = sorted(c for c, s in rows.items() if s != paper[c]["side"])
        out.append(
            {
                "guess": g,
                "rows": len(rows),
                "matching": len(rows) - len(wrong),
                "mismatched": ", ".join(wrong) or "-",
            }
        )
    return pd.DataFrame(out)


# Display precision per column (default 1 decimal).
DIGITS = {
    "cost": 0,
    "paper_cost": 0,
    "cost_alt": 0,
    "global_cost": 0,
    "local_cost": 0,
    "margin_there_pct": 3,
    "min_clearance": 3,
    "max_penetration_m": 3,
    "time_inside_s": 2,
    "dt1": 2,
    "dt2": 2,
}


def fmt(df: pd.DataFrame) -> pd.DataFrame:
    """Round float columns for display (``DIGITS``, else 1 decimal)."""
    out = df.copy()
    for col in out.columns:
        if out[col].dtype.kind == "f":
            out[col] = out[col].round(DIGITS.get(col, 1))
    return out


def to_markdown(df: pd.DataFrame) -> str:
    """Markdown table of ``fmt(df)`` with missing values shown as a dash."""
    shown = fmt(df)
    return shown.astype(object).where(shown.notna(), "–").to_markdown(index=False)


# The paper's names of the rows (its Table I tells the standard rows apart by k_s and Delta t_1).
PAPER_NAMES = {
    "standard_n10": "standard",
    "standard_n13": "standard",
    "standard_n16": "standard",
    "standard_n8_dt04": "standard",
    "nush": "NUSH",
    "gran": "gran.",
    "proposed": "proposed",
}


def _horizon_cells(t: pd.DataFrame) -> tuple[list[str], list[str]]:
    """The paper's k_f - k_s and Delta t_2 cells: "3 (cor.)" / "0.4", blank for standard MPC."""
    long = [
        f"{int(n)} ({'cor.' if m == 'coarse' else 'det.'})" if n else ""
        for n, m in zip(t["n_long"], t["long_model"], strict=True)
    ]
    dt2 = [f"{d:g}" if n else "" for n, d in zip(t["n_long"], t["dt2"], strict=True)]
    return long, dt2


def table1_latex(t: pd.DataFrame, note: str) -> str:
    """Table I as a booktabs ``tabular``: the paper's columns (horizon, cost) and its effort
    beside mgmpc's V*, side passed and effort from ``make bench``, with its 95 % interval.

    Parameters
    ----------
    t : DataFrame
        :func:`table1` with :func:`with_bench_effort`.
    note : str
        A LaTeX comment line (provenance) written above the table.

    Returns
    -------
    str
        The ``tabular`` in a group setting small type (needs ``\\usepackage{booktabs}``); cell
        text is escaped for LaTeX.
    """
    long, dt2 = _horizon_cells(t)
    paper_effort = [f"{v:.0f}" if pd.notna(v) else "" for v in t["paper_effort_pct"]]
    # a row of one's own has no paper values: a dash, as in the Markdown table, not "nan"
    paper_cost = [f"{c:.0f}" if pd.notna(c) else "–" for c in t["paper_cost"]]
    paper_side = [s if isinstance(s, str) else "–" for s in t["paper_side"]]
    cols = pd.MultiIndex.from_tuples(
        [
            ("", "MPC"),
            ("horizon", "$k_\\mathrm{s}$"),
            ("horizon", "$\\Delta t_1$"),
            ("horizon", "$k_\\mathrm{f} - k_\\mathrm{s}$"),
            ("horizon", "$\\Delta t_2$"),
            ("cost $V^*$", "paper"),
            ("cost $V^*$", "mgmpc"),
            ("side", "paper"),
            ("side", "mgmpc"),
            ("effort (\\%)", "paper"),
            ("effort (\\%)", "mgmpc"),
        ]
    )
    body = pd.DataFrame(
        list(
            zip(
                [PAPER_NAMES.get(c, c) for c in t["controller"]],
                [f"{int(k)}" for k in t["k_s"]],
                [f"{d:g}" for d in t["dt1"]],
                long,
                dt2,
                paper_cost,
                [f"{c:.0f}" for c in t["cost"]],
                paper_side,
                t["side"],
                paper_effort,
                effort_cells(t),
                strict=True,
            )
        ),
        columns=cols,
    )
    styler = body.style.hide(axis="index").format(escape="latex")
    latex = styler.to_latex(column_format="l" + "r" * 4 + "rr" + "ll" + "rr", hrules=True,
                            multicol_align="c")  # fmt: skip
    # small type and narrow columns: eleven columns fit the text width of a one-column article
    return (
        f"% {note}\n{{\\footnotesize\\setlength{{\\tabcolsep}}{{3pt}}\n"
        + latex.replace("–", "--")
        + "}\n"
    )

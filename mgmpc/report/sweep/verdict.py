"""The verdicts of ``reports/README.md``: the first screen (one line per claim of the paper),
the evidence per claim, recursive feasibility measured exactly, the effort per solver class, and
the path choice per row.

The cells (claim x reading x solver class) are decided by :mod:`mgmpc.report.sweep.claims` from
the committed reports of ``experiment=ground_truth`` and ``experiment=verdicts``; the timed
effort comes from ``make bench`` (:func:`mgmpc.report.bench.effort.class_ratios`, passed in by
``python -m mgmpc.report``). Every statement here is computed from those figures; where a source
is missing, the text says which preset produces it.
"""

from __future__ import annotations

import math

import pandas as pd

from mgmpc.config import CANDIDATE_ALTERNATIVES
from mgmpc.report.sweep.claims import (
    CLASS_SHORT,
    CLASSES,
    DEFAULT,
    NOT_CONVERGED,
    STEPS,
    TAIL_ROW,
    Evidence,
    effort_ratio,
    reading_label,
)
from mgmpc.report.sweep.ground_truth import DEFAULT_READING
from mgmpc.report.sweep.tables import to_markdown

STANDARD = ("standard_n10", "standard_n13", "standard_n16", "standard_n8_dt04")
STANDSTILL = "zci_standstill"
FREE = "vks_free"


def _value(x):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return None
    return x


def _gt_row(gt: pd.DataFrame | None, row: str, reading: str = DEFAULT_READING) -> dict:
    if gt is None:
        return {}
    sel = gt[(gt["controller"] == row) & (gt["reading"] == reading)]
    return {k: _value(v) for k, v in sel.iloc[-1].items()} if len(sel) else {}


def _share(shares: pd.DataFrame | None, row: str) -> str | None:
    if shares is None or row not in set(shares["controller"]):
        return None
    s = shares[shares["controller"] == row].iloc[-1]
    return f"{s['share_below_pct']:.0f} % ({s['ci_low_pct']:.0f}–{s['ci_high_pct']:.0f} %)"


def _below_with(by_guess: pd.DataFrame | None, row: str) -> str | None:
    """The initial-guess strategies most of whose robustness loops pass below."""
    if by_guess is None or row not in set(by_guess["controller"]):
        return None
    sel = by_guess[(by_guess["controller"] == row) & (by_guess["share_below_pct"] > 50)]
    return ", ".join(sel["guess"]) or "none"


def verdict_table(
    t1: pd.DataFrame,
    gt: pd.DataFrame | None,
    shares: pd.DataFrame | None,
    by_guess: pd.DataFrame | None = None,
):
    """Per row of Table I (and the proposed row with its tail read as 6 x 0.4 s when the ground
    truth holds it): the paper's side, the local default's, the globally optimal MPC's, the share
    of robustness loops passing below, and the decision (step, preferred side, margin)."""
    rows = []
    for _, r in t1.iterrows():
        rows.append(
            {
                "controller": r["controller"],
                "covered_s": r["k_s"] * r["dt1"] + r["n_long"] * (_value(r["dt2"]) or 0.0),
                "paper_side": r["paper_side"],
                "local_side": r["side"],
                "local_cost": r["cost"],
                "global_side": _value(r.get("global_side")),
                "global_cost": _value(r.get("global_cost")),
            }
        )
    text = _gt_row(gt, TAIL_ROW)
    if text:
        rows.append(
            {
                "controller": TAIL_ROW,
                "covered_s": text.get("covered_s"),
                "paper_side": "below",  # the paper's claim for its proposed scheme
                "local_side": text["side"],
                "local_cost": text["cost"],
                "global_side": text["gt_loop_side"],
                "global_cost": text["gt_loop_cost"],
            }
        )
    for row in rows:
        g, s = _gt_row(gt, row["controller"]), _gt_row(gt, row["controller"], STANDSTILL)
        row |= {
            "share_below": _share(shares, row["controller"]),
            "below_with_guess": _below_with(by_guess, row["controller"]),
            "deciding_step": g.get("gt_deciding_step"),
            "preferred_there": g.get("gt_preferred_at_decision"),
            "margin_there_pct": g.get("gt_margin_at_decision_pct"),
            "global_side_zci_standstill": s.get("gt_loop_side"),
        }
    return pd.DataFrame(rows)


def render_paths(
    t1: pd.DataFrame,
    gt: pd.DataFrame | None,
    shares: pd.DataFrame | None,
    sources: dict,
    by_guess: pd.DataFrame | None = None,
) -> str:
    """Markdown of the path choice per row (:func:`verdict_table`); ``sources`` says where ``gt``
    and ``shares`` come from (keys ``gt``, ``shares``; a missing key names the preset)."""
    v = verdict_table(t1, gt, shares, by_guess)
    return "\n".join(
        [
            "## Path choice per row",
            "",
            "Which side of the circle a row passes is decided by near-ties in the first steps at "
            "which the obstacle comes into view, and a local solver settles them by its initial "
            "guess. The globally optimal MPC (every OCP solved to a certified global optimum, "
            "`solver=global`) gives the answer of the horizon itself.",
            "",
            to_markdown(v),
            "",
            "`local_*`: IPOPT with the default guess (Table I above; for proposed_6x04 from the "
            "ground truth); `global_*`: the globally optimal MPC; `share_below`: closed loops "
            "passing below over initial guesses × noise seeds × barrier strategies, with an exact "
            "95 % interval, and `below_with_guess` the strategies most of whose loops pass below: "
            "the side follows the initial guess, so the loops are not independent draws ("
            + sources.get("shares", "not available: run `make sweep EXP=robustness`")
            + "); `deciding_step`, `preferred_there`, `margin_there_pct`: the first step at "
            "which the local plan passes the circle, the side whose best plan is cheaper there, "
            "and by how much (% of the OCP objective; > 0: below cheaper); "
            "`global_side_zci_standstill`: the globally optimal MPC with Z_CI read as standstill ("
            + sources.get("gt", "not available: run `make sweep EXP=ground_truth`")
            + "; the margin over every step: "
            "[ground_truth/margins.png](ground_truth/margins.png)).",
            "",
        ]
    )


# --- the claims: first screen and evidence ----------------------------------------------------


def _headline(claim: dict, cells: pd.DataFrame) -> pd.Series | None:
    """The claim's deciding cell: its headline class under the default reading (or the one
    reading it is decided under), else the first cell it has."""
    reading = claim.get("readings") or DEFAULT
    pick = cells[(cells["reading"] == reading) & (cells["class"] == claim["headline"])]
    if len(pick):
        return pick.iloc[0]
    return cells.iloc[0] if len(cells) else None


def _classes(grp: pd.DataFrame) -> str:
    return ", ".join(CLASS_SHORT[c] for c in CLASSES if c in set(grp["class"]))


def _where(cells: pd.DataFrame, every: pd.DataFrame) -> str:
    """``vks_free (global, IPOPT); tail 6×0.4 s with every reading``: the readings of ``cells``
    and their classes. The tail readings are grouped: "with every reading" when every cell the
    claim has under a tail reading (``every``: all its cells) is among ``cells``."""
    parts, tail = [], {}
    have = every.groupby("reading")["class"].agg(set).to_dict()
    for reading, grp in cells.groupby("reading", sort=False):
        base, _, rest = reading.partition("+")
        if rest:
            full = set(grp["class"]) == have[reading]
            tail.setdefault("every class it was run with" if full else _classes(grp), []).append(
                base
            )
        else:
            parts.append(f"{reading_label(reading)} ({_classes(grp)})")
    bases = {r.partition("+")[0] for r in have if "+" in r}
    for classes, found in tail.items():
        with_ = "with every reading" if set(found) == bases else "with " + ", ".join(found)
        parts.append(f"tail 6×0.4 s {with_} ({classes})")
    return "; ".join(parts)


def claim_summary(claim: dict, cells: pd.DataFrame) -> dict:
    """The first-screen line of one claim: ``verdict`` (holds, fails, undecided or depends),
    ``headline`` (its deciding cell's verdict, reading, class and figure) and ``flips`` (the
    cells whose verdict differs from the headline's, by verdict)."""
    head = _headline(claim, cells)
    if head is None:
        return {"verdict": "not run", "headline": None, "flips": {}}
    found = set(cells["verdict"])
    verdict = found.pop() if len(found) == 1 else "depends"
    others = cells[cells["verdict"] != head["verdict"]]
    flips = {v: _where(grp, cells) for v, grp in others.groupby("verdict", sort=True)}
    return {"verdict": verdict, "headline": head, "flips": flips}


def _verdict_words(s: dict) -> str:
    head = s["headline"]
    if head is None:
        return "**not run**"
    where = f"{reading_label(head['reading'])} reading, {CLASS_SHORT[head['class']]}"
    if s["verdict"] != "depends":
        return f"**{s['verdict']}** (every cell)"
    return f"**depends**: {head['verdict']} under the {where}"


def first_screen(claims: dict, cells: pd.DataFrame, ev: Evidence) -> str:
    """The verdict table of the report's first screen: one line per claim, the verdict in words,
    the deciding figure, the readings under which it flips, a link to its evidence."""
    lines = [
        "## Does the paper hold? One line per claim",
        "",
        "Each claim of the paper, decided under every reading of its text and every solver class "
        "(how to read it: [docs/readings-and-verdicts.md](../docs/readings-and-verdicts.md)).",
        "",
        "| claim | verdict | deciding figure | flips under | |",
        "|:--|:--|:--|:--|:--|",
    ]
    for c in claims["claims"]:
        s = claim_summary(c, cells[cells["claim"] == c["id"]])
        head = s["headline"]
        figure = head["figure"] if head is not None else "–"
        flips = " — ".join(f"{v}: {w}" for v, w in s["flips"].items()) or "–"
        lines.append(
            f"| {c['claim']} | {_verdict_words(s)} | {figure} | {flips} | "
            f"[evidence](#claim-{c['id']}) |"
        )
    lines += [
        "",
        "The claims of the abstract, Sections IV–V and the conclusion, their quotes and how each "
        "is decided: [conf/paper/claims.yaml](../conf/paper/claims.yaml). Readings: "
        "`conf/reading/` (each file opens with the paper's sentences for and against it) and the "
        "proposed row's tail read as 6 × 0.4 s (`proposed_6x04`). Solver classes: IPOPT with the "
        "default guess; global: every OCP solved to its certified global optimum "
        "(`solver=global`); fmincon SS/MS: the fmincon-class stand-in `solver=fmincon_like`, "
        "single/multiple shooting, not fmincon. The deciding figure is the headline cell's "
        "(default reading, the claim's class); *flips under* lists the readings (classes) whose "
        "verdict differs from it; *undecided*: the data cannot decide (an interval containing "
        "1, no counterexample to a missing guarantee, a loop that never settles on a side). "
        "Every cell: [verdicts.csv](verdicts.csv). Sources: "
        + "; ".join(f"{k}: {v}" for k, v in ev.sources.items())
        + ".",
        "",
    ]
    return "\n".join(lines)


def _cell_table(cells: pd.DataFrame) -> str:
    """Readings x classes of one claim, each cell ``verdict: figure``."""
    classes = [c for c in CLASSES if c in set(cells["class"])]
    rows = []
    for reading, grp in cells.groupby("reading", sort=False):
        by = dict(zip(grp["class"], grp["verdict"] + ": " + grp["figure"], strict=True))
        rows.append({"reading": reading_label(reading), **{CLASS_SHORT[c]: by.get(c, "–")
                                                            for c in classes}})  # fmt: skip
    return pd.DataFrame(rows).to_markdown(index=False)


def evidence(claims: dict, cells: pd.DataFrame) -> str:
    """One section per claim: its quotes, what confirms and refutes it, and every cell."""
    lines = ["## Evidence per claim", ""]
    for c in claims["claims"]:
        own = cells[cells["claim"] == c["id"]]
        lines += [
            f'<a id="claim-{c["id"]}"></a>',
            f"### {c['claim']}",
            "",
            "\n>\n".join(f"> {q['text']} ({q['section']})" for q in c["quotes"]),
            "",
            f"Confirmed if {c['confirm']}; refuted if {c['refute']}. Decided by: "
            f"{', '.join(c['quantities'])}.",
            "",
            _cell_table(own) if len(own) else "No runs: `make sweep EXP=ground_truth JOBS=2`.",
            "",
        ]
    lines += ["Not decided by any run here:", ""]
    lines += [f'- "{n["text"]}" ({n["section"]}): {n["why"]}.' for n in claims["not_decided"]]
    return "\n".join([*lines, ""])


# --- Theorem 1, measured exactly ----------------------------------------------------------------


def _counts(loop: dict | None, held: str, checked: str = "certificate_checked") -> str:
    if loop is None or pd.isna(loop.get(checked)) or pd.isna(loop.get(held)):
        return "–"
    return f"{int(loop[held])}/{int(loop[checked])}"


def feasibility_table(ev: Evidence, reading: str = DEFAULT) -> pd.DataFrame:
    """Per row and loop (IPOPT's, the globally optimal MPC's): steps checked after a successful
    solve, those whose next OCP is feasible, certified infeasible, and Theorem 1's candidate and
    its alternatives on the same steps."""
    rows = []
    for row in [*dict.fromkeys(ev.loops["controller"])]:
        for cls in ("local", "global"):
            lp = (
                ev.loop(row, reading, cls)
                if row != TAIL_ROW
                else ev.loop("proposed", f"{reading}+tail_6x04", cls)
            )
            if lp is None or pd.isna(lp.get("next_ocp_checked")):
                continue
            rows.append(
                {
                    "row": row,
                    "loop": CLASS_SHORT[cls],
                    "failed solves": int(lp["failures"]),
                    "next OCP feasible": _counts(lp, "next_ocp_feasible", "next_ocp_checked"),
                    "certified infeasible": ", ".join(
                        f"step {s}" for s in lp["next_ocp_infeasible_steps"]
                    )
                    or "none",
                    "candidate": _counts(lp, "certificate_held"),
                    **{
                        name: _counts(lp, f"certificate_held_{name}")
                        for name in CANDIDATE_ALTERNATIVES
                    },
                }
            )
    return pd.DataFrame(rows)


def theorem1(ev: Evidence) -> str:
    """Recursive feasibility per row, exactly, beside the proof's candidate and its alternatives;
    what Theorem 1 guarantees and what the data show for the rows it does not cover."""
    table = feasibility_table(ev)
    if table.empty:
        return ""
    infeasible = table[table["certified infeasible"] != "none"]
    covered = table[table["row"].isin(["proposed", TAIL_ROW])]
    held = all(a.split("/")[0] == a.split("/")[1] for a in covered["next OCP feasible"])
    return "\n".join(
        [
            "## Theorem 1, measured exactly",
            "",
            "After every successful solve at step t, is the OCP at the next state x_{t+1} "
            "feasible at all? Gurobi answers it for these QCQPs with certainty "
            "(`analysis.exact_feasibility`, `mgmpc/closed_loop/feasibility.py`: the OCP with a "
            "zero objective; *feasible*: a point violating no constraint by more than Gurobi's "
            "FeasibilityTol 1e-6; *certified infeasible*: no point satisfies the constraints "
            "even relaxed by 1e-6). Beside it, on the same steps, Theorem 1's candidate: the "
            "previous detailed inputs shifted one plant step, then inputs that keep or drive the "
            "state into the CI set (the model's braking input), u_{k_s} = 0, coarse inputs that "
            "stay in Z_CI (zero), the states rolled out from the measured state "
            "(`mgmpc/closed_loop/certificate.py`). For the rows whose CI set is not at k_s (NUSH, "
            "gran) that extension is one choice of several, and for NUSH, whose projection is the "
            "identity, u_{k_s} = 0 is its first 0.4 s input: a coast. Three alternatives are "
            "counted too: `brake_at_boundary` makes that input the braking one; `hold_one_step` "
            "besides keeps, for one more node after the shifted first segment, the input the "
            "previous plan foresaw at that time (NUSH: its 0.4 s input u_{k_s|t} one more 0.2 s "
            "step; gran: its coarse velocity, as zero force); `hold_all` keeps the previous "
            "plan's inputs for as long as its horizon covers. "
            "Default reading; every reading in "
            "[ground_truth/sweep.md](ground_truth/sweep.md#recursive-feasibility-exactly).",
            "",
            table.to_markdown(index=False),
            "",
            "What Theorem 1 guarantees: with X_CI at the end of the first segment (the proposed "
            "scheme) and Assumptions 1–3 (a surjective projection, an initially feasible OCP, "
            "P(X_CI) ⊆ Z_CI: checked when the scenario is built), every OCP after a feasible one "
            "is feasible. Measured: the proposed rows' next OCPs were "
            + ("feasible after every successful solve." if held else "NOT always feasible.")
            + " For the rows it does not cover: "
            + (
                "certified infeasible next OCPs in "
                + ", ".join(
                    f"{r['row']} ({r['loop']} loop: {r['certified infeasible']})"
                    for _, r in infeasible.iterrows()
                )
                + "; every other row's next OCP was feasible after every successful solve"
                if len(infeasible)
                else "every next OCP of every row was feasible after every successful solve"
            )
            + ". Where the candidate fails but the next OCP is feasible, the count describes "
            "the candidate, not the scheme.",
            "",
        ]
    )


# --- the effort per solver class ----------------------------------------------------------------


def _count_ratio(ev: Evidence, cls: str, reading: str) -> tuple[str, str] | None:
    """(verdict word, text) of proposed/gran's per-step count in class ``cls``: "saving" when
    the interval lies below 1, "no saving" above, else "undecided"; budget-capped loops named."""
    found = effort_ratio(ev, "proposed", "gran", reading, cls)
    if found is None:
        return None
    r, lo, hi, name, loops = found
    word = "saving" if hi < 1 else "no saving" if lo > 1 else "undecided"
    if any(lp.get("limited_solves", 0) > NOT_CONVERGED * STEPS for lp in loops):
        word = "no verdict: a loop did not converge"
    text = f"{name} per step {r:.2f} [{lo:.2f}, {hi:.2f}], {word}"
    capped = [lp for lp in loops if lp.get("limited_solves")]
    if capped:
        text += (
            " (budget-capped: "
            + ", ".join(
                f"{lp['controller']}'s loop, {int(lp['limited_solves'])} of 50 solves stopped by "
                f"{lp['limited_status']}"
                for lp in capped
            )
            + ")"
        )
    return word, text


def _timed(b: dict) -> str:
    failed = {row: n for row, n in b.get("failures", {}).items() if n}
    text = f"{b['ratio']:.2f} [{b['ci'][0]:.2f}, {b['ci'][1]:.2f}]"
    if failed:
        text += " (failed solves: " + ", ".join(f"{r} {n} of 50" for r, n in failed.items()) + ")"
    return text


CLASS_LABELS = {"local": ("ipopt MS", "ipopt SS"), "fmincon_like SS": ("fmincon_like SS",),
                "fmincon_like MS": ("fmincon_like MS",)}  # fmt: skip


def effort_section(ev: Evidence, bench: list[dict] | None, paper_ratio: float) -> str:
    """One verdict line per solver class: the machine-independent effort (iterations or
    evaluations per step, :mod:`mgmpc.report.sweep.claims`) under every reading, and the bench's
    time, with intervals; budget-capped loops named."""
    lines = [
        "## The effort claim per solver class",
        "",
        f"proposed/gran per step (the paper: {paper_ratio:.2f}, fmincon's time on MATLAB). The "
        "machine-independent counts of the presets' loops decide (IPOPT: iterations per step; "
        "the fmincon-class stand-in: evaluations of objective and constraints per step, as "
        "fmincon's funcCount; 95 % percentile bootstrap over each loop's 50 steps); the time per "
        "step from `make bench` (paired bootstrap over rounds; machine and load in "
        "[bench.md](bench.md)) stands beside them. A budget-capped loop did not converge: its "
        "figures are those of the budget, not of the method.",
        "",
    ]
    timed = {b["label"]: b for b in bench or []}
    words = {}
    for cls, labels in CLASS_LABELS.items():
        found = {r: _count_ratio(ev, cls, r) for r in ev.readings() if "+" not in r}
        found = {r: f for r, f in found.items() if f is not None}
        parts = [f"{reading_label(r)}: {text}" for r, (_, text) in found.items()]
        if DEFAULT in found:
            words[cls] = found[DEFAULT][0]
        times = [f"{lab} {_timed(timed.pop(lab))}" for lab in labels if lab in timed]
        if times:
            parts.append("time per step (make bench) " + ", ".join(times))
        if parts:
            lines.append(f"- **{CLASS_SHORT[cls]}**: " + "; ".join(parts) + ".")
    if timed:  # the other backends of make bench
        lines.append(
            "- Other backends, time per step (make bench only): "
            + "; ".join(f"{lab} {_timed(b)}" for lab, b in timed.items())
            + "."
        )
    lines += ["", _stand_in(words), ""]
    return "\n".join(lines)


def _stand_in(words: dict) -> str:
    """What the fmincon-class stand-in shows against IPOPT, worded as a hypothesis."""
    stand, ipopt = words.get("fmincon_like SS"), words.get("local")
    if stand is None or ipopt is None:
        return "No fmincon-class loops yet: `make sweep EXP=verdicts JOBS=2`."
    if stand == "saving" and ipopt != "saving":
        return (
            "What the stand-in shows, a hypothesis and not a fact about fmincon: under the "
            "default reading the proposed scheme's saving over gran appears with the "
            "fmincon-class stand-in (dense quasi-Newton Hessian, forward-difference derivatives, "
            "fmincon's limits, the paper's single shooting) and not with IPOPT (exact sparse "
            "Hessian), so the paper's 33 % may come from its solver class rather than from the "
            "method alone. `solver=fmincon_like` is not fmincon: MATLAB's own counts could differ."
        )
    return (
        f"Under the default reading: fmincon SS {stand}, IPOPT {ipopt}: the stand-in does not "
        "single out its solver class here. `solver=fmincon_like` is not fmincon."
    )


def render(
    claims: dict,
    cells: pd.DataFrame,
    ev: Evidence,
    bench: list[dict] | None,
    paper_ratio: float,
) -> tuple[str, str]:
    """(first screen, the sections below it) of the verdicts in ``reports/README.md``."""
    below = "\n".join(
        [evidence(claims, cells), theorem1(ev), effort_section(ev, bench, paper_ratio)]
    )
    return first_screen(claims, cells, ev), below

"""The section "Does the paper's path claim hold?" of ``reports/README.md``, from the data.

Inputs: Table I of the reference sweep (local rows with the default guess, and the globally
optimal MPC of every row: ``global_side``/``global_cost``), the ground-truth table of
``experiment=ground_truth`` (per row and reading: the local loop, the globally optimal loop,
the side preferred at the deciding step and the margin there) and the side shares of
``experiment=robustness``. Every statement is computed from these figures; where a source is
missing, the section says which preset produces it.
"""

from __future__ import annotations

import math

import pandas as pd

from mgmpc.report.sweep.ground_truth import DEFAULT_READING
from mgmpc.report.sweep.tables import to_markdown

STANDARD = ("standard_n10", "standard_n13", "standard_n16", "standard_n8_dt04")
TEXT_HORIZON = "proposed_kf16"  # the proposed scheme with the text's k_f = 16
STANDSTILL = "zci_standstill"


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
    """Per row of Table I (and the text's horizon of the proposed scheme when the ground truth
    holds it): the paper's side, the local default's, the globally optimal MPC's, the share of
    robustness loops passing below, and the decision (step, preferred side, margin)."""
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
    text = _gt_row(gt, TEXT_HORIZON)
    if text:
        rows.append(
            {
                "controller": TEXT_HORIZON,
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


def _row(v: pd.DataFrame, name: str) -> dict | None:
    sel = v[v["controller"] == name]
    return {k: _value(x) for k, x in sel.iloc[0].items()} if len(sel) else None


def _sc(side, cost) -> str:
    return f"{side} (V* {cost:.0f})" if side is not None and cost is not None else "not run"


def _decision(r: dict) -> str:
    if r.get("preferred_there") is None or r.get("margin_there_pct") is None:
        return ""
    return (
        f"; at step {int(r['deciding_step'])}, where its plan first passes the circle, the best "
        f"plan {r['preferred_there']} is cheaper by {abs(r['margin_there_pct']):.3f} % of the "
        "OCP objective"
    )


def _standard_claim(v: pd.DataFrame) -> str:
    n10 = _row(v, "standard_n10")
    if n10 is None:
        return "(standard_n10 is not in this sweep.)"
    text = (
        f"standard_n10 (a {n10['covered_s']:.1f} s horizon) passes {n10['local_side']} with the "
        f"local solver and {_sc(n10['global_side'], n10['global_cost'])} when every OCP is "
        "solved to its global optimum" + _decision(n10) + ". "
    )
    if n10["global_side"] == n10["paper_side"] == "above":
        text += "The longer path is this horizon's choice, not the solver's: the claim holds. "
    elif n10["global_side"] is not None:
        text += f"The paper reports {n10['paper_side']}: the claim does not hold here. "
    longer = [_row(v, c) for c in STANDARD if c != "standard_n10" and _row(v, c) is not None]
    if longer:
        text += "Solved to optimality, the other standard rows pass " + ", ".join(
            f"{r['controller']} ({r['covered_s']:.1f} s) {_sc(r['global_side'], r['global_cost'])}"
            for r in longer
        )
        below = [r for r in longer if r["global_side"] == "below"]
        if below:
            names = ", ".join(r["controller"] for r in below)
            local_above = all(r["local_side"] == "above" for r in below)
            text += (
                f": a standard MPC with a longer horizon ({names}) finds the path below by "
                "itself, so the horizon's length decides, as the claim's \"due to the shorter "
                'horizon" says'
                + (
                    "; the paper reports these rows above, as the local solver with the default "
                    "guess passes them, but their optimal plans pass below"
                    if local_above
                    else ""
                )
            )
        text += "."
    return text


def _long_claim(v: pd.DataFrame) -> str:
    parts = []
    for name in ("gran", "proposed", TEXT_HORIZON, "nush"):
        r = _row(v, name)
        if r is None:
            continue
        best, local = _sc(r["global_side"], r["global_cost"]), _sc(r["local_side"], r["local_cost"])
        text = f"{name} ({r['covered_s']:.1f} s): globally optimal {best}, local {local}"
        if r.get("share_below"):
            text += f", {r['share_below']} of its robustness loops below"
            if r.get("below_with_guess") not in (None, "none"):
                text += f" (those from the initial guesses {r['below_with_guess']})"
        if r.get("global_side_zci_standstill"):
            text += f"; with Z_CI as standstill, globally optimal {r['global_side_zci_standstill']}"
        parts.append(text)
    out = "Measured: " + "; ".join(parts) + ". " if parts else ""
    gran, prop, text_h = _row(v, "gran"), _row(v, "proposed"), _row(v, TEXT_HORIZON)
    holds = [r["controller"] for r in (gran, prop) if r and r["global_side"] == "below"]
    fails = [r["controller"] for r in (gran, prop) if r and r["global_side"] == "above"]
    if holds:
        out += f"The claim holds for {', '.join(holds)}: its optimal plans pass below. "
    if fails:
        out += (
            f"It does not hold for {', '.join(fails)} with Table I's horizon: solved to "
            "optimality it passes above"
        )
        if prop and "proposed" in fails:
            out += (
                " (its X_CI at k_s brings every plan to rest at 2 s, and the projection makes the "
                "first coarse step a standstill, so only n_long − 1 coarse steps look further)"
            )
            if text_h and text_h["global_side"] == "below":
                out += (
                    "; with the horizon the paper's text states (k_f = 16, 6 × 0.4 s) its optimal "
                    f"plans pass below (V* {text_h['global_cost']:.0f})"
                )
        out += ". "
    misses = [
        r["controller"]
        for r in (gran, prop, text_h)
        if r and r["global_side"] == "below" and r["local_side"] != "below"
    ]
    if misses:
        out += (
            f"The local solver with the default guess misses the path below for "
            f"{', '.join(misses)}: there the paper's result depends on the solver's start, not "
            "only on the horizon. "
        )
    return out.strip()


def _cheaper_path(v: pd.DataFrame) -> str:
    g = v.dropna(subset=["global_side", "global_cost"])
    g = g[g["controller"] != "standard_n8_dt04"]  # its 0.4 s steps cut into the obstacle
    above, below = g[g["global_side"] == "above"], g[g["global_side"] == "below"]
    if above.empty or below.empty:
        return ""
    cheaper = below["global_cost"].max() < above["global_cost"].min()
    return (
        "Across the globally optimal closed loops (standard_n8_dt04 aside, whose 0.4 s steps "
        f"cut into the obstacle), those passing below reach V* {below['global_cost'].min():.0f}–"
        f"{below['global_cost'].max():.0f}, those passing above "
        f"{above['global_cost'].min():.0f}–{above['global_cost'].max():.0f}: "
        + (
            "the path below is the cheaper one in closed loop, as the paper says."
            if cheaper
            else "neither side is cheaper for every horizon."
        )
    )


def render(
    t1: pd.DataFrame,
    gt: pd.DataFrame | None,
    shares: pd.DataFrame | None,
    sources: dict,
    by_guess: pd.DataFrame | None = None,
) -> str:
    """Markdown of the verdict section; ``sources`` says where ``gt`` and ``shares`` come from
    (keys ``gt``, ``shares``; a missing key names the preset that produces it); ``by_guess``:
    the shares per initial-guess strategy."""
    v = verdict_table(t1, gt, shares, by_guess)
    lines = [
        "## Does the paper's path claim hold?",
        "",
        "Which side of the circle a row passes is decided by near-ties in the first steps at "
        "which the obstacle comes into view, and a local solver settles them by its initial "
        "guess. The globally optimal MPC (every OCP solved to a certified global optimum, "
        "`solver=global`) gives the answer of the horizon itself.",
        "",
        to_markdown(v),
        "",
        "`local_*`: IPOPT with the default guess (Table I above; for proposed_kf16 from the "
        "ground truth); `global_*`: the globally optimal MPC; `share_below`: closed loops "
        "passing below over initial guesses × noise seeds × barrier strategies, with an exact "
        "95 % interval, and `below_with_guess` the strategies most of whose loops pass below: "
        "the side follows the initial guess, so the loops are not independent draws ("
        + sources.get("shares", "not available: run `make sweep EXP=robustness`")
        + "); `deciding_step`, `preferred_there`, `margin_there_pct`: the first step at which "
        "the local plan passes the circle, the side whose best plan is cheaper there, and by how "
        "much (% of the OCP objective; > 0: below cheaper); `global_side_zci_standstill`: the "
        "globally optimal MPC with Z_CI read as standstill ("
        + sources.get("gt", "not available: run `make sweep EXP=ground_truth`")
        + "; the margin over every step: [ground_truth/margins.png](ground_truth/margins.png)).",
        "",
        '**"The standard MPC chooses the longer path due to the shorter horizon."** '
        + _standard_claim(v),
        "",
        '**"Both long-horizon methods find the shorter path."** ' + _long_claim(v),
        "",
    ]
    cheaper = _cheaper_path(v)
    if cheaper:
        lines += [cheaper, ""]
    return "\n".join(lines)

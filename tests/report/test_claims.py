"""The paper's claims decided from loops whose figures are known: every claim of the claims file
gets a verdict cell, and a cell flips when the figure that decides it changes."""

from __future__ import annotations

import copy

import numpy as np
import pandas as pd
import pytest

from mgmpc.config import CLAIMS, PAPER_TABLE, REPO
from mgmpc.report.sweep.claims import (
    CLASSES,
    VERDICTS,
    Evidence,
    cells,
    load_claims,
    load_evidence,
)
from mgmpc.report.sweep.tables import load_paper
from mgmpc.report.sweep.verdict import claim_summary, evidence, first_screen

# row -> (n_vars, covered time, side, V*, detection step, commitment step, effort per step)
ROWS = {
    "standard_n10": (64, 2.0, "above", 5549.0, 12, 7, 8.0),
    "standard_n13": (82, 2.6, "above", 5521.0, 9, 4, 11.0),
    "standard_n16": (100, 3.2, "below", 5106.0, 1, 1, 12.0),
    "standard_n8_dt04": (52, 3.2, "below", 5227.0, 1, 1, 17.0),
    "nush": (82, 3.2, "below", 5139.0, 1, 4, 11.5),
    "gran": (88, 3.2, "below", 5220.0, 1, 4, 20.0),
    "proposed": (76, 3.2, "above", 5525.0, 1, 3, 14.0),
    "proposed_6x04": (88, 4.4, "below", 5201.0, 0, 0, 15.0),
}
SOURCE = {"local": "ground_truth", "global": "ground_truth", "fmincon_like SS": "verdicts",
          "fmincon_like MS": "verdicts"}  # fmt: skip


def make_evidence(reading: str = "default", circle_only: bool = True) -> Evidence:
    """Every row x class under ``reading`` (and the circle alone, everyone passing above),
    each loop's effort constant over its 50 steps but for a first, costlier one (half again)."""
    loops, steps = [], {}
    for (row, (n, covered, side, cost, seen, kept, effort)), cls in (
        (r, c) for r in ROWS.items() for c in CLASSES
    ):
        for rd in [reading, *(["circle_only"] if circle_only else [])]:
            job = f"{row}_{rd}_{cls}"
            loops.append(
                {"controller": row, "reading": rd, "class": cls, "source": SOURCE[cls],
                 "job": job, "side": "above" if rd == "circle_only" else side, "cost": cost,
                 "reached": True, "n_vars": n, "covered_s": covered, "failures": 0,
                 "certificate_held": 49, "certificate_checked": 49,
                 "next_ocp_checked": 49, "next_ocp_feasible": 49, "next_ocp_infeasible": 0,
                 "next_ocp_undecided": 0, "next_ocp_infeasible_steps": [],
                 "detection_step": seen, "commitment_step": kept, "limited_solves": 0,
                 "limited_status": ""}
            )  # fmt: skip
            per_step = np.full(50, effort)
            per_step[0] = 1.5 * effort
            count = "iterations" if cls == "local" else "func_count"
            steps[(SOURCE[cls], job)] = pd.DataFrame({count: per_step})
    return Evidence(pd.DataFrame(loops), steps, {}, load_paper(PAPER_TABLE))


def changed(ev: Evidence, row: str, cls: str, **figures) -> Evidence:
    """``ev`` with ``row``'s loop of class ``cls`` (every reading) given other figures (a new
    Evidence: none of its effort ratios computed yet)."""
    loops, steps = copy.deepcopy(ev.loops), copy.deepcopy(ev.steps)
    pick = (loops["controller"] == row) & (loops["class"] == cls)
    for key, value in figures.items():
        if key == "effort":  # scale the per-step counts
            for job in loops.loc[pick, "job"]:
                steps[(SOURCE[cls], job)] *= value
        else:
            loops.loc[pick, key] = pd.Series([value] * int(pick.sum()), index=loops.index[pick])
    return Evidence(loops, steps, ev.sources, ev.paper)


def cell(table: pd.DataFrame, claim: str, cls: str, reading: str = "default") -> str:
    sel = table[(table["claim"] == claim) & (table["class"] == cls) & (table["reading"] == reading)]
    assert len(sel) == 1, (claim, cls, reading)
    return sel.iloc[0]["verdict"]


CLAIM_IDS = [c["id"] for c in load_claims(CLAIMS)["claims"]]


def test_every_claim_in_the_claims_file_has_a_verdict_cell():
    claims = load_claims(CLAIMS)
    table = cells(claims, make_evidence())
    assert set(table["claim"]) == set(CLAIM_IDS)
    assert set(table["verdict"]) <= set(VERDICTS)
    assert len(CLAIM_IDS) == len(set(CLAIM_IDS)) >= 15
    # the circle-alone claim is decided with the circle alone, and only there
    circle = table[table["claim"] == "circle_only_above"]
    assert set(circle["reading"]) == {"circle_only"}
    assert "circle_only" not in set(table.loc[table["claim"] != "circle_only_above", "reading"])


def test_every_claim_has_a_verdict_cell_from_the_committed_reports():
    """The verdict table of reports/README.md: every claim decided from the committed presets."""
    ev = load_evidence(REPO / "reports", paper=load_paper(PAPER_TABLE))
    assert not ev.loops.empty, ev.sources
    table = cells(load_claims(CLAIMS), ev)
    assert set(table["claim"]) == set(CLAIM_IDS)
    assert set(table["class"]) == set(CLASSES)


@pytest.mark.parametrize(
    ("claim", "row", "cls", "figures", "before", "after"),
    [
        ("long_horizon_below", "proposed", "global", {"side": "below"}, "fails", "holds"),
        ("standard_above", "standard_n10", "local", {"side": "below"}, "holds", "fails"),
        ("standard_detects_late", "standard_n10", "global", {"detection_step": 3},
         "holds", "fails"),
        ("long_horizon_detects_first", "proposed", "global", {"detection_step": 5},
         "holds", "fails"),
        ("lower_cost_than_standard", "proposed", "global", {"cost": 5600.0}, "holds", "fails"),
        ("costs_equal", "gran", "global", {"cost": 5500.0}, "fails", "holds"),
        ("below_is_cheaper", "standard_n13", "global", {"cost": 5000.0}, "holds", "fails"),
        ("fewer_variables", "proposed", "fmincon_like SS", {"n_vars": 88}, "holds", "fails"),
        ("fewer_variables", "proposed", "global", {"covered_s": 4.4}, "holds", "fails"),
        ("all_reach", "gran", "local", {"reached": False}, "holds", "fails"),
        ("effort_below_gran", "proposed", "fmincon_like SS", {"effort": 2.0}, "holds", "fails"),
        ("effort_below_gran", "gran", "fmincon_like MS",
         {"limited_solves": 40, "limited_status": "MaxFunctionEvaluations"}, "holds", "undecided"),
        ("effort_below_same_span_standard", "proposed", "local", {"effort": 0.5},
         "fails", "holds"),
        ("standard_least_effort", "standard_n10", "fmincon_like MS", {"effort": 2.0},
         "holds", "fails"),
        ("proposed_recursively_feasible", "proposed", "global",
         {"next_ocp_infeasible": 1, "next_ocp_feasible": 48, "next_ocp_infeasible_steps": [7]},
         "holds", "fails"),
        ("ci_at_end_not_guaranteed", "nush", "local",
         {"next_ocp_infeasible": 2, "next_ocp_feasible": 47}, "undecided", "holds"),
    ],
)  # fmt: skip
def test_a_verdict_flips_when_its_deciding_figure_changes(claim, row, cls, figures, before, after):
    claims = load_claims(CLAIMS)
    ev = make_evidence(circle_only=False)
    was = cells(claims, ev, only=[claim])
    now = cells(claims, changed(ev, row, cls, **figures), only=[claim])
    assert (cell(was, claim, cls), cell(now, claim, cls)) == (before, after)
    # no other class moved with it
    others = set(was["class"]) - {cls}
    assert [cell(now, claim, c) for c in others] == [cell(was, claim, c) for c in others]


def test_table1_costs_hold_only_at_the_papers_precision():
    claims, paper = load_claims(CLAIMS), load_paper(PAPER_TABLE)
    ev = make_evidence()
    at = {r: paper[r]["cost"] for r in ("standard_n10", "gran", "proposed")}
    for r, v in at.items():
        ev = changed(ev, r, "global", cost=v + 40.0)  # within half of 0.1e3
    assert cell(cells(claims, ev, only=["table1_costs"]), "table1_costs", "global") == "holds"
    ev = changed(ev, "gran", "global", cost=at["gran"] - 60.0)
    assert cell(cells(claims, ev, only=["table1_costs"]), "table1_costs", "global") == "fails"


def test_the_tail_reading_swaps_only_the_proposed_row():
    ev = make_evidence()
    assert "default+tail_6x04" in ev.readings()
    assert ev.loop("proposed", "default+tail_6x04", "global")["controller"] == "proposed_6x04"
    assert ev.loop("gran", "default+tail_6x04", "global")["controller"] == "gran"
    table = cells(load_claims(CLAIMS), ev, only=["long_horizon_below", "fewer_variables"])
    assert cell(table, "long_horizon_below", "global", "default+tail_6x04") == "holds"
    assert cell(table, "fewer_variables", "global", "default+tail_6x04") == "fails"  # 88, 4.4 s


def test_first_screen_one_line_per_claim_with_its_flips_and_evidence():
    claims = load_claims(CLAIMS)
    ev = make_evidence()
    table = cells(claims, ev)
    screen, below = first_screen(claims, table, ev), evidence(claims, table)
    rows = [line for line in screen.splitlines() if line.startswith("| ") and "](#claim-" in line]
    assert len(rows) == len(claims["claims"])
    for c in claims["claims"]:
        assert f'<a id="claim-{c["id"]}"></a>' in below
    line = next(r for r in rows if r.startswith("| gran and the proposed scheme pass the circle"))
    # fails for the global loops under the default reading, holds with the 6 x 0.4 s tail
    assert "**depends**: fails under the default reading, global" in line
    assert "holds: tail 6×0.4 s with every reading (every class it was run with)" in line
    s = claim_summary(claims["claims"][0], table[table["claim"] == "standard_above"])
    assert s["verdict"] == "holds" and s["flips"] == {}

"""The path choice per row and the ground-truth report sections, from hand-made tables whose
figures are known (the claims' verdicts: test_claims.py)."""

from __future__ import annotations

import pandas as pd
import pytest

from mgmpc.report.sweep.ground_truth import side_shares
from mgmpc.report.sweep.verdict import render_paths, verdict_table


def table1(**global_sides) -> pd.DataFrame:
    """A Table I with every row passing above locally and the given global sides."""
    rows = {
        "standard_n10": (10, 0.2, 0, None, "above"),
        "standard_n16": (16, 0.2, 0, None, "above"),
        "gran": (10, 0.2, 6, 0.2, "below"),
        "proposed": (10, 0.2, 3, 0.4, "below"),
    }
    return pd.DataFrame(
        [
            {
                "controller": c, "k_s": k, "dt1": d1, "n_long": n, "dt2": d2, "paper_side": ps,
                "side": "above", "cost": 5550.0, "global_side": global_sides.get(c, "above"),
                "global_cost": 5100.0 if global_sides.get(c) == "below" else 5530.0,
            }
            for c, (k, d1, n, d2, ps) in rows.items()
        ]
    )  # fmt: skip


def ground_truth() -> pd.DataFrame:
    return pd.DataFrame(
        [
            {"controller": "standard_n10", "reading": "default", "covered_s": 2.0, "side": "above",
             "cost": 5549.0, "gt_loop_side": "above", "gt_loop_cost": 5549.0,
             "gt_deciding_step": 7, "gt_preferred_at_decision": "above",
             "gt_margin_at_decision_pct": -0.038},
            {"controller": "proposed_6x04", "reading": "default", "covered_s": 4.4,
             "side": "below", "cost": 5201.0, "gt_loop_side": "below", "gt_loop_cost": 5201.0,
             "gt_deciding_step": 0, "gt_preferred_at_decision": "above",
             "gt_margin_at_decision_pct": -0.056},
        ]
    )  # fmt: skip


def test_verdict_table_adds_the_tail_row_and_the_decision():
    v = verdict_table(table1(gran="below"), ground_truth(), None).set_index("controller")
    assert list(v.index) == ["standard_n10", "standard_n16", "gran", "proposed", "proposed_6x04"]
    assert v.loc["proposed", "covered_s"] == pytest.approx(3.2)
    assert v.loc["proposed_6x04", "global_side"] == "below"
    assert v.loc["standard_n10", "deciding_step"] == 7
    assert v.loc["gran", "share_below"] is None  # no robustness sweep given


def test_path_section_names_its_sources_and_what_is_missing():
    text = render_paths(table1(gran="below"), ground_truth(), None, {"gt": "[gt](gt), code x"})
    assert "| proposed_6x04 " in text and "[gt](gt), code x" in text
    assert "make sweep EXP=robustness" in text  # the missing source is named


def test_side_shares_with_exact_intervals():
    runs = pd.DataFrame(
        {"controller": ["gran"] * 32 + ["proposed"] * 10, "status": "ok",
         "side": ["below"] * 16 + ["above"] * 16 + ["above"] * 9 + ["none"]}
    )  # fmt: skip
    s = side_shares(runs).set_index("controller")
    assert s.loc["gran", "share_below_pct"] == 50.0 and s.loc["gran", "loops"] == 32
    # Clopper-Pearson 95 % for 16 of 32
    assert s.loc["gran", "ci_low_pct"] == pytest.approx(31.89, abs=0.01)
    assert s.loc["gran", "ci_high_pct"] == pytest.approx(68.11, abs=0.01)
    assert s.loc["proposed", "share_below_pct"] == 0.0 and s.loc["proposed", "none"] == 1
    assert s.loc["proposed", "ci_high_pct"] == pytest.approx(30.85, abs=0.01)

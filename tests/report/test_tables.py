"""Table I and the path-choice tables against a sweep fixture computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from conftest import CONF

from mgmpc.report.sweep.tables import (
    INSIDE_TOL,
    TABLE1_COLUMNS,
    ReportError,
    collect,
    flags,
    fmt,
    guess_table,
    load_paper,
    pattern_matches,
    table1,
    to_markdown,
)

PAPER = {
    "standard_n10": {"cost": 5900.0, "side": "above", "effort_pct": 100},
    "gran": {"cost": 5600.0, "side": "below", "effort_pct": 226},
    "proposed": {"cost": 5600.0, "side": "below", "effort_pct": 151},
}


def run(controller, method="shifted", **kw):
    row = {
        "controller": controller, "method": method, "k_s": 10, "dt1": 0.2, "n_long": 3,
        "dt2": 0.4, "long_model": "coarse", "n_vars": 76, "cost": 5000.0, "cost_alt": 5000.0,
        "solve_ms_mean": 4.0, "solve_ms_median": 3.0, "solve_ms_p95": 5.0, "iters_mean": 10.0,
        "failures": 0, "fallbacks": 0, "failed_steps": [], "failures_feasible": 0,
        "side": "above", "reached": True, "final_distance": 0.1, "min_clearance": 1.2,
        "max_penetration_m": 0.0, "time_inside_s": 0.0, "certificate_held": 48,
        "certificate_checked": 48,
    }  # fmt: skip
    return {**row, **kw}


@pytest.fixture
def runs():
    return pd.DataFrame(
        [
            run("proposed", cost=5040.0, cost_alt=6160.0, solve_ms_mean=5.0, failures=2,
                fallbacks=2, failed_steps=[24, 30], failures_feasible=1, side="below"),
            run("gran", cost=1.0, side="below"),  # replaced by the later run of the same row
            run("gran", cost=5530.0, cost_alt=5600.0, solve_ms_mean=5.2, min_clearance=0.99),
            run("standard_n10", cost=5549.4, cost_alt=5900.0, certificate_held=40),
            run("custom", cost=10.0, failures=4, fallbacks=3, failed_steps=[1, 2, 3, 4],
                reached=False, final_distance=1.2345),
            run("standard_n10", "hold", cost=9999.0, side="below", failures=1),
            run("standard_n10", "global", cost=5500.0, side="below"),
            run("proposed", "global", cost=1.0, side="above"),  # replaced by the next
            run("proposed", "global", cost=5020.0, side="below"),
        ]
    )  # fmt: skip


def test_table1_columns_by_hand(runs):
    t = table1(runs, PAPER, "shifted")
    assert list(t.columns) == TABLE1_COLUMNS
    assert list(t["controller"]) == ["standard_n10", "gran", "proposed", "custom"]  # paper order
    np.testing.assert_allclose(t["cost"], [5549.4, 5530.0, 5040.0, 10.0])
    # (ours - paper) / paper
    np.testing.assert_allclose(t["cost_delta_pct"][:3], [-5.94237288, -1.25, -10.0], rtol=1e-8)
    np.testing.assert_allclose(t["cost_alt_delta_pct"][:3], [0.0, 0.0, 10.0], atol=1e-12)
    assert math.isnan(t["cost_delta_pct"][3]) and math.isnan(t["paper_cost"][3])
    # mean solve time relative to standard_n10 of the same strategy
    np.testing.assert_allclose(t["effort_pct"], [100.0, 130.0, 125.0, 100.0])
    assert list(t["paper_effort_pct"][:3]) == [100, 226, 151]
    assert list(t["paper_side"][:3]) == ["above", "below", "below"]
    assert list(t["certificate"]) == ["40/48", "48/48", "48/48", "48/48"]
    np.testing.assert_allclose(t["global_cost"], [5500.0, np.nan, 5020.0, np.nan])
    assert t["global_side"].tolist()[0] == "below" and t["global_side"].tolist()[2] == "below"
    assert pd.isna(t["global_side"][1])
    assert list(t["flags"]) == [
        "",
        "entered an obstacle",
        "2 failed solves (2 fallbacks) at step 24, 30, 1 of them on an OCP that Theorem 1's "
        "candidate shows feasible",
        "4 failed solves (3 fallbacks); target missed by 1.23 m",
    ]
    hold = table1(runs, PAPER, "hold")
    assert list(hold["controller"]) == ["standard_n10"] and hold["cost"][0] == 9999.0
    with pytest.raises(ReportError, match=r"no runs with guess\.strategy=multistart"):
        table1(runs, PAPER, "multistart")
    # no baseline row: no effort ratio
    assert (
        table1(runs[runs.controller != "standard_n10"], PAPER, "shifted")["effort_pct"].isna().all()
    )


@pytest.mark.parametrize(
    "changes, text",
    [
        ({}, ""),
        ({"min_clearance": 1 - 2 * INSIDE_TOL}, "entered an obstacle"),
        ({"min_clearance": 1 - 0.5 * INSIDE_TOL}, ""),
        ({"reached": False, "final_distance": 0.705}, "target missed by 0.70 m"),
        ({"failures": 1, "fallbacks": 0, "failed_steps": [7]},
         "1 failed solves (0 fallbacks) at step 7"),
        ({"failures": 3, "fallbacks": 3, "failed_steps": [1, 2, 3], "failures_feasible": 3},
         "3 failed solves (3 fallbacks) at step 1, 2, 3, 3 of them on an OCP that Theorem 1's "
         "candidate shows feasible"),
        ({"failures": 1, "fallbacks": 1, "failed_steps": [9], "failures_feasible": float("nan")},
         "1 failed solves (1 fallbacks) at step 9"),
        ({"failures": 2, "fallbacks": 2, "failed_steps": None, "min_clearance": 0.5,
          "reached": False, "final_distance": 3.0},
         "2 failed solves (2 fallbacks); entered an obstacle; target missed by 3.00 m"),
    ],
)  # fmt: skip
def test_flags(changes, text):
    assert flags(pd.Series(run("r", **changes))) == text
    assert INSIDE_TOL == 1e-6


def test_guess_table_and_pattern_matches(runs):
    # every row with every method, as in a Table I sweep (a missing pair would make the pivoted
    # failure counts floats)
    grid = pd.concat(
        [runs[runs.controller.isin(["standard_n10", "proposed"])],
         pd.DataFrame([run("proposed", "hold", cost=5100.4, side="above")])],
        ignore_index=True,
    )  # fmt: skip
    g = guess_table(grid, PAPER)
    assert list(g.columns) == ["controller", "paper", "global", "hold", "shifted"]
    assert list(g["controller"]) == ["standard_n10", "proposed"]
    assert list(g["paper"]) == ["above 5900", "below 5600"]
    assert list(g["shifted"]) == ["above 5549", "below 5040 (2 fail)"]
    assert list(g["hold"]) == ["below 9999 (1 fail)", "above 5100"]
    assert list(g["global"]) == ["below 5500", "below 5020"]
    full = guess_table(runs, PAPER).set_index("controller")
    assert list(full.index) == ["standard_n10", "gran", "proposed", "custom"]
    assert (full.loc["gran", "shifted"], full.loc["proposed", "global"]) == (
        "above 5530", "below 5020",
    )  # fmt: skip  # the later of two runs of a row and method
    p = pattern_matches(runs, PAPER).set_index("guess")
    assert p.loc["shifted"].tolist() == [3, 2, "gran"]
    assert p.loc["hold"].tolist() == [1, 0, "standard_n10"]
    assert p.loc["global"].tolist() == [2, 1, "standard_n10"]
    assert pattern_matches(grid[grid.method == "global"], PAPER).loc[0].tolist() == [
        "global", 2, 1, "standard_n10",
    ]  # fmt: skip
    assert pattern_matches(runs[runs.controller == "proposed"], PAPER)["mismatched"][0] == "-"
    assert list(pattern_matches(runs, PAPER).columns) == ["guess", "rows", "matching", "mismatched"]
    flipped = {
        c: {**v, "side": "above" if v["side"] == "below" else "below"} for c, v in PAPER.items()
    }
    assert pattern_matches(runs, flipped).set_index("guess").loc["shifted", "mismatched"] == (
        "proposed, standard_n10"
    )
    # a row of one's own: no paper cell; a method it was not run with: an empty cell
    assert (full.loc["custom", "paper"], full.loc["custom", "hold"]) == ("", "")
    assert g.columns.name is None


def test_display_rounding_and_missing_values():
    df = pd.DataFrame({"cost": [5549.46], "min_clearance": [1.23456], "dt1": [0.2049],
                       "other": [2.25], "paper_cost": [np.nan], "n": [3]})  # fmt: skip
    shown = fmt(df)  # cost to 0 decimals, min_clearance 3, dt1 2, others 1; integers left
    assert (shown["cost"][0], shown["min_clearance"][0], shown["dt1"][0]) == (5549.0, 1.235, 0.2)
    assert (shown["other"][0], shown["n"][0]) == (2.2, 3) and shown["n"].dtype.kind == "i"
    assert math.isnan(shown["paper_cost"][0])
    assert df["cost"][0] == 5549.46  # a copy is rounded
    md = to_markdown(df)
    assert [c.strip() for c in md.splitlines()[2].split("|")[1:-1]] == [
        "5549", "1.235", "0.2", "2.2", "–", "3"
    ]  # fmt: skip


def test_collect_keeps_solved_runs_and_names_how_each_was_solved(tmp_path):
    prov = {"git_sha": "abc", "timestamp": "2026-01-01T00:00:00+00:00", "host": "h", "python": 3}
    records = [
        (tmp_path / "0_a", {"controller": "a", "guess": "hold", "solver": "ipopt",
                            "provenance": prov, "files": {}, "checksum": "x"}),
        (tmp_path / "1_a" / "deep", {"controller": "a", "guess": "shifted", "solver": "global"}),
        (tmp_path / "2_b", {"controller": "b", "status": "failed", "solver": "ipopt"}),
        (tmp_path / "3_c", {"controller": "c", "status": "rejected"}),
    ]  # fmt: skip
    df = collect(records)
    assert list(df["controller"]) == ["a", "a"]  # failed and rejected runs are not Table I rows
    assert list(df["method"]) == ["hold", "global"]  # a global solve is its own method
    assert df.loc[0, ["git_sha", "timestamp", "host"]].tolist() == ["abc", prov["timestamp"], "h"]
    assert df["git_sha"].isna().tolist() == [False, True] and "provenance" not in df
    assert not {"files", "checksum"} & set(df.columns)  # the record's bookkeeping stays out
    assert list(df["run_dir"]) == [str(tmp_path / "0_a"), str(tmp_path / "1_a" / "deep")]
    with pytest.raises(ReportError, match="holds no solved run"):
        collect(records[2:])


def test_paper_reference_file(tmp_path):
    paper = load_paper(CONF / "paper" / "table1.yaml")
    assert list(paper) == ["standard_n10", "standard_n13", "standard_n16", "standard_n8_dt04",
                           "nush", "gran", "proposed"]  # fmt: skip
    assert paper["proposed"] == {
        "cost": 5600.0,
        "side": "below",
        "effort_pct": 151,
        "solve_s": 0.41,
    }
    for content in ("rows: [unclosed", "other: 1\n", "- a list\n"):
        (tmp_path / "bad.yaml").write_text(content)
        with pytest.raises(ReportError, match="cannot read the paper's reference table"):
            load_paper(tmp_path / "bad.yaml")


def test_relative_difference_needs_a_finite_non_zero_reference():
    from mgmpc.report.sweep.tables import _pct

    assert _pct(110.0, 100.0) == pytest.approx(10.0) and _pct(90.0, -100.0) == pytest.approx(-190.0)
    assert all(math.isnan(_pct(1.0, ref)) for ref in (None, 0.0, math.nan, math.inf))


def small_table():
    from mgmpc.report.sweep.tables import with_bench_effort

    runs = pd.DataFrame(
        [
            run("standard_n10", n_long=0, dt2=None, long_model=None, cost=5549.4, side="above"),
            run("proposed", cost=5040.0, side="below", solve_ms_mean=5.0),
            run("my_row", k_s=8, dt1=0.4, n_long=2, dt2=0.8, long_model="detailed", cost=7.0,
                side="none"),
        ]
    )  # fmt: skip
    bench = {"rows": {"standard_n10": (100.0, 98.6, 101.4), "proposed": (128.4, 127.2, 130.6)}}
    return with_bench_effort(table1(runs, PAPER, "shifted"), bench)


def test_table1_latex_by_hand():
    """The paper's columns beside ours; a row of one's own has no paper values (dashes) and no
    bench effort; names escaped; the note a comment line above."""
    from mgmpc.report.sweep.tables import table1_latex

    assert table1_latex(small_table(), "made by hand") == (
        "% made by hand\n"
        "{\\footnotesize\\setlength{\\tabcolsep}{3pt}\n"
        "\\begin{tabular}{lrrrrrrllrr}\n"
        "\\toprule\n"
        " & \\multicolumn{4}{c}{horizon} & \\multicolumn{2}{c}{cost $V^*$} & "
        "\\multicolumn{2}{c}{side} & \\multicolumn{2}{c}{effort (\\%)} \\\\\n"
        "MPC & $k_\\mathrm{s}$ & $\\Delta t_1$ & $k_\\mathrm{f} - k_\\mathrm{s}$ & $\\Delta t_2$ & "
        "paper & mgmpc & paper & mgmpc & paper & mgmpc \\\\\n"
        "\\midrule\n"
        "standard & 10 & 0.2 &  &  & 5900 & 5549 & above & above & 100 & 100 [99, 101] \\\\\n"
        "proposed & 10 & 0.2 & 3 (cor.) & 0.4 & 5600 & 5040 & below & below & 151 & "
        "128 [127, 131] \\\\\n"
        "my\\_row & 8 & 0.4 & 2 (det.) & 0.8 & -- & 7 & -- & none &  & -- \\\\\n"
        "\\bottomrule\n"
        "\\end{tabular}\n"
        "}\n"
    )


def test_results_view_drops_single_loop_timings_and_puts_the_bench_effort_first():
    from mgmpc.report.sweep.tables import results_view, with_bench_effort

    t = small_table()
    view = results_view(t, ["controller", "cost", "effort_pct", "paper_effort_pct", "side"])
    assert list(view.columns) == ["controller", "cost", "effort_bench", "paper_effort_pct", "side"]
    assert view["effort_bench"].tolist() == ["100 [99, 101]", "128 [127, 131]", "–"]
    assert list(results_view(t, ["controller", "cost"]).columns) == [
        "controller", "cost", "effort_bench",
    ]  # fmt: skip
    every = results_view(t)  # all columns but the timings, the bench effort before the paper's
    assert "effort_pct" not in every and "effort_bench_pct" not in every
    assert list(every.columns).index("effort_bench") + 1 == list(every.columns).index(
        "paper_effort_pct"
    )
    plain = with_bench_effort(t, None)  # no bench run: no effort
    assert plain["effort_bench_pct"].isna().all() and plain["effort_bench_high"].isna().all()
    assert t["effort_bench_low"].tolist()[:2] == [98.6, 127.2]  # the input is left as it was


def test_commit_note_names_every_commit_and_warns_of_a_dirty_tree():
    from mgmpc.report.sweep.tables import commit_note

    text, warning = commit_note(["a" * 40, "b" * 40 + "-dirty", None, "", "a" * 40])
    assert text == "commits `aaaaaaaaaaaa`, `bbbbbbbbbbbb-dirty`"
    assert warning == (
        "**Warning: produced from a working tree with uncommitted changes (bbbbbbbbbbbb-dirty): "
        "the commit alone may not give these numbers. Commit, then run again.**"
    )
    assert commit_note(["c" * 40]) == ("commit `cccccccccccc`", "")
    _, both = commit_note(["a" * 40 + "-dirty", "b" * 40 + "-dirty"])
    assert "(aaaaaaaaaaaa-dirty, bbbbbbbbbbbb-dirty)" in both
    assert commit_note([None]) == ("an unknown commit", "")


def test_collect_skips_unsolved_runs_drops_bookkeeping_and_says_when_none_is_left(tmp_path):
    rejected = {"status": "rejected", "reason": "bad"}
    ok = {**run("proposed"), "status": "ok", "overrides": ["a=1"], "files": {}, "checksum": "x"}
    df = collect([(tmp_path / "0", rejected), (tmp_path / "1", ok)])
    assert len(df) == 1 and df["run_dir"].tolist() == [str(tmp_path / "1")]
    assert not {"overrides", "files", "checksum", "provenance"} & set(df.columns)
    with pytest.raises(ReportError, match=r"^the sweep holds no solved run$"):
        collect([(tmp_path / "0", rejected)])


def test_flags_at_the_inside_tolerance_and_without_a_feasibility_count():
    edge = pd.Series(run("proposed", min_clearance=1 - INSIDE_TOL))
    assert flags(edge) == ""  # at the tolerance: not inside
    older = pd.Series({k: v for k, v in run("proposed", failures=1, fallbacks=1,
                       failed_steps=[3]).items() if k != "failures_feasible"})  # fmt: skip
    assert flags(older) == "1 failed solves (1 fallbacks) at step 3"


def test_markdown_has_no_index_column():
    text = to_markdown(pd.DataFrame({"controller": ["a", "b"], "cost": [1.25, float("nan")]}))
    lines = text.splitlines()
    assert lines[0].split("|")[1].strip() == "controller"
    assert lines[2].split("|")[1].strip() == "a" and "–" in lines[3]

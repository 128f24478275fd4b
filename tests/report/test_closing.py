"""The last lines of make reproduce: the headline of the report, and which committed files its
run changed and why (provenance and timings only, or which results)."""

from __future__ import annotations

import subprocess

import pandas as pd
import pytest

from mgmpc.report.closing import describe, headline

RUNS = pd.DataFrame({
    "job": ["0_gran_shifted", "1_proposed_shifted"], "cost": [5530.2, 5524.6],
    "side": ["above", "below"], "solve_ms_mean": [5.0, 6.0], "prov.timestamp": ["t0", "t1"],
    "code_version": ["a", "a"],
})  # fmt: skip


@pytest.fixture
def checkout(tmp_path):
    """A git checkout with a committed reports/results.parquet and README.md."""

    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)

    git("init", "-q")
    (tmp_path / "reports").mkdir()
    RUNS.to_parquet(tmp_path / "reports" / "results.parquet")
    (tmp_path / "README.md").write_text("readme\n")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "reports")
    return tmp_path


def test_an_unchanged_reference_says_so(checkout):
    assert describe(checkout / "reports", checkout / "README.md") == [
        f"{checkout / 'reports'}: every file as committed"
    ]


def test_timings_and_provenance_alone_are_named_as_such(checkout):
    runs = RUNS.assign(solve_ms_mean=[9.0, 1.0], **{"prov.timestamp": ["t2", "t3"]})
    runs.assign(code_version="b").to_parquet(checkout / "reports" / "results.parquet")
    (checkout / "reports" / "sweep.md").write_text("new\n")
    lines = describe(checkout / "reports", checkout / "README.md")
    assert lines[0] == "2 files differ from the commit: reports/results.parquet, reports/sweep.md"
    assert "only in provenance and timings" in lines[1] and "equals the committed one" in lines[1]


def test_a_changed_result_is_named_with_its_runs(checkout):
    runs = RUNS.assign(side=["above", "above"], cost=[5530.2, 5524.6 * (1 + 3e-9)])
    runs.to_parquet(checkout / "reports" / "results.parquet")
    assert describe(checkout / "reports") == [
        "1 file differs from the commit: reports/results.parquet",
        "  besides provenance and timings, the results differ from the committed ones, of "
        f"commit unknown (git diff {checkout / 'reports'}):",
        "    outcomes: side in 1 run",
        "    numbers: cost in 1 run (at most 3.0e-09 relative)",
    ]


def test_missing_values_are_equal_however_they_are_spelt(checkout):
    runs = RUNS.assign(dt2=[float("nan"), 0.4], long_model=[None, "coarse"])
    runs.to_parquet(checkout / "reports" / "results.parquet")
    subprocess.run(["git", "-C", str(checkout), "-c", "user.name=t", "-c", "user.email=t@t",
                    "commit", "-qam", "x"], check=True, capture_output=True)  # fmt: skip
    spelt = runs.assign(long_model=[float("nan"), "coarse"], dt2=[None, 0.4])
    spelt.astype({"long_model": object}).to_parquet(checkout / "reports" / "results.parquet")
    assert "only in provenance and timings" in describe(checkout / "reports")[1]


def test_outside_a_checkout_nothing_is_said(tmp_path):
    assert describe(tmp_path) == []


def test_the_headline_is_the_verdicts_then_table1_beside_the_paper():
    t1 = pd.DataFrame({
        "controller": ["standard_n10", "proposed"], "cost": [5549.4, 5524.6],
        "side": ["above", "above"], "paper_cost": [5900.0, 5600.0],
        "paper_side": ["above", "below"], "global_cost": [5549.4, float("nan")],
        "global_side": ["above", None],
    })  # fmt: skip
    readme = (
        "# r\n\n| a | b |\n|:--|:--|\n| not | this |\n\n## Does the paper hold?\n\n"
        "| claim | verdict | deciding figure |\n|:--|:--|:--|\n"
        "| (ii) | **holds** (every cell) | 1 |\n"
        "| (iii) | **depends**: fails under x | 2 |\n\nx\n\n| claim | verdict |\n| (iv) | no |\n"
    )
    assert headline(t1, "shifted", readme) == [
        "Verdicts:",
        "  (ii): holds (every cell)",
        "  (iii): depends: fails under x",
        "Table I (initial guess 'shifted'): V* and side of the circle; the paper's, and the "
        "globally optimal MPC's",
        "  standard_n10    5549 above  paper 5900 above  global 5549 above",
        "  proposed        5525 above  paper 5600 below",
    ]
    assert headline(t1, "shifted")[0].startswith("Table I")  # no verdict table: Table I only

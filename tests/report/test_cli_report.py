"""End to end through the real entry points: a small sweep, its report, and bad input."""

import json
import re
import shutil
import subprocess
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest
from conftest import ROOT, run_python

from mgmpc.report.sweep.aggregate import SCHEMA, SCHEMA_VERSION, _segments
from mgmpc.report.sweep.tables import TIMING_COLUMNS, commit_note

SPEC_COLUMNS = [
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
    "solve_ms_mean",
    "solve_ms_median",
    "solve_ms_p95",
    "effort_pct",
    "paper_effort_pct",
    "iters_mean",
    "failures",
    "side",
    "reached",
]


run = run_python


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    proc = run(
        "-m",
        "mgmpc",
        "-m",
        "controller=standard_n10,gran,proposed",
        "guess.strategy=shifted,hold",
        "closed_loop.steps=6",
        f"hydra.sweep.dir={root}",
    )
    assert proc.returncode == 0, proc.stderr
    return root


def test_sweep_writes_complete_run_directories(sweep):
    summaries = sorted(sweep.rglob("summary.json"))
    assert len(summaries) == 6
    for path in summaries:
        s = json.loads(path.read_text())
        assert s["complete"] is True and s["n_steps"] == 6
        assert {"git_sha", "packages", "python", "host", "timestamp"} <= set(s["provenance"])
        assert len(s["config_hash"]) == 12
        steps = pd.read_parquet(path.parent / "steps.parquet")
        assert len(steps) == 6 and steps["success"].all()
        preds = pd.read_parquet(path.parent / "predictions.parquet")
        assert set(preds["step"]) == set(range(6))
        assert (path.parent / ".hydra" / "config.yaml").is_file()


@pytest.fixture(scope="module")
def report(sweep, tmp_path_factory):
    """The report of the small sweep, written once by the real entry point."""
    out = tmp_path_factory.mktemp("report") / "reports"
    proc = run("-m", "mgmpc.report", str(sweep), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    return out


def test_report_from_a_small_sweep(sweep, report):
    out = report
    for name in (
        "table1.md",
        "table1.csv",
        "table1.tex",
        "trajectories.png",
        "README.md",
        "guesses.csv",
    ):
        assert (out / name).is_file(), name
    t = pd.read_csv(out / "table1.csv")
    assert list(t["controller"]) == ["standard_n10", "gran", "proposed"]
    assert set(SPEC_COLUMNS) <= set(t.columns)
    assert t.loc[0, "effort_pct"] == pytest.approx(100.0)
    assert list(t["paper_cost"]) == [5900.0, 5600.0, 5600.0]
    assert list(t["paper_effort_pct"].fillna(-1)) == [100, 226, 151]
    assert list(t["n_vars"]) == [64, 88, 76]
    readme = (out / "README.md").read_text()
    assert "## Deviations from the paper" in readme and "`shifted`" in readme
    assert "SPEC" not in readme and "§" not in readme
    assert len(pd.read_csv(out / "guesses.csv")) == 3
    sha = json.loads(next(sweep.rglob("summary.json")).read_text())["provenance"]["git_sha"]
    assert f"closed loops of commit `{sha[:12]}" in readme
    assert ("**Warning: produced from a working tree" in readme) == sha.endswith("-dirty")
    # single-loop timings stay in the CSV, out of the committed Markdown
    md = (out / "table1.md").read_text() + readme
    assert not any(re.search(rf"\b{c}\b", md.split("Timing:")[0]) for c in TIMING_COLUMNS)
    assert "effort_bench" in md


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="pdflatex not installed")
def test_table1_tex_compiles(report, tmp_path):
    out = tmp_path / "reports"
    shutil.copytree(report, out)
    doc = tmp_path / "doc.tex"
    doc.write_text(
        "\\documentclass{article}\n\\usepackage{booktabs}\n\\begin{document}\n"
        "\\begin{table}\\centering\n\\input{reports/table1.tex}\n\\end{table}\n"
        "\\end{document}\n"
    )
    proc = subprocess.run(
        ["pdflatex", "-interaction=nonstopmode", "-halt-on-error", doc.name],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout[-2000:]
    assert "Output written on doc.pdf (1 page" in proc.stdout
    log = (tmp_path / "doc.log").read_text()
    assert "Overfull" not in log and "Missing $" not in log
    tex = (out / "table1.tex").read_text()
    assert "\\toprule" in tex and "standard\\_n10" not in tex  # the paper's row names
    assert tex.count("\\\\") == 2 + 3  # two header rows, one per row of the sweep


def test_commit_note_is_loud_about_a_dirty_tree():
    clean, warning = commit_note(["0123456789abcdef0123"])
    assert clean == "commit `0123456789ab`" and warning == ""
    text, warning = commit_note(["0123456789abcdef0123-dirty", "0123456789abcdef0123"])
    assert "`0123456789ab-dirty`" in text and warning.startswith("**Warning")


def test_report_skips_a_corrupt_run_with_a_warning(sweep, tmp_path):
    broken = tmp_path / "sweep"
    subprocess.run(["cp", "-r", str(sweep), str(broken)], check=True)
    victim = sorted(broken.rglob("summary.json"))[0]
    victim.write_text(victim.read_text()[:40])  # truncated
    proc = run("-m", "mgmpc.report", str(broken), "--out", str(tmp_path / "out"))
    assert proc.returncode == 0, proc.stderr
    assert f"excluded {victim.parent}: summary.json unreadable" in proc.stderr


@pytest.mark.parametrize("target", ["does-not-exist", "empty"])
def test_report_of_a_missing_or_empty_sweep_is_one_line(tmp_path, target):
    (tmp_path / "empty").mkdir()
    proc = run("-m", "mgmpc.report", str(tmp_path / target), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("mgmpc.report: error: ")


def test_bad_config_fails_before_any_work(tmp_path):
    run_dir = tmp_path / "bad"
    proc = run(
        "-m",
        "mgmpc",
        "controller=gran",
        "controller.segments.1.dt=-0.4",
        f"hydra.run.dir={run_dir}",
    )
    assert proc.returncode == 2
    assert (
        proc.stderr
        == "mgmpc: error: controller.segments[1].dt: must be finite and >= 1e-06 and <= 10000, "
        "got -0.4\n"
    )
    assert not (run_dir / "summary.json").exists()
    assert not (run_dir / "steps.parquet").exists()


def _tree(path):
    return {p.relative_to(path): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def test_report_goes_next_to_the_sweep_and_never_touches_the_reference(sweep, tmp_path):
    copy = tmp_path / "sweep"
    shutil.copytree(sweep, copy)
    reference, readme = _tree(ROOT / "reports"), (ROOT / "README.md").read_bytes()
    proc = run("-m", "mgmpc.report", str(copy))
    assert proc.returncode == 0, proc.stderr
    assert (copy / "report" / "table1.md").is_file() and (copy / "report" / "sweep.md").is_file()
    meta = json.loads((copy / "report" / "report.json").read_text())
    assert (meta["found"], meta["used"], meta["excluded"], meta["expected"]) == (6, 6, [], 6)
    assert "table1.md" in meta["files"]
    assert _tree(ROOT / "reports") == reference and (ROOT / "README.md").read_bytes() == readme


def test_a_report_on_a_partial_sweep_leaves_reports_byte_identical(sweep, tmp_path):
    copy = tmp_path / "sweep"
    shutil.copytree(sweep, copy)
    shutil.rmtree(sorted(copy.glob("*_proposed_hold"))[0])  # a run that never ran
    reference, readme = _tree(ROOT / "reports"), (ROOT / "README.md").read_bytes()
    own = _tree(copy / "report")  # the callback's report of the whole sweep
    proc = run("-m", "mgmpc.report", str(copy), "--reference", str(ROOT / "reports"),
               "--readme", str(ROOT / "README.md"))  # fmt: skip
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert f"{ROOT / 'reports'} left unchanged: not a whole preset" in proc.stderr
    assert _tree(ROOT / "reports") == reference and (ROOT / "README.md").read_bytes() == readme
    assert _tree(copy / "report") == own  # a refused report writes nothing anywhere


def test_a_reference_needs_the_whole_preset_every_run_verified():
    from mgmpc.report.__main__ import reference_refusal
    from mgmpc.report.sweep.scan import Scan

    whole = {"task": ["experiment=table1"], "expected": 28}
    records = [(Path(f"{i}_x"), {"status": "ok"}) for i in range(28)]
    assert reference_refusal(Scan(Path("s"), records, [], 28, "v", whole)) is None
    partial = reference_refusal(Scan(Path("s"), records[:27], [], 27, "v", whole))
    assert partial == "partial sweep: 27 of 28 runs"
    damaged = reference_refusal(Scan(Path("s"), records[:27], [(Path("s/9_x"), "run.rrd missing")],
                                     28, "v", whole))  # fmt: skip
    assert damaged == "1 records excluded (first: 9_x: run.rrd missing)"
    narrowed = {"task": ["experiment=table1", "closed_loop.steps=20"], "expected": 28}
    assert "not a whole preset" in reference_refusal(
        Scan(Path("s"), records, [], 28, "v", narrowed)
    )


def test_a_failing_report_leaves_the_previous_one_as_it_was(sweep, tmp_path, monkeypatch):
    import mgmpc.report.__main__ as report

    out = tmp_path / "out"
    report.report_sweep(sweep, out, guess="shifted")
    before = _tree(out)
    smaller = tmp_path / "smaller"  # another sweep: a report of it differs in every table
    shutil.copytree(sweep, smaller)
    shutil.rmtree(sorted(smaller.glob("*_proposed_hold"))[0])

    def broken(*args, **kwargs):
        raise RuntimeError("figure failed")

    monkeypatch.setattr(report, "trajectories", broken)  # after the tables, before README.md
    with pytest.raises(RuntimeError, match="figure failed"):
        report.report_sweep(smaller, out, guess="shifted")
    assert _tree(out) == before
    assert not [p for p in out.iterdir() if p.name.startswith(".report")]


def _arrow_type(t) -> str:
    """``list<element: large_string>`` -> ``list<string>``: the docs' spelling."""
    return re.sub(r"element: |large_", "", str(t))


def test_results_parquet_is_typed_and_documented(report):
    table = pq.read_table(report / "results.parquet")
    types = {f.name: _arrow_type(f.type) for f in table.schema}
    documented = {name: kind for name, kind, _, _ in SCHEMA}
    for name, kind in types.items():
        if name in documented:
            assert kind == documented[name], name
        else:  # a family of columns: ov.<key>, cfg.<key>, prov.pkg.<package>
            assert any(name.startswith(p.split("<")[0].split("{")[0]) for p in documented), name
    assert set(table.column("schema_version").to_pylist()) == {SCHEMA_VERSION}
    assert types["ov.guess.strategy"] == "string" and types["cfg.scenario.x0"] == "list<double>"
    assert types["cfg.closed_loop.steps"] == "int64" and types["cfg.logging.rerun"] == "bool"
    rows = table.to_pandas()
    assert rows["reached"].map(type).eq(bool).all()
    assert {tuple(s) for s in rows["segments"]} >= {("detailed:10×0.2", "coarse:3×0.4")}
    page = (ROOT / "docs" / "reading-the-report.md").read_text()
    for name, kind, _, _ in SCHEMA:
        assert f"| `{name}` | {kind} |" in page, name


def test_every_segment_of_a_long_horizon_is_listed():
    cfg = {
        "controller": {
            "segments": [
                {"model": "detailed", "dt": 0.2, "steps": 10},
                {"model": "coarse", "dt": 0.4, "steps": 3},
                {"model": "coarse", "dt": 0.8, "steps": 2},
            ]
        }
    }
    assert _segments(cfg) == ["detailed:10×0.2", "coarse:3×0.4", "coarse:2×0.8"]


def test_a_report_replaces_only_the_files_of_an_earlier_report(sweep, tmp_path):
    """``--out`` a directory of one's own (the repository root, say): its README.md is not a
    report's, so nothing moves; a report's own files are replaced, and one it no longer writes
    is removed only if report.json lists it."""
    import mgmpc.report.__main__ as report
    from mgmpc.report.sweep.tables import ReportError

    out = tmp_path / "mine"
    out.mkdir()
    (out / "README.md").write_text("my notes\n")
    with pytest.raises(ReportError, match=r"holds README\.md, which no earlier report wrote"):
        report.report_sweep(sweep, out, guess="shifted")
    assert [p.name for p in out.iterdir() if not p.name.startswith(".mgmpc")] == ["README.md"]
    assert (out / "README.md").read_text() == "my notes\n"
    (out / "README.md").unlink()
    report.report_sweep(sweep, out, guess="shifted")
    (out / "notes.txt").write_text("mine\n")  # beside a report: left alone
    meta = json.loads((out / "report.json").read_text())
    (out / "report.json").write_text(json.dumps({**meta, "files": [*meta["files"], "old.csv"]}))
    (out / "old.csv").write_text("a report's leftover\n")
    report.report_sweep(sweep, out, guess="shifted")
    assert (out / "notes.txt").read_text() == "mine\n" and not (out / "old.csv").exists()

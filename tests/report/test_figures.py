"""Every report figure reads at a glance: each visible axes has both labels, no offset or
scientific factor on its ticks, and a Table I row keeps its colour across figures."""

from __future__ import annotations

import itertools
import shutil

import numpy as np
import pandas as pd
import pytest
from conftest import ROOT, run_python
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_hex

from mgmpc.report.bench.scaling import scaling_plot
from mgmpc.report.style import ROW_COLORS, row_color, short_labels
from mgmpc.report.sweep import figures
from mgmpc.report.sweep.layout import value_bands
from mgmpc.report.sweep.tables import TABLE1_ROWS

OBSTACLES = [{"x": 10.0, "y": -0.1, "a": 1.5, "b": 1.5}, {"x": 15.2, "y": 1.3, "a": 5.0, "b": 1.4}]
TARGET = [20.0, 0.0]


def check_axes(fig) -> None:
    """Labels present and no offset text on every visible axes (colour bars: their own label)."""
    checked = 0
    for ax in fig.axes:
        if not ax.axison:
            continue
        checked += 1
        if ax.get_label() == "<colorbar>":
            assert ax.get_ylabel() or ax.get_xlabel(), "colour bar without label"
        else:
            assert ax.get_xlabel(), f"no x label on {ax.get_title()!r}"
            assert ax.get_ylabel(), f"no y label on {ax.get_title()!r}"
        for axis in (ax.xaxis, ax.yaxis):
            assert axis.get_offset_text().get_text() == "", ax.get_title()
    assert checked


def _run_dir(tmp_path, name: str, side: float):
    """A run directory with a 50-step path passing above (side > 0) or below the circle."""
    run_dir = tmp_path / name
    run_dir.mkdir()
    px = np.linspace(0.0, 20.0, 51)
    py = side * 2.5 * np.sin(np.pi * px / 20.0)
    pd.DataFrame(
        {"x_p_x": px[:-1], "x_p_y": py[:-1], "x_next_p_x": px[1:], "x_next_p_y": py[1:]}
    ).to_parquet(run_dir / "steps.parquet")
    return str(run_dir)


@pytest.fixture
def table1_runs(tmp_path):
    rows = list(TABLE1_ROWS)
    runs = pd.DataFrame(
        [
            {"controller": r, "guess": g, "method": g, "run_dir": _run_dir(tmp_path, f"{r}_{g}", s)}
            for r in rows
            for g, s in (("shifted", 1.0), ("hold", -1.0))
        ]
    )
    table = pd.DataFrame(
        {"controller": rows, "cost": np.linspace(5500.0, 5600.0, 7), "side": ["above"] * 7}
    )
    return table, runs


def test_trajectories_and_guess_paths(table1_runs, tmp_path):
    table, runs = table1_runs
    shifted = runs[runs["guess"] == "shifted"]
    fig = figures.trajectories(
        table, shifted, OBSTACLES, TARGET, 5.0, tmp_path / "t.png", "initial guess 'shifted'"
    )
    check_axes(fig)
    for ax in fig.axes:  # the whole corridor |p_y| <= 5 is on every map
        lo, hi = ax.get_ylim()
        assert lo < -5.0 and hi > 5.0
    top = fig.axes[0]
    colours = {line.get_label(): to_hex(line.get_color()) for line in top.get_lines()}
    for row in figures.FIG2_ROWS:
        assert colours[row] == ROW_COLORS[row]
    widths = [ln.get_linewidth() for ln in top.get_lines() if ln.get_label() in figures.FIG2_ROWS]
    assert widths == sorted(widths, reverse=True)  # widest first: coinciding paths stay visible
    check_axes(figures.guess_paths(runs, OBSTACLES, TARGET, 5.0, tmp_path / "g.png"))
    assert (tmp_path / "t.png").stat().st_size > 0 and (tmp_path / "g.png").stat().st_size > 0


def _groups() -> pd.DataFrame:
    rng = np.random.default_rng(0)
    rows = [
        {"controller": c, "guess.strategy": g, "controller.params.k_s": k}
        for c in ("proposed", "gran", "h_standard")
        for g in ("shifted", "multistart")
        for k in (5, 10)
    ]
    t = pd.DataFrame(rows)
    t["cost_mean"] = 5549.4776 + rng.normal(0, 1e-5, len(t))  # rounding noise only
    t["solve_ms_mean"] = rng.uniform(1, 60, len(t))
    return t


def test_pareto_plot(tmp_path):
    t = _groups()
    keys = ["controller", "guess.strategy", "controller.params.k_s"]
    fig = figures.plot_pareto(t, keys, tmp_path / "p.png", "contended cores")
    check_axes(fig)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log"  # solve times spanning more than 5x
    colours = {to_hex(c) for coll in ax.collections for c in coll.get_edgecolors()}
    assert {ROW_COLORS["proposed"], ROW_COLORS["gran"], ROW_COLORS["standard_n10"]} <= colours


def _heatmap_runs(keys: dict[str, tuple], noise: float) -> pd.DataFrame:
    """One run per combination of ``keys``; the costs differ by multiples of ``noise``."""
    grid = pd.MultiIndex.from_product(list(keys.values()), names=list(keys)).to_frame(index=False)
    runs = grid.rename(columns={k: f"ov.{k}" for k in keys}).assign(status="ok")
    runs["cost"] = 5549.477 + noise * np.arange(len(runs))
    runs["solve_ms_mean"] = 2.0 + np.arange(len(runs)) % 7
    return runs


def test_heatmaps_of_three_keys_share_one_scale_without_offset():
    keys = {
        "controller": ("proposed", "gran"),
        "controller.segments.0.terminal_set": ("ci", "none"),
        "controller.segments.1.terminal_set": ("ci", "none"),
        "guess.strategy": ("shifted", "multistart"),
    }
    figs = figures.heatmaps(_heatmap_runs(keys, 1e-7), list(keys))  # rounding noise only
    assert list(figs) == ["cost", "solve_ms_mean"]
    for fig in figs.values():
        fig.canvas.draw()
        check_axes(fig)
        panels = [ax for ax in fig.axes if ax.axison and ax.get_label() != "<colorbar>"]
        assert len(panels) == 2 * 3  # controllers x pairs of keys
        for ax in panels:  # the two terminal_set keys are told apart
            assert ax.get_xlabel() != ax.get_ylabel()
        assert sum(ax.get_label() == "<colorbar>" for ax in fig.axes) == 1  # one shared scale


def test_heatmaps_of_one_pair_wrap_into_rows():
    keys = {"controller": TABLE1_ROWS, "guess.strategy": ("hold", "shifted"), "speed": (1, 2, 3)}
    for fig in figures.heatmaps(_heatmap_runs(keys, 1.0), list(keys)).values():
        fig.canvas.draw()
        check_axes(fig)
        w, h = fig.get_size_inches()
        assert w > h  # seven panels in rows of four, not a one-column strip
        titles = {ax.get_title(): ax.title.get_color() for ax in fig.axes if ax.get_title()}
        assert to_hex(titles["gran"]) == ROW_COLORS["gran"]


def test_montecarlo_plot(tmp_path):
    rng = np.random.default_rng(1)
    frame = pd.DataFrame(
        {
            "cost_ratio_proposed_standard": rng.normal(0.98, 0.02, 50),
            "time_ratio_proposed_gran": rng.lognormal(0, 0.3, 50),
            "path_changed_proposed_vs_standard": rng.integers(0, 2, 50).astype(float),
        }
    )
    stats = pd.DataFrame(
        [
            {
                "quantity": q,
                "mean": frame[q].mean(),
                "mean_ci_low": frame[q].mean() - 0.01,
                "mean_ci_high": frame[q].mean() + 0.01,
                "median": frame[q].median(),
            }
            for q in frame.columns
        ]
    )
    fig = figures.plot_montecarlo(
        {"per_scenario": frame, "stats": stats, "rejected": 2}, tmp_path / "m.png"
    )
    check_axes(fig)


@pytest.mark.parametrize(
    "values",
    [
        [0.2188232194149646],  # one scenario: np.geomspace(a, a, 30) has edges that step back
        [0.2188232194149646, 0.2188232194149646 * (1 + 1e-15)],
        [],
    ],
    ids=["one-scenario", "equal-ratios", "none"],
)
def test_montecarlo_plot_degenerate_ratios(tmp_path, values):
    frame = pd.DataFrame({"time_ratio_proposed_gran": pd.Series(values, dtype=float)})
    m = frame["time_ratio_proposed_gran"].mean() if values else np.nan
    stats = pd.DataFrame(
        [
            {
                "quantity": "time_ratio_proposed_gran",
                "mean": m,
                "mean_ci_low": np.nan,
                "mean_ci_high": np.nan,
                "median": m,
            }
        ]
    )
    fig = figures.plot_montecarlo(
        {"per_scenario": frame, "stats": stats, "rejected": 0}, tmp_path / "m.png"
    )
    assert (tmp_path / "m.png").is_file()
    assert fig.axes[0].get_title()


def test_scaling_plot(tmp_path):
    df = pd.DataFrame(
        {
            "backend": ["ipopt"] * 3 + ["fatrop"] * 3,
            "n_vars": [76, 150, 300] * 2,
            "median_ms": [4.0, 6.0, 7.0, 0.7, 1.5, 3.0],
        }
    )
    check_axes(scaling_plot(df, {"ipopt": 0.4, "fatrop": 1.1}, tmp_path / "s.png", "hold"))


def test_row_colours_and_labels():
    assert len(set(ROW_COLORS.values())) == len(ROW_COLORS) == len(TABLE1_ROWS)
    assert row_color("h_proposed") == ROW_COLORS["proposed"]
    seen: list[str] = []
    assert row_color("mine", seen) != row_color("yours", seen)
    assert short_labels(
        ["guess.strategy", "a.segments.0.terminal_set", "a.segments.1.terminal_set"]
    ) == {
        "guess.strategy": "strategy",
        "a.segments.0.terminal_set": "segments.0.terminal_set",
        "a.segments.1.terminal_set": "segments.1.terminal_set",
    }


def test_marker_classes_name_a_missing_value():
    """A key a part of the sweep does not set (the global rows have no initial guess) is "–",
    not a crash of the join (pandas keeps NaN through ``astype(str)``)."""
    from mgmpc.report.sweep.figures import _variants

    table = pd.DataFrame({"guess.strategy": ["hold", None], "experiment": ["table1", np.nan]})
    combo, title = _variants(table, ["guess.strategy", "experiment"])
    assert combo.tolist() == ["hold / table1", "– / –"] and " / " in title


def test_vehicle_rows_take_the_colour_of_their_kind_in_every_figure():
    assert row_color("vehicle/proposed") == row_color("v_proposed") == ROW_COLORS["proposed"]
    assert row_color("vehicle/standard_short") == ROW_COLORS["standard_n10"]
    assert row_color("vehicle/standard_long") == ROW_COLORS["standard_n16"]
    assert row_color("vehicle/proposed", ["vehicle/gran"]) == ROW_COLORS["proposed"]  # no order


def _front_table(costs, times) -> pd.DataFrame:
    return pd.DataFrame({"controller": [f"r{i}" for i in range(len(costs))],
                         "cost_mean": costs, "solve_ms_mean": times})  # fmt: skip


def test_pareto_numbers_never_overprint(tmp_path):
    # init/pareto.png's front: 1-3 apart, 4-8 within a few pixels of each other
    # (and standard_n8_dt04's groups near 6000, which set the scale)
    t = _front_table([5549, 5523, 5194, 5141, 5139.4, 5138.9, 5107, 5106, 5990, 5990, 6000],
                     [7.25, 7.79, 8.91, 89.6, 95, 98.5, 100, 105, 18, 24, 50])  # fmt: skip
    fig = figures.plot_pareto(t, ["controller"], tmp_path / "p.png", "")
    canvas = FigureCanvasAgg(fig)  # the figure comes back closed
    canvas.draw()
    renderer = canvas.get_renderer()
    boxes = [a.get_window_extent(renderer) for ax in fig.axes for a in ax.texts
             if a.get_text().isdigit()]  # fmt: skip
    assert len(boxes) == 8
    for a, b in itertools.combinations(boxes, 2):
        assert not a.overlaps(b), (a, b)


def test_two_clusters_of_v_get_a_broken_axis_each_readable(tmp_path):
    # solver/pareto.png: one row near 5990, the others within 5520-5556
    costs = [5989.7, 5989.8, 5520.8, 5521.3, 5529.6, 5549.5, 5555.6, 5524.6]
    t = _front_table(costs, [2.0, 3.5, 1.2, 1.16, 1.3, 0.68, 3.4, 2.1])
    fig = figures.plot_pareto(t, ["controller"], tmp_path / "p.png", "")
    upper, lower = [ax for ax in fig.axes if ax.axison][:2]
    assert upper.get_ylim()[0] > 5556 and lower.get_ylim()[1] < 5989  # each cluster its own
    assert np.ptp(lower.get_ylim()) < 60  # not squeezed into a line by the upper cluster
    assert value_bands([5100, 5549, 5990, 6000]) == [(5100.0, 6000.0)]  # init: one


@pytest.mark.parametrize("case", ["one-controller", "every-draw-rejected"])
def test_a_montecarlo_sweep_without_a_pair_is_said_so(tmp_path, case):
    """A Monte-Carlo sweep of one controller (or whose every draw was rejected) once failed
    its report with ``KeyError: 'quantity'``: there is no ratio, and sweep.md says why."""
    from mgmpc.report.sweep.aggregate import INDEX_KEY, MC_STATS, montecarlo, montecarlo_section

    rejected = case == "every-draw-rejected"
    runs = pd.DataFrame(
        {
            f"ov.{INDEX_KEY}": [0, 1, 2],
            "controller": ["proposed"] * 3,
            "status": ["rejected" if rejected else "ok"] * 3,
            "reason": ["scenario.x0: inside" if rejected else None] * 3,
            "cost": [800.0, 810.0, 790.0],
            "solve_ms_mean": [10.0, 11.0, 9.0],
            "failures": [0, 0, 0],
            "min_clearance": [1.5, 1.4, 1.6],
            "reached": [True, True, True],
            "side": ["above", "below", "above"],
        }
    )
    mc = montecarlo(runs)
    assert list(mc["stats"].columns) == MC_STATS and mc["stats"].empty
    text = "\n".join(montecarlo_section(mc, tmp_path))
    solved = "0 solved (by no controller)" if rejected else "3 solved (by proposed)"
    assert solved in text and "this sweep has no such pair" in text
    assert not (tmp_path / "montecarlo.png").exists()


def test_render_figures_writes_a_montecarlo_reports_tables_and_section_as_the_report_does(
    tmp_path,
):
    """tools/render_figures.py writes a committed Monte-Carlo report's tables and sweep.md
    section from its results.parquet: reports/montecarlo, made by the current code, comes out
    byte for byte; a section from older code is replaced, the text around it kept."""
    committed = ROOT / "reports" / "montecarlo"
    report = tmp_path / "montecarlo"
    shutil.copytree(committed, report)
    text = (report / "sweep.md").read_text()
    head, _, tail = text.partition("## Monte-Carlo\n")
    (report / "sweep.md").write_text(
        head + "## Monte-Carlo\n\nold words\n\n" + tail[tail.index("\n## ") + 1 :]
    )
    (report / "montecarlo.csv").write_text("quantity\n")
    proc = run_python("tools/render_figures.py", str(report))
    assert proc.returncode == 0, proc.stderr
    for name in ("montecarlo.csv", "montecarlo_per_scenario.csv", "sweep.md"):
        assert (report / name).read_bytes() == (committed / name).read_bytes(), name


def test_the_front_leaves_out_groups_whose_loops_stopped_short(tmp_path):
    # vehicle/pareto.png listed proposed on fatrop_c first: the lowest time and a V* of 1404,
    # from loops that never reached the target (side none), below every loop that did
    t = _front_table([1404, 269, 261, 38, 1862], [1.0, 1.8, 11, 16.8, 6.0])
    t["reached_pct"] = [0.0, 100, 100, 100, 0]
    t["collisions"] = [0, 0, 0, 1, 0]
    fig = figures.plot_pareto(t, ["controller"], tmp_path / "p.png", "")
    listing = next(
        a.get_text() for ax in fig.axes for a in ax.texts if "Pareto front" in a.get_text()
    )
    assert "1. r1" in listing and "2. r2" in listing
    assert "r0" not in listing and "r3" not in listing and "r4" not in listing
    assert "3 groups off the front (hollow)" in fig.axes[0].get_title()
    t["reached_pct"], t["collisions"] = 100.0, 0
    listing = next(
        a.get_text()
        for ax in figures.plot_pareto(t, ["controller"], tmp_path / "q.png", "").axes
        for a in ax.texts
        if "Pareto front" in a.get_text()
    )
    assert "1. r0" in listing and "4. r3" in listing and "r4" not in listing  # all arrived

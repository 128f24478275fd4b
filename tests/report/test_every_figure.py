"""Every figure a sweep's report draws, rendered from fixture sweeps (verified records on disk,
two values of every swept key): each value of each swept key appears in it (tick labels,
legends, panel titles, cells), and every V* a heatmap cell shows is one some closed loop had."""

from __future__ import annotations

import copy
import itertools
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import CONF
from matplotlib.figure import Figure
from matplotlib.text import Text

from mgmpc.report.__main__ import report_sweep
from mgmpc.report.sweep.figures import _cell
from mgmpc.report.sweep.tables import TABLE1_ROWS
from mgmpc.store.records import write_run

SCENARIO = yaml.safe_load((CONF / "scenario" / "paper.yaml").read_text())
STEPS = 4


def record(root: Path, num: int, overrides: dict, cost: float, side: str, **summary) -> None:
    """A verified record of a made-up closed loop: ``STEPS`` steps whose stage costs add up to
    ``cost``, a path passing the circle on ``side``, and the summary fields the report reads."""
    controller = str(overrides.get("controller", "proposed"))
    guess = str(overrides.get("guess.strategy", "shifted"))
    run_dir = root / f"{num}_{controller}_{guess}"
    run_dir.mkdir(parents=True)
    px = np.linspace(0.0, 20.0, STEPS + 1)
    py = (1.0 if side == "above" else -1.0) * 2.5 * np.sin(np.pi * px / 20.0)
    steps = pd.DataFrame(
        {
            "step": range(STEPS),
            "stage_cost": [cost] + [0.0] * (STEPS - 1),  # sums to V* exactly
            "x_p_x": px[:-1], "x_p_y": py[:-1], "x_next_p_x": px[1:], "x_next_p_y": py[1:],
        }
    )  # fmt: skip
    config = {"controller": {"name": controller, "segments": [
        {"model": "detailed", "dt": 0.2, "steps": 10, "terminal_set": "ci"},
        {"model": "coarse", "dt": 0.4, "steps": 3, "terminal_set": "ci"}]},
        "scenario": copy.deepcopy(SCENARIO), "guess": {"strategy": guess}}  # fmt: skip
    data = {
        "controller": controller, "guess": guess, "label": controller, "scenario": "paper",
        "solver": summary.pop("solver", "ipopt"), "transcription": "multiple_shooting",
        "status": "ok", "config_hash": f"{num:012x}", "code_version": "0" * 40,
        "n_vars": 76, "n_constraints": 100, "plant_dt": 0.2, "n_steps": STEPS,
        "cost": cost, "cost_alt": cost + 400.0, "solve_ms_mean": 5.0 + num, "solve_ms_median": 5.0,
        "solve_ms_p95": 6.0, "solve_ms_max": 7.0, "iters_mean": 10.0, "iters_max": 12,
        "failures": 0, "failures_feasible": 0, "failed_steps": [], "fallbacks": 0,
        "side": side, "reached": True, "final_distance": 0.1, "min_clearance": 1.2,
        "max_penetration_m": 0.0, "time_inside_s": 0.0, "certificate_held": STEPS,
        "certificate_checked": STEPS, "candidate_below_optimum": 0, "k_s": 10, "dt1": 0.2,
        "n_long": 3, "dt2": 0.4, "long_model": "coarse", "covered_s": 3.2, "build_s": 0.1,
        "wall_s": 1.0, "overrides": [f"{k}={_value(v)}" for k, v in overrides.items()],
        "provenance": {"git_sha": "0" * 40, "host": "test",
                       "timestamp": f"2026-01-01T00:{num // 60:02d}:{num % 60:02d}+00:00"},
        **summary,
    }  # fmt: skip
    write_run(run_dir, data, yaml.safe_dump(config), steps, steps[["step"]])


def _value(v) -> str:
    return str(v).lower() if isinstance(v, bool) else str(v)


@pytest.fixture
def drawn(monkeypatch):
    """Every figure saved while the test runs, by file name."""
    figures: dict[str, Figure] = {}
    save = Figure.savefig

    def keep(fig, path, *args, **kwargs):
        figures[Path(path).name] = fig
        return save(fig, path, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    return figures


def texts(fig: Figure) -> list[str]:
    return [t.get_text() for t in fig.findobj(Text) if t.get_visible() and t.get_text()]


def tokens(fig: Figure) -> set[str]:
    """Every word of the figure's texts (legend entries like ``True / shifted`` split)."""
    return {w for t in texts(fig) for w in re.split(r"[\s/:,()\[\]']+", t) if w}


ABLATION = {  # two values of every key; booleans as the weights preset sweeps them
    "controller": ("proposed", "gran"),
    "controller.scale_weights": (True, False),
    "scenario.models.coarse.ci_input_zero": (False, True),
    "guess.strategy": ("shifted", "multistart"),
}


def test_every_value_of_every_swept_key_is_drawn_and_cells_show_real_loops(tmp_path, drawn):
    sweep = tmp_path / "ablation"
    costs = []
    for num, values in enumerate(itertools.product(*ABLATION.values())):
        overrides = dict(zip(ABLATION, values, strict=True))
        below = overrides["guess.strategy"] == "multistart"  # cells over the guess mix sides
        cost = 5500.0 + 37.0 * num - (300.0 if below else 0.0)
        costs.append(cost)
        record(sweep, num, overrides, cost, "below" if below else "above")
    report_sweep(sweep, tmp_path / "report", guess="shifted")
    assert {"pareto.png", "heatmap_cost.png", "heatmap_solve_ms_mean.png"} <= set(drawn)
    for name, fig in drawn.items():
        words = tokens(fig)
        for key, values in ABLATION.items():
            missing = [v for v in values if _cell(v) not in words]
            assert not missing, f"{name}: {key} = {missing} not drawn"
    cells = [
        t.get_text()
        for ax in drawn["heatmap_cost.png"].axes
        if ax.get_label() != "<colorbar>"
        for t in ax.texts
    ]
    real = {f"{c:.0f}" for c in costs}
    shown = [w for t in cells for w in t.split() if w.isdigit()]
    assert shown and set(shown) <= real, sorted(set(shown) - real)  # no median between loops
    assert any(t.startswith("above") for t in cells) and any(t.startswith("below") for t in cells)


def test_a_montecarlo_sweep_draws_every_controller(tmp_path, drawn):
    sweep = tmp_path / "mc"
    rows = ("standard_n10", "proposed")
    for num, (index, row) in enumerate(itertools.product(range(3), rows)):
        side = "below" if (index + (row == "proposed")) % 2 else "above"
        record(sweep, num, {"scenario.perturbation.index": index, "controller": row},
               5400.0 + 10 * num, side)  # fmt: skip
    report_sweep(sweep, tmp_path / "report", guess="shifted")
    assert {"pareto.png", "montecarlo.png"} <= set(drawn)
    for name in ("pareto.png", "montecarlo.png"):
        text = " ".join(texts(drawn[name]))
        assert all(row in text or "standard" in text for row in rows), name
    assert "proposed" in " ".join(texts(drawn["montecarlo.png"]))


def test_a_table1_sweep_draws_every_row_and_guess(tmp_path, drawn):
    sweep = tmp_path / "table1"
    guesses = ("shifted", "hold")
    for num, (row, guess) in enumerate(itertools.product(TABLE1_ROWS, guesses)):
        record(sweep, num, {"controller": row, "guess.strategy": guess}, 5500.0 + num,
               "above" if guess == "shifted" else "below")  # fmt: skip
    report_sweep(sweep, tmp_path / "report", guess="shifted")
    assert {"trajectories.png", "guesses.png", "pareto.png"} <= set(drawn)
    for name in ("trajectories.png", "pareto.png"):
        words = tokens(drawn[name])
        assert set(TABLE1_ROWS) <= words, (name, set(TABLE1_ROWS) - words)
    assert set(guesses) <= tokens(drawn["guesses.png"]) | tokens(drawn["pareto.png"])
    assert {"hold", "shifted"} <= tokens(drawn["pareto.png"])

"""The fmincon-class section of reports/bench.md from a synthetic benchmark run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mgmpc.report.bench.common import load
from mgmpc.report.bench.fmincon import fmincon_inputs, per_iteration_fits
from mgmpc.report.bench.render import render
from mgmpc.report.sweep.tables import TABLE1_ROWS

ROWS = list(TABLE1_ROWS)
# time per step relative to standard_n10 as the paper printed it (proposed 151 %, gran 226 %)
SHAPE = {row: 1.0 + 0.1 * i for i, row in enumerate(ROWS)} | {"proposed": 1.51, "gran": 2.26}


def effort_benchmark(backend, transcription, n_vars, per_iter_s, rounds=4):
    rng = np.random.default_rng(0)
    out = []
    for _ in range(rounds):
        noise = 1 + 0.002 * rng.standard_normal()  # the machine's speed, shared by the round
        out.append(
            {
                row: {
                    "mean_solve_s": per_iter_s[row] * 10 * noise,
                    "median_solve_s": per_iter_s[row] * 10 * noise,
                    "iterations_mean": 10.0,
                    "func_count_mean": 10.0 * (n_vars[row] + 1),
                    "failures": 0,
                    "cost": 5500.0,
                    "side": "above",
                }
                for row in ROWS
            }
        )
    return {
        "group": f"effort_tr:{backend}:{transcription}",
        "stats": {},
        "extra_info": {
            "backend": backend,
            "transcription": transcription,
            "n_vars": n_vars,
            "rounds": out,
        },
    }


@pytest.fixture
def bench_json(tmp_path):
    # 10 iterations a step; fmincon_like: an iteration costs 1e-5 s * SHAPE (the paper's
    # ratios exactly), ipopt: 1e-5 s * n_vars^2 (exponent 2)
    n_vars = {row: 20 + 2 * i for i, row in enumerate(ROWS)}
    data = {
        "benchmarks": [
            effort_benchmark(
                "fmincon_like", "single_shooting", n_vars, {r: 1e-5 * SHAPE[r] for r in ROWS}
            ),
            effort_benchmark(
                "ipopt", "multiple_shooting", n_vars, {r: 1e-5 * n_vars[r] ** 2 for r in ROWS}
            ),
        ]
    }
    path = tmp_path / "bench.json"
    path.write_text(json.dumps(data))
    return path


def test_exponent_and_ratios_are_recovered(bench_json):
    data = load(bench_json)
    src, labels = fmincon_inputs(data)
    assert labels == ["ipopt MS", "fmincon_like SS"]
    fits = per_iteration_fits(src, labels, ROWS)
    assert fits["ipopt MS"]["exponent"] == pytest.approx(2.0, abs=0.01)
    lo, hi = fits["ipopt MS"]["ci"]
    assert lo <= 2.0 <= hi
    assert fits["fmincon_like SS"]["evals_per_iter"] == (21.0, 33.0)  # n_vars + 1


def test_section_says_whether_the_paper_is_reproduced(bench_json, tmp_path):
    text = render(load(bench_json), "bench.json", tmp_path)
    assert "## The effort claim with an fmincon-class solver" in text
    assert "**not fmincon**" in text
    line = next(ln for ln in text.splitlines() if ln.startswith("- fmincon_like SS:"))
    assert "proposed 151 %" in line and "gran 226 %" in line
    assert "proposed/gran 0.67" in line and "the paper's value lies in the interval" in line
    # all of the saving from the cheaper iteration: same iterations per step
    assert (
        "Closest to the paper's pattern (proposed/gran and gran/standard_n10 together; of the "
        "loops that converged): **fmincon_like SS**" in text
    )
    assert "100 % of the log-ratio comes from the cheaper iteration" in text
    # evaluations: 10 iterations of n_vars + 1 each
    assert "| fmincon_like SS | 1.57 | 1.48 | 1.06 |" in text
    assert "In evaluations per step (below; of the loops that converged) the closest is" in text
    assert "did not converge" not in text  # no loop failed


def test_a_loop_that_did_not_converge_is_flagged_and_never_the_closest(bench_json, tmp_path):
    """fmincon_like's gran loop failing on 40 of 50 steps (IPOPT's on none): its label is
    flagged in the verdict lines and in the note, and no longer the closest to the paper."""
    data = json.loads(bench_json.read_text())
    for r in data["benchmarks"][0]["extra_info"]["rounds"]:
        r["gran"]["failures"] = 40
        r["gran"]["limited"] = {"MaxFunctionEvaluations": 40}
    bench_json.write_text(json.dumps(data))
    text = render(load(bench_json), "bench.json", tmp_path)
    line = next(ln for ln in text.splitlines() if ln.startswith("- fmincon_like SS:"))
    assert line.endswith(
        "**not converged**: gran (40 of 50 failed: 40 stopped by MaxFunctionEvaluations), so "
        "these figures are not the method's."
    )
    assert "**Loops that did not converge**" in text
    assert "Closest to the paper's pattern" not in text  # no other fmincon-class loop left
    assert "the closest is **fmincon_like SS**" not in text


def vehicle_benchmark(scenario, step_s, rounds=6):
    return {
        "group": "vehicle:proposed:fatrop_c",
        "stats": {},
        "extra_info": {
            "scenario": scenario,
            "backend": "fatrop_c",
            "n_vars": 76,
            "rounds": [
                {
                    "solve_s": [step_s * (1 + 0.01 * k)] * 50,
                    "sum_t_wall_total_s": 45 * step_s,
                    "iterations_sum": 700,
                    "wall_s": 60 * step_s,
                    "failures": 0,
                    "cost": 1.0,
                    "side": "none",
                }
                for k in range(rounds)
            ],
        },
    }


def overhead_benchmark(mode: str, scale: float) -> dict:
    """A synthetic result of benchmarks/test_bench_overhead.py: 4 runs, each phase 10 ms x
    ``scale`` (compose 100 ms)."""
    phases = ["compose", "hydra_job", "validate", "resume", "perturb", "build", "loop"]
    phases += ["certificate", "records", "rerun", "other"]
    per_run = {p: [scale * (0.1 if p == "compose" else 0.01)] * 4 for p in phases}
    return {
        "group": "overhead",
        "stats": {},
        "extra_info": {
            "mode": mode,
            "n_runs": 4,
            "wall_s": 8.0 * scale,
            "first_job_s": 2.0,
            "aggregation_s": 1.0,
            "per_run": per_run,
            "overhead_per_run": [scale * 0.2] * 4,
            "solve_per_run": [0.05] * 4,
            "wall_minus_solve_per_run": 1.95 * scale,
            "load": [1.0, 1.0, 1.0],
            "commit": "abc" if scale == 1 else "def",
        },
    }


@pytest.mark.parametrize("vehicle_s, met", [(2e-3, "**yes**"), (4e-3, "**no**")])
def test_vehicle_section_states_the_ratio_and_the_target(tmp_path, vehicle_s, met):
    """The vehicle's per-step time against the paper scenario's, from a second run file."""
    main_run, extra = tmp_path / "main.json", tmp_path / "vehicle.json"
    main_run.write_text(json.dumps({"benchmarks": []}))
    extra.write_text(json.dumps({"datetime": "2026-12-15T09:04:15", "benchmarks": [
        vehicle_benchmark("paper", 1e-3), vehicle_benchmark("vehicle", vehicle_s)]}))  # fmt: skip
    from mgmpc.report.bench.__main__ import main

    assert main([str(main_run), "--extra", str(extra), "--out", str(tmp_path)]) == 0
    text = (tmp_path / "bench.md").read_text()
    ratio = vehicle_s / 1e-3
    assert f"Vehicle / paper mean time per step: **{ratio:.2f}**" in text
    assert f"target ≤ 3: {met}" in text and "run of 2026-12-15T09:04:15" in text
    assert main([str(main_run), "--extra", str(tmp_path / "missing.json")]) == 2


def test_overhead_section_shows_every_phase_before_and_now(tmp_path, monkeypatch):
    import mgmpc.report.bench.overhead as bench

    for name, scale in (("before", 1.0), ("now", 0.5)):
        modes = ("basic", "joblib") if name == "before" else ("basic", "batch_joblib")
        data = {"benchmarks": [overhead_benchmark(m, scale) for m in modes]}
        (tmp_path / f"{name}.json").write_text(json.dumps(data))
    monkeypatch.setattr(bench, "OVERHEAD_BEFORE", tmp_path / "before.json")
    text = render(load(tmp_path / "now.json"), "now.json", tmp_path)
    assert "## Per-run overhead of a sweep" in text
    header = next(ln for ln in text.splitlines() if "basic, before" in ln)
    for column in ("basic, before", "joblib (2 jobs), before", "basic, now", "batch, joblib"):
        assert column in header
    compose = next(ln for ln in text.splitlines() if ln.startswith("| Hydra: compose"))
    assert compose.split("|")[2].strip() == "100 / 100" and "50 / 50" in compose
    assert "| total overhead " in text and "| Monte-Carlo draw " in text

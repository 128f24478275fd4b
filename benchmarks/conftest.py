"""Shared set-up of the benchmark suite (pytest-benchmark; run with `make bench`).

Every problem is built once per session and per backend (as in a run: never per step). The
single-solve benchmarks replay the OCPs of a reference closed loop (IPOPT, default initial guess):
the plant state *and* the initial guess of each recorded solve, so every backend solves the
identical problems. Per-round measurements go into ``benchmark.extra_info`` for the report
(``python -m mgmpc.report.bench``).

Every benchmark runs through :func:`calibrated`: a fixed workload is timed right before and after
each round, so that ``make bench-compare`` can compare runs also in units of the machine's speed at
the time (``python -m mgmpc.report.bench.regression``). On the shared 2-core machine this suite was
developed on, the speed moves by up to 40 % within seconds (a fixed pure-Python workload: 2-second
medians from 8.4 to 13.9 ms); the time of a closed loop divided by the calibration just before it
moved by 3 %.
"""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from mgmpc.closed_loop.loop import run_closed_loop
from mgmpc.closed_loop.metrics import side_passed, stage_costs
from mgmpc.config import register_configs
from mgmpc.mpc.horizon import build_horizon
from mgmpc.mpc.ocp import build_ocp
from mgmpc.pipeline import validate
from mgmpc.problem.scenario import build_scenario
from mgmpc.report.sweep.tables import TABLE1_ROWS
from mgmpc.solvers import SOLVERS

ROOT = Path(__file__).resolve().parent.parent
CONF = ROOT / "conf"
ROWS = list(TABLE1_ROWS)
# The fmincon-class backends (dense, finite differences: ~1 s a step) have their own, shorter
# benchmark (test_bench_fmincon.py); the global one certifies optima and is not a speed contender
# (and its size-limited licence refuses the long horizons of the scaling study).
DENSE = ("fmincon_like", "slsqp")
BACKENDS = [be for be in SOLVERS if be not in (*DENSE, "global")]
STEPS = 50  # closed-loop steps, as in the paper
DT = 0.2
REPLAY_EVERY = 5  # single-solve benchmarks: every 5th OCP of the reference loop (10 per row)
LOOP_ROUNDS = 10  # repeated closed loops per row x backend
SOLVE_ROUNDS = 20

CALIBRATION_MATRIX = np.random.default_rng(0).standard_normal((60, 60))

# What a benchmark measures only counts if the solves were valid: no more failed solves than the
# row is known to have, and IPOPT's optimum where reports/bench.md says a backend reaches it.
# Measured in the run of 2026-12-14 (reports/bench.md); a pair not listed has none.
# Single solves of the replayed OCPs: (failed, optimum other than IPOPT's of those both solved).
KNOWN_SOLVE = {
    **{("standard_n8_dt04", be): (6, 0) for be in BACKENDS},  # 6 of 10 OCPs infeasible
    ("standard_n10", "sqp_hpipm"): (2, 0),
    ("standard_n13", "sqp_hpipm"): (3, 0),
    ("standard_n16", "sqp_hpipm"): (3, 0),
    ("nush", "sqp_hpipm"): (2, 0),
    ("gran", "fatrop"): (0, 1),
    ("gran", "codegen"): (0, 1),
    ("gran", "fatrop_c"): (0, 1),
    ("gran", "sqp_hpipm"): (2, 1),
    ("proposed", "fatrop"): (1, 0),
    ("proposed", "codegen"): (1, 0),
    ("proposed", "fatrop_c"): (1, 0),
    ("proposed", "sqp_hpipm"): (3, 0),
}
# Failed solves in one 50-step closed loop.
KNOWN_LOOP_FAILURES = {
    **{("standard_n8_dt04", be): 31 for be in BACKENDS},
    ("standard_n8_dt04", "sqp"): 32,
    ("standard_n10", "sqp_hpipm"): 1,
    ("nush", "sqp"): 4,
    **{("proposed", be): 1 for be in ("ipopt", "fatrop", "codegen", "fatrop_c")},
    ("proposed", "sqp"): 3,
}
# Closed loops that end in another local solution than IPOPT's (tests/solvers/test_solvers.py too).
OTHER_LOCAL_SOLUTION = {("proposed", "sqp_hpipm")}
AGREE_REL = 5e-3  # "agrees": V* within 0.5 % of IPOPT's, and the same side

register_configs()
_PROBLEMS: dict[tuple, tuple] = {}


def problem(row: str, backend: str, *overrides: str):
    """(cfg, scenario, horizon, ocp), built once per session."""
    key = (row, backend, *overrides)
    if key not in _PROBLEMS:
        with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
            cfg = compose(
                "config", overrides=[f"controller={row}", f"solver={backend}", *overrides]
            )
        validate(cfg)
        scenario = build_scenario(cfg.scenario)
        horizon = build_horizon(cfg.controller, scenario)
        ocp = build_ocp(
            horizon,
            scenario,
            cfg.solver,
            scenario_parameters=cfg.controller.scenario_parameters,
            transcription=cfg.controller.transcription,
        )
        _PROBLEMS[key] = (cfg, scenario, horizon, ocp)
    return _PROBLEMS[key]


_REPLAYS: dict[str, list] = {}


def reference_problems(row: str) -> list[tuple[np.ndarray, np.ndarray, float | None]]:
    """(state, initial guess, IPOPT's optimum or None if it failed) of every REPLAY_EVERY-th
    solve of the IPOPT reference loop."""
    if row not in _REPLAYS:
        _, scenario, _, ocp = problem(row, "ipopt")
        calls = []
        solve = ocp.solve

        def recording(x, w0, t=0.0):
            res = solve(x, w0, t)
            optimum = res.objective if res.success else None
            calls.append((np.array(x, float), np.array(w0, float), optimum))
            return res

        ocp.solve = recording
        try:
            run_closed_loop(ocp, scenario, STEPS, DT)
        finally:
            del ocp.solve
        _REPLAYS[row] = calls[::REPLAY_EVERY]
    return _REPLAYS[row]


def assert_valid_solves(row: str, backend: str, outcomes: list[tuple[float, bool]]) -> None:
    """Failed solves and optima other than IPOPT's on the replayed OCPs, within what is known."""
    reference = [optimum for *_, optimum in reference_problems(row)]
    failed = sum(not ok for _, ok in outcomes)
    other = sum(
        ok and ref is not None and abs(obj - ref) > AGREE_REL * abs(ref)
        for (obj, ok), ref in zip(outcomes, reference, strict=True)
    )
    known_failed, known_other = KNOWN_SOLVE.get((row, backend), (0, 0))
    assert failed <= known_failed, f"{row}/{backend}: {failed} failed solves, known {known_failed}"
    assert other <= known_other, f"{row}/{backend}: {other} optima not IPOPT's, known {known_other}"


_REFERENCE_LOOPS: dict[tuple, dict] = {}


def assert_valid_loop(
    row: str,
    backend: str,
    r: dict,
    *overrides: str,
    steps: int = STEPS,
    first_guess: str = "hold",
    max_failures: int | None = None,
    agree: bool = True,
) -> None:
    """A closed loop (:func:`loop_round`) with no more failures than known (``max_failures``,
    else the row's 50-step figure) and, where the bench report says the backend agrees with
    IPOPT (``agree``), IPOPT's V* within 0.5 % and its side. IPOPT's loop is run once, outside
    the timed rounds."""
    known = KNOWN_LOOP_FAILURES.get((row, backend), 0) if max_failures is None else max_failures
    assert r["failures"] <= known, f"{row}/{backend}: {r['failures']} failures, known {known}"
    if not agree or backend == "ipopt" or (row, backend) in OTHER_LOCAL_SOLUTION:
        return
    key = (row, overrides, steps, first_guess)
    if key not in _REFERENCE_LOOPS:
        _, scenario, _, ocp = problem(row, "ipopt", *overrides)
        _REFERENCE_LOOPS[key] = loop_round(ocp, scenario, steps, first_guess)
    ref = _REFERENCE_LOOPS[key]
    assert r["side"] == ref["side"], f"{row}/{backend}: side {r['side']}, IPOPT {ref['side']}"
    assert abs(r["cost"] - ref["cost"]) <= AGREE_REL * abs(ref["cost"]), (
        f"{row}/{backend}: V* {r['cost']:.1f}, IPOPT {ref['cost']:.1f}"
    )


def microseconds(seconds) -> list[float]:
    """Per-step times (s) for the saved run, to 0.01 us (nothing measured here is finer)."""
    return np.round(np.asarray(seconds, float), 8).tolist()


def saved_round(r: dict) -> dict:
    """What the report needs of one :func:`loop_round` in the run file: the per-step solve times,
    sums of the rest (the per-step lists of all three took the file to 3.7 MB)."""
    return {
        "solve_s": microseconds(r["solve_s"]),
        "sum_t_wall_total_s": float(np.sum(r["t_wall_total_s"])),
        "iterations_sum": int(np.sum(r["iterations"])),
        **{k: r[k] for k in ("wall_s", "failures", "cost", "side")},
    }


def loop_round(ocp, scenario, steps: int = STEPS, first_guess: str = "hold") -> dict:
    """One timed closed loop (default initial guess; ``first_guess`` before the first
    successful solve) and what the report needs of it."""
    t0 = time.perf_counter()
    cl = run_closed_loop(ocp, scenario, steps, DT, first_guess=first_guess)
    wall = time.perf_counter() - t0
    res = [r.result for r in cl.records]
    solve = np.array([r.solve_time for r in res])
    t_wall = np.array([r.t_wall_total for r in res])
    positions = cl.X[:, list(scenario.plant.position)]
    times = DT * np.arange(len(positions))
    return {
        "wall_s": wall,
        "solve_s": solve.tolist(),
        "t_wall_total_s": t_wall.tolist(),
        "iterations": [int(r.iterations) for r in res],
        "func_count": [float(r.info.get("func_count", np.nan)) for r in res],
        "failures": int(sum(not r.success for r in res)),
        # solves stopped by a limit (fmincon_like: MaxFunctionEvaluations), by status
        "limited": dict(Counter(r.status for r in res if r.return_code == "SOLVER_RET_LIMITED")),
        "cost": float(
            stage_costs(cl.X, cl.U, scenario.plant, scenario.x_ref, scenario.u_ref)[0].sum()
        ),
        "side": side_passed(positions, scenario.obstacles[scenario.side_obstacle], times),
    }


def interleaved_effort(benchmark, built: dict, n_rounds: int, valid_as: str | None = None) -> None:
    """The effort benchmark of one backend: each round runs every row's 50-step closed loop
    (``built``: row -> problem), the row order rotated from round to round so that a change of
    machine load hits all rows of a round alike; per-row figures of every round go into
    ``extra_info["rounds"]`` (the report bootstraps rounds). With ``valid_as`` (a backend name),
    every loop is then checked by :func:`assert_valid_loop` as that backend's."""
    rows = list(built)
    rounds: list[dict] = []
    loops: list[tuple[str, dict]] = []  # checked after the timed rounds

    def one_round():
        shift = len(rounds) % len(rows)
        result = {}
        for row in rows[shift:] + rows[:shift]:
            _, scenario, _, ocp = built[row]
            r = loop_round(ocp, scenario)
            loops.append((row, r))
            result[row] = {
                "mean_solve_s": float(np.mean(r["solve_s"])),
                "median_solve_s": float(np.median(r["solve_s"])),
                "iterations_mean": float(np.mean(r["iterations"])),
                "func_count_mean": float(np.mean(r["func_count"])),
                "failures": r["failures"],
                "limited": r["limited"],
                "cost": r["cost"],
                "side": r["side"],
            }
        rounds.append(result)

    for row in rows:  # warm-up outside the record
        _, scenario, _, ocp = built[row]
        loop_round(ocp, scenario, steps=2)
    benchmark.extra_info["n_vars"] = {row: built[row][3].n_vars for row in rows}
    calibrated(benchmark, one_round, n_rounds)
    benchmark.extra_info["rounds"] = rounds
    for row, r in loops if valid_as else ():
        assert_valid_loop(row, valid_as, r)


def calibration() -> float:
    """Seconds of a fixed workload (~1.5 ms: an interpreted loop and small matrix products, the mix
    of a closed-loop step): how fast the machine runs right now."""
    t0 = time.perf_counter()
    acc = 0
    for i in range(30_000):
        acc += i * i
    a = CALIBRATION_MATRIX
    for _ in range(20):
        a = a @ CALIBRATION_MATRIX
        a /= np.abs(a).max()
    return time.perf_counter() - t0


def calibrated(benchmark, target, rounds: int, warmup_rounds: int = 0) -> None:
    """``benchmark.pedantic(target)`` for ``rounds`` rounds, :func:`calibration` timed right
    before and right after each; the round times and the mean of their two calibrations go into
    ``extra_info`` (``round_s``, ``calibration_s``)."""
    if benchmark.disabled:  # --benchmark-disable: one round, to check what the benchmark asserts
        benchmark.pedantic(target, rounds=1, iterations=1)
        return
    round_s: list[float] = []
    before: list[float] = []
    after: list[float] = []

    def timed():
        t0 = time.perf_counter()
        target()
        round_s.append(time.perf_counter() - t0)

    benchmark.pedantic(
        timed,
        setup=lambda: before.append(calibration()),
        teardown=lambda: after.append(calibration()),
        rounds=rounds,
        warmup_rounds=warmup_rounds,
        iterations=1,
    )
    benchmark.extra_info["round_s"] = round_s[-rounds:]
    benchmark.extra_info["calibration_s"] = [
        0.5 * (b + a) for b, a in zip(before[-rounds:], after[-rounds:], strict=True)
    ]


@pytest.fixture(params=BACKENDS)
def backend(request) -> str:
    return request.param


def pytest_benchmark_update_json(config, benchmarks, output_json):
    """Record the machine's load at the end of the run and the BLAS thread settings: other
    processes share these 2 cores. (Kept out of machine_info, which bench-compare checks.)"""
    import os

    output_json["run_conditions"] = {
        "loadavg_1_5_15": list(os.getloadavg()),
        "threads_env": {
            k: os.environ.get(k, "") for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")
        },
    }

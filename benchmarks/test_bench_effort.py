"""The paper's computational comparison, per backend: every Table I row's 50-step closed loop in
each round, the row order rotated from round to round, so that a change of machine load hits all
rows of a round alike (the effort ratios are paired within a round; the report bootstraps rounds).
"""

from __future__ import annotations

import numpy as np
from conftest import ROWS, assert_valid_loop, calibrated, loop_round, problem

EFFORT_ROUNDS = 10


def test_effort_interleaved(benchmark, backend):
    built = {row: problem(row, backend) for row in ROWS}
    rounds: list[dict] = []
    loops: list[tuple[str, dict]] = []  # checked after the timed rounds

    def one_round():
        shift = len(rounds) % len(ROWS)
        result = {}
        for row in ROWS[shift:] + ROWS[:shift]:
            _, scenario, _, ocp = built[row]
            r = loop_round(ocp, scenario)
            loops.append((row, r))
            result[row] = {
                "mean_solve_s": float(np.mean(r["solve_s"])),
                "median_solve_s": float(np.median(r["solve_s"])),
                "iterations_mean": float(np.mean(r["iterations"])),
                "failures": r["failures"],
            }
        rounds.append(result)

    for row in ROWS:  # warm-up outside the record
        _, scenario, _, ocp = built[row]
        loop_round(ocp, scenario, steps=3)
    benchmark.group = f"effort:{backend}"
    benchmark.extra_info.update(backend=backend, n_vars={row: built[row][3].n_vars for row in ROWS})
    calibrated(benchmark, one_round, EFFORT_ROUNDS)
    benchmark.extra_info["rounds"] = rounds
    for row, r in loops:
        assert_valid_loop(row, backend, r)

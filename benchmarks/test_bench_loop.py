"""A whole 50-step closed loop per Table I row x backend, repeated LOOP_ROUNDS times."""

from __future__ import annotations

import pytest
from conftest import (
    LOOP_ROUNDS,
    ROWS,
    assert_valid_loop,
    calibrated,
    loop_round,
    problem,
    saved_round,
)


@pytest.mark.parametrize("row", ROWS)
def test_closed_loop(benchmark, row, backend):
    _, scenario, _, ocp = problem(row, backend)
    rounds: list[dict] = []

    benchmark.group = f"loop:{row}"
    benchmark.extra_info.update(row=row, backend=backend, n_vars=ocp.n_vars)
    loop_round(ocp, scenario, steps=5)  # warm-up outside the record
    calibrated(benchmark, lambda: rounds.append(loop_round(ocp, scenario)), LOOP_ROUNDS)
    benchmark.extra_info["rounds"] = [saved_round(r) for r in rounds]
    for r in rounds:
        assert_valid_loop(row, backend, r)

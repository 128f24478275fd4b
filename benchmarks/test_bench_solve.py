"""One OCP solve per Table I row x backend, on the identical problems of a reference loop."""

from __future__ import annotations

import time

import numpy as np
import pytest
from conftest import (
    ROWS,
    SOLVE_ROUNDS,
    assert_valid_solves,
    calibrated,
    problem,
    reference_problems,
)


@pytest.mark.parametrize("row", ROWS)
def test_single_solve(benchmark, row, backend):
    *_, ocp = problem(row, backend)
    cases = reference_problems(row)
    per_solve: list[list[float]] = [[] for _ in cases]
    outcome = {}

    def solve_all():
        for i, (x, w0, _) in enumerate(cases):
            t0 = time.perf_counter()
            res = ocp.solve(x, w0)
            per_solve[i].append(time.perf_counter() - t0)
            outcome[i] = (res.objective, res.success, res.iterations)

    benchmark.group = f"solve:{row}"
    benchmark.extra_info.update(row=row, backend=backend, n_vars=ocp.n_vars, n_cases=len(cases))
    calibrated(benchmark, solve_all, SOLVE_ROUNDS, warmup_rounds=1)
    benchmark.extra_info["median_solve_s"] = [float(np.median(t)) for t in per_solve]
    benchmark.extra_info["objective"] = [outcome[i][0] for i in range(len(cases))]
    benchmark.extra_info["success"] = [bool(outcome[i][1]) for i in range(len(cases))]
    benchmark.extra_info["iterations"] = [int(outcome[i][2]) for i in range(len(cases))]
    assert_valid_solves(row, backend, [outcome[i][:2] for i in range(len(cases))])

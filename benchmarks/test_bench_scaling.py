"""Horizon scaling: the proposed row with k_s in {10, ..., 160} and the coarse tail scaled alike
(3 steps of 0.4 s per 10 detailed steps), per backend."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import BACKENDS, loop_round, problem

KS = [10, 20, 40, 80, 160]
STEPS = 10  # closed-loop steps per round
ROUNDS = 2
# sqpmethod + qrqp (active-set QP) grows steeply: 0.56 s per step at k_s = 80 and 5.8 s at
# k_s = 160 in the first full run (2026-12-14); k_s = 160 is left out to keep `make bench` short.
SKIP = {("sqp", 160)}


CASES = [
    pytest.param(be, k, marks=pytest.mark.skip(reason="too slow for the suite, see SKIP"))
    if (be, k) in SKIP
    else (be, k)
    for be in BACKENDS
    for k in KS
]


@pytest.mark.parametrize("backend, k_s", CASES)
def test_horizon_scaling(benchmark, backend, k_s):
    tail = 3 * k_s // 10
    _, scenario, _, ocp = problem(
        "proposed",
        backend,
        f"controller.segments.0.steps={k_s}",
        f"controller.segments.1.steps={tail}",
    )
    rounds: list[dict] = []
    benchmark.group = f"scaling:{backend}"
    benchmark.extra_info.update(
        backend=backend, k_s=k_s, n_long=tail, n_vars=ocp.n_vars, steps=STEPS, rounds=ROUNDS
    )
    loop_round(ocp, scenario, steps=1)  # warm-up
    benchmark.pedantic(
        lambda: rounds.append(loop_round(ocp, scenario, steps=STEPS)), rounds=ROUNDS, iterations=1
    )
    solve = np.concatenate([r["solve_s"] for r in rounds])
    benchmark.extra_info["median_solve_s"] = float(np.median(solve))
    benchmark.extra_info["solve_s"] = solve.tolist()  # for the bootstrap of the fitted exponent
    benchmark.extra_info["iterations_mean"] = float(np.mean([r["iterations"] for r in rounds]))
    benchmark.extra_info["failures"] = int(sum(r["failures"] for r in rounds))

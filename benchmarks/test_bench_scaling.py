"""Horizon scaling: the proposed row with k_s in {10, ..., 160} and the coarse tail scaled alike
(3 steps of 0.4 s per 10 detailed steps), every backend, interleaved.

Two protocols for the first step, whose guess has no previous solution: ``hold`` (the default,
as in Table I) and ``multistart`` (the best of the homotopy guesses). From ``hold`` fatrop's
first solve ends, on long horizons, in a poor local optimum (a detour back around the circle;
first-step cost 9358 against IPOPT's 5483 at k_s = 80) that the shifted guesses then carry into
every later plan, at 17-46 iterations a step; from the homotopy start every backend follows
IPOPT's plans. The second protocol measures how a step's cost grows with the horizon when all
backends solve the same problems; the first shows what the default start costs.

Every round runs each backend's closed loop in a rotated order (load drift cancels out of the
comparison between backends; each backend's exponent still sees the drift between k_s, which run
one after another).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import BACKENDS, assert_valid_loop, calibrated, loop_round, microseconds, problem

KS = [10, 20, 40, 80, 160]
FIRST = ["hold", "multistart"]
STEPS = 10  # closed-loop steps per round
ROUNDS = 3
# sqpmethod + qrqp (active-set QP) grows steeply: 0.56 s per step at k_s = 80 and 5.8 s at
# k_s = 160 in the first full run (2026-12-14); k_s = 160 is left out to keep `make bench` short.
SKIP = {("sqp", 160)}
# Failed solves of a backend over all rounds of one k_s (at most its total over all k_s in the run
# of 2026-12-14); other backends none. Only from the homotopy first step do all backends follow
# IPOPT's plans (reports/bench.md): there their 10-step cost must be IPOPT's.
KNOWN_FAILURES = {
    ("hold", "fatrop"): 3,
    ("hold", "codegen"): 3,
    ("hold", "fatrop_c"): 3,
    ("hold", "sqp"): 69,
    ("multistart", "sqp"): 24,
}


@pytest.mark.parametrize("first", FIRST)
@pytest.mark.parametrize("k_s", KS)
def test_horizon_scaling(benchmark, k_s, first):
    tail = 3 * k_s // 10
    overrides = (f"controller.segments.0.steps={k_s}", f"controller.segments.1.steps={tail}")
    names = [be for be in BACKENDS if (be, k_s) not in SKIP]
    built = {be: problem("proposed", be, *overrides) for be in names}
    rounds: list[dict] = []

    def run(be, steps):
        _, scenario, _, ocp = built[be]
        return loop_round(ocp, scenario, steps=steps, first_guess=first)

    def one_round():
        shift = len(rounds) % len(names)
        rounds.append({be: run(be, STEPS) for be in names[shift:] + names[:shift]})

    for be in names:  # warm-up outside the record
        run(be, 1)
    benchmark.group = f"scaling:{first}"
    benchmark.extra_info.update(
        first=first,
        k_s=k_s,
        n_long=tail,
        steps=STEPS,
        rounds=ROUNDS,
        skipped=sorted(be for be in BACKENDS if (be, k_s) in SKIP),
    )
    calibrated(benchmark, one_round, ROUNDS)
    per_backend = {}
    for be in names:
        rs = [r[be] for r in rounds]
        solve = np.concatenate([r["solve_s"] for r in rs])
        per_backend[be] = {
            "n_vars": built[be][3].n_vars,
            "median_solve_s": float(np.median(solve)),
            "solve_s": microseconds(solve),  # for the bootstrap of the fitted exponent
            "iterations_mean": float(np.mean([r["iterations"] for r in rs])),
            "iterations_median": float(np.median([r["iterations"] for r in rs])),
            "failures": int(sum(r["failures"] for r in rs)),
            "cost": float(np.mean([r["cost"] for r in rs])),
        }
    benchmark.extra_info["backends"] = per_backend
    for one in rounds:
        for be in names:
            assert_valid_loop(
                "proposed", be, one[be], *overrides, steps=STEPS, first_guess=first,
                max_failures=KNOWN_FAILURES.get((first, be), 0), agree=first == "multistart",
            )  # fmt: skip

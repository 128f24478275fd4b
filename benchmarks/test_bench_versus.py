"""Backends against each other on the same row, interleaved: every round runs the row's 50-step
closed loop with each backend (and do-mpc on standard_n10 when installed) in a rotated order, so
the speed-up ratios of the targets are paired within a round and immune to slow load drift."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from conftest import BACKENDS, assert_valid_loop, calibrated, loop_round, problem

VERSUS_ROWS = ["standard_n10", "proposed"]
VERSUS_ROUNDS = 10


def _peer():
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import do_mpc
    except ImportError:
        return None
    return do_mpc


@pytest.mark.parametrize("row", VERSUS_ROWS)
def test_backends_interleaved(benchmark, row):
    built = {be: problem(row, be) for be in BACKENDS}
    runners = {}
    for be, (_, scenario, _, ocp) in built.items():
        runners[be] = lambda ocp=ocp, scenario=scenario, steps=50: loop_round(ocp, scenario, steps)
    do_mpc = _peer() if row == "standard_n10" else None
    if do_mpc is not None:
        from test_bench_peers import do_mpc_loop

        _, scenario, horizon, _ = built["ipopt"]

        def run_peer(steps=50):
            return {"solve_s": do_mpc_loop(do_mpc, scenario, horizon, steps)["step_s"]}

        runners["do-mpc"] = run_peer
    names = list(runners)
    rounds: list[dict] = []
    loops: list[tuple[str, dict]] = []  # mgmpc's, checked after the timed rounds

    def one_round():
        shift = len(rounds) % len(names)
        result = {}
        for name in names[shift:] + names[:shift]:
            r = runners[name]()
            if name in built:
                loops.append((name, r))
            result[name] = {
                "median_solve_s": float(np.median(r["solve_s"])),
                "sum_solve_s": float(np.sum(r["solve_s"])),
            }
            if "wall_s" in r:  # mgmpc backends: the solver's own time and the loop's
                result[name]["sum_t_wall_total_s"] = float(np.sum(r["t_wall_total_s"]))
                result[name]["wall_s"] = float(r["wall_s"])
        rounds.append(result)

    for name in names:  # warm-up outside the record
        runners[name](steps=3)
    benchmark.group = f"versus:{row}"
    benchmark.extra_info.update(row=row, names=names)
    calibrated(benchmark, one_round, VERSUS_ROUNDS)
    benchmark.extra_info["rounds"] = rounds
    for be, r in loops:
        assert_valid_loop(row, be, r)

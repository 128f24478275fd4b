"""The paper's computational comparison, per backend: every Table I row's 50-step closed loop in
each round, the row order rotated from round to round, so that a change of machine load hits all
rows of a round alike (the effort ratios are paired within a round; the report bootstraps rounds).
"""

from __future__ import annotations

from conftest import ROWS, interleaved_effort, problem

EFFORT_ROUNDS = 10


def test_effort_interleaved(benchmark, backend):
    benchmark.group = f"effort:{backend}"
    benchmark.extra_info["backend"] = backend
    interleaved_effort(
        benchmark, {row: problem(row, backend) for row in ROWS}, EFFORT_ROUNDS, backend
    )

"""The paper's effort claim with an fmincon-class solver: every Table I row's 50-step
closed loop per round, rows rotated from round to round (as test_bench_effort.py), for the dense
backends and IPOPT in both transcriptions; and the two fmincon stand-in candidates on the same
replayed OCPs (which is closer to fmincon: mgmpc/solvers/fmincon_like.py).

The dense backends take ~1 s a step with fmincon's limits (3-6 min a round of the seven rows), so
they run fewer rounds than the sparse backends.
"""

from __future__ import annotations

import pytest
from conftest import ROWS, interleaved_effort, problem, reference_problems

from mgmpc.solvers.fmincon_like import METHODS as CANDIDATES

TRANSCRIPTIONS = ["multiple_shooting", "single_shooting"]
ROUNDS = {"ipopt": 10, "slsqp": 10, "fmincon_like": 3}
CANDIDATE_ROWS = ["standard_n10", "gran", "proposed"]


def _problem(row, backend, transcription):
    return problem(row, backend, f"controller.transcription={transcription}")


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
@pytest.mark.parametrize("backend", list(ROUNDS))
def test_effort_fmincon_class(benchmark, backend, transcription):
    benchmark.group = f"effort_tr:{backend}:{transcription}"
    benchmark.extra_info.update(backend=backend, transcription=transcription)
    built = {row: _problem(row, backend, transcription) for row in ROWS}
    interleaved_effort(benchmark, built, ROUNDS[backend])


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
@pytest.mark.parametrize("row", CANDIDATE_ROWS)
def test_fmincon_candidates(benchmark, row, transcription):
    """The two fmincon stand-in methods (fmincon_like's ``method``) on the OCPs of the IPOPT
    reference loop (state and initial guess of every 5th solve): success, iterations,
    evaluations, and the objective against exact-Hessian IPOPT's."""
    *_, exact = _problem(row, "ipopt", transcription)
    built = {
        m: problem(row, "fmincon_like", f"controller.transcription={transcription}",
                   f"solver.options.method={m}")[3]
        for m in CANDIDATES
    }  # fmt: skip
    cases = reference_problems(row)
    out: dict = {}

    def solve_all():
        best = [exact.solve(x, w0).objective for x, w0, _ in cases]
        for m, ocp in built.items():
            res = [ocp.solve(x, w0) for x, w0, _ in cases]
            out[m] = {
                "success": [bool(r.success) for r in res],
                "status": [r.status for r in res],
                "iterations": [int(r.iterations) for r in res],
                "evaluations": [int(r.info["func_count"]) for r in res],
                "solve_s": [float(r.solve_time) for r in res],
                "objective_rel": [
                    float(r.objective / b - 1) for r, b in zip(res, best, strict=True)
                ],
            }

    benchmark.group = f"candidates:{row}:{transcription}"
    benchmark.extra_info.update(row=row, transcription=transcription, n_vars=exact.n_vars)
    benchmark.pedantic(solve_all, rounds=1, iterations=1)
    benchmark.extra_info["methods"] = out

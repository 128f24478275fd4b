"""Recursive feasibility measured exactly: is the OCP at the state after a solve feasible at all?

Theorem 1 (recursive feasibility) says: if the OCP is feasible at time t, it is feasible at t+1.
Its proof's candidate (:mod:`mgmpc.closed_loop.certificate`) shows feasibility where that one
input sequence happens to satisfy every constraint; where it does not, the OCP may still be
feasible. For the paper's OCPs, which are QCQPs, the question has an exact answer:
:class:`Feasibility` asks the global backend (Gurobi's spatial branch and bound,
:mod:`mgmpc.solvers.gurobi`) for any point satisfying every constraint and bound of the OCP at the
measured state, the objective zero.

What an answer means, with Gurobi's ``FeasibilityTol`` ε (1e-6 here, ``analysis.solver``):

- ``feasible``: Gurobi found a point that violates no constraint by more than ε; the largest
  violation of that point in the OCP's own terms (:func:`mgmpc.closed_loop.certificate.check`) is
  recorded beside it (``StepRecord.feasibility_violation``);
- ``infeasible``: Gurobi proved that no point satisfies every constraint to within ε: the OCP has
  no solution, not even with every constraint relaxed by ε. A certificate, not a solver's failure;
- anything else (``TIME_LIMIT``, ``NUMERIC``): undecided, recorded as Gurobi's status.

ε also covers what the closed loop carries in: the measured state comes from the previous solve,
whose constraints hold to its solver's tolerance (~1e-8 for IPOPT), so a first predicted position
fixed by that state may lie that far inside an obstacle; with a tolerance below such errors every
OCP after an obstacle's outline would be called infeasible (see :data:`DEFAULT_PARAMS`).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from mgmpc.closed_loop.certificate import check
from mgmpc.closed_loop.loop import ClosedLoop
from mgmpc.mpc.ocp import OCP
from mgmpc.solvers.common import plain
from mgmpc.solvers.gurobi import DEFAULT_PARAMS, GlobalQCQP

FEASIBLE, INFEASIBLE = "feasible", "infeasible"


class Feasibility:
    """Exact feasibility of one OCP at any measured state.

    Parameters
    ----------
    ocp : OCP
        The OCP of the closed loop (any backend): its multiple-shooting NLP and bounds.
    solver_options : mapping, optional
        Options of the ``global`` backend (``params``: Gurobi's; others are ignored).
    """

    def __init__(self, ocp: OCP, solver_options=None):
        params = dict(plain(solver_options or {}).get("params") or {})
        self.ocp = ocp
        backend = GlobalQCQP(ocp.nlp, params, ocp.g_labels, polish=False)
        self.tol = float({**DEFAULT_PARAMS, **params}["FeasibilityTol"])
        self.model = backend.model(ocp.lbx, ocp.ubx, ocp.lbg, ocp.ubg, objective=False)

    def at(self, x: np.ndarray, t: float = 0.0) -> tuple[str, float]:
        """(answer, violation) at measured state ``x`` and time ``t``: ``feasible`` with the
        largest constraint violation of the point found, ``infeasible`` or Gurobi's status with
        NaN (module docstring)."""
        res = self.model.solve(self.ocp.parameter(x, t))
        if res.success:
            return FEASIBLE, check(self.ocp, res.x, x, self.tol, t).violation
        if res.status == "INFEASIBLE":
            return INFEASIBLE, math.nan
        return res.status, math.nan


def check_closed_loop(ocp: OCP, cl: ClosedLoop, solver_options=None) -> None:
    """Fill in ``feasibility`` (and ``feasibility_violation``) of every step of ``cl`` whose
    previous solve succeeded: the steps at which Theorem 1 promises a feasible OCP, the same ones
    :func:`~mgmpc.closed_loop.certificate.certify_closed_loop` checks the candidate at."""
    checked = [r for prev, r in itertools.pairwise(cl.records) if prev.result.success]
    if not checked:
        return
    exact = Feasibility(ocp, solver_options)
    for r in checked:
        r.feasibility, r.feasibility_violation = exact.at(r.x, r.t)

"""The closed loop: solve, apply the first input for one plant step, repeat."""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from mgmpc.certificate import DEFAULT_TOL, Certificate, candidate, check
from mgmpc.guess import initial_guesses, sample_plan
from mgmpc.ocp import OCP, Plan, SolveResult
from mgmpc.scenario import Scenario

# Set by the signal handler of ``mgmpc.__main__``. CasADi turns a KeyboardInterrupt raised during a
# solve into a stopped solve and swallows it, so the loop checks this flag after every solve.
STOP = threading.Event()


@dataclass
class StepRecord:
    """Everything known about one closed-loop step ``step`` (time ``t``)."""

    step: int
    t: float
    x: np.ndarray  # plant state before the step
    u: np.ndarray  # input applied for one plant step
    x_next: np.ndarray
    result: SolveResult  # the chosen solve; times and iterations summed over all starts
    n_starts: int
    plan: Plan  # what the solver returned (also when it failed)
    cost_terms: np.ndarray  # objective share of every segment
    fallback: str  # "none" when the solver's own first input was applied
    # Theorem 1's candidate built from the previous step's solution; None when that solve failed
    certificate: Certificate | None = None


@dataclass
class ClosedLoop:
    records: list[StepRecord]
    X: np.ndarray  # (steps + 1, nx): x_0 ... x_steps
    U: np.ndarray  # (steps, nu)


class Interrupted(KeyboardInterrupt):
    """The loop was interrupted (SIGINT); ``partial`` holds the steps completed so far."""

    def __init__(self, partial: ClosedLoop):
        super().__init__(f"interrupted after {len(partial.records)} steps")
        self.partial = partial


def run_closed_loop(
    ocp: OCP,
    scenario: Scenario,
    steps: int,
    dt: float,
    guess: str = "shifted",
    fallback: str = "previous_plan",
    guess_speed: float = 2.0,
    certificate_tol: float = DEFAULT_TOL,
    on_step: Callable[[StepRecord], None] | None = None,
) -> ClosedLoop:
    """Run ``steps`` plant steps of ``dt`` from ``scenario.x0`` under the MPC of ``ocp``.

    The first predicted input is applied for one plant step, also when the first segment's step
    differs from ``dt``. When a solve fails, ``fallback`` decides the input:
    ``previous_plan`` applies the input that the last successful plan foresaw for this time and
    brakes (``LinearModel.brake``) once that plan's first segment is used up; ``solver_output``
    applies the failed solve's first input clipped to the input bounds.

    Parameters
    ----------
    ocp : OCP
        Built once; only its parameter (the current state) changes from step to step.
    scenario : Scenario
        Plant model and start state.
    steps : int
        Number of closed-loop steps.
    dt : float
        Plant step (s).
    guess : str
        Initial-guess strategy (see :mod:`mgmpc.guess`). With several starts, the successful
        solve of least objective is used and the solve times and iterations of all are summed.
    fallback : str
        Input on a failed solve, see above.
    guess_speed : float
        Nominal speed of the homotopy guesses (m/s).
    certificate_tol : float
        Constraint violation up to which Theorem 1's candidate counts as feasible.
    on_step : callable, optional
        Called with every :class:`StepRecord` after the timed solve (logging, progress).

    Returns
    -------
    ClosedLoop

    Raises
    ------
    Interrupted
        On SIGINT (``KeyboardInterrupt``), with the steps completed so far.
    """
    plant = scenario.plant
    x = scenario.x0.copy()
    guess_plan, guess_step = None, 0  # last successful plan and its step
    records = []
    try:
        for t in range(steps):
            starts = initial_guesses(
                guess, ocp, scenario, x, guess_plan, (t - guess_step) * dt, guess_speed
            )
            res = _best([ocp.solve(x, w0) for w0 in starts])
            if STOP.is_set():
                raise KeyboardInterrupt
            cert = None
            if records and records[-1].result.success:
                w_cand = candidate(ocp, records[-1].plan, x, dt)
                cert = check(ocp, w_cand, x, certificate_tol)
            plan = ocp.unpack(res.w)
            tau = (t - guess_step) * dt
            if res.success:
                u, used = plan.inputs[0][0], "none"
                guess_plan, guess_step = plan, t
            elif fallback == "solver_output":
                u = np.clip(np.nan_to_num(plan.inputs[0][0]), plant.input_lower, plant.input_upper)
                used = "solver_output"
            elif guess_plan is not None and tau < guess_plan.times[0][-1]:
                u, used = sample_plan(guess_plan, ocp, tau, 0)[plant.nx :], "previous_plan"
            else:
                u, used = plant.brake(x, dt), "brake"
            x_next = plant.step(x, u, dt)
            rec = StepRecord(
                step=t,
                t=t * dt,
                x=x,
                u=np.asarray(u, float),
                x_next=x_next,
                result=res,
                plan=plan,
                cost_terms=np.asarray(ocp.cost_terms(res.w, x)).ravel(),
                fallback=used,
                n_starts=len(starts),
                certificate=cert,
            )
            records.append(rec)
            if on_step is not None:
                on_step(rec)
            x = x_next
    except KeyboardInterrupt:
        raise Interrupted(_closed_loop(records, scenario)) from None
    return _closed_loop(records, scenario)


def _closed_loop(records: list[StepRecord], scenario: Scenario) -> ClosedLoop:
    X = np.array([scenario.x0, *(r.x_next for r in records)])
    U = np.array([r.u for r in records]).reshape(-1, scenario.plant.nu)
    return ClosedLoop(records, X, U)


def _best(results: list[SolveResult]) -> SolveResult:
    """The successful result of least objective (else the first), with summed effort."""
    ok = [r for r in results if r.success]
    best = min(ok, key=lambda r: r.objective) if ok else results[0]
    if len(results) == 1:
        return best
    return replace(
        best,
        solve_time=sum(r.solve_time for r in results),
        t_wall_total=sum(r.t_wall_total for r in results),
        iterations=sum(r.iterations for r in results),
    )

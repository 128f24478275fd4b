"""The closed loop: solve, apply the first input for one plant step, repeat."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from mgmpc.checks import check_loop
from mgmpc.mpc.guess import initial_guesses, sample_plan
from mgmpc.mpc.ocp import OCP, Plan, SolveResult
from mgmpc.problem.scenario import Scenario
from mgmpc.solvers.common import EFFORT_INFO


@dataclass(frozen=True)
class Certificate:
    """Constraint check of the proof's candidate at one closed-loop step
    (:func:`mgmpc.closed_loop.certificate.certify_closed_loop`)."""

    feasible: bool
    violation: float  # largest violation over all constraints and bounds (0 when satisfied)
    worst: str  # label of the most violated constraint ("" when none is violated)
    cost: float  # OCP objective of the candidate


@dataclass
class StepRecord:
    """Everything known about one closed-loop step ``step`` (time ``t``).

    ``plan`` and ``cost_terms`` are derived from ``result.w`` on first access (after the loop,
    for records and logging), not inside the timed loop.
    """

    step: int
    t: float
    x: np.ndarray  # plant state before the step
    u: np.ndarray  # input applied for one plant step
    x_next: np.ndarray
    result: SolveResult  # the chosen solve; times and iterations summed over all starts
    n_starts: int
    fallback: str  # "none" when the solver's own first input was applied
    ocp: OCP = field(repr=False, compare=False)
    # Theorem 1's candidate built from the previous step's solution, filled in after the loop by
    # mgmpc.closed_loop.certificate.certify_closed_loop; None when that solve failed (and at the
    # first step)
    certificate: Certificate | None = None
    # the same check of the alternative candidates (mgmpc.closed_loop.certificate.ALTERNATIVES)
    alternatives: dict[str, Certificate] = field(default_factory=dict)
    # Whether the OCP at this step's state is feasible at all, where the previous solve succeeded
    # (mgmpc.closed_loop.feasibility, analysis.exact_feasibility): "feasible", "infeasible" or
    # the global backend's status when it decided neither; None when not checked
    feasibility: str | None = None
    feasibility_violation: float = float("nan")  # of the feasible point found

    @cached_property
    def plan(self) -> Plan:
        """What the solver returned (also when it failed), per segment."""
        return self.ocp.unpack(self.result.w)

    @cached_property
    def cost_terms(self) -> np.ndarray:
        """Objective share of every segment."""
        return self.ocp.segment_costs(self.result.w, self.x, self.t)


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
    first_guess: str = "hold",
    hold_mode: str = "state",
    jitter: float = 0.0,
    jitter_seed: int = 0,
    on_step: Callable[[StepRecord], None] | None = None,
    stop: Callable[[], bool] | None = None,
) -> ClosedLoop:
    """Run ``steps`` plant steps of ``dt`` from ``scenario.x0`` under the MPC of ``ocp``.

    The first predicted input is applied for one plant step, also when the first segment's step
    differs from ``dt``. When a solve fails, ``fallback`` decides the input:
    ``previous_plan`` applies the input that the last successful plan foresaw for this time and
    brakes (the plant's ``ci_input``) once that plan's first segment is used up; ``solver_output``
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
        Initial-guess strategy (see :mod:`mgmpc.mpc.guess`). With several starts, the successful
        solve of least objective is used and the solve times and iterations of all are summed.
    fallback : str
        Input on a failed solve, see above.
    guess_speed : float
        Nominal speed of the homotopy guesses (m/s).
    first_guess : str
        Guesses before the first successful solve (``initial_guesses``' ``first``).
    hold_mode : str
        What the ``hold`` guess holds: the current ``state``, or its position at ``rest``.
    jitter, jitter_seed : float, int
        Every initial guess is multiplied by 1 + ``jitter`` * N(0, 1) per entry (a generator
        seeded with ``jitter_seed``): the sensitivity of the loop to rounding. 0: no noise.
    on_step : callable, optional
        Called with every :class:`StepRecord` after the timed solve (logging, progress).
    stop : callable, optional
        Asked after every solve; ``True`` ends the loop as interrupted. CasADi turns a
        KeyboardInterrupt raised during a solve into a stopped solve and swallows it, so the
        caller's signal handler sets a flag that ``stop`` reads
        (:func:`mgmpc.jobs.interrupt.requested`).

    Returns
    -------
    ClosedLoop

    Raises
    ------
    Interrupted
        On SIGINT (``KeyboardInterrupt``), with the steps completed so far.
    ConfigError
        Before any solve, for an argument a config could not have (the same check, the same
        one line: :func:`mgmpc.checks.check_loop`).
    """
    check_loop(steps, dt, guess, fallback, guess_speed, first_guess, hold_mode, jitter,
               jitter_seed)  # fmt: skip
    plant = scenario.plant
    x = scenario.x0.copy()
    last_ok: StepRecord | None = None  # record of the last successful solve
    rng = np.random.default_rng(jitter_seed) if jitter else None
    records = []
    try:
        for t in range(steps):
            previous = None if last_ok is None else last_ok.result.w
            tau = 0.0 if last_ok is None else (t - last_ok.step) * dt
            starts = initial_guesses(
                guess, ocp, scenario, x, previous, tau, guess_speed, first_guess, hold_mode,
                t=t * dt,
            )  # fmt: skip
            if rng is not None:
                starts = [w0 * (1.0 + jitter * rng.standard_normal(w0.shape)) for w0 in starts]
            res = _best([ocp.solve(x, w0, t * dt) for w0 in starts])
            if stop is not None and stop():
                raise KeyboardInterrupt
            u_first = res.w[ocp.u_index[0]]
            if res.success:
                u, used = u_first, "none"
            elif fallback == "solver_output":
                u = np.clip(np.nan_to_num(u_first), plant.input_lower, plant.input_upper)
                used = "solver_output"
            elif last_ok is not None and tau < last_ok.plan.times[0][-1]:
                u, used = sample_plan(last_ok.plan, ocp, tau, 0)[plant.nx :], "previous_plan"
            else:
                u, used = plant.ci_input(x, dt), "brake"
            x_next = plant.step(x, u, dt)
            rec = StepRecord(
                step=t,
                t=t * dt,
                x=x,
                u=np.asarray(u, float),
                x_next=x_next,
                result=res,
                n_starts=len(starts),
                fallback=used,
                ocp=ocp,
            )
            records.append(rec)
            if res.success:
                last_ok = rec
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
    """The successful result of least objective (else the first), with summed effort (times,
    iterations, evaluations)."""
    ok = [r for r in results if r.success]
    best = min(ok, key=lambda r: r.objective) if ok else results[0]
    if len(results) == 1:
        return best
    return replace(
        best,
        solve_time=sum(r.solve_time for r in results),
        t_wall_total=sum(r.t_wall_total for r in results),
        iterations=sum(r.iterations for r in results),
        info={
            **best.info,
            **{k: sum(r.info[k] for r in results) for k in EFFORT_INFO if k in best.info},
        },
    )

"""The value checks, written once: the config path (:func:`mgmpc.pipeline.validate`) and the
Python API (:meth:`mgmpc.Scenario.create`, the models, :func:`mgmpc.build_horizon`,
:func:`mgmpc.run_closed_loop`, the solver backends) call the same functions, so both refuse the
same values with the same one-line :class:`~mgmpc.config.ConfigError` naming the config key.

Ranges of the physical quantities (what a real problem could have; far beyond the paper's
0.2-0.6 s steps, positions within 25 m and speeds within 5 m/s, and far below what makes the
arithmetic overflow: a step of 1e308 s once ended in an SVD that did not converge):

- time steps (``controller.segments[j].dt``, ``closed_loop.dt``): :data:`TIME_STEP`, in s;
- every entry of a start, reference or input reference (``scenario.x0``, ``x_ref``, ``u_ref``),
  lane centres, an obstacle's centre, semi-axes and speed, the Monte-Carlo ranges, a model's
  mass or wheelbase, the guess speed and the reach tolerance: at most :data:`MAGNITUDE` in
  absolute value (the model's units; m, m/s, kg in mgmpc's models), semi-axes and the
  other sizes above zero;
- weights (``Q``, ``R``): in [0, :data:`MAX_WEIGHT`];
- sizes: :data:`~mgmpc.config.MAX_LOOP_STEPS` closed-loop steps,
  :data:`~mgmpc.config.MAX_SEGMENT_STEPS` steps per segment,
  :data:`~mgmpc.config.MAX_HORIZON_STEPS` in a horizon, and what a backend states it can solve
  (:func:`mgmpc.solvers.check_size`).

A model's bounds may be infinite (no bound); every other number must be finite.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mgmpc.config import (
    FALLBACKS,
    FIRST_GUESSES,
    GUESS_STRATEGIES,
    HOLD_MODES,
    MAX_LOOP_STEPS,
    SOLVER_NAMES,
    ConfigError,
)

TIME_STEP = (1e-6, 1e4)  # s
MAGNITUDE = 1e6
MAX_WEIGHT = 1e12
# relative noise on the guesses; beyond 0.5 a guess entry changes sign in over 2 % of the draws:
# no longer a perturbation of the guess
MAX_JITTER = 0.5


def check_number(
    key: str, value: Any, low: float = -MAGNITUDE, high: float = MAGNITUDE, low_open: bool = False
) -> float:
    """``value`` as a float, finite and in ``[low, high]`` (``(low, high]`` with ``low_open``)."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise ConfigError(f"{key}: must be a number, got {value!r}")
    try:
        x = float(value)
    except OverflowError:  # an int beyond any float
        x = math.inf
    if not (math.isfinite(x) and (x > low if low_open else x >= low) and x <= high):
        what = f"> {low:g}" if low_open else f">= {low:g}"
        if math.isfinite(high):
            what += f" and <= {high:g}"
        raise ConfigError(f"{key}: must be finite and {what}, got {value}")
    return x


def check_integer(key: str, value: Any, low: int = 0, high: int | None = None) -> int:
    """``value`` an integer (not a bool) in ``[low, high]``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ConfigError(f"{key}: must be an integer, got {value!r}")
    if value < low or (high is not None and value > high):
        bound = f" and <= {high}" if high is not None else ""
        raise ConfigError(f"{key}: must be >= {low}{bound}, got {value}")
    return int(value)


def check_flag(key: str, value: Any) -> bool:
    """``value`` true or false itself: OmegaConf reads any integer as a bool (3 as true)."""
    if not isinstance(value, bool):
        raise ConfigError(f"{key}: must be true or false, got {value!r}")
    return value


def check_choice(key: str, value: Any, choices: tuple) -> Any:
    """``value`` one of ``choices``."""
    if value not in choices:
        raise ConfigError(f"{key}: unknown '{value}', expected one of {choices}")
    return value


def check_vector(
    key: str,
    values: Any,
    n: int | None = None,
    limit: float | None = MAGNITUDE,
    allow_inf: bool = False,
) -> np.ndarray:
    """``values`` as a 1-D float array of ``n`` entries, none NaN, none infinite unless
    ``allow_inf``, every finite one at most ``limit`` in absolute value."""
    if values is None:
        raise ConfigError(f"{key}: required" + (f", {n} entries" if n is not None else ""))
    try:
        arr = np.asarray(list(values), dtype=float)
    except (TypeError, ValueError, OverflowError):
        arr = None
    if arr is None or arr.ndim != 1:
        what = f"{n} numbers" if n is not None else "a list of numbers"
        raise ConfigError(f"{key}: expected {what}, got {values!r}")
    if n is not None and arr.size != n:
        raise ConfigError(f"{key}: expected {n} entries, got {arr.size}")
    if np.isnan(arr).any():
        need = "not be NaN" if allow_inf else "be finite"
        raise ConfigError(f"{key}: must {need}, got NaN in {arr.tolist()}")
    if not allow_inf and np.isinf(arr).any():
        raise ConfigError(f"{key}: must be finite, got inf in {arr.tolist()}")
    if limit is not None:
        out = np.flatnonzero(np.isfinite(arr) & (np.abs(arr) > limit))
        if out.size:
            i = int(out[0])
            raise ConfigError(f"{key}[{i}]: {arr[i]:g} lies outside [{-limit:g}, {limit:g}]")
    return arr


def check_weights(key: str, diag: Any, n: int) -> np.ndarray:
    """``diag``, the diagonal of a weight matrix: ``n`` entries in [0, :data:`MAX_WEIGHT`]."""
    arr = check_vector(key, diag, n, limit=MAX_WEIGHT)
    if (arr < 0).any():
        raise ConfigError(
            f"{key}: weight must be positive semi-definite (diagonal >= 0), got {arr.tolist()}"
        )
    return arr


def check_size(key: str, value: Any) -> float:
    """A length or other size of the task: finite, > 0 and at most :data:`MAGNITUDE`."""
    return check_number(key, value, 0.0, MAGNITUDE, low_open=True)


def check_time_step(key: str, dt: Any) -> float:
    """A time step in :data:`TIME_STEP` (s)."""
    return check_number(key, dt, *TIME_STEP)


OBSTACLE_FIELDS = ("a", "b", "x", "y", "vx", "vy")


def check_obstacle(key: str, fields: dict) -> dict:
    """An obstacle's numbers (:data:`OBSTACLE_FIELDS`; ``vx``, ``vy`` default 0): semi-axes in
    (0, :data:`MAGNITUDE`], centre and speed at most :data:`MAGNITUDE`; returned as floats."""
    out = {}
    for name in OBSTACLE_FIELDS:
        if name not in fields and name in ("vx", "vy"):
            out[name] = 0.0
            continue
        if name not in fields:
            raise ConfigError(f"{key}.{name}: required")
        value = fields[name]
        if name in ("a", "b"):
            if isinstance(value, int | float) and not isinstance(value, bool) and value <= 0:
                raise ConfigError(f"{key}.{name}: semi-axis must be > 0, got {value}")
            out[name] = check_size(f"{key}.{name}", value)
        else:
            out[name] = check_number(f"{key}.{name}", value)
    return out


def check_loop(
    steps: Any,
    dt: Any,
    guess: Any = "shifted",
    fallback: Any = "previous_plan",
    guess_speed: Any = 2.0,
    first_guess: Any = "hold",
    hold_mode: Any = "state",
    jitter: Any = 0.0,
    jitter_seed: Any = 0,
) -> None:
    """The arguments of a closed loop (:func:`mgmpc.run_closed_loop`), named by their config
    keys (``closed_loop.steps``, ``guess.strategy``, ...)."""
    check_integer("closed_loop.steps", steps, 1, MAX_LOOP_STEPS)
    check_time_step("closed_loop.dt", dt)
    check_choice("closed_loop.fallback", fallback, FALLBACKS)
    check_choice("guess.strategy", guess, GUESS_STRATEGIES)
    check_choice("guess.first", first_guess, FIRST_GUESSES)
    check_choice("guess.hold", hold_mode, HOLD_MODES)
    check_size("guess.speed", guess_speed)
    check_number("guess.jitter", jitter, 0.0, MAX_JITTER)
    check_integer("guess.jitter_seed", jitter_seed)


PERTURBATION_RANGES = (
    "obstacle_dx",
    "obstacle_dy",
    "radius_rel",
    "start_dx",
    "start_dy",
    "obstacle_dvx",
)


def validate_perturbation(p: Any) -> None:
    """Check ``scenario.perturbation``, enabled or not (a later ``enabled=true`` must not be
    the first to find a bad range)."""
    check_flag("scenario.perturbation.enabled", p.enabled)
    for key in PERTURBATION_RANGES:
        check_number(f"scenario.perturbation.{key}", p[key], 0.0)
    if p.radius_rel >= 1:
        raise ConfigError(f"scenario.perturbation.radius_rel: must be < 1, got {p.radius_rel}")
    check_integer("scenario.perturbation.seed", p.seed)
    check_integer("scenario.perturbation.index", p.index)


def check_settings(cfg: Any) -> None:
    """The checks of ``cfg`` beyond the schema that need no built object: the backend's name, the
    initial guess, the ground truth's backend, the closed loop and the flags.

    Raises
    ------
    ConfigError
        One line naming the offending key and what was expected.
    """
    if cfg.solver.name not in SOLVER_NAMES:
        raise ConfigError(
            f"solver.name: unknown solver '{cfg.solver.name}', expected one of "
            f"{sorted(SOLVER_NAMES)}"
        )
    g, cl = cfg.guess, cfg.closed_loop
    check_loop(cl.steps, cl.dt, g.strategy, cl.fallback, g.speed, g.first, g.hold, g.jitter,
               g.jitter_seed)  # fmt: skip
    check_number("closed_loop.certificate_tol", cl.certificate_tol, 0.0)
    check_flag("analysis.global_reference", cfg.analysis.global_reference)
    check_flag("logging.rerun", cfg.logging.rerun)
    for key in ("scale_weights", "boundary_stage_cost", "scenario_parameters"):
        check_flag(f"controller.{key}", cfg.controller[key])
    if cfg.analysis.global_reference and cfg.analysis.solver.name != "global":
        raise ConfigError(
            f"analysis.solver.name: the ground truth needs the 'global' backend, got "
            f"'{cfg.analysis.solver.name}'"
        )

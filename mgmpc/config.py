"""Structured-config schemas and the semantic checks run before any solve.

The dataclasses are registered in Hydra's ConfigStore as the schema of ``conf/config.yaml``, so
OmegaConf already rejects unknown keys and wrong types while composing. :func:`validate` adds the
checks a type cannot express (positive steps, bound order, shapes, obstacles, ...). Every failure
is a :class:`ConfigError` whose message is one line naming the offending key.
"""

from __future__ import annotations

import hashlib
import json
import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

MODEL_KINDS = ("double_integrator", "single_integrator")
GUESS_STRATEGIES = ("hold", "previous", "shifted", "multistart")
FIRST_GUESSES = ("hold", "multistart")
HOLD_MODES = ("state", "rest")
TERMINAL_SETS = ("none", "ci")
FALLBACKS = ("previous_plan", "solver_output")
TRANSCRIPTIONS = ("multiple_shooting", "single_shooting")  # mgmpc.ocp.single_shooting


class ConfigError(ValueError):
    """A configuration value is invalid; the message is one line naming the key."""


@dataclass
class ModelConf:
    """One prediction model: dynamics, bounds, base weights and control-invariant set."""

    kind: str = MISSING
    mass: float = 1.0
    state_names: list[str] = MISSING
    input_names: list[str] = MISSING
    position: list[int] = MISSING  # indices of (p_x, p_y) in the state
    state_lower: list[float] = MISSING
    state_upper: list[float] = MISSING
    input_lower: list[float] = MISSING
    input_upper: list[float] = MISSING
    Q: list[float] = MISSING  # diagonal of the base state weight
    R: list[float] = MISSING  # diagonal of the base input weight
    ci_lower: list[float] = MISSING  # control-invariant set, as state bounds
    ci_upper: list[float] = MISSING
    # The CI set also fixes the last input of the segment to zero ("standstill" reading of Z_CI).
    ci_input_zero: bool = False


@dataclass
class ProjectionConf:
    """(z, v) = matrix @ (x, u) from model ``source`` to model ``target``."""

    source: str = MISSING
    target: str = MISSING
    matrix: list[Any] = MISSING  # rows; checked numerically in validate() (ints allowed)


@dataclass
class ObstacleConf:
    """Ellipse ((p_x - x)/a)^2 + ((p_y - y)/b)^2 >= 1 kept out of every predicted position."""

    a: float = MISSING
    b: float = MISSING
    x: float = MISSING
    y: float = MISSING
    name: str = ""


@dataclass
class PerturbationConf:
    """Seeded random variant of the scenario (Monte-Carlo studies); off by default.

    Draw ``index`` of stream ``seed`` shifts every obstacle centre uniformly by at most
    ``obstacle_dx``/``obstacle_dy`` (m), scales its semi-axes by one factor uniform in
    [1 - ``radius_rel``, 1 + ``radius_rel``], and shifts the start position by at most
    ``start_dx``/``start_dy`` (m). See :mod:`mgmpc.perturb`.
    """

    enabled: bool = False
    seed: int = 2021
    index: int = 0
    obstacle_dx: float = 1.0
    obstacle_dy: float = 0.5  # the circle's y* = -0.1 then lies in [-0.6, 0.4]
    radius_rel: float = 0.2
    start_dx: float = 1.0
    start_dy: float = 2.0


@dataclass
class ScenarioConf:
    name: str = MISSING
    plant_model: str = "detailed"
    x0: list[float] = MISSING
    x_ref: list[float] = MISSING
    models: dict[str, ModelConf] = field(default_factory=dict)
    projections: list[ProjectionConf] = field(default_factory=list)
    obstacles: list[ObstacleConf] = field(default_factory=list)
    side_obstacle: int = 0  # which obstacle decides "above"/"below" in the report
    reach_tol: float = 0.5  # m; final distance to the target that counts as reached
    perturbation: PerturbationConf = field(default_factory=PerturbationConf)


@dataclass
class SegmentConf:
    """One horizon segment; ``Q``/``R`` override the dt-scaled base weights when given."""

    model: str = MISSING
    dt: float = MISSING
    steps: int = MISSING
    terminal_set: str = "none"
    terminal_cost: bool = True
    Q: list[float] | None = None
    R: list[float] | None = None


@dataclass
class ControllerConf:
    name: str = MISSING
    label: str = ""
    segments: list[SegmentConf] = MISSING
    scale_weights: bool = True  # Q_j = Q dt_j/dt_1 (paper eq. qadapt)
    # Count l_{j+1}(Proj(x_ks, u_ks)) at a segment boundary besides V_j(x_ks) (printed objective).
    boundary_stage_cost: bool = True
    # The NLP the solver sees: states and inputs as variables (multiple_shooting), or the inputs
    # only with the states simulated from them (single_shooting, the paper's decision vector)
    transcription: str = "multiple_shooting"
    # Free numbers for interpolations in controller files (e.g. conf/controller/h_gran.yaml
    # derives its segments from k_s, n_long, dt2 so a sweep varies one horizon for all rows).
    params: dict[str, Any] = field(default_factory=dict)


@dataclass
class SolverConf:
    name: str = MISSING
    options: dict[str, Any] = field(default_factory=dict)


@dataclass
class GuessConf:
    strategy: str = "shifted"
    speed: float = 2.0  # m/s, nominal speed of the multistart homotopy guesses
    first: str = "hold"  # guesses without a previous solution (first step): hold or multistart
    # what `hold` holds: the current state at every node (velocity included), or the current
    # position at rest (zero velocities after the first node)
    hold: str = "state"
    # Relative Gaussian noise on every initial guess (seeded): how much a run's failures and path
    # depend on rounding (conf/experiment/jitter.yaml); 0 for none
    jitter: float = 0.0
    jitter_seed: int = 0


@dataclass
class ClosedLoopConf:
    steps: int = 50
    dt: float = 0.2
    fallback: str = "previous_plan"
    certificate_tol: float = 1.0e-6  # Theorem 1's candidate is feasible up to this violation


@dataclass
class AnalysisConf:
    """Ground truth along the closed loop (:mod:`mgmpc.ground_truth`); off by default.

    With ``global_reference`` every OCP that the loop solved (same state) is solved again to its
    certified global optimum by ``solver`` (the ``global`` backend, conf/solver/global.yaml), and
    also constrained to pass the side obstacle above and below: steps.parquet gains the columns
    ``gt_*`` (the local solve's suboptimality, the side of each plan, the margin between sides).
    """

    global_reference: bool = False
    solver: SolverConf = field(default_factory=lambda: SolverConf(name="global"))


@dataclass
class LoggingConf:
    rerun: bool = True  # write run.rrd (mgmpc.rerun_log); the RERUN=off env var also disables
    level: str = "INFO"


@dataclass
class Config:
    controller: ControllerConf = MISSING
    scenario: ScenarioConf = MISSING
    solver: SolverConf = MISSING
    guess: GuessConf = field(default_factory=GuessConf)
    closed_loop: ClosedLoopConf = field(default_factory=ClosedLoopConf)
    analysis: AnalysisConf = field(default_factory=AnalysisConf)
    logging: LoggingConf = field(default_factory=LoggingConf)


def steps_covering(dt: float, *terms: float) -> int:
    """Steps of length ``dt`` covering ``sum(n_i * dt_i)`` for ``terms = (n_1, dt_1, ...)``.

    The ``mgmpc.steps`` resolver: e.g. ``${mgmpc.steps:0.2,${controller.params.k_s},0.2}``.

    Raises
    ------
    ConfigError
        If the covered time is not a whole number of steps of ``dt``.
    """
    covered = sum(float(n) * float(d) for n, d in zip(terms[::2], terms[1::2], strict=True))
    steps = round(covered / float(dt))
    if abs(steps * float(dt) - covered) > 1e-9 * max(1.0, covered):
        raise ConfigError(f"mgmpc.steps: {covered} s is not a whole number of {dt} s steps")
    return int(steps)


def register_resolvers() -> None:
    """The ``mgmpc.steps`` resolver (:func:`steps_covering`), and one warning filter.

    Idempotent. Called by :func:`register_configs` and at import of :mod:`mgmpc.callbacks`:
    joblib workers receive the task function of ``python -m mgmpc`` by value (it lives in
    ``__main__``), so they never run this module's callers, but they do import the callbacks.
    """
    OmegaConf.register_new_resolver("mgmpc.steps", steps_covering, replace=True)
    # conf/hydra/launcher/{joblib,submitit_*}.yaml keep the plugins' names on purpose (the
    # documented interface) and so are validated against the plugins' schemas; Hydra 1.3 warns
    # that this matching by name is deprecated. The validation is what we want: silence it.
    warnings.filterwarnings(
        "ignore", message=r"\s*'hydra/launcher/\w+' is validated against ConfigStore schema"
    )


def register_configs() -> None:
    """Register :class:`Config` as ``base_config`` (the schema of ``conf/config.yaml``).

    Also registers the resolvers (:func:`register_resolvers`).
    """
    ConfigStore.instance().store(name="base_config", node=Config)
    register_resolvers()


# --- semantic validation -------------------------------------------------------------------------


def _finite(key: str, values: Any, allow_inf: bool = False) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if np.isnan(arr).any() or (not allow_inf and np.isinf(arr).any()):
        what = "NaN" if np.isnan(arr).any() else "inf"
        raise ConfigError(f"{key}: must be finite, got {what} in {arr.ravel().tolist()}")
    return arr


def _length(key: str, values: Any, n: int) -> None:
    if len(values) != n:
        raise ConfigError(f"{key}: expected {n} entries, got {len(values)}")


def _bounds(key: str, lower: Any, upper: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    _length(f"{key}_lower", lower, n)
    _length(f"{key}_upper", upper, n)
    lo = _finite(f"{key}_lower", lower, allow_inf=True)
    hi = _finite(f"{key}_upper", upper, allow_inf=True)
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        i = int(bad[0])
        raise ConfigError(f"{key}_lower[{i}]: lower bound {lo[i]} exceeds upper bound {hi[i]}")
    return lo, hi


def _weights(key: str, diag: Any, n: int) -> None:
    _length(key, diag, n)
    arr = _finite(key, diag)
    if (arr < 0).any():
        raise ConfigError(
            f"{key}: weight must be positive semi-definite (diagonal >= 0), got {arr.tolist()}"
        )


def _validate_model(name: str, m: Any) -> None:
    key = f"scenario.models.{name}"
    if m.kind not in MODEL_KINDS:
        raise ConfigError(
            f"{key}.kind: unknown model kind '{m.kind}', expected one of {MODEL_KINDS}"
        )
    nx, nu = len(m.state_names), len(m.input_names)
    if m.kind == "double_integrator":
        if (nx, nu) != (4, 2):
            raise ConfigError(
                f"{key}: double_integrator has 4 states and 2 inputs, got {nx} and {nu}"
            )
        if not (math.isfinite(m.mass) and m.mass > 0):
            raise ConfigError(f"{key}.mass: must be finite and > 0, got {m.mass}")
    elif (nx, nu) != (2, 2):
        raise ConfigError(f"{key}: single_integrator has 2 states and 2 inputs, got {nx} and {nu}")
    _length(f"{key}.position", m.position, 2)
    if any(not 0 <= i < nx for i in m.position):
        raise ConfigError(f"{key}.position: indices must lie in [0, {nx}), got {list(m.position)}")
    s_lo, s_hi = _bounds(f"{key}.state", m.state_lower, m.state_upper, nx)
    _bounds(f"{key}.input", m.input_lower, m.input_upper, nu)
    c_lo, c_hi = _bounds(f"{key}.ci", m.ci_lower, m.ci_upper, nx)
    lo, hi = np.maximum(s_lo, c_lo), np.minimum(s_hi, c_hi)
    if (lo > hi).any():
        i = int(np.flatnonzero(lo > hi)[0])
        raise ConfigError(
            f"{key}.ci_lower[{i}]: control-invariant set [{c_lo[i]}, {c_hi[i]}] does not meet "
            f"the state bounds [{s_lo[i]}, {s_hi[i]}]"
        )
    _weights(f"{key}.Q", m.Q, nx)
    _weights(f"{key}.R", m.R, nu)


def _validate_scenario(s: Any) -> None:
    if not s.models:
        raise ConfigError("scenario.models: at least one model is required")
    for name, m in s.models.items():
        _validate_model(name, m)
    if s.plant_model not in s.models:
        raise ConfigError(
            f"scenario.plant_model: unknown model '{s.plant_model}', have {list(s.models)}"
        )
    plant = s.models[s.plant_model]
    nx = len(plant.state_names)
    for key in ("x0", "x_ref"):
        _length(f"scenario.{key}", s[key], nx)
        _finite(f"scenario.{key}", s[key])
        val = np.asarray(s[key], dtype=float)
        lo, hi = np.asarray(plant.state_lower, float), np.asarray(plant.state_upper, float)
        out = np.flatnonzero((val < lo) | (val > hi))
        if out.size:
            i = int(out[0])
            raise ConfigError(
                f"scenario.{key}[{i}]: {val[i]} lies outside the state bounds [{lo[i]}, {hi[i]}]"
            )
    for i, p in enumerate(s.projections):
        key = f"scenario.projections[{i}]"
        for end in ("source", "target"):
            if p[end] not in s.models:
                raise ConfigError(f"{key}.{end}: unknown model '{p[end]}', have {list(s.models)}")
        src, tgt = s.models[p.source], s.models[p.target]
        rows = len(tgt.state_names) + len(tgt.input_names)
        cols = len(src.state_names) + len(src.input_names)
        try:
            shape = (len(p.matrix), *{len(r) for r in p.matrix})
        except TypeError:
            raise ConfigError(f"{key}.matrix: must be a list of rows") from None
        if shape != (rows, cols):
            raise ConfigError(
                f"{key}.matrix: expected shape ({rows}, {cols}) mapping {p.source} (x, u) onto "
                f"{p.target} (z, v), got {shape}"
            )
        try:
            P = np.asarray([list(r) for r in p.matrix], dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"{key}.matrix: entries must be numbers") from None
        _finite(f"{key}.matrix", P)
        if np.linalg.matrix_rank(P) < rows:
            raise ConfigError(
                f"{key}.matrix: must be surjective (rank {rows}), got rank "
                f"{np.linalg.matrix_rank(P)}"
            )
    if not 0 <= s.side_obstacle < max(len(s.obstacles), 1):
        raise ConfigError(f"scenario.side_obstacle: index {s.side_obstacle} out of range")
    for i, o in enumerate(s.obstacles):
        key = f"scenario.obstacles[{i}]"
        _finite(key, [o.a, o.b, o.x, o.y])
        for ax in ("a", "b"):
            if o[ax] <= 0:
                raise ConfigError(f"{key}.{ax}: semi-axis must be > 0, got {o[ax]}")
        for state_key in ("x0", "x_ref"):
            pos = np.asarray(s[state_key], float)[list(plant.position)]
            if ((pos[0] - o.x) / o.a) ** 2 + ((pos[1] - o.y) / o.b) ** 2 < 1:
                raise ConfigError(
                    f"scenario.{state_key}: position {[float(v) for v in pos]} lies inside {key}"
                )
    if not (math.isfinite(s.reach_tol) and s.reach_tol > 0):
        raise ConfigError(f"scenario.reach_tol: must be finite and > 0, got {s.reach_tol}")


def _validate_controller(c: Any, s: Any) -> None:
    if not c.segments:
        raise ConfigError("controller.segments: at least one segment is required")
    for j, seg in enumerate(c.segments):
        key = f"controller.segments[{j}]"
        if seg.model not in s.models:
            raise ConfigError(f"{key}.model: unknown model '{seg.model}', have {list(s.models)}")
        if not (math.isfinite(seg.dt) and seg.dt > 0):
            raise ConfigError(f"{key}.dt: must be finite and > 0, got {seg.dt}")
        if seg.steps < 1:
            raise ConfigError(f"{key}.steps: must be >= 1, got {seg.steps}")
        if seg.terminal_set not in TERMINAL_SETS:
            raise ConfigError(
                f"{key}.terminal_set: unknown '{seg.terminal_set}', expected one of {TERMINAL_SETS}"
            )
        m = s.models[seg.model]
        if seg.Q is not None:
            _weights(f"{key}.Q", seg.Q, len(m.state_names))
        if seg.R is not None:
            _weights(f"{key}.R", seg.R, len(m.input_names))
        if j > 0:
            prev = c.segments[j - 1].model
            if prev != seg.model and not any(
                p.source == prev and p.target == seg.model for p in s.projections
            ):
                raise ConfigError(
                    f"{key}.model: no projection from '{prev}' to '{seg.model}' "
                    "in scenario.projections"
                )
    if c.transcription not in TRANSCRIPTIONS:
        raise ConfigError(
            f"controller.transcription: unknown '{c.transcription}', expected one of "
            f"{TRANSCRIPTIONS}"
        )
    if c.segments[0].model != s.plant_model:
        raise ConfigError(
            f"controller.segments[0].model: the first segment must use the plant model "
            f"'{s.plant_model}', got '{c.segments[0].model}'"
        )


def validate(cfg: DictConfig) -> None:
    """Check every value that a type alone cannot; raise :class:`ConfigError` on the first bad one.

    Parameters
    ----------
    cfg : DictConfig
        The composed configuration (schema :class:`Config`).

    Raises
    ------
    ConfigError
        One line naming the offending key and what was expected.
    """
    from mgmpc.solvers import SOLVERS, check_transcription  # the registry lives with the backends

    _validate_scenario(cfg.scenario)
    _validate_controller(cfg.controller, cfg.scenario)
    if cfg.solver.name not in SOLVERS:
        raise ConfigError(
            f"solver.name: unknown solver '{cfg.solver.name}', expected one of {sorted(SOLVERS)}"
        )
    check_transcription(cfg.solver.name, cfg.solver.options, cfg.controller.transcription)
    if cfg.guess.strategy not in GUESS_STRATEGIES:
        raise ConfigError(
            f"guess.strategy: unknown '{cfg.guess.strategy}', expected one of {GUESS_STRATEGIES}"
        )
    if cfg.guess.first not in FIRST_GUESSES:
        raise ConfigError(
            f"guess.first: unknown '{cfg.guess.first}', expected one of {FIRST_GUESSES}"
        )
    if cfg.guess.hold not in HOLD_MODES:
        raise ConfigError(f"guess.hold: unknown '{cfg.guess.hold}', expected one of {HOLD_MODES}")
    if not (math.isfinite(cfg.guess.jitter) and cfg.guess.jitter >= 0):
        raise ConfigError(f"guess.jitter: must be finite and >= 0, got {cfg.guess.jitter}")
    if cfg.analysis.global_reference and cfg.analysis.solver.name != "global":
        raise ConfigError(
            f"analysis.solver.name: the ground truth needs the 'global' backend, got "
            f"'{cfg.analysis.solver.name}'"
        )
    cl = cfg.closed_loop
    if cl.steps < 1:
        raise ConfigError(f"closed_loop.steps: must be >= 1, got {cl.steps}")
    if not (math.isfinite(cl.dt) and cl.dt > 0):
        raise ConfigError(f"closed_loop.dt: must be finite and > 0, got {cl.dt}")
    if not (math.isfinite(cl.certificate_tol) and cl.certificate_tol >= 0):
        raise ConfigError(
            f"closed_loop.certificate_tol: must be finite and >= 0, got {cl.certificate_tol}"
        )
    if cl.fallback not in FALLBACKS:
        raise ConfigError(
            f"closed_loop.fallback: unknown '{cl.fallback}', expected one of {FALLBACKS}"
        )


def config_hash(cfg: DictConfig) -> str:
    """SHA-256 (first 12 hex digits) of everything in ``cfg`` that can change a result."""
    data = OmegaConf.to_container(cfg, resolve=True)
    data.pop("logging", None)
    data.pop("hydra", None)
    # Defaults that cannot change a result stay out, so hashes of older records still match.
    if not data.get("scenario", {}).get("perturbation", {}).get("enabled", False):
        data.get("scenario", {}).pop("perturbation", None)
    if not data.get("controller", {}).get("params"):
        data.get("controller", {}).pop("params", None)
    if data.get("controller", {}).get("transcription") == "multiple_shooting":
        data["controller"].pop("transcription")
    if not data.get("analysis", {}).get("global_reference", False):
        data.pop("analysis", None)
    blob = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:12]

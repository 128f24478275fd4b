"""Structured-config schemas and the semantic checks run before any solve.

The dataclasses are registered in Hydra's ConfigStore as the schema of ``conf/config.yaml``, so
OmegaConf already rejects unknown keys and wrong types while composing. :func:`validate` adds the
checks a type cannot express (positive steps, bound order, shapes, obstacles, ...), written once in
:mod:`mgmpc.checks`. Every failure is a :class:`ConfigError` whose message is one line naming the
offending key. The flags are typed ``Any`` in the schema and checked to be true or false there:
OmegaConf's bool would read ``terminal_cost=3`` as true.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import hashlib
import json
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from hydra.core.config_store import ConfigStore
from hydra.errors import HydraException
from omegaconf import MISSING, DictConfig, ListConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

GUESS_STRATEGIES = ("hold", "previous", "shifted", "multistart")
FIRST_GUESSES = ("hold", "multistart")
HOLD_MODES = ("state", "rest")
TERMINAL_SETS = ("none", "ci")
FALLBACKS = ("previous_plan", "solver_output")
TRANSCRIPTIONS = ("multiple_shooting", "single_shooting")  # mgmpc.mpc.ocp.single_shooting
# The later segment's first input at a boundary: the projection's (v_ks from P(x_ks, u_ks)), or a
# decision variable of its own within the later model's input bounds (mgmpc.mpc.ocp.build_ocp)
BOUNDARY_INPUTS = ("projected", "free")
# The backends of solver.name (mgmpc.solvers.SOLVERS builds them; a test holds the two equal)
SOLVER_NAMES = (
    "ipopt",
    "fatrop",
    "sqp",
    "codegen",
    "fatrop_c",
    "sqp_hpipm",
    "global",
    "fmincon_like",
    "slsqp",
)
# The Hydra callbacks of conf/config.yaml (classes of mgmpc.callbacks; a test holds them equal)
CALLBACK_NAMES = ("DirectoryLock", "SweepCheck", "SweepProgress", "Aggregate")
# Theorem 1's candidates beside the proof's (mgmpc.closed_loop.certificate.ALTERNATIVES; a test
# holds the two equal): the reports read their counts (summary.json certificate_held_<name>)
CANDIDATE_ALTERNATIVES = ("brake_at_boundary", "hold_one_step", "hold_all")
# The scenario of the paper's simulation study: the only one a report compares with the paper
PAPER_SCENARIO = "paper"
# mgmpc's model and projection classes, which configs name by their public names
# (``_target_: mgmpc.DoubleIntegrator``; a test holds these equal to the API's classes)
MODEL_CLASSES = (
    "Model",
    "LinearModel",
    "DoubleIntegrator",
    "SingleIntegrator",
    "NonlinearModel",
    "KinematicBicycle",
)
PROJECTION_CLASSES = ("Projection", "LinearProjection", "VehicleToPoint")

# Upper bounds on sizes far beyond any use (the paper: 50 closed-loop steps, 10 + 3 horizon
# steps; the scaling benchmark: 160): a typo such as steps=5000000 would otherwise build an
# OCP for hours or run for days before anything is written.
MAX_LOOP_STEPS = 10_000
MAX_SEGMENT_STEPS = 1_000
MAX_HORIZON_STEPS = 1_500


# The checkout mgmpc runs from: conf/, reports/ and runs/ lie beside the package
REPO = Path(__file__).resolve().parent.parent
CONF = REPO / "conf"
PAPER_TABLE = CONF / "paper" / "table1.yaml"  # the paper's values: reference columns only
CLAIMS = CONF / "paper" / "claims.yaml"  # the paper's claims and how each is decided


class ConfigError(ValueError):
    """A configuration value is invalid; the message is one line naming the key."""


def hydra_error_line(exc: BaseException) -> str:
    """Hydra's/OmegaConf's multi-line error text as one line: message, key, available options."""
    parts = [str(exc)]
    if exc.__cause__ is not None and str(exc.__cause__) not in parts[0]:
        parts.append(str(exc.__cause__))
    kept_lines, options = [], []
    for line in "\n".join(parts).splitlines():
        text = line.strip()
        if not text or text.startswith(("reference_type=", "object_type=", "provider=")):
            continue
        if text.startswith("Config search path"):
            continue
        if line.startswith("\t") and kept_lines and kept_lines[-1].startswith("Available options"):
            options.append(text)
            continue
        if options:
            kept_lines[-1] += " " + ", ".join(options)
            options = []
        kept_lines.append(re.sub(r"^full_key: (.*)$", r"(key: \1)", text))
    if options:
        kept_lines[-1] += " " + ", ".join(options)
    return " ".join(kept_lines)


def composition_error_line(exc: BaseException) -> str | None:
    """The one line of an error that Hydra or OmegaConf raised composing or reading a config
    (their own exceptions, and the ``ValueError``/``TypeError`` that Hydra's own code raises for
    some overrides, e.g. ``=3``); ``None`` for anything else."""
    if isinstance(exc, HydraException | OmegaConfBaseException):
        return hydra_error_line(exc)
    if isinstance(exc, ValueError | TypeError) and exc.__traceback__ is not None:
        tb = exc.__traceback__
        while tb.tb_next is not None:
            tb = tb.tb_next
        module = tb.tb_frame.f_globals.get("__name__", "")
        if module.split(".")[0] in ("hydra", "omegaconf"):
            return str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return None


@dataclass
class ObstacleConf:
    """Ellipse ((p_x - x(t))/a)^2 + ((p_y - y(t))/b)^2 >= 1 kept out of every predicted
    position, its centre moving at constant velocity: x(t) = x + vx t, y(t) = y + vy t."""

    a: float = MISSING
    b: float = MISSING
    x: float = MISSING
    y: float = MISSING
    name: str = ""
    vx: float = 0.0
    vy: float = 0.0


@dataclass
class PerturbationConf:
    """Seeded random variant of the scenario (Monte-Carlo studies); off by default.

    Draw ``index`` of stream ``seed`` shifts every obstacle centre uniformly by at most
    ``obstacle_dx``/``obstacle_dy`` (m), scales its semi-axes by one factor uniform in
    [1 - ``radius_rel``, 1 + ``radius_rel``], and shifts the start position by at most
    ``start_dx``/``start_dy`` (m), and shifts every obstacle's velocity v_x by at most
    ``obstacle_dvx`` (m/s). See :mod:`mgmpc.problem.perturb`.
    """

    enabled: Any = False  # bool (mgmpc.checks.check_flag: OmegaConf reads 3 as true)
    seed: int = 2021
    index: int = 0
    obstacle_dx: float = 1.0
    obstacle_dy: float = 0.5  # the circle's y* = -0.1 then lies in [-0.6, 0.4]
    radius_rel: float = 0.2
    start_dx: float = 1.0
    start_dy: float = 2.0
    obstacle_dvx: float = 0.0  # m/s, shift of every obstacle's velocity (moving obstacles)


@dataclass
class ScenarioConf:
    """The task (mgmpc.problem.scenario.build_scenario checks it).

    ``models``: name -> a ``_target_`` subclass of mgmpc.Model and its arguments;
    ``projections``: ``{source, target, matrix}`` or ``{source, target, _target_, ...}`` (a
    subclass of mgmpc.Projection); ``plant_model``: the model that is
    simulated, with ``plant_overrides`` of its arguments (plant-model mismatch in one line, e.g.
    ``+scenario.plant_overrides.mass=0.6``); ``goal``: the state indices compared with ``x_ref``
    for ``reached`` (default: the position).
    """

    name: str = MISSING
    plant_model: str = "detailed"
    plant_overrides: dict[str, Any] = field(default_factory=dict)
    x0: list[float] = MISSING
    x_ref: list[float] = MISSING
    u_ref: list[float] | None = None  # plant input reference (default zero)
    goal: list[int] | None = None
    lanes: list[float] = field(default_factory=list)  # lane centres (p_y) of a road, if any
    models: dict[str, Any] = field(default_factory=dict)
    projections: list[Any] = field(default_factory=list)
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
    terminal_cost: Any = True  # bool (mgmpc.checks.check_flag)
    Q: list[float] | None = None
    R: list[float] | None = None


@dataclass
class ControllerConf:
    name: str = MISSING
    label: str = ""
    segments: list[SegmentConf] = MISSING
    scale_weights: Any = True  # bool: Q_j = Q dt_j/dt_1 (paper eq. qadapt)
    # Count l_{j+1}(Proj(x_ks, u_ks)) at a segment boundary besides V_j(x_ks) (printed objective).
    boundary_stage_cost: Any = True  # bool
    # Obstacles and reference as parameters of the OCP instead of constants: one built (and
    # compiled) solver serves every scenario of a sweep with the same shape (mgmpc.mpc.ocp); the
    # derivatives are then evaluated in another order, which moves rounding-sensitive solves.
    scenario_parameters: Any = False  # bool
    # The NLP the solver sees: states and inputs as variables (multiple_shooting), or the inputs
    # only with the states simulated from them (single_shooting, the paper's decision vector)
    transcription: str = "multiple_shooting"
    # v_ks, the later segment's first input at a segment boundary: "projected" takes it from
    # (z_ks, v_ks) = P(x_ks, u_ks) (eq. sim_projection: the velocities of x_ks), "free" makes it a
    # decision variable of its own within the later model's input bounds V (the paper's decision
    # vector lists v_ks; conf/reading/vks_free.yaml); z_ks stays P's
    boundary_input: str = "projected"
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
    """Ground truth along the closed loop (:mod:`mgmpc.closed_loop.ground_truth`); off by default.

    With ``global_reference`` every OCP that the loop solved (same state) is solved again to its
    certified global optimum by ``solver`` (the ``global`` backend, conf/solver/global.yaml), and
    also constrained to pass the side obstacle above and below: steps.parquet gains the columns
    ``gt_*`` (the local solve's suboptimality, the side of each plan, the margin between sides).
    """

    global_reference: Any = False  # bool
    # Whether the OCP at the state after every successful solve is feasible at all, decided by
    # the global backend on a feasibility problem (mgmpc.closed_loop.feasibility); needs gurobipy
    exact_feasibility: Any = False  # bool
    solver: SolverConf = field(default_factory=lambda: SolverConf(name="global"))


@dataclass
class LoggingConf:
    # bool: write run.rrd (mgmpc.closed_loop.rerun_log); the RERUN=off env var also disables
    rerun: Any = True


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
    """The ``mgmpc.steps`` and ``mgmpc.run_name`` resolvers, and one warning filter.

    Idempotent. Called by :func:`register_configs` and at import of :mod:`mgmpc.callbacks`:
    joblib workers receive the task function of ``python -m mgmpc`` by value (it lives in
    ``__main__``), so they never run this module's callers, but they do import the callbacks.
    """
    OmegaConf.register_new_resolver("mgmpc.steps", steps_covering, replace=True)
    OmegaConf.register_new_resolver("mgmpc.run_name", run_name, replace=True)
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


def check_resolvable(cfg: DictConfig) -> None:
    """Every value of ``cfg`` given and every interpolation resolvable, or one line naming the
    key: OmegaConf raises these only when the value is read, deep inside building a run
    (``scenario.obstacles=[{a:1}]``, an unset ``${oc.env:...}``)."""
    missing = sorted(OmegaConf.missing_keys(cfg))
    if missing:
        raise ConfigError(f"{missing[0]}: required, but no value was given")
    try:
        OmegaConf.to_container(cfg, resolve=True)
    except OmegaConfBaseException as exc:
        raise ConfigError(hydra_error_line(exc)) from None


def check_keys(node: Any, key: str = "") -> None:
    """Refuse keys the schema does not know, also those added with ``+key=value``.

    OmegaConf refuses an unknown key while composing, but Hydra adds a ``+`` key with the
    struct flag lifted, so ``+closed_loop.stepz=3`` would otherwise be ignored silently.
    """
    if isinstance(node, DictConfig):
        schema = OmegaConf.get_type(node)
        if dataclasses.is_dataclass(schema):
            known = [f.name for f in dataclasses.fields(schema)]
            for k in node.keys():
                if k not in known:
                    raise ConfigError(unknown_key_line(f"{key}.{k}" if key else str(k), known))
        for k in node.keys():
            child = node._get_node(k)
            if isinstance(child, DictConfig | ListConfig):
                check_keys(child, f"{key}.{k}" if key else str(k))
    elif isinstance(node, ListConfig):
        for i in range(len(node)):
            child = node._get_node(i)
            if isinstance(child, DictConfig | ListConfig):
                check_keys(child, f"{key}[{i}]")


def unknown_key_line(key: str, known: list[str]) -> str:
    """``<key>: unknown key; did you mean <the closest known keys>? <node> has <known>``."""
    where, _, name = key.rpartition(".")
    close = difflib.get_close_matches(name, known, n=3, cutoff=0.6)
    full = [f"{where}.{k}" if where else k for k in close]
    closest = f"did you mean {' or '.join(full)}? " if close else ""
    has = ", ".join(known) or "no keys"
    return f"{key}: unknown key; {closest}{where or 'the config'} has {has}"


def config_hash(cfg: DictConfig | dict) -> str:
    """SHA-256 (first 12 hex digits) of everything in ``cfg`` that can change a result.

    ``cfg`` is the composed config or the plain data it resolves to (left unchanged).
    """
    data = (
        copy.deepcopy(cfg) if isinstance(cfg, dict) else OmegaConf.to_container(cfg, resolve=True)
    )
    data.pop("logging", None)
    data.pop("hydra", None)
    # Defaults that cannot change a result stay out, so hashes of older records still match.
    if not data.get("scenario", {}).get("perturbation", {}).get("enabled", False):
        data.get("scenario", {}).pop("perturbation", None)
    if not data.get("controller", {}).get("params"):
        data.get("controller", {}).pop("params", None)
    for key, default in (("transcription", "multiple_shooting"), ("boundary_input", "projected")):
        if data.get("controller", {}).get(key) == default:
            data["controller"].pop(key)
    analysis = data.get("analysis", {})
    if not analysis.get("exact_feasibility", False):
        analysis.pop("exact_feasibility", None)
    if not analysis.get("global_reference", False) and "exact_feasibility" not in analysis:
        data.pop("analysis", None)
    blob = json.dumps(_hashed_targets(data), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def _hashed_targets(node: Any) -> Any:
    """``node`` with every ``_target_`` of an mgmpc model or projection class spelt as the first
    records spelt it (``mgmpc.models.X``, ``mgmpc.projection.X``), whatever path or public name
    the config gives: a record's identity is the class, not the module it lives in."""
    if isinstance(node, list):
        return [_hashed_targets(v) for v in node]
    if not isinstance(node, dict):
        return node
    out = {k: _hashed_targets(v) for k, v in node.items()}
    target = out.get("_target_")
    if isinstance(target, str) and target.startswith("mgmpc."):
        name = target.rsplit(".", 1)[-1]
        if name in MODEL_CLASSES:
            out["_target_"] = f"mgmpc.models.{name}"
        elif name in PROJECTION_CLASSES:
            out["_target_"] = f"mgmpc.projection.{name}"
    return out


# Scenario keys that no OCP depends on: the start (the measured state is a parameter), the draw
# (already applied to the obstacles and the start), and what only the records use.
NOT_IN_OCP = ("x0", "perturbation", "name", "side_obstacle", "reach_tol", "goal", "lanes")
# ... and, with controller.scenario_parameters, the values that are parameters too
SCENARIO_PARAMETERS = ("obstacles", "x_ref", "u_ref")


def ocp_key(cfg: DictConfig | dict) -> str:
    """SHA-256 (first 16 hex digits) of everything the OCP of ``cfg`` is built from.

    The controller (horizon, weights, CI placement, transcription), the backend and its options,
    and the scenario without :data:`NOT_IN_OCP`; with ``controller.scenario_parameters`` the
    obstacles' values, the reference and the input reference are parameters of the OCP, and only
    the number of obstacles stays in the key. Runs with equal keys solve the same OCP.
    ``cfg`` may be given as the plain data it resolves to.
    """
    data = cfg if isinstance(cfg, dict) else OmegaConf.to_container(cfg, resolve=True)
    scenario = {k: v for k, v in data["scenario"].items() if k not in NOT_IN_OCP}
    if data["controller"].get("scenario_parameters"):
        scenario["obstacles"] = len(scenario["obstacles"])
        for k in SCENARIO_PARAMETERS[1:]:
            scenario.pop(k, None)
    key = {"controller": data["controller"], "solver": data["solver"], "scenario": scenario}
    blob = json.dumps(key, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


# What a config may name for Hydra to instantiate (``_target_``): mgmpc's callbacks
# (CALLBACK_NAMES) and the sweeper and launchers mgmpc ships configs for.
PLUGIN_TARGETS = (
    "hydra._internal.core_plugins.basic_sweeper.BasicSweeper",
    "hydra._internal.core_plugins.basic_launcher.BasicLauncher",
    "hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher",
    "hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher",
    "hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher",
    "hydra_plugins.mgmpc_slurm.slurm_launcher.SlurmLauncher",
    "hydra_plugins.mgmpc_batch.batch_sweeper.BatchSweeper",
    "hydra_plugins.mgmpc_optuna.optuna_sweeper.OptunaSweeper",
)
# The config entries that name a class mgmpc.problem.scenario instantiates itself, restricted to
# subclasses of mgmpc.Model and mgmpc.Projection (a user's own model is one of those): their
# ``_target_`` is the class, their other keys its arguments (see check_class_entry)
CLASS_ENTRY = re.compile(r"scenario\.(models\.[^.\[\]]+|projections\[\d+\]|plant_overrides)")
# Keys of Hydra's instantiate that would change what an entry builds (a partial, positional
# arguments) or how: never in a class entry
INSTANTIATION_KEYS = ("_args_", "_partial_", "_recursive_", "_convert_")


def check_class_entry(key: str, entry: Any) -> None:
    """The config entry ``key`` of a model or projection: ``_target_`` names its class (checked
    where it is instantiated), every other key is an argument, and no argument instantiates
    anything (a ``_target_`` nested in one once wrote a file before the run failed).

    Raises
    ------
    ConfigError
        Naming the nested ``_target_`` or the instantiation key.
    """
    stack = [(key, entry, True)]
    while stack:
        where, node, top = stack.pop()
        if isinstance(node, dict):
            for k, v in node.items():
                sub = f"{where}.{k}"
                if k == "_target_" and not top:
                    raise ConfigError(
                        f"{sub}: '{v}' is not instantiated: a _target_ names the class of a "
                        "model or projection entry (scenario.models.<name>._target_, "
                        "scenario.projections[i]._target_), never one of its arguments"
                    )
                if top and k in INSTANTIATION_KEYS:
                    raise ConfigError(
                        f"{sub}: not accepted in a model or projection entry (its keys are "
                        "_target_ and the class's arguments)"
                    )
                stack.append((sub, v, False))
        elif isinstance(node, list):
            stack.extend((f"{where}[{i}]", v, False) for i, v in enumerate(node))


# Logging handler classes of hydra/job_logging and hydra/hydra_logging
LOGGING_CLASSES = (
    "logging.StreamHandler",
    "logging.FileHandler",
    "logging.NullHandler",
    "mgmpc.jobs.progress.TqdmHandler",
)


def check_targets(cfg: DictConfig) -> None:
    """Refuse any ``_target_`` (and logging handler ``class``/``()``) outside what mgmpc ships;
    the class of a model or projection entry (:data:`CLASS_ENTRY`) is checked where it is
    instantiated, and nothing inside such an entry instantiates anything
    (:func:`check_class_entry`).

    Read without resolving interpolations: an interpolated target is refused like any other.

    Raises
    ------
    ConfigError
        Naming the key and what is allowed.
    """
    allowed = {*PLUGIN_TARGETS, *(f"mgmpc.callbacks.{name}" for name in CALLBACK_NAMES)}
    data = OmegaConf.to_container(cfg, resolve=False)

    def walk(node: Any, key: str, in_logging: bool) -> None:
        if CLASS_ENTRY.fullmatch(key):
            check_class_entry(key, node)
            return
        if isinstance(node, dict):
            for k, v in node.items():
                sub = f"{key}.{k}" if key else str(k)
                if k == "_target_" and v not in allowed:
                    raise ConfigError(
                        f"{sub}: '{v}' is not instantiated by mgmpc; allowed: "
                        f"{', '.join(sorted(allowed))}"
                    )
                if in_logging and k in ("class", "()") and v not in LOGGING_CLASSES:
                    raise ConfigError(
                        f"{sub}: '{v}' is not an allowed logging class; allowed: "
                        f"{', '.join(LOGGING_CLASSES)}"
                    )
                walk(v, sub, in_logging or sub in ("hydra.job_logging", "hydra.hydra_logging"))
        elif isinstance(node, list):
            for i, v in enumerate(node):
                walk(v, f"{key}[{i}]", in_logging)

    walk(data, "", False)


def count_jobs(params: dict, task: list) -> int | None:
    """Number of jobs of the basic sweeper's ``params`` and ``task`` overrides, or ``None``.

    Plain data in, so that a report counts a sweep's jobs from its ``multirun.yaml`` without
    resolving anything in it.
    """
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    args = [f"{k}={v}" for k, v in (params or {}).items()] + [str(t) for t in task or []]
    try:
        overrides = OverridesParser.create().parse_overrides(args)
        return len(BasicSweeper.split_arguments(overrides, None)[0])
    except Exception:  # glob() needs the config loader, another sweeper other grammar: no bar
        return None


# --- overrides the composed config cannot take --------------------------------------------------


def _dotted(full_key: str) -> str:
    """``controller.segments[1].dt`` as typed on the command line: ``controller.segments.1.dt``."""
    return re.sub(r"\[(\d+)\]", r".\1", full_key)


def _flow(node: Any) -> str:
    """A config node as one line of YAML flow style (``{model: coarse, dt: 0.4, steps: 3}``)."""
    return yaml.safe_dump(node, default_flow_style=True, sort_keys=False, width=10**6).strip()


def _segment_text(segment: Any) -> str:
    """One segment in flow style, without the values that are its defaults."""
    defaults = {f.name: f.default for f in dataclasses.fields(SegmentConf)}
    try:
        data = OmegaConf.to_container(segment, resolve=True)
    except Exception:  # an interpolation that needs the whole config: keep it as written
        data = OmegaConf.to_container(segment, resolve=False)
    return _flow({k: v for k, v in data.items() if defaults.get(k, MISSING) != v})


def override_error(exc: BaseException, multirun: bool = False) -> str | None:
    """mgmpc's one line for an override that Hydra could not apply to the composed config, or
    ``None`` for any other error.

    - a key the config does not have: the closest keys of its node (Hydra's own text suggests
      ``+key=...``, which mgmpc refuses for a key its schema does not know);
    - a segment appended key by key (``controller.segments.2.dt=0.8`` or
      ``+controller.segments.2={...}`` on a horizon of two): the one way that works, the whole
      list, written out from the current segments.

    Parameters
    ----------
    exc : BaseException
        What Hydra raised while composing (its cause is OmegaConf's error, which knows the
        node).
    multirun : bool
        Whether the command line is a sweep: then a key that only the swept configs have is
        given per job (``key=choice(value)``).
    """
    from omegaconf.errors import ConfigAttributeError, ConfigIndexError, ConfigKeyError
    from omegaconf.errors import ValidationError as OmegaValidationError

    cause = exc.__cause__
    parent = getattr(cause, "parent_node", None)
    full_key = getattr(cause, "full_key", None)
    if parent is None or not full_key:
        return None
    typed = re.search(r"override (\+?)(\S+?)=(.*)$", str(exc).splitlines()[0])
    if isinstance(parent, ListConfig) and re.fullmatch(r"controller\.segments\[\d+\]", full_key):
        if not isinstance(cause, ConfigIndexError | OmegaValidationError):
            return None
        index = int(cause.key)
        new = typed.group(3) if typed and typed.group(1) else None  # +...segments.2={...}
        if new is None:
            field_value = re.search(r"segments\.\d+\.(\w+)=(\S+)", str(exc))
            given = f"{field_value.group(1)}: {field_value.group(2)}" if field_value else ""
            new = "{" + ", ".join(p for p in ("model: <model>", "steps: <steps>", given) if p) + "}"
        segments = [_segment_text(s) for s in parent] + [new]
        return (
            f"controller.segments.{index}: the horizon has {len(parent)} segments "
            f"(0 to {len(parent) - 1}), and a segment is not added key by key: give the whole "
            f"list, 'controller.segments=[{', '.join(segments)}]'"
        )
    if not isinstance(cause, ConfigKeyError | ConfigAttributeError):
        return None
    key = _dotted(full_key)
    known = [str(k) for k in parent.keys()]
    line = unknown_key_line(key, known)
    if dataclasses.is_dataclass(OmegaConf.get_type(parent)):
        return line  # the schema's keys are all there are
    # a free mapping (solver options, a model's arguments, controller.params): new keys welcome
    if typed is None:
        plus = re.search(r"use \+(\S+?=.*?)(?:\n|$)", str(exc))
        value = plus.group(1).split("=", 1)[1] if plus else "<value>"
    else:
        value = typed.group(3)
    line = line.replace(": unknown key; ", ": not in the composed config; ", 1)
    line += f"; a new key of this mapping is added with +{key}={value}"
    if multirun:  # the sweep's first config is composed without the swept groups
        line += f", in a sweep whose swept configs have it with {key}=choice({value})"
    return line


def check_controller_scenario(choices: Any, loader: Any) -> None:
    """Refuse a controller written for another scenario's models, naming both.

    A scenario with controllers of its own keeps them in ``conf/controller/<scenario>/``
    (``scenario=vehicle``: ``controller=vehicle/proposed``); the controllers at the top of
    ``conf/controller/`` are the paper's rows. Model names alone cannot tell them apart (both
    scenarios call theirs ``detailed`` and ``coarse``), so the config groups do: a controller
    from a scenario's folder runs only with that scenario, and a scenario that has a folder runs
    only controllers from it. A scenario without a folder (your own, in ``--config-dir``) takes
    any controller.

    Parameters
    ----------
    choices : mapping
        Hydra's config-group choices of the run (``hydra.runtime.choices``).
    loader : hydra ConfigLoader
        To list the groups (``GlobalHydra.instance().config_loader()``).

    Raises
    ------
    ConfigError
        One line naming the controller, its scenario and the scenario's own controllers.
    """
    controller, scenario = choices.get("controller"), choices.get("scenario")
    if not controller or not scenario:
        return
    scenarios = set(loader.get_group_options("scenario"))
    folders = set(loader.list_groups("controller")) & scenarios
    own = controller.rsplit("/", 1)[0] if "/" in controller else None
    if own not in folders:
        own = None  # a folder that is no scenario's: no claim
    if own == scenario or (own is None and scenario not in folders):
        return
    if scenario in folders:
        theirs = [f"{scenario}/{c}" for c in loader.get_group_options(f"controller/{scenario}")]
    else:
        theirs = loader.get_group_options("controller")
    of = f"scenario={own}" if own else f"the paper's scenario (scenario={PAPER_SCENARIO})"
    raise ConfigError(
        f"controller={controller} is a controller of {of}, not of scenario={scenario}: "
        f"scenario={scenario}'s controllers are {', '.join(theirs)}"
    )


# --- what a sweep varies: in its run directories' names and its result lines ------------------

# The keys a sweep varies (JSON list), set by the sweep's process for the jobs it launches
# (mgmpc.callbacks), which inherit it: their run directories and result lines name the values
SWEPT_ENV = "MGMPC_SWEPT_KEYS"
# Always in a run's name and result line, as ever: the controller's name and the initial guess
NAMED_ALWAYS = ("controller", "guess.strategy")


def swept_keys(params: dict, task: list) -> list[str]:
    """The keys of the sweep overrides among the sweeper's ``params`` and the command line's
    ``task`` overrides (``controller=gran,proposed``, ``range(...)``, ``choice(...)``, globs),
    in order; plain data in."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    args = [f"{k}={v}" for k, v in (params or {}).items()] + [str(t) for t in task or []]
    try:
        overrides = OverridesParser.create().parse_overrides(args)
    except Exception:  # a grammar of another sweeper: nothing named
        return []
    keys = [o.key_or_group for o in overrides if o.is_sweep_override()]
    return list(dict.fromkeys(keys))


def swept_from_env() -> list[str]:
    """The swept keys of the sweep this process runs jobs of (:data:`SWEPT_ENV`), or none."""
    try:
        keys = json.loads(os.environ.get(SWEPT_ENV, "[]"))
    except ValueError:
        return []
    return [str(k) for k in keys] if isinstance(keys, list) else []


def swept_values(overrides: list[str], swept: list[str]) -> list[str]:
    """``key=value`` of a job's ``overrides`` for each swept key but :data:`NAMED_ALWAYS`, the
    key shortened to its last part where that names it alone (``scale_weights=false``;
    ``segments.0.terminal_set=ci`` beside ``segments.1.terminal_set``)."""
    given = {}
    for item in overrides or []:
        key, _, value = str(item).lstrip("+~").partition("=")
        given[key] = value
    keys = [k for k in swept if k in given and k not in NAMED_ALWAYS]
    out = []
    for key in keys:
        parts = key.split(".")
        n = 1
        while n < len(parts) and (
            parts[-n].isdigit()
            or any(o != key and o.split(".")[-n:] == parts[-n:] for o in keys)
            or parts[-n - 1].isdigit()
        ):
            n += 1
        out.append(f"{'.'.join(parts[-n:])}={given[key]}")
    return out


def run_name(*, _root_: DictConfig) -> str:
    """The ``mgmpc.run_name`` resolver: ``<controller>_<guess>`` and the job's value of every
    other swept key (``proposed_shifted_scale_weights=false``), for ``hydra.sweep.subdir``.

    Characters a directory name cannot hold (``/``) become ``-``.
    """
    overrides = list(OmegaConf.select(_root_, "hydra.overrides.task", default=[]) or [])
    parts = [str(_root_.controller.name), str(_root_.guess.strategy)]
    parts += swept_values(overrides, swept_from_env())
    return "_".join(parts).replace("/", "-").replace(os.sep, "-")

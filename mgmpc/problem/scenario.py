"""The simulated task: models, projections, obstacles, start, reference and the plant.

A scenario config names its models by ``_target_`` (a subclass of
:class:`mgmpc.problem.models.Model`, instantiated with the entry's other keys:
:func:`instantiate_model`) and its projections by a ``matrix`` or a ``_target_`` (a subclass of
:class:`mgmpc.problem.projection.Projection`). Obstacles may move at constant velocity (``vx``,
``vy``): their centre at time t is (x + vx t, y + vy t).
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import re
from dataclasses import dataclass, field

import numpy as np
from hydra.errors import InstantiationException
from hydra.utils import instantiate as hydra_instantiate
from omegaconf import DictConfig, OmegaConf

from mgmpc.checks import OBSTACLE_FIELDS, check_integer, check_obstacle, check_size, check_vector
from mgmpc.config import PAPER_SCENARIO, ConfigError, check_class_entry
from mgmpc.problem.models import Model
from mgmpc.problem.projection import LinearProjection, Projection, check_assumption3, identity

# The name of the paper's scenario: the only one whose runs are compared with Table I.
# A message about one argument starts with its name ("Q: ...", "state_lower[1]: ...")
_FIELD = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\[\d+\])?:")


def _prefixed(key: str, exc: ConfigError) -> ConfigError:
    msg = str(exc)
    return ConfigError(f"{key}.{msg}" if _FIELD.match(msg) else f"{key}: {msg}")


@dataclass(frozen=True)
class Obstacle:
    """Ellipse with semi-axes ``a``, ``b`` centred at (``x``, ``y``) at time 0, moving with
    constant velocity (``vx``, ``vy``)."""

    a: float
    b: float
    x: float
    y: float
    name: str = ""
    vx: float = 0.0
    vy: float = 0.0

    @property
    def moving(self) -> bool:
        return self.vx != 0.0 or self.vy != 0.0

    def centre(self, t=0.0):
        """Centre at time ``t`` (NumPy or CasADi values)."""
        return self.x + self.vx * t, self.y + self.vy * t

    def at(self, t: float) -> Obstacle:
        """The obstacle frozen where it is at time ``t``."""
        x, y = self.centre(t)
        return Obstacle(self.a, self.b, float(x), float(y), self.name)

    def level(self, px, py, t=0.0):
        """((p_x - x(t))/a)^2 + ((p_y - y(t))/b)^2: < 1 inside; NumPy and CasADi values (``t``
        may be an array of the samples' times)."""
        x, y = self.centre(t)
        return ((px - x) / self.a) ** 2 + ((py - y) / self.b) ** 2

    def values(self) -> np.ndarray:
        """(x, y, a, b, vx, vy): how the obstacle enters the OCP as parameters."""
        return np.array([self.x, self.y, self.a, self.b, self.vx, self.vy], float)


@dataclass(frozen=True)
class Scenario:
    """Models, projections between them, obstacles, start, reference, and the plant.

    ``u_ref`` is the plant's input reference (zero in the paper); a later segment's state and
    input references are the projection of (x_ref, u_ref).
    """

    name: str
    models: dict[str, Model]
    plant: Model
    projections: dict[tuple[str, str], Projection]
    obstacles: tuple[Obstacle, ...]
    x0: np.ndarray
    x_ref: np.ndarray
    side_obstacle: int = 0
    reach_tol: float = 0.5
    u_ref: np.ndarray | None = None
    goal: tuple[int, ...] | None = None  # state indices compared with x_ref (default: position)
    lanes: tuple[float, ...] = ()  # lane centres (p_y) of a road
    # Scenario data that enter the OCP as parameters; see mgmpc.mpc.ocp.ScenarioParameters
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.u_ref is None:
            object.__setattr__(self, "u_ref", np.zeros(self.plant.nu))
        if self.goal is None:
            object.__setattr__(self, "goal", self.plant.position)

    @property
    def paper(self) -> bool:
        """Whether this is the paper's scenario (compared with the paper's Table I)."""
        return self.name == PAPER_SCENARIO

    def projection(self, source: str, target: str) -> Projection:
        """The projection from model ``source`` onto model ``target``; identity if equal."""
        if source == target:
            return identity(self.models[source])
        return self.projections[(source, target)]

    def obstacles_at(self, t: float) -> tuple[Obstacle, ...]:
        """Every obstacle where it is at time ``t``."""
        return tuple(o.at(t) for o in self.obstacles)

    @classmethod
    def create(
        cls,
        models: dict[str, Model],
        plant: str | Model,
        x0,
        x_ref,
        projections: dict[tuple[str, str], Projection] | None = None,
        obstacles=(),
        name: str = "custom",
        side_obstacle: int = 0,
        reach_tol: float = 0.5,
        u_ref=None,
        goal=None,
        lanes=(),
    ) -> Scenario:
        """A scenario from objects, checked as a config's is (:func:`build_scenario` builds
        every config's scenario through it): models by name, the plant (the name of one, or a
        model of its own: a plant-model mismatch), projections keyed by (source, target) (each
        checked against its models and Assumption 3), obstacles as :class:`Obstacle` or
        mappings of its fields; ``side_obstacle``, ``reach_tol``, ``u_ref``, ``goal``,
        ``lanes`` as in the config.

        Raises
        ------
        ConfigError
            One line naming the value by its config key (``scenario.x0``, ...): the ranges of
            :mod:`mgmpc.checks`, a start or target inside an obstacle or outside the state
            bounds, an unknown plant, a bad projection.
        """
        if not models:
            raise ConfigError("scenario.models: at least one model is required")
        for key, m in models.items():
            m.name = key
        if isinstance(plant, Model):
            plant_model = plant
        elif plant in models:
            plant_model = models[plant]
        else:
            raise ConfigError(f"scenario.plant_model: unknown model '{plant}', have {list(models)}")
        bound = {}
        for (src, tgt), p in (projections or {}).items():
            key = f"scenario.projections[{src!r}, {tgt!r}]"
            for end in (src, tgt):
                if end not in models:
                    raise ConfigError(f"{key}: unknown model '{end}', have {list(models)}")
            bound[(src, tgt)] = _bound(key, p, models[src], models[tgt])
        x0 = _state("scenario.x0", x0, plant_model)
        x_ref = _state("scenario.x_ref", x_ref, plant_model)
        if u_ref is not None:
            u_ref = check_vector("scenario.u_ref", u_ref, plant_model.nu)
        obs = tuple(
            _obstacle(f"scenario.obstacles[{i}]", o, plant_model, x0, x_ref)
            for i, o in enumerate(obstacles)
        )
        check_integer("scenario.side_obstacle", side_obstacle, 0, max(len(obs), 1) - 1)
        reach_tol = check_size("scenario.reach_tol", reach_tol)
        if goal is not None:
            goal = tuple(check_integer(f"scenario.goal[{i}]", g) for i, g in enumerate(goal))
            if not goal or any(i >= plant_model.nx for i in goal) or len(set(goal)) != len(goal):
                raise ConfigError(
                    f"scenario.goal: distinct state indices in [0, {plant_model.nx}) expected, "
                    f"got {list(goal)}"
                )
        lanes = check_vector("scenario.lanes", list(lanes or ()))
        return cls(name=str(name), models=dict(models), plant=plant_model, projections=bound,
                   obstacles=obs, x0=x0, x_ref=x_ref, side_obstacle=int(side_obstacle),
                   reach_tol=reach_tol, u_ref=u_ref, goal=goal,
                   lanes=tuple(float(v) for v in lanes))  # fmt: skip


def _bound(key: str, p: Projection, source: Model, target: Model) -> Projection:
    """``p`` bound to ``source`` and ``target`` and checked (Assumption 3), unless it is bound
    to them already (a config's projections are, as they are built)."""
    if getattr(p, "source", None) is source and getattr(p, "target", None) is target:
        return p
    try:
        p.bind(source, target)
        check_assumption3(p)
    except ConfigError as exc:
        raise _prefixed(key, exc) from None
    return p


def _state(key: str, values, plant: Model) -> np.ndarray:
    """A state of the plant (start, target) within its ranges and state bounds."""
    val = check_vector(key, values, plant.nx)
    out = np.flatnonzero((val < plant.state_lower) | (val > plant.state_upper))
    if out.size:
        i = int(out[0])
        raise ConfigError(
            f"{key}[{i}]: {val[i]} lies outside the state bounds "
            f"[{plant.state_lower[i]}, {plant.state_upper[i]}]"
        )
    return val


def _obstacle(key: str, o, plant: Model, x0: np.ndarray, x_ref: np.ndarray) -> Obstacle:
    """Obstacle ``o`` (an :class:`Obstacle` or a mapping of its fields) checked: its numbers
    in range, the start outside it, and the target too unless it moves."""
    fields = dataclasses.asdict(o) if isinstance(o, Obstacle) else dict(o)
    unknown = sorted(set(fields) - {f.name for f in dataclasses.fields(Obstacle)})
    if unknown:
        raise ConfigError(f"{key}.{unknown[0]}: unknown, an obstacle has {OBSTACLE_FIELDS}, name")
    ob = Obstacle(**check_obstacle(key, fields), name=str(fields.get("name", "")))
    for state_key, state in (("x0", x0), ("x_ref", x_ref)):
        pos = state[list(plant.position)]
        if ob.level(pos[0], pos[1]) < 1 and not (ob.moving and state_key == "x_ref"):
            raise ConfigError(
                f"scenario.{state_key}: position {[float(v) for v in pos]} lies inside {key}"
            )
    return ob


def _locate(key: str, path: str):
    """The object at dotted ``path`` (module.attribute), imported; one line if it cannot be."""
    module, _, attr = path.rpartition(".")
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError, ValueError) as exc:
        raise ConfigError(f"{key}._target_: cannot import '{path}' ({exc})") from None


def instantiate(key: str, node, base: type, name: str | None = None):
    """``node['_target_']`` instantiated by Hydra with the node's other keys, if it names a
    subclass of ``base``; every failure a one-line :class:`ConfigError` naming ``key``."""
    data = (
        OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else dict(node)
    )
    target = data.get("_target_")
    what = f"a subclass of mgmpc.{base.__name__}"  # the public name
    if target is None:
        raise ConfigError(f"{key}._target_: required ({what})")
    check_class_entry(key, data)
    cls = _locate(key, str(target))
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise ConfigError(f"{key}._target_: '{target}' is not {what}")
    if name is not None:
        data["name"] = name
    try:
        return hydra_instantiate(data, _convert_="all", _recursive_=False)
    except InstantiationException as exc:
        cause = exc.__cause__
        if isinstance(cause, ConfigError):
            raise _prefixed(key, cause) from None
        why = re.sub(r"^\w+\.__init__\(\) ", "", str(cause or exc).splitlines()[0])
        raise ConfigError(f"{key}: {cls.__name__} {why}") from None


# Models of this process by name and config entry: a run builds its scenario up to three times
# (validation before and after a Monte-Carlo draw, then the run), a sweep's runs share models,
# and instantiating one through Hydra takes ~25 ms. Models are not changed after construction.
_MODELS: dict[str, Model] = {}


def instantiate_model(name: str, node, overrides: dict | None = None) -> Model:
    """The model of config entry ``scenario.models.<name>`` (with ``overrides`` of its keys,
    ``scenario.plant_overrides``: an error then names that key); the same object for the same
    entry, once built in this process."""
    where = "scenario.plant_overrides" if overrides else f"scenario.models.{name}"
    data = OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node
    data = {**data, **(overrides or {})}
    try:
        key = json.dumps([name, data], sort_keys=True)
    except TypeError:  # not plain data (an object in the mapping): built every time
        return instantiate(where, data, Model, name=name)
    if key not in _MODELS:
        _MODELS[key] = instantiate(where, data, Model, name=name)
    return _MODELS[key]


def _projection(i: int, node, models: dict[str, Model]) -> Projection:
    key = f"scenario.projections[{i}]"
    data = (
        OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else dict(node)
    )
    ends = []
    for end in ("source", "target"):
        if data.get(end) not in models:
            raise ConfigError(f"{key}.{end}: unknown model '{data.get(end)}', have {list(models)}")
        ends.append(models[data.pop(end)])
    if "matrix" in data and "_target_" not in data:
        if set(data) != {"matrix"}:
            raise ConfigError(f"{key}: a matrix projection takes source, target, matrix only")
        try:
            p = LinearProjection(data["matrix"])
        except ConfigError as exc:
            raise _prefixed(key, exc) from None
    else:
        if data.get("matrix") is None:
            data.pop("matrix", None)
        p = instantiate(key, data, Projection)
    return _bound(key, p, *ends)


def build_scenario(cfg) -> Scenario:
    """Build and check the :class:`Scenario` of a ``scenario`` config node: its models and
    projections instantiated, then everything checked by :meth:`Scenario.create`.

    Raises
    ------
    ConfigError
        One line naming the offending key (models, projections, start, reference, obstacles).
    """
    if not cfg.models:
        raise ConfigError("scenario.models: at least one model is required")
    models = {name: instantiate_model(name, node) for name, node in cfg.models.items()}
    plant = cfg.plant_model
    overrides = OmegaConf.to_container(cfg.plant_overrides) if cfg.get("plant_overrides") else {}
    if overrides and plant in models:
        plant = instantiate_model(plant, cfg.models[plant], overrides)
    projections = {}
    for i, node in enumerate(cfg.projections):
        p = _projection(i, node, models)
        projections[(p.source.name, p.target.name)] = p
    return Scenario.create(
        models,
        plant,
        cfg.x0,
        cfg.x_ref,
        projections,
        [OmegaConf.to_container(o) if isinstance(o, DictConfig) else o for o in cfg.obstacles],
        name=str(cfg.name),
        side_obstacle=cfg.side_obstacle,
        reach_tol=cfg.reach_tol,
        u_ref=cfg.get("u_ref"),
        goal=cfg.get("goal"),
        lanes=cfg.get("lanes") or (),
    )

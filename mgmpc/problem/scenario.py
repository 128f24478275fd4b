"""The simulated task: models, projections, obstacles, start, reference and the plant.

A scenario config names its models by ``_target_`` (a subclass of
:class:`mgmpc.problem.models.Model`, instantiated with the entry's other keys:
:func:`instantiate_model`) and its projections by a ``matrix`` or a ``_target_`` (a subclass of
:class:`mgmpc.problem.projection.Projection`). Obstacles may move at constant velocity (``vx``,
``vy``): their centre at time t is (x + vx t, y + vy t).
"""

from __future__ import annotations

import importlib
import json
import re
from dataclasses import dataclass, field

import numpy as np
from hydra.errors import InstantiationException
from hydra.utils import instantiate as hydra_instantiate
from omegaconf import DictConfig, OmegaConf

from mgmpc.config import PAPER_SCENARIO, ConfigError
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
        plant: str,
        x0,
        x_ref,
        projections: dict[tuple[str, str], Projection] | None = None,
        obstacles=(),
        name: str = "custom",
        **kwargs,
    ) -> Scenario:
        """A scenario from objects (the Python API): models by name, the plant's name,
        projections keyed by (source, target) (each checked against its models and Assumption
        3), obstacles as :class:`Obstacle` or mappings of its fields. ``kwargs``:
        ``side_obstacle``, ``reach_tol``, ``u_ref``, ``goal``."""
        for key, m in models.items():
            m.name = key
        bound = {}
        for (src, tgt), p in (projections or {}).items():
            try:
                p.bind(models[src], models[tgt])
                check_assumption3(p)
            except ConfigError as exc:
                raise _prefixed(f"projections[{src!r}, {tgt!r}]", exc) from None
            bound[(src, tgt)] = p
        obs = tuple(o if isinstance(o, Obstacle) else Obstacle(**o) for o in obstacles)
        if "u_ref" in kwargs and kwargs["u_ref"] is not None:
            kwargs["u_ref"] = np.asarray(kwargs["u_ref"], float)
        return cls(name=name, models=dict(models), plant=models[plant], projections=bound,
                   obstacles=obs, x0=np.asarray(x0, float), x_ref=np.asarray(x_ref, float),
                   **kwargs)  # fmt: skip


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
    cls = _locate(key, str(target))
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise ConfigError(f"{key}._target_: '{target}' is not {what}")
    if name is not None:
        data["name"] = name
    try:
        return hydra_instantiate(data, _convert_="all")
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
    """The model of config entry ``scenario.models.<name>`` (with ``overrides`` of its keys);
    the same object for the same entry, once built in this process."""
    if overrides:
        node = (
            OmegaConf.merge(node, overrides)
            if isinstance(node, DictConfig)
            else {**node, **overrides}
        )
    data = OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node
    try:
        key = json.dumps([name, data], sort_keys=True)
    except TypeError:  # not plain data (an object in the mapping): built every time
        return instantiate(f"scenario.models.{name}", node, Model, name=name)
    if key not in _MODELS:
        _MODELS[key] = instantiate(f"scenario.models.{name}", data, Model, name=name)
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
    try:
        p.bind(*ends)
        check_assumption3(p)
    except ConfigError as exc:
        raise _prefixed(key, exc) from None
    return p


def _vector(key: str, values, n: int) -> np.ndarray:
    if len(values) != n:
        raise ConfigError(f"{key}: expected {n} entries, got {len(values)}")
    arr = np.asarray(list(values), float)
    if not np.isfinite(arr).all():
        what = "NaN" if np.isnan(arr).any() else "inf"
        raise ConfigError(f"{key}: must be finite, got {what} in {arr.tolist()}")
    return arr


def build_scenario(cfg) -> Scenario:
    """Build and check the :class:`Scenario` of a ``scenario`` config node.

    Raises
    ------
    ConfigError
        One line naming the offending key (models, projections, start, reference, obstacles).
    """
    if not cfg.models:
        raise ConfigError("scenario.models: at least one model is required")
    models = {name: instantiate_model(name, node) for name, node in cfg.models.items()}
    if cfg.plant_model not in models:
        raise ConfigError(
            f"scenario.plant_model: unknown model '{cfg.plant_model}', have {list(models)}"
        )
    overrides = OmegaConf.to_container(cfg.plant_overrides) if cfg.get("plant_overrides") else {}
    plant = (
        instantiate_model(cfg.plant_model, cfg.models[cfg.plant_model], overrides)
        if overrides
        else models[cfg.plant_model]
    )
    projections = {}
    for i, node in enumerate(cfg.projections):
        p = _projection(i, node, models)
        projections[(p.source.name, p.target.name)] = p
    x0 = _vector("scenario.x0", cfg.x0, plant.nx)
    x_ref = _vector("scenario.x_ref", cfg.x_ref, plant.nx)
    u_ref = _vector("scenario.u_ref", cfg.u_ref, plant.nu) if cfg.get("u_ref") is not None else None
    for key, val in (("x0", x0), ("x_ref", x_ref)):
        out = np.flatnonzero((val < plant.state_lower) | (val > plant.state_upper))
        if out.size:
            i = int(out[0])
            raise ConfigError(
                f"scenario.{key}[{i}]: {val[i]} lies outside the state bounds "
                f"[{plant.state_lower[i]}, {plant.state_upper[i]}]"
            )
    obstacles = []
    for i, o in enumerate(cfg.obstacles):
        key = f"scenario.obstacles[{i}]"
        _vector(key, [o.a, o.b, o.x, o.y, o.get("vx", 0.0), o.get("vy", 0.0)], 6)
        for ax in ("a", "b"):
            if o[ax] <= 0:
                raise ConfigError(f"{key}.{ax}: semi-axis must be > 0, got {o[ax]}")
        ob = Obstacle(float(o.a), float(o.b), float(o.x), float(o.y), str(o.name),
                      float(o.get("vx", 0.0)), float(o.get("vy", 0.0)))  # fmt: skip
        for state_key, state in (("x0", x0), ("x_ref", x_ref)):
            pos = state[list(plant.position)]
            if ob.level(pos[0], pos[1]) < 1 and not (ob.moving and state_key == "x_ref"):
                raise ConfigError(
                    f"scenario.{state_key}: position {[float(v) for v in pos]} lies inside {key}"
                )
        obstacles.append(ob)
    if not 0 <= cfg.side_obstacle < max(len(obstacles), 1):
        raise ConfigError(f"scenario.side_obstacle: index {cfg.side_obstacle} out of range")
    if not (np.isfinite(cfg.reach_tol) and cfg.reach_tol > 0):
        raise ConfigError(f"scenario.reach_tol: must be finite and > 0, got {cfg.reach_tol}")
    goal = tuple(int(i) for i in cfg.goal) if cfg.get("goal") is not None else None
    lanes = list(cfg.get("lanes") or [])
    if goal is not None and (not goal or any(not 0 <= i < plant.nx for i in goal)
                             or len(set(goal)) != len(goal)):  # fmt: skip
        raise ConfigError(
            f"scenario.goal: distinct state indices in [0, {plant.nx}) expected, got {list(goal)}"
        )
    return Scenario(
        name=str(cfg.name),
        models=models,
        plant=plant,
        projections=projections,
        obstacles=tuple(obstacles),
        x0=x0,
        x_ref=x_ref,
        side_obstacle=int(cfg.side_obstacle),
        reach_tol=float(cfg.reach_tol),
        u_ref=u_ref,
        goal=goal,
        lanes=tuple(float(v) for v in _vector("scenario.lanes", lanes, len(lanes))),
    )

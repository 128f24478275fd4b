"""The design space: what a trial may choose, and a design as config overrides.

The space (``hydra.sweeper.space``) gives the number of segments, the models, the steps ``dt``,
the range of steps per segment and the terminal-set placements. A trial always suggests every
parameter of the largest design (``n_segments``, then ``model_j``, ``dt_j``, ``steps_j``,
``terminal_set_j`` for every j), and the design is its first ``n_segments`` segments: a search
space that never changes shape is what NSGA-II's crossover works on. The first segment's model
is drawn from the models with the plant's states and inputs only (the loop applies its input to
the plant); every later one from all of ``models``, so that an order the scenario's projections
do not allow is drawn and pruned with its reason (:mod:`mgmpc.search.prune`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from mgmpc.config import MAX_SEGMENT_STEPS, TERMINAL_SETS, ConfigError

KEY = "hydra.sweeper.space"


@dataclass(frozen=True)
class SegmentDesign:
    """One segment of a design: ``controller.segments[j]`` without explicit weights."""

    model: str
    dt: float
    steps: int
    terminal_set: str

    def key(self) -> str:
        return f"{self.model}-{self.steps}x{self.dt:g}-{self.terminal_set}"

    def as_config(self) -> dict:
        return {
            "model": self.model,
            "dt": self.dt,
            "steps": self.steps,
            "terminal_set": self.terminal_set,
        }


Design = tuple[SegmentDesign, ...]


def design_key(design: Design) -> str:
    """A design's name, e.g. ``detailed-10x0.2-ci+coarse-3x0.4-ci``: its controller name and
    run directory, so that a design drawn twice is one run."""
    return "+".join(s.key() for s in design)


def design_from_config(segments: Sequence[Mapping]) -> Design:
    """The design of ``controller.segments``-like mappings (e.g. a trial's ``design`` attribute)."""
    return tuple(
        SegmentDesign(str(s["model"]), float(s["dt"]), int(s["steps"]), str(s["terminal_set"]))
        for s in segments
    )


def design_overrides(design: Design) -> list[str]:
    """The Hydra overrides that make ``conf/config.yaml``'s controller this design."""
    items = ",".join(
        f"{{model:'{s.model}',dt:{s.dt!r},steps:{s.steps},terminal_set:'{s.terminal_set}'}}"
        for s in design
    )
    key = design_key(design)
    return [
        f"controller.segments=[{items}]",
        f"controller.name='{key}'",
        f"controller.label='{key}'",
    ]


def _pair(key: str, value, low: int, high: int) -> tuple[int, int]:
    if not (
        isinstance(value, Sequence)
        and len(value) == 2
        and all(isinstance(v, int) and not isinstance(v, bool) for v in value)
        and low <= value[0] <= value[1] <= high
    ):
        raise ConfigError(
            f"{KEY}.{key}: expected [min, max], integers with {low} <= min <= max <= {high}, "
            f"got {value}"
        )
    return int(value[0]), int(value[1])


def _choices(key: str, values, allowed: Sequence[str] | None = None) -> tuple:
    if not isinstance(values, Sequence) or isinstance(values, str) or not values:
        raise ConfigError(f"{KEY}.{key}: expected a non-empty list, got {values}")
    if len(set(values)) != len(values):
        raise ConfigError(f"{KEY}.{key}: repeated entries in {list(values)}")
    if allowed is not None:
        for v in values:
            if v not in allowed:
                raise ConfigError(f"{KEY}.{key}: unknown '{v}', expected one of {list(allowed)}")
    return tuple(values)


@dataclass(frozen=True)
class SearchSpace:
    """The choices of a trial (see the module docstring).

    Attributes
    ----------
    segments : (int, int)
        Fewest and most segments of a design.
    first_models : tuple of str
        Models the first segment may use (those with the plant's states and inputs).
    models : tuple of str
        Models a later segment may use.
    dt : tuple of float
        Steps a segment may take (s).
    steps : (int, int)
        Fewest and most steps of a segment.
    terminal_set : tuple of str
        Where a segment may end: ``none`` or ``ci`` (the model's control-invariant set).
    """

    segments: tuple[int, int]
    first_models: tuple[str, ...]
    models: tuple[str, ...]
    dt: tuple[float, ...]
    steps: tuple[int, int]
    terminal_set: tuple[str, ...]

    @classmethod
    def from_config(cls, node: Mapping, scenario) -> SearchSpace:
        """Check ``hydra.sweeper.space`` (plain data) against the built ``scenario``.

        ``models: null`` takes every model of the scenario.

        Raises
        ------
        ConfigError
            One line naming the key.
        """
        known = {"segments", "models", "dt", "steps", "terminal_set"}
        for k in node:
            if k not in known:
                raise ConfigError(
                    f"{KEY}.{k}: unknown key, the space has {', '.join(sorted(known))}"
                )
        models = node.get("models") or list(scenario.models)
        models = _choices("models", list(models), list(scenario.models))
        plant = scenario.plant
        first = tuple(
            m
            for m in models
            if (scenario.models[m].state_names, scenario.models[m].input_names)
            == (plant.state_names, plant.input_names)
        )
        if not first:
            raise ConfigError(
                f"{KEY}.models: none of {list(models)} has the plant's states and inputs (the "
                f"plant model '{plant.name}'): no first segment is possible"
            )
        dts = _choices("dt", list(node.get("dt") or []))
        for v in dts:
            if (
                isinstance(v, bool)
                or not isinstance(v, int | float)
                or not (math.isfinite(v) and v > 0)
            ):
                raise ConfigError(f"{KEY}.dt: steps must be finite numbers > 0, got {v}")
        return cls(
            segments=_pair("segments", node.get("segments"), 1, 10),
            first_models=first,
            models=models,
            dt=tuple(float(v) for v in dts),
            steps=_pair("steps", node.get("steps"), 1, MAX_SEGMENT_STEPS),
            terminal_set=_choices(
                "terminal_set", list(node.get("terminal_set") or []), TERMINAL_SETS
            ),
        )

    def suggest(self, trial) -> Design:
        """Ask ``trial`` (an ``optuna.Trial``) for every parameter; return its design."""
        n = trial.suggest_int("n_segments", *self.segments)
        design = []
        for j in range(self.segments[1]):
            seg = SegmentDesign(
                model=trial.suggest_categorical(
                    f"model_{j}", list(self.first_models if j == 0 else self.models)
                ),
                dt=trial.suggest_categorical(f"dt_{j}", list(self.dt)),
                steps=trial.suggest_int(f"steps_{j}", *self.steps),
                terminal_set=trial.suggest_categorical(
                    f"terminal_set_{j}", list(self.terminal_set)
                ),
            )
            design.append(seg)
        return tuple(design[:n])

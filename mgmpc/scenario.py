"""The simulated task: models, projections, obstacles, start and reference."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mgmpc.models import LinearModel, model_from_config


@dataclass(frozen=True)
class Obstacle:
    """Ellipse with semi-axes ``a``, ``b`` centred at (``x``, ``y``)."""

    a: float
    b: float
    x: float
    y: float
    name: str = ""

    def level(self, px, py):
        """((p_x - x)/a)^2 + ((p_y - y)/b)^2: < 1 inside, works on NumPy and CasADi values."""
        return ((px - self.x) / self.a) ** 2 + ((py - self.y) / self.b) ** 2


@dataclass(frozen=True)
class Scenario:
    name: str
    models: dict[str, LinearModel]
    plant: LinearModel
    projections: dict[tuple[str, str], np.ndarray]
    obstacles: tuple[Obstacle, ...]
    x0: np.ndarray
    x_ref: np.ndarray
    side_obstacle: int
    reach_tol: float

    def projection(self, source: str, target: str) -> np.ndarray:
        """Matrix mapping (x, u) of ``source`` onto (z, v) of ``target``; identity if equal."""
        if source == target:
            m = self.models[source]
            return np.eye(m.nx + m.nu)
        return self.projections[(source, target)]


def build_scenario(cfg) -> Scenario:
    """Build a :class:`Scenario` from a validated ``scenario`` config node."""
    models = {name: model_from_config(name, m) for name, m in cfg.models.items()}
    return Scenario(
        name=cfg.name,
        models=models,
        plant=models[cfg.plant_model],
        projections={
            (p.source, p.target): np.asarray([list(r) for r in p.matrix], float)
            for p in cfg.projections
        },
        obstacles=tuple(Obstacle(o.a, o.b, o.x, o.y, o.name) for o in cfg.obstacles),
        x0=np.asarray(list(cfg.x0), float),
        x_ref=np.asarray(list(cfg.x_ref), float),
        side_obstacle=int(cfg.side_obstacle),
        reach_tol=float(cfg.reach_tol),
    )

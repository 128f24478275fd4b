"""Seeded random scenarios for Monte-Carlo studies (``scenario.perturbation``).

A draw depends only on ``(seed, index)``: scenario ``index`` is the same on every machine, in
every launcher and after every restart, whatever else the sweep runs. The perturbed values are
written into a copy of the config *before* validation, so a draw whose start or target lies
inside an obstacle is rejected by the ordinary checks of :func:`mgmpc.pipeline.validate`, with
their one-line reason, instead of reaching the solver.
"""

from __future__ import annotations

import copy

import numpy as np
from omegaconf import DictConfig, OmegaConf

from mgmpc.checks import validate_perturbation


def draw(p, n_obstacles: int) -> dict:
    """The random offsets of draw ``p.index`` of stream ``p.seed``.

    Parameters
    ----------
    p : DictConfig
        The ``scenario.perturbation`` node.
    n_obstacles : int
        Number of obstacles of the scenario.

    Returns
    -------
    dict
        ``obstacles``: per obstacle ``(dx, dy, scale)``; ``start``: ``(dx, dy)``.
    """
    # SeedSequence over (seed, index): independent streams per scenario, no dependence on order.
    rng = np.random.default_rng([int(p.seed), int(p.index)])
    u = rng.uniform(-1.0, 1.0, size=(n_obstacles, 3))
    s = rng.uniform(-1.0, 1.0, size=2)
    dv = rng.uniform(-1.0, 1.0, size=n_obstacles)  # drawn after the rest: older draws unchanged
    return {
        "obstacles": [
            (float(p.obstacle_dx * a), float(p.obstacle_dy * b), float(1.0 + p.radius_rel * c))
            for a, b, c in u
        ],
        "start": (float(p.start_dx * s[0]), float(p.start_dy * s[1])),
        "speeds": [float(p.obstacle_dvx * v) for v in dv],
    }


def perturb(cfg: DictConfig) -> tuple[DictConfig, dict | None]:
    """A copy of ``cfg`` with draw ``scenario.perturbation.index`` applied, and what was drawn.

    Returns ``(cfg, None)`` unchanged when the perturbation is disabled. The returned config is
    not validated: the caller validates it and treats a :class:`ConfigError` as a rejected draw.

    Raises
    ------
    ConfigError
        If a perturbation range itself is invalid.
    """
    p = cfg.scenario.perturbation
    if not p.enabled:
        return cfg, None
    validate_perturbation(p)
    sc = cfg.scenario
    d = draw(p, len(sc.obstacles))
    out = OmegaConf.to_container(cfg, resolve=True)
    scen = out["scenario"]
    for o, (dx, dy, scale), dvx in zip(scen["obstacles"], d["obstacles"], d["speeds"], strict=True):
        o["x"] += dx
        o["y"] += dy
        o["a"] *= scale
        o["b"] *= scale
        o["vx"] += dvx
    ix, iy = sc.models[sc.plant_model].position
    scen["x0"][ix] += d["start"][0]
    scen["x0"][iy] += d["start"][1]
    new = copy.deepcopy(cfg)  # with the drawn values set (a merge of the scenario took 6x longer)
    for node, o in zip(new.scenario.obstacles, scen["obstacles"], strict=True):
        for k in ("x", "y", "a", "b", "vx"):
            node[k] = o[k]
    new.scenario.x0 = scen["x0"]
    info = {
        "index": int(p.index),
        "seed": int(p.seed),
        "obstacles": [
            {k: o[k] for k in ("name", "x", "y", "a", "b", "vx")} for o in scen["obstacles"]
        ],
        "x0": list(scen["x0"]),
    }
    return new, info

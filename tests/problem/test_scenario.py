"""The Python API's scenario refuses what a config's refuses, with the same one line: both go
through :meth:`mgmpc.Scenario.create`."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import make_cfg

from mgmpc.config import ConfigError
from mgmpc.pipeline import validate
from mgmpc.problem.scenario import Obstacle, Scenario, build_scenario

NAN = float("nan")


@pytest.fixture(scope="module")
def paper():
    return build_scenario(make_cfg().scenario)


def _create(paper, **changes):
    args = {
        "models": paper.models,
        "plant": "detailed",
        "x0": paper.x0,
        "x_ref": paper.x_ref,
        "projections": paper.projections,
        "obstacles": paper.obstacles,
        "side_obstacle": paper.side_obstacle,
    }
    return Scenario.create(**{**args, **changes})


def _obstacle(paper, i, **fields):
    obs = list(paper.obstacles)
    obs[i] = {**dataclasses.asdict(obs[i]), **fields}
    return obs


# (config override, changes to Scenario.create's arguments, the one line both give)
CASES = [
    ("scenario.x0=[10,0,0,0]", lambda p: {"x0": [10, 0, 0, 0]},
     "scenario.x0: position [10.0, 0.0] lies inside scenario.obstacles[0]"),
    ("scenario.x_ref=[10,0,0,0]", lambda p: {"x_ref": [10, 0, 0, 0]},
     "scenario.x_ref: position [10.0, 0.0] lies inside scenario.obstacles[0]"),
    ("scenario.x0=[0,0,6,0]", lambda p: {"x0": [0, 0, 6, 0]},
     "scenario.x0[2]: 6.0 lies outside the state bounds [-5.0, 5.0]"),
    ("scenario.x0=[0,0]", lambda p: {"x0": [0, 0]}, "scenario.x0: expected 4 entries, got 2"),
    ("scenario.x0=[nan,0,0,0]", lambda p: {"x0": [NAN, 0, 0, 0]},
     "scenario.x0: must be finite, got NaN in [nan, 0.0, 0.0, 0.0]"),
    ("scenario.x_ref=[1e300,0,0,0]", lambda p: {"x_ref": [1e300, 0, 0, 0]},
     "scenario.x_ref[0]: 1e+300 lies outside [-1e+06, 1e+06]"),
    ("scenario.obstacles.0.a=0", lambda p: {"obstacles": _obstacle(p, 0, a=0.0)},
     "scenario.obstacles[0].a: semi-axis must be > 0, got 0.0"),
    ("scenario.obstacles.1.x=nan", lambda p: {"obstacles": _obstacle(p, 1, x=NAN)},
     "scenario.obstacles[1].x: must be finite and >= -1e+06 and <= 1e+06, got nan"),
    ("scenario.obstacles.0.vy=1e300", lambda p: {"obstacles": _obstacle(p, 0, vy=1e300)},
     "scenario.obstacles[0].vy: must be finite and >= -1e+06 and <= 1e+06, got 1e+300"),
    ("scenario.side_obstacle=5", lambda p: {"side_obstacle": 5},
     "scenario.side_obstacle: must be >= 0 and <= 1, got 5"),
    ("scenario.plant_model=fine", lambda p: {"plant": "fine"},
     "scenario.plant_model: unknown model 'fine', have ['detailed', 'coarse']"),
    ("scenario.reach_tol=0", lambda p: {"reach_tol": 0.0},
     "scenario.reach_tol: must be finite and > 0 and <= 1e+06, got 0.0"),
    ("scenario.goal=[0,0]", lambda p: {"goal": [0, 0]},
     "scenario.goal: distinct state indices in [0, 4) expected, got [0, 0]"),
]  # fmt: skip


@pytest.mark.parametrize("override, changes, line", CASES, ids=[c[0] for c in CASES])
def test_the_api_refuses_what_a_config_refuses_in_the_same_line(paper, override, changes, line):
    with pytest.raises(ConfigError) as from_config:
        validate(make_cfg(override))
    with pytest.raises(ConfigError) as from_api:
        _create(paper, **changes(paper))
    assert str(from_config.value) == str(from_api.value) == line


def test_the_api_takes_obstacles_as_objects_or_mappings_and_names_an_unknown_field(paper):
    same = _create(paper, obstacles=[dataclasses.asdict(o) for o in paper.obstacles])
    assert same.obstacles == paper.obstacles
    with pytest.raises(ConfigError, match=r"^scenario.obstacles\[0\].radius: unknown"):
        _create(paper, obstacles=[{**dataclasses.asdict(paper.obstacles[0]), "radius": 1.0}])
    assert isinstance(same.obstacles[0], Obstacle) and np.array_equal(same.x0, paper.x0)


def test_a_plant_of_its_own_is_a_model_object(paper):
    plant = paper.models["detailed"]
    assert _create(paper, plant=plant).plant is plant

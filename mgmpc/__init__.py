"""mgmpc: MPC with models of different granularity and a non-uniformly spaced horizon.

The data flows one way: config -> model -> horizon -> OCP -> closed loop -> record -> report::

    import mgmpc
    summary, steps = mgmpc.run("controller=proposed")          # a config by name
    model = mgmpc.NonlinearModel(ode=..., state_names=..., ...) # or objects of your own
    ocp = mgmpc.build_ocp(horizon, scenario, {"name": "ipopt", "options": {}})
    cl = mgmpc.run_closed_loop(ocp, scenario, steps=50, dt=0.2)
    mgmpc.summarize(cl, scenario, horizon, 0.2)                 # V*, side, failures, ...

The names below are imported on first use, so that ``import mgmpc`` stays cheap.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "Model": "mgmpc.problem.models",
    "PredictionModel": "mgmpc.problem.models",
    "LinearModel": "mgmpc.problem.models",
    "NonlinearModel": "mgmpc.problem.models",
    "DoubleIntegrator": "mgmpc.problem.models",
    "SingleIntegrator": "mgmpc.problem.models",
    "KinematicBicycle": "mgmpc.problem.models",
    "Projection": "mgmpc.problem.projection",
    "LinearProjection": "mgmpc.problem.projection",
    "VehicleToPoint": "mgmpc.problem.projection",
    "Obstacle": "mgmpc.problem.scenario",
    "Scenario": "mgmpc.problem.scenario",
    "Segment": "mgmpc.mpc.horizon",
    "Horizon": "mgmpc.mpc.horizon",
    "build_horizon": "mgmpc.mpc.horizon",
    "build_ocp": "mgmpc.mpc.ocp",
    "Backend": "mgmpc.solvers.common",
    "run_closed_loop": "mgmpc.closed_loop.loop",
    "steps_frame": "mgmpc.closed_loop.summary",
    "summarize": "mgmpc.closed_loop.summary",
    "ConfigError": "mgmpc.config",
    "run": "mgmpc.api",
    "compose": "mgmpc.api",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'mgmpc' has no attribute '{name}'")


def __dir__() -> list[str]:
    """The API (what ``help(mgmpc)`` and tab completion show), not the helpers of this file."""
    return sorted({*(k for k in globals() if k.startswith("__")), *_EXPORTS})

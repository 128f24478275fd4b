"""What every backend shares: the build error, the structure hint, CasADi error condensing."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
from omegaconf import DictConfig, ListConfig, OmegaConf

from mgmpc.config import ConfigError

# Every backend is silent and records its own wall time (stats()["t_wall_total"]). None computes
# lam_p, the parameter sensitivity of the optimum: nothing uses it, and CasADi evaluates it after
# the solver's timer stops (an extra ~5 % of a fast backend's solve-call time).
TIMED = {"print_time": False, "record_time": True, "calc_lam_p": False}


class SolverBuildError(ConfigError):
    """A backend cannot be built; the message is one line naming what is missing."""


@dataclass
class Structure:
    """Structure of the stage-wise OCP that a backend may exploit.

    ``equality[i]`` says whether constraint ``g[i]`` is an equality (fatrop's ``equality``).
    """

    equality: list[bool] = field(default_factory=list)


def plain(value: Any) -> Any:
    """``value`` with every OmegaConf container turned into plain dicts and lists."""
    if isinstance(value, DictConfig | ListConfig):
        return OmegaConf.to_container(value, resolve=True)
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    return value


_LOCATION = re.compile(r"^(\.\.\./)?\S*\.(cpp|hpp):\d+:\s*")


def condense(exc: BaseException) -> str:
    """The one informative line of a (multi-line) CasADi error message."""
    lines = []
    for raw in str(exc).splitlines():
        line = _LOCATION.sub("", raw.strip())
        if not line or line.startswith(("Error in Function::", "Error calling ")):
            continue
        lines.append(line)
    if not lines:
        return type(exc).__name__
    return re.sub(r"\s+", " ", lines[0]).strip()


def require_plugin(backend: str, kind: str, plugin: str) -> None:
    """Raise :class:`SolverBuildError` unless CasADi can load ``kind`` plugin ``plugin``."""
    has = {"nlpsol": ca.has_nlpsol, "conic": ca.has_conic}[kind]
    try:
        if has(plugin):
            return
        reason = f"libcasadi_{kind}_{plugin} is not shipped with casadi {ca.__version__}"
    except RuntimeError as exc:
        reason = condense(exc)
    raise SolverBuildError(f"solver {backend}: CasADi plugin '{plugin}' not available: {reason}")


def nlpsol(backend: str, plugin: str, problem: Any, opts: dict) -> ca.Function:
    """``casadi.nlpsol`` whose failures become a one-line :class:`SolverBuildError`."""
    require_plugin(backend, "nlpsol", plugin)
    try:
        return ca.nlpsol("ocp", plugin, problem, opts)
    except RuntimeError as exc:
        raise SolverBuildError(f"solver {backend}: {condense(exc)}") from None

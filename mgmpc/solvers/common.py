"""What every backend shares: its contract (:class:`Backend`, :class:`Solver`,
:class:`Evaluator`), the build error, the structure hint, CasADi error condensing."""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import casadi as ca
import numpy as np
from omegaconf import DictConfig, ListConfig, OmegaConf

from mgmpc.config import ConfigError

# Every backend is silent and records its own wall time (stats()["t_wall_total"]). None computes
# lam_p, the parameter sensitivity of the optimum: nothing uses it, and CasADi evaluates it after
# the solver's timer stops (an extra ~5 % of a fast backend's solve-call time).
TIMED = {"print_time": False, "record_time": True, "calc_lam_p": False}


# Keys of a solve's statistics (SolveResult.info) that count work like the iterations: summed over
# the starts of a closed-loop step, averaged per step in summary.json (``<key>_mean``)
EFFORT_INFO = ("func_count",)


class SolverBuildError(ConfigError):
    """A backend cannot be built; the message is one line naming what is missing."""


@dataclass
class Structure:
    """Structure of the stage-wise OCP that a backend may exploit.

    ``equality[i]`` says whether constraint ``g[i]`` is an equality (fatrop's ``equality``).
    The stage sizes (as CasADi's hpipm interface takes them, see :func:`stage_sizes`): the OCP
    has ``N = len(nu) - 1`` stages; node k has ``nx[k]`` states and ``nu[k]`` inputs
    (``nu[N] = 0``); stage k's rows of g are the ``nx[k + 1]`` rows of its dynamics gap followed by
    ``ng[k]`` other constraints on (x_k, u_k), ``ng[N]`` those on x_N. Empty when not known.
    """

    equality: list[bool] = field(default_factory=list)
    labels: list[str] = field(default_factory=list)  # name of every row of g
    nx: list[int] = field(default_factory=list)
    nu: list[int] = field(default_factory=list)
    ng: list[int] = field(default_factory=list)

    @property
    def n_stages(self) -> int:
        return len(self.nu) - 1


def stage_sizes(w, g, x_index, u_index) -> dict[str, list[int]]:
    """The stage sizes ``nx``, ``nu``, ``ng`` of :class:`Structure` for the NLP variables ``w``
    and constraints ``g`` (CasADi symbols) with node k's state at ``w[x_index[k]]`` and input at
    ``w[u_index[k]]``.

    A row of g belongs to the stage of the first node it depends on. Raises ``ValueError``
    unless the rows come stage by stage, each stage's dynamics gap first, depending on x_{k+1}
    through a diagonal only (the layout of :func:`mgmpc.mpc.ocp.build_ocp`).
    """
    n_nodes = len(x_index)
    node = np.empty(w.numel(), dtype=int)
    for k, idx in enumerate(x_index):
        node[idx] = k
    for k, idx in enumerate(u_index):
        node[idx] = k
    sp = ca.jacobian(g, w).sparsity().T  # column i: the variables row i depends on
    colind, var = np.asarray(sp.colind()), np.asarray(sp.row())
    nx = [len(i) for i in x_index]
    nu = [len(i) for i in u_index] + [0]
    ng = [0] * n_nodes
    row, stage = 0, 0
    while row < sp.size2():
        deps = var[colind[row] : colind[row + 1]]
        k = int(node[deps].min()) if deps.size else stage
        if not stage <= k <= stage + 1:
            raise ValueError(f"row {row} of g (stage {k}) does not follow stage {stage}")
        if k > stage or row == 0:  # a new stage begins with its dynamics gap
            stage = k
            if k < n_nodes - 1:
                xn = np.asarray(x_index[k + 1])
                for i in range(nx[k + 1]):
                    deps = var[colind[row + i] : colind[row + i + 1]]
                    later = deps[node[deps] > k]
                    if later.tolist() != [xn[i]]:
                        raise ValueError(f"row {row + i} of g is not row {i} of gap {k}")
                row += nx[k + 1]
                continue
        ng[stage] += 1
        row += 1
    if stage < n_nodes - 2:
        raise ValueError(f"g ends at stage {stage}, before the last gap")
    return {"nx": nx, "nu": nu, "ng": ng}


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


class Evaluator(Protocol):
    """Repeated solves of one built solver with fixed bounds, at the lowest call overhead.

    ``x0`` and ``p`` are NumPy arrays to fill before :meth:`run`; ``x``, ``f``, ``g`` hold the
    solution after it. :meth:`run` returns the solver's own wall time (s), :meth:`stats` the
    solver's statistics of the last run (``success``, ``return_status``,
    ``unified_return_status``, ``iter_count``, and the keys of :attr:`extra_stats`).
    """

    x0: np.ndarray
    p: np.ndarray
    x: np.ndarray
    f: np.ndarray
    g: np.ndarray
    # keys of stats() beyond the common ones that go into the records (steps.parquet: solver_*)
    extra_stats: tuple[str, ...] = ()

    def run(self) -> float: ...

    def stats(self) -> dict: ...


@runtime_checkable
class Solver(Protocol):
    """A backend's own built solver, where it is not a CasADi ``nlpsol`` Function."""

    def evaluator(self, lbx, ubx, lbg, ubg) -> Evaluator:
        """The :class:`Evaluator` of this solver for fixed bounds of w and g."""
        ...


@runtime_checkable
class Backend(Protocol):
    """The contract of a solver backend (a module of :mod:`mgmpc.solvers`, registered by name
    in :data:`mgmpc.solvers.SOLVERS` and :data:`mgmpc.config.SOLVER_NAMES`).

    ``build(nlp, options, structure)`` takes the NLP as CasADi symbols (``nlp`` with keys ``x``,
    ``p``, ``f``, ``g``: every backend solves the same problem), the backend's options from
    ``conf/solver/<name>.yaml`` as plain data, and the stage structure the OCP knows
    (:class:`Structure`, which a backend that does not need it ignores). It returns a CasADi
    Function with nlpsol's signature, or a :class:`Solver`. ``OPTIONS`` (a
    :class:`mgmpc.solvers.schema.Table`) is the schema of the options: every option it does not
    list, or a value of the wrong type or out of range, is refused before anything is built
    (:func:`mgmpc.solvers.check_options`). A backend that cannot be built raises
    :class:`SolverBuildError` with one line naming the backend and what is wrong, before
    anything is solved.
    """

    OPTIONS: Any

    def build(
        self, nlp: dict, options: dict, structure: Structure | None = None
    ) -> ca.Function | Solver: ...


class FunctionEvaluator(Evaluator):
    """A CasADi ``nlpsol`` evaluated through ``Function.buffer`` bound to NumPy arrays.

    The bounds are copied in once; the multiplier inputs stay unset (zero, the nlpsol default)
    and the multiplier outputs are not requested (nothing reads them). The buffer skips the
    Python binding's argument conversion and dispatch of ``Function.call`` (~40 us a call, of
    which ~30 us in the binding). CasADi's total timer (``stats()["t_wall_total"]``) is kept by
    ``Function.call`` only, so the solver's own time is ``perf_counter`` around the bare
    evaluation (``FunctionBuffer._eval``: the solver's ``eval``, which is what CasADi's timer
    brackets, plus one argument-less call into C++, ~1 us).
    """

    def __init__(self, solver: ca.Function, lbx, ubx, lbg, ubg):
        names_in, names_out = solver.name_in(), solver.name_out()
        self._buf, self._eval = solver.buffer()
        given = {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        self._keep = {}
        for i, name in enumerate(names_in):
            if name in given or name in ("x0", "p"):
                arr = np.zeros(solver.nnz_in(i))
                if name in given:
                    arr[:] = given[name]
                self._buf.set_arg(i, memoryview(arr))
                self._keep[name] = arr
        self.x0, self.p = self._keep["x0"], self._keep["p"]
        for name in ("x", "f", "g"):
            i = names_out.index(name)
            arr = np.zeros(solver.nnz_out(i))
            self._buf.set_res(i, memoryview(arr))
            setattr(self, name, arr)

    def run(self) -> float:
        t0 = time.perf_counter()
        try:
            self._eval()
        except SystemError as exc:
            # A Python signal handler that raised during the evaluation (Ctrl-C, SIGTERM): the
            # binding reports it as "returned a result with an exception set"; raise the original.
            if exc.__cause__ is not None:
                raise exc.__cause__ from None
            raise
        return time.perf_counter() - t0

    def stats(self) -> dict:
        return self._buf.stats()


def evaluator(solver, lbx, ubx, lbg, ubg) -> Evaluator:
    """The :class:`Evaluator` of a built backend (a CasADi Function, or a backend's own solver
    object with a method ``evaluator(lbx, ubx, lbg, ubg)``)."""
    if isinstance(solver, ca.Function):
        return FunctionEvaluator(solver, lbx, ubx, lbg, ubg)
    return solver.evaluator(lbx, ubx, lbg, ubg)

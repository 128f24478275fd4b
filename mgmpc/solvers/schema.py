"""Schemas of the backends' options (``solver.options``), checked before anything is built.

Every backend module declares ``OPTIONS``, a :class:`Table` of the options mgmpc knows for it:
the type, whether a number must be finite, its range, the values of a choice. An option that
is not in the table is refused like an unknown key of the config (one line naming it), and so
is a value of the wrong type or out of range: ``tol=nan`` or ``max_iter=-1`` once built a solver
whose every solve failed, and the run was recorded as ok. To pass an option of a solver that
the table lacks, add it to the backend's ``OPTIONS`` with its range.

:func:`check_options` is called by :func:`mgmpc.pipeline.validate` (``solver.options``, and
``analysis.solver.options`` for the ground truth) and again by
:func:`mgmpc.solvers.build_solver` for the Python API: one check for both.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from mgmpc.checks import check_integer, check_number
from mgmpc.config import ConfigError
from mgmpc.solvers.common import SolverBuildError

# A solver's positive real parameters (tolerances, barrier and step parameters): finite, > 0 and
# at most this; a tolerance of 1e10 is already "no test"
MAX_PARAMETER = 1e10


class OptionError(SolverBuildError):
    """An option of ``solver.options`` is unknown, of the wrong type or out of range."""


@dataclass(frozen=True)
class Number:
    """A real number in ``[low, high]`` (``(low, high]`` with ``low_open``), finite."""

    low: float = 0.0
    high: float = MAX_PARAMETER
    low_open: bool = True

    def check(self, key: str, value: Any, options: dict) -> None:
        check_number(key, value, self.low, self.high, self.low_open)


@dataclass(frozen=True)
class Integer:
    """An integer in ``[low, high]``."""

    low: int = 0
    high: int = 10**9

    def check(self, key: str, value: Any, options: dict) -> None:
        check_integer(key, value, self.low, self.high)


@dataclass(frozen=True)
class Choice:
    """One of ``values``."""

    values: tuple

    def check(self, key: str, value: Any, options: dict) -> None:
        if isinstance(value, bool) or value not in self.values:
            raise OptionError(f"{key}: unknown '{value}', expected one of {list(self.values)}")


@dataclass(frozen=True)
class Flag:
    """true or false (not 0, 1 or a string)."""

    def check(self, key: str, value: Any, options: dict) -> None:
        if not isinstance(value, bool):
            raise OptionError(f"{key}: must be true or false, got {value!r}")


@dataclass(frozen=True)
class Items:
    """A list whose every entry ``check(key, entry)`` accepts (a custom check, e.g. a
    compiler flag)."""

    entry: Callable[[str, Any], None]
    what: str

    def check(self, key: str, value: Any, options: dict) -> None:
        if not isinstance(value, list | tuple):
            raise OptionError(f"{key}: must be a list of {self.what}, e.g. [-O2], got {value!r}")
        for i, item in enumerate(value):
            self.entry(f"{key}[{i}]", item)


@dataclass(frozen=True)
class Custom:
    """A value that ``check(key, value)`` accepts."""

    entry: Callable[[str, Any], None]

    def check(self, key: str, value: Any, options: dict) -> None:
        self.entry(key, value)


@dataclass(frozen=True)
class Fixed:
    """An option that mgmpc sets itself (from the OCP, or to keep the loop alive): refused."""

    why: str

    def check(self, key: str, value: Any, options: dict) -> None:
        raise OptionError(f"{key}: not an option to set: {self.why}")


@dataclass(frozen=True)
class Table:
    """A mapping of option names to their specs; ``name`` says whose options these are."""

    name: str
    specs: dict[str, Any] = field(default_factory=dict)

    def check(self, key: str, value: Any, options: dict) -> None:
        if not isinstance(value, dict):
            raise OptionError(f"{key}: must be a mapping of {self.name}'s options, got {value!r}")
        for k, v in value.items():
            spec = self.specs.get(k)
            if spec is None:
                known = ", ".join(sorted(self.specs)) or "none"
                raise OptionError(f"{key}.{k}: unknown option of {self.name} (known: {known})")
            if v is not None:  # `null` in YAML: the solver's default
                spec.check(f"{key}.{k}", v, value)


@dataclass(frozen=True)
class ChosenBy:
    """A table whose schema depends on another option of the same mapping (``qpsol_options``
    by ``qpsol``, ``backend_options`` by ``backend``)."""

    option: str
    default: str
    tables: dict[str, Table]

    def check(self, key: str, value: Any, options: dict) -> None:
        chosen = options.get(self.option) or self.default
        table = self.tables.get(chosen)
        if table is not None:  # an unknown choice is refused as the option itself
            table.check(key, value, options)


def check_options(table: Table, options: Any, key: str = "solver.options") -> None:
    """Check ``options`` against ``table``.

    Raises
    ------
    OptionError
        One line naming the option by its config key (``solver.options.tol: ...``).
    """
    try:
        table.check(key, {} if options is None else options, {})
    except OptionError:
        raise
    except ConfigError as exc:  # a number's or an integer's check
        raise OptionError(str(exc)) from None


# Shared specs
TOLERANCE = Number()
POSITIVE = Number()
ITERATIONS = Integer(0, 10**9)
FRACTION = Number(0.0, 1.0)

"""The horizon-search sweeper (``hydra/sweeper=optuna``); the search itself is in ``_search.py``.

Hydra imports this module at every start of ``python -m mgmpc`` to find its plugins, so it imports
nothing of the search: Optuna and the study's code (``_search.py``, a name Hydra's scan skips)
are imported when a search is composed.
"""

from __future__ import annotations

from typing import Any

from hydra.plugins.sweeper import Sweeper


class OptunaSweeper(Sweeper):
    """``_search.OptunaSearch``, imported when Hydra instantiates the sweeper."""

    def __init__(self, **params: Any) -> None:
        from hydra_plugins.mgmpc_optuna._search import OptunaSearch

        self._search = OptunaSearch(**params)

    def setup(self, **kwargs: Any) -> None:
        self._search.setup(**kwargs)

    def sweep(self, arguments: list[str]) -> Any:
        return self._search.sweep(arguments)

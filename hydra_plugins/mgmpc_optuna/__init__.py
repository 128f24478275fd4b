"""mgmpc's horizon-search sweeper (``hydra/sweeper=optuna``); see :mod:`mgmpc.search`."""

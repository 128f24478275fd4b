"""mgmpc's batch sweeper (``hydra/sweeper=batch``); see :mod:`mgmpc.jobs.batch`."""

"""Multi-objective search over prediction-horizon designs (``experiment=horizon_search``).

A *design* is a list of horizon segments, each a model of the scenario, a step ``dt``, a number
of steps and where the control-invariant set sits (``terminal_set``: ``none`` or ``ci``): the
``controller.segments`` of one closed loop. The search asks Optuna for designs
(:mod:`mgmpc.search.space`), refuses before any solve those that cannot or may not be solved
(:mod:`mgmpc.search.prune`: an order of models the scenario's projections do not allow,
Assumption 3, a decision-variable budget), runs every other one as an ordinary mgmpc run with
its own verified record, and tells Optuna the two objectives and three constraints read back from
that record (:mod:`mgmpc.search.objectives`): closed-loop V* and a compute measure; no failed
solve, no obstacle entered, target reached. :mod:`mgmpc.search.study` opens the study's storage
and sampler and reads the front; :mod:`mgmpc.search.trials` runs trials inside a Hydra job.

The Hydra side is the sweeper plugin ``hydra_plugins/mgmpc_optuna`` (``hydra/sweeper=optuna``).
Nothing here imports the command line, the callbacks or the report.
"""

# The sweeper's _target_ (conf/hydra/sweeper/optuna.yaml): python -m mgmpc hands its Hydra jobs
# to mgmpc.search.trials.run_task when it sees it.
SWEEPER_TARGET = "hydra_plugins.mgmpc_optuna.optuna_sweeper.OptunaSweeper"

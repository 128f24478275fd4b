"""Designs refused before any solve, each with the reason stored on its trial.

:func:`prune_reason` checks, in this order:

1. the design as a controller (:func:`mgmpc.mpc.horizon.validate_controller`): every model known,
   the first one the plant's, and a projection for every change of model in
   ``scenario.projections`` (an order of models they do not allow is refused here);
2. Assumption 3 at every change of model (:func:`mgmpc.problem.projection.check_assumption3`: the
   projection maps the source's control-invariant set, inputs within bounds, into the target's);
   a scenario built from config has already passed it for each of its projections, a scenario
   object built otherwise (the Python API) may not have;
3. the decision-variable budget: :func:`count_vars`, counted from the segments without building
   the OCP (``tests/test_search.py`` checks the count against built OCPs).
"""

from __future__ import annotations

import itertools

from omegaconf import OmegaConf

from mgmpc.config import TRANSCRIPTIONS, ConfigError, ControllerConf
from mgmpc.mpc.horizon import validate_controller
from mgmpc.problem.projection import check_assumption3
from mgmpc.problem.scenario import Scenario
from mgmpc.search.space import Design


def node_segments(design: Design) -> list[int]:
    """The segment whose variables each node k = 0 .. K carries (a boundary node belongs to the
    earlier segment, as in :class:`mgmpc.mpc.horizon.Horizon`)."""
    nodes = [0]
    for j, seg in enumerate(design):
        nodes += [j] * seg.steps
    return nodes


def count_vars(design: Design, scenario: Scenario, transcription: str = "multiple_shooting") -> int:
    """Decision variables of the design's OCP (the summary's ``n_vars``), without building it.

    Multiple shooting: node k's state (k = 0 .. K) and input (k < K), each of the model of the
    segment that node k belongs to. Single shooting: the inputs only.
    """
    if transcription not in TRANSCRIPTIONS:
        raise ConfigError(
            f"transcription: unknown '{transcription}', expected one of {TRANSCRIPTIONS}"
        )
    nodes = node_segments(design)
    models = [scenario.models[design[j].model] for j in nodes]
    inputs = sum(m.nu for m in models[:-1])
    if transcription == "single_shooting":
        return inputs
    return inputs + sum(m.nx for m in models)


def prune_reason(
    design: Design,
    scenario: Scenario,
    budget: int | None,
    transcription: str = "multiple_shooting",
) -> str | None:
    """Why ``design`` is not solved (one line), or ``None`` (see the module docstring).

    Parameters
    ----------
    design : Design
        The segments.
    scenario : Scenario
        The built scenario (models, projections, plant).
    budget : int or None
        Most decision variables a design may have; ``None`` for no limit.
    transcription : str
        ``controller.transcription`` of the runs (what ``n_vars`` counts).
    """
    controller = OmegaConf.merge(
        OmegaConf.structured(ControllerConf),
        {
            "name": "design",
            "segments": [s.as_config() for s in design],
            "transcription": transcription,
        },
    )
    try:
        validate_controller(controller, scenario)
    except ConfigError as exc:
        return f"model order: {exc}" if "projection" in str(exc) else f"invalid design: {exc}"
    for before, after in itertools.pairwise(design):
        if before.model == after.model:
            continue
        try:
            check_assumption3(scenario.projection(before.model, after.model))
        except ConfigError as exc:
            return f"{exc} ({before.model} -> {after.model})"
    if budget is not None:
        n = count_vars(design, scenario, transcription)
        if n > budget:
            return f"budget: {n} decision variables, more than the budget of {budget}"
    return None

"""Segments of a (possibly non-uniform, multi-model) prediction horizon.

Node numbering follows the paper: segment ``j`` spans nodes ``start[j] .. start[j+1]``. The node at
a boundary (k = k_s) carries the *earlier* segment's state and input (x_ks, u_ks); the later
segment's first state and input are their projection (z_ks, v_ks) = P (x_ks, u_ks).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from omegaconf import DictConfig, OmegaConf

from mgmpc.checks import check_flag, check_integer, check_time_step, check_weights
from mgmpc.config import (
    BOUNDARY_INPUTS,
    MAX_HORIZON_STEPS,
    MAX_SEGMENT_STEPS,
    TERMINAL_SETS,
    TRANSCRIPTIONS,
    ConfigError,
    ControllerConf,
)
from mgmpc.problem.models import Model
from mgmpc.problem.projection import Projection
from mgmpc.problem.scenario import Scenario


@dataclass(frozen=True)
class Segment:
    """One horizon segment.

    Attributes
    ----------
    model : Model
        Prediction model of the segment.
    dt : float
        Step of the segment (s).
    steps : int
        Number of steps.
    Q, R : ndarray
        Diagonals of the stage weights actually used (dt-scaled or explicit).
    terminal_weight : ndarray or None
        Diagonal of the terminal weight at the segment's last node, None for no terminal cost.
    ci : bool
        Whether the segment's last state must lie in the model's control-invariant set.
    ref : ndarray
        State reference in the segment's model space (the projection of the scenario's
        (x_ref, u_ref) for a later segment); the OCP takes it as a parameter.
    input_ref : ndarray
        Input reference in the segment's model space.
    """

    model: Model
    dt: float
    steps: int
    Q: np.ndarray
    R: np.ndarray
    terminal_weight: np.ndarray | None
    ci: bool
    ref: np.ndarray
    input_ref: np.ndarray


@dataclass(frozen=True)
class Horizon:
    """An ordered list of segments and the projections between consecutive ones."""

    segments: tuple[Segment, ...]
    projections: tuple[Projection, ...]  # projections[j]: segment j (x, u) -> segment j+1 (z, v)
    boundary_stage_cost: bool = True
    # v_ks a decision variable of its own (controller.boundary_input=free): a boundary node then
    # carries (u_ks, v_ks) as its input, the later segment's first input no longer projected
    free_boundary_input: bool = False

    # The layout is fixed once built; the closed loop asks for it thousands of times per run
    # (initial guesses), so it is computed once and returned read-only.
    @cached_property
    def start(self) -> np.ndarray:
        """First node of every segment, and the last node of the horizon at the end."""
        return frozen(np.concatenate([[0], np.cumsum([s.steps for s in self.segments])]))

    @cached_property
    def n_nodes(self) -> int:
        return int(self.start[-1]) + 1

    @cached_property
    def times(self) -> np.ndarray:
        """Prediction time of every node (s)."""
        dts = np.concatenate([np.full(s.steps, s.dt) for s in self.segments])
        return frozen(np.concatenate([[0.0], np.cumsum(dts)]))

    @property
    def linear(self) -> bool:
        """Whether every projection is a matrix (the initial guesses are then linear maps)."""
        return all(p.linear for p in self.projections)

    def segment_of_node(self, k: int) -> int:
        """Segment whose variables node ``k`` carries (a boundary node belongs to the earlier)."""
        return 0 if k == 0 else int(np.searchsorted(self.start, k, side="left")) - 1

    def segment_after_node(self, k: int) -> int:
        """Segment of the step leaving node ``k`` (k < n_nodes - 1)."""
        return int(np.searchsorted(self.start, k, side="right")) - 1

    def is_boundary(self, k: int) -> bool:
        return 0 < k < self.n_nodes - 1 and self.segment_of_node(k) != self.segment_after_node(k)

    def free_input_of(self, k: int) -> int | None:
        """The later segment whose first input node ``k`` carries as a variable of its own
        (``free_boundary_input`` at a boundary), else None."""
        if self.free_boundary_input and self.is_boundary(k):
            return self.segment_after_node(k)
        return None

    def map_joint(self, xu: np.ndarray, source: int, target: int) -> np.ndarray:
        """Map a joint (state, input) vector from segment ``source``'s space to ``target``'s.

        Forward through the projections, backward through their lifts (for a matrix P the
        least-norm pinv(P): for the paper's P it restores positions and velocities and sets the
        force to zero).
        """
        xu = np.asarray(xu, float)
        for j in range(source, target):
            xu = self.projections[j](xu)
        for j in range(source - 1, target - 1, -1):
            xu = self.projections[j].lift(xu)
        return xu

    def describe(self) -> dict:
        """Row descriptors used by the report (k_s, dt1, n_long, dt2, long_model)."""
        first = self.segments[0]
        rest = self.segments[1:]
        return {
            "k_s": first.steps,
            "dt1": first.dt,
            "n_long": sum(s.steps for s in rest) if rest else 0,
            "dt2": rest[0].dt if rest else None,
            "long_model": rest[0].model.name if rest else None,
            "covered_s": float(self.times[-1]),
        }


def validate_controller(c, s: Scenario) -> None:
    """The segments of controller ``c`` (its config) against the built scenario ``s``.

    Raises
    ------
    ConfigError
        One line naming the offending key.
    """
    if not c.segments:
        raise ConfigError("controller.segments: at least one segment is required")
    for j, seg in enumerate(c.segments):
        key = f"controller.segments[{j}]"
        if seg.model not in s.models:
            raise ConfigError(f"{key}.model: unknown model '{seg.model}', have {list(s.models)}")
        check_time_step(f"{key}.dt", seg.dt)
        check_integer(f"{key}.steps", seg.steps, 1, MAX_SEGMENT_STEPS)
        check_flag(f"{key}.terminal_cost", seg.terminal_cost)
        if seg.terminal_set not in TERMINAL_SETS:
            raise ConfigError(
                f"{key}.terminal_set: unknown '{seg.terminal_set}', expected one of {TERMINAL_SETS}"
            )
        m = s.models[seg.model]
        if seg.Q is not None:
            check_weights(f"{key}.Q", seg.Q, m.nx)
        if seg.R is not None:
            check_weights(f"{key}.R", seg.R, m.nu)
        if j > 0:
            prev = c.segments[j - 1].model
            if prev != seg.model and (prev, seg.model) not in s.projections:
                raise ConfigError(
                    f"{key}.model: no projection from '{prev}' to '{seg.model}' "
                    "in scenario.projections"
                )
    if c.transcription not in TRANSCRIPTIONS:
        raise ConfigError(
            f"controller.transcription: unknown '{c.transcription}', expected one of "
            f"{TRANSCRIPTIONS}"
        )
    if c.boundary_input not in BOUNDARY_INPUTS:
        raise ConfigError(
            f"controller.boundary_input: unknown '{c.boundary_input}', expected one of "
            f"{BOUNDARY_INPUTS}"
        )
    total = sum(seg.steps for seg in c.segments)
    if total > MAX_HORIZON_STEPS:
        raise ConfigError(
            f"controller.segments: {total} horizon steps in all, at most {MAX_HORIZON_STEPS}"
        )
    first = s.models[c.segments[0].model]
    if (first.state_names, first.input_names) != (s.plant.state_names, s.plant.input_names):
        raise ConfigError(
            f"controller.segments[0].model: the first segment must use the plant's states and "
            f"inputs (the plant model '{s.plant.name}'), got '{c.segments[0].model}'"
        )


def variable_count(c, s: Scenario) -> int:
    """The number of variables of the NLP of controller ``c`` (its config, checked by
    :func:`validate_controller`) on scenario ``s``, as :func:`mgmpc.mpc.ocp.build_ocp` lays it
    out, without building anything: every node's state (node 0 and each segment's steps) and
    every input but the last node's; single shooting keeps the inputs only."""
    models = [s.models[seg.model] for seg in c.segments]
    steps = [int(seg.steps) for seg in c.segments]
    inputs = sum(n * m.nu for n, m in zip(steps, models, strict=True))
    inputs += models[0].nu - models[-1].nu
    if c.boundary_input == "free":  # every later segment's first input v_ks: a variable too
        inputs += sum(m.nu for m in models[1:])
    if c.transcription == "single_shooting":
        return inputs
    return models[0].nx + sum(n * m.nx for n, m in zip(steps, models, strict=True)) + inputs


def build_horizon(controller_cfg, scenario: Scenario) -> Horizon:
    """Build the :class:`Horizon` of a ``controller`` config node (or a plain mapping).

    Stage weights default to the model's base weights scaled by ``dt_j / dt_1`` (paper eq.
    qadapt); a segment's explicit ``Q``/``R`` override them. Terminal weights are the model's base
    weights, unscaled, as printed for V_s and V_f.

    Parameters
    ----------
    controller_cfg : DictConfig or mapping
        ``segments`` (each ``model``, ``dt``, ``steps``, optional ``terminal_set`` ("none" or
        "ci"), ``terminal_cost``, ``Q``, ``R``), optional ``scale_weights``,
        ``boundary_stage_cost``, ``boundary_input``. A plain mapping gets the config's defaults
        and checks (one-line :class:`~mgmpc.config.ConfigError`).
    scenario : Scenario
    """
    if not isinstance(controller_cfg, DictConfig):
        controller_cfg = OmegaConf.merge(
            OmegaConf.structured(ControllerConf), {"name": "custom", **dict(controller_cfg)}
        )
        validate_controller(controller_cfg, scenario)
    dt1 = controller_cfg.segments[0].dt
    segments, projections = [], []
    ref_joint = np.concatenate([scenario.x_ref, scenario.u_ref])
    prev_name = None
    for seg in controller_cfg.segments:
        model = scenario.models[seg.model]
        if prev_name is not None:
            P = scenario.projection(prev_name, seg.model)
            projections.append(P)
            ref_joint = P(ref_joint)
        scale = seg.dt / dt1 if controller_cfg.scale_weights else 1.0
        Q = np.asarray(list(seg.Q), float) if seg.Q is not None else model.Q * scale
        R = np.asarray(list(seg.R), float) if seg.R is not None else model.R * scale
        segments.append(
            Segment(
                model=model,
                dt=float(seg.dt),
                steps=int(seg.steps),
                Q=Q,
                R=R,
                terminal_weight=model.Q.copy() if seg.terminal_cost else None,
                ci=seg.terminal_set == "ci",
                ref=ref_joint[: model.nx].copy(),
                input_ref=ref_joint[model.nx :].copy(),
            )
        )
        prev_name = seg.model
    return Horizon(
        tuple(segments),
        tuple(projections),
        bool(controller_cfg.boundary_stage_cost),
        controller_cfg.get("boundary_input", "projected") == "free",
    )


def frozen(a: np.ndarray) -> np.ndarray:
    """``a``, made read-only (layouts and operators shared for a whole run)."""
    a.setflags(write=False)
    return a

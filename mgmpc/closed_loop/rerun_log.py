"""The Rerun recording of one run: ``run.rrd`` in the run directory.

One :class:`RunLog` per run owns a private ``rr.RecordingStream`` (never the global one: a Hydra
multirun with the basic launcher runs every job in one process, and their recordings must not mix).
Data flows one way: :func:`run_closed_loop` hands every :class:`~mgmpc.closed_loop.loop.StepRecord`
to :meth:`RunLog.on_step` *after* the timed solve, so logging never counts in solve time.

:meth:`RunLog.on_step` only keeps the step's numbers; :meth:`RunLog.finish` sends every entity's
steps as columns (``send_columns``), a few calls per run instead of several per step.

The stream is encoded in memory and written by :meth:`RunLog.finish` with
:func:`mgmpc.files.write_owned`: ``run.rrd`` appears only once it is whole (flushed by the OS:
the record's ``summary.json`` holds its checksum), a full disk raises instead of leaving a
truncated file, and a run that crashes leaves no file at all.

Entity layout (what the tests and the blueprint rely on):

- ``world`` (static): :data:`MAP_UP`, the flip that draws p_y upwards
- ``world/obstacles/<name>``, ``world/corridor``, ``world/start``, ``world/target`` (static; a
  moving obstacle's outline per step, with ``world/vehicles/<name>``, a car-sized box)
- ``world/road`` (lane lines, for a scenario with ``lanes``), ``world/ego`` (the ego car as an
  oriented box, for a plant with a heading)
- ``world/robot``, ``world/path``, ``world/input`` (applied input as an arrow)
- ``world/prediction/segment_<j>`` (line plus a marker at every predicted sample)
- ``world/ci_set`` (positions where a segment's control-invariant set applies)
- ``metrics/stage_cost``, ``metrics/cost_cumulative``, ``solver/solve_ms``,
  ``solver/iterations``, ``solver/success``, ``objective/segment_<j>`` (one scalar per step)
"""

from __future__ import annotations

import uuid
import weakref
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from omegaconf import DictConfig, OmegaConf

from mgmpc.closed_loop.loop import StepRecord
from mgmpc.closed_loop.metrics import stage_costs
from mgmpc.closed_loop.recording import enabled
from mgmpc.config import config_hash
from mgmpc.files import write_owned
from mgmpc.mpc.horizon import Horizon
from mgmpc.problem.scenario import Scenario

RRD = "run.rrd"
APP_ID = "mgmpc"  # one application for every run, so merged sweeps share one blueprint
INPUT_SCALE = 0.5  # m of arrow per N (or m/s) of applied input
# Segment colours: detailed first segment warm, coarse/later segments cold and clearly apart.
SEGMENT_COLORS = [(235, 120, 20), (30, 110, 230), (40, 170, 80), (150, 70, 200)]
OBSTACLE_COLOR = (200, 40, 40)
# Drawing only: a car's length and width (m) for the boxes of moving obstacles and of an ego
# vehicle; the OCP knows only the safety ellipses.
CAR = (4.5, 1.8)
# Rerun's 2D views draw y downwards; the map is logged in (p_x, p_y) under this flip of /world,
# so that p_y points up as in the paper's Fig. 2 while the logged values stay p_x, p_y.
MAP_UP = rr.Transform3D(scale=[1.0, -1.0, 1.0])
# Time series (entity -> legend name), one value per closed-loop step.
SERIES = {
    "metrics/stage_cost": "l_s(x_k+1, u_k)",
    "metrics/cost_cumulative": "V* so far",
    "solver/solve_ms": "solve time (ms)",
    "solver/iterations": "iterations",
    "solver/success": "success",
}
# Buffered per step; the cumulative V* and the objective shares are derived in finish().
_PER_STEP = ("metrics/stage_cost", "solver/solve_ms", "solver/iterations", "solver/success")


def recording_name(cfg: DictConfig, identity: str) -> str:
    """Name shown in the viewer's recording list: row, initial guess and short config hash."""
    return f"{cfg.controller.name} [{cfg.guess.strategy}] {identity[:8]}"


def _flat(node, prefix: str = "") -> dict[str, str]:
    """Dotted keys -> printable values of a (resolved) config container."""
    if isinstance(node, dict):
        items = node.items()
    elif isinstance(node, list) and any(isinstance(v, dict | list) for v in node):
        items = ((str(i), v) for i, v in enumerate(node))
    else:
        return {prefix: str(node)}
    out = {}
    for k, v in items:
        out |= _flat(v, f"{prefix}.{k}" if prefix else str(k))
    return out


def _ellipse(a: float, b: float, x: float, y: float, n: int = 72) -> np.ndarray:
    phi = np.linspace(0.0, 2.0 * np.pi, n + 1)  # closed: last point repeats the first
    return np.column_stack([x + a * np.cos(phi), y + b * np.sin(phi)])


def _box(centre, heading: float, size=CAR) -> np.ndarray:
    """Closed outline of a box of ``size`` (length, width) at ``centre``, turned by ``heading``."""
    hl, hw = size[0] / 2, size[1] / 2
    corners = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw], [hl, hw]])
    c, s = np.cos(heading), np.sin(heading)
    return np.asarray(centre, float) + corners @ np.array([[c, s], [-s, c]])


def _discard(rec: rr.RecordingStream, stream: rr.BinaryStream) -> None:
    """Close the stream of a run that never finished; its bytes are read and dropped (rerun
    warns about a stream closed unread)."""
    try:
        stream.read(flush=True, flush_timeout_sec=2.0)
    except Exception:  # a stream that cannot flush in time: dropped all the same
        pass
    rec.disconnect()


def blueprint() -> rrb.Blueprint:
    """Default layout: the 2-D map large, the time series stacked beside it, timeline ``step``.

    The viewer keeps one blueprint per application, shared by every run of a merged sweep, so
    nothing in it depends on one run's horizon.

    Returns
    -------
    rrb.Blueprint
    """
    # One series per view: its name says what it is, a legend would only cover the line.
    hidden = rrb.PlotLegend(visible=False)
    series = [
        rrb.TimeSeriesView(origin="/metrics/stage_cost", name="stage cost l_s", plot_legend=hidden),
        rrb.TimeSeriesView(
            origin="/metrics/cost_cumulative", name="cumulative V*", plot_legend=hidden
        ),
        rrb.TimeSeriesView(origin="/solver/solve_ms", name="solve time (ms)", plot_legend=hidden),
        rrb.TimeSeriesView(origin="/solver/iterations", name="iterations", plot_legend=hidden),
        rrb.TimeSeriesView(
            origin="/solver/success", name="solver success (0/1)", plot_legend=hidden
        ),
        rrb.TimeSeriesView(
            origin="/objective",
            name="objective share per segment",
            plot_legend=rrb.PlotLegend(corner="RightTop"),  # the shares fall towards the end
        ),
    ]
    return rrb.Blueprint(
        rrb.Horizontal(
            # origin "/", not "/world": the view then applies MAP_UP, logged on /world
            rrb.Spatial2DView(origin="/", contents="/world/**", name="map (p_x right, p_y up)"),
            # four plots tall enough for their axes' numbers (six were not), the solver's
            # success and the objective's shares a tab away
            rrb.Vertical(*series[:4], rrb.Tabs(*series[4:][::-1])),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="step", play_state="following"),
        rrb.SelectionPanel(state="collapsed"),
        collapse_panels=False,
    )


class RunLog:
    """The recording of one closed loop; a disabled log ignores every call.

    Parameters
    ----------
    cfg : DictConfig
        The run's composed config (name, properties, ``logging.rerun``).
    scenario : Scenario
        Obstacles, start, target and the plant used for stage cost and bounds.
    horizon : Horizon
        Segments of the prediction (colours, CI sets, objective shares).
    run_dir : Path
        Where ``run.rrd`` goes.
    plant_dt : float
        Plant step (s), for the ``time`` timeline.
    identity : str, optional
        The run's config hash (its identity in ``summary.json``); computed from ``cfg`` if not
        given.
    resolved : dict, optional
        ``cfg`` resolved to plain data, if the caller has it already.
    """

    def __init__(
        self,
        cfg: DictConfig,
        scenario: Scenario,
        horizon: Horizon,
        run_dir: Path,
        plant_dt: float,
        identity: str | None = None,
        resolved: dict | None = None,
    ) -> None:
        self.path = Path(run_dir) / RRD
        self.enabled = enabled(cfg)
        self._scenario, self._horizon, self._dt = scenario, horizon, float(plant_dt)
        self._steps: list[int] = []
        self._xy: list[np.ndarray] = []  # the robot at every step, and where the last input took it
        self._inputs: list[np.ndarray] = []
        self._headings: list[float] = []
        self._plans: list[list[np.ndarray]] = []  # per step: each segment's predicted positions
        self._series: dict[str, list[float]] = {k: [] for k in _PER_STEP}
        self._shares: list[np.ndarray] = []
        self._last: StepRecord | None = None
        if not self.enabled:
            return
        identity = identity or config_hash(cfg)
        # default_enabled=True: the RERUN env var was already honoured by `enabled`.
        self.rec = rr.RecordingStream(APP_ID, recording_id=uuid.uuid4())
        self.rec.set_log_time_enabled(False)  # wall-clock stamps would only clutter the timelines
        self._stream = self.rec.binary_stream()
        self._finalizer = weakref.finalize(self, _discard, self.rec, self._stream)
        # what rr.save(default_blueprint=...) sends: the layout used until the user changes it
        self.rec.send_blueprint(blueprint(), make_active=False, make_default=True)
        self.rec.send_recording_name(recording_name(cfg, identity))
        self._properties(cfg, identity, resolved)
        self._static()

    # --- static content ---------------------------------------------------------------------

    def _properties(self, cfg: DictConfig, identity: str, resolved: dict | None) -> None:
        data = dict(resolved) if resolved is not None else OmegaConf.to_container(cfg, resolve=True)
        data.pop("hydra", None)
        self.rec.send_property(
            "run",
            rr.AnyValues(
                controller=cfg.controller.name,
                guess=cfg.guess.strategy,
                config_hash=identity,
                **{k: str(v) for k, v in self._horizon.describe().items()},
            ),
        )
        # Every leaf of the composed config, dotted keys as in a Hydra override.
        self.rec.send_property("config", rr.AnyValues(**_flat(data)))

    def _static(self) -> None:
        s, rec = self._scenario, self.rec
        rec.log("world", MAP_UP, static=True)
        for i, ob in enumerate(s.obstacles):
            name = ob.name or f"obstacle_{i}"
            if ob.moving:  # logged where it is at every step (on_step)
                continue
            rec.log(
                f"world/obstacles/{name}",
                rr.LineStrips2D(
                    [_ellipse(ob.a, ob.b, ob.x, ob.y)],
                    colors=[OBSTACLE_COLOR],
                    radii=[0.05],
                    labels=[name],
                    show_labels=True,
                ),
                static=True,
            )
        plant = s.plant
        px, py = plant.position
        start, target = s.x0[[px, py]], s.x_ref[[px, py]]
        x_lo, x_hi = min(start[0], target[0]) - 2.0, max(start[0], target[0]) + 2.0
        y_lo, y_hi = plant.state_lower[py], plant.state_upper[py]
        if not s.lanes:  # a road's lanes are drawn by _road once the path's extent is known
            rec.log(
                "world/corridor",
                rr.LineStrips2D(
                    [[[x_lo, y_lo], [x_hi, y_lo]], [[x_lo, y_hi], [x_hi, y_hi]]],
                    colors=[(120, 120, 120)],
                    radii=[0.04],
                    labels=[f"p_y = {y_lo:g}", f"p_y = {y_hi:g}"],
                    show_labels=True,
                ),
                static=True,
            )
        rec.log(
            "world/start",
            rr.Points2D([start], radii=[0.25], colors=[(90, 90, 90)], labels=["start"]),
            static=True,
        )
        rec.log(
            "world/target",
            rr.Points2D([target], radii=[0.25], colors=[(20, 160, 60)], labels=["target"]),
            static=True,
        )
        self._style()

    def _style(self) -> None:
        """Colours, sizes and labels, logged once as static so a step only sends coordinates."""
        rec = self.rec
        dark = (20, 20, 20)
        rec.log(
            "world/robot",
            rr.Points2D.from_fields(radii=[0.2], colors=[dark], draw_order=40),
            static=True,
        )
        rec.log(
            "world/path",
            rr.LineStrips2D.from_fields(radii=[0.04], colors=[dark], draw_order=20),
            static=True,
        )
        rec.log(
            "world/input",
            rr.Arrows2D.from_fields(
                radii=[0.05],
                colors=[(200, 0, 120)],
                labels=[f"applied input ({INPUT_SCALE:g} m per unit)"],
                show_labels=False,
                draw_order=45,
            ),
            static=True,
        )
        ci_labels = []
        for j, seg in enumerate(self._horizon.segments):
            color = SEGMENT_COLORS[j % len(SEGMENT_COLORS)]
            label = f"segment {j}: {seg.model.name}, {seg.steps} x {seg.dt:g} s"
            rec.log(
                f"world/prediction/segment_{j}",
                rr.LineStrips2D.from_fields(
                    colors=[color], radii=[0.03], labels=[label], show_labels=False, draw_order=30
                ),
                rr.Points2D.from_fields(colors=[color], radii=[0.09], draw_order=31),
                static=True,
            )
            rec.log(
                f"objective/segment_{j}",
                rr.SeriesLines(colors=[color], names=[f"segment {j} ({seg.model.name})"]),
                static=True,
            )
            if seg.ci:
                ci_labels.append(f"CI set, end of segment {j}")
        if ci_labels:
            rec.log(
                "world/ci_set",
                rr.Points2D.from_fields(
                    radii=[0.18],
                    colors=[(250, 200, 0)],
                    labels=ci_labels,
                    show_labels=False,
                    draw_order=35,
                ),
                static=True,
            )
        for path, name in SERIES.items():
            rec.log(path, rr.SeriesLines(names=[name]), static=True)

    # --- per step: kept here, sent as columns by finish() ----------------------------------

    def on_step(self, r: StepRecord) -> None:
        """Keep one closed-loop step; pass as ``run_closed_loop(..., on_step=log.on_step)``.

        Parameters
        ----------
        r : StepRecord
            The step just taken (called after the timed solve).
        """
        if not self.enabled:
            return
        s, plant = self._scenario, self._scenario.plant
        self._steps.append(r.step)
        self._xy.append(r.x[list(plant.position)])
        self._inputs.append(INPUT_SCALE * np.asarray(r.u[:2], float))
        if getattr(plant, "heading_index", None) is not None:
            self._headings.append(float(r.x[plant.heading_index]))
        self._plans.append(
            [
                r.plan.states[j][:, list(seg.model.position)]
                for j, seg in enumerate(self._horizon.segments)
            ]
        )
        X = np.array([r.x, r.x_next])
        stage = float(stage_costs(X, r.u[None, :], plant, s.x_ref, s.u_ref)[0][0])
        res = r.result
        self._series["metrics/stage_cost"].append(stage)
        self._series["solver/solve_ms"].append(1e3 * res.solve_time)
        self._series["solver/iterations"].append(float(res.iterations))
        self._series["solver/success"].append(float(res.success))
        self._shares.append(np.asarray(r.cost_terms, float))
        self._last = r

    def _index(self, steps) -> list:
        steps = np.asarray(steps, dtype=np.int64)
        return [
            rr.TimeColumn("step", sequence=steps),
            rr.TimeColumn("time", duration=steps * self._dt),
        ]

    def _strips(self, path: str, strips: list[np.ndarray], steps, **style) -> None:
        """One line strip per step on ``path``; ``style`` (colors, radii, labels) on every row."""
        n = len(strips)
        fields = {k: [v] * n for k, v in style.items()}
        cols = rr.LineStrips2D.columns(strips=strips, **fields).partition([1] * n)
        self.rec.send_columns(path, indexes=self._index(steps), columns=cols)

    def _send_map(self) -> None:
        """The robot, its path, the applied inputs, the plans, CI points and moving things."""
        rec, h = self.rec, self._horizon
        steps, rows = self._steps, [*self._steps, self._steps[-1] + 1]
        xy = np.array(self._xy)
        n = len(rows)
        rec.send_columns(
            "world/robot",
            indexes=self._index(rows),
            columns=rr.Points2D.columns(positions=xy).partition([1] * n),
        )
        # The whole path at each step (quadratic in steps, ~1 300 points for 50): a latest-at
        # query then shows exactly the path up to the selected step.
        self._strips("world/path", [xy[: k + 1] for k in range(n)], rows)
        m = len(steps)
        rec.send_columns(
            "world/input",
            indexes=self._index(steps),
            columns=rr.Arrows2D.columns(origins=xy[:m], vectors=np.array(self._inputs)).partition(
                [1] * m
            ),
        )
        ci_xy = []
        for j, seg in enumerate(h.segments):
            plans = [p[j] for p in self._plans]
            # Line and sample markers on one entity: the markers show the non-uniform spacing.
            rec.send_columns(
                f"world/prediction/segment_{j}",
                indexes=self._index(steps),
                columns=[
                    *rr.LineStrips2D.columns(strips=plans).partition([1] * m),
                    *rr.Points2D.columns(positions=np.concatenate(plans)).partition(
                        [len(p) for p in plans]
                    ),
                ],
            )
            if seg.ci:
                ci_xy.append(np.array([p[-1] for p in plans]))
        if ci_xy:
            pts = np.stack(ci_xy, axis=1)  # step x CI segment x 2
            rec.send_columns(
                "world/ci_set",
                indexes=self._index(steps),
                columns=rr.Points2D.columns(positions=pts.reshape(-1, 2)).partition(
                    [pts.shape[1]] * m
                ),
            )
        if self._headings:
            boxes = [_box(p, hd) for p, hd in zip(xy[:m], self._headings, strict=True)]
            self._strips("world/ego", boxes, steps, colors=(20, 20, 20), radii=0.06)
        self._moving_obstacles(rows)

    def _moving_obstacles(self, rows: list[int]) -> None:
        """Every moving obstacle's outline and a car-sized box where it is at each step."""
        for i, ob in enumerate(self._scenario.obstacles):
            if not ob.moving:
                continue
            name = ob.name or f"obstacle_{i}"
            centres = [ob.centre(k * self._dt) for k in rows]
            self._strips(
                f"world/obstacles/{name}",
                [_ellipse(ob.a, ob.b, cx, cy) for cx, cy in centres],
                rows,
                colors=OBSTACLE_COLOR,
                radii=0.05,
                labels=name,
                show_labels=True,
            )
            heading = float(np.arctan2(ob.vy, ob.vx))
            self._strips(
                f"world/vehicles/{name}",
                [_box(c, heading) for c in centres],
                rows,
                colors=(120, 30, 30),
                radii=0.06,
            )

    def _road(self, x_hi: float) -> None:
        """Lane lines (between the lane centres) and road edges from the start to ``x_hi``."""
        lanes = np.asarray(self._scenario.lanes, float)
        if lanes.size < 1:
            return
        half = (np.diff(lanes).min() / 2) if lanes.size > 1 else 1.75
        lines = np.concatenate(
            [[lanes[0] - half], (lanes[1:] + lanes[:-1]) / 2, [lanes[-1] + half]]
        )
        x_lo = float(self._scenario.x0[self._scenario.plant.position[0]]) - 10.0
        self.rec.log(
            "world/road",
            rr.LineStrips2D([[[x_lo, y], [x_hi, y]] for y in lines], colors=[(150, 150, 150)],
                            radii=[0.05]),
            static=True,
        )  # fmt: skip

    def _send_series(self) -> None:
        steps = np.asarray(self._steps, dtype=np.int64)
        index = self._index(steps)
        series = {k: np.asarray(v, float) for k, v in self._series.items()}
        series["metrics/cost_cumulative"] = np.cumsum(series["metrics/stage_cost"])
        shares = np.array(self._shares).reshape(len(steps), -1)
        for j in range(shares.shape[1]):
            series[f"objective/segment_{j}"] = shares[:, j]
        for path, values in series.items():
            self.rec.send_columns(path, indexes=index, columns=rr.Scalars.columns(scalars=values))

    def discard(self) -> None:
        """Drop the recording of a run that does not finish (nothing is written)."""
        if self.enabled:
            self._finalizer()

    def finish(self) -> Path | None:
        """Log the final state, close the stream and write it to ``run.rrd``.

        Returns
        -------
        Path or None
            The written ``run.rrd`` (its SHA-256 in ``sha256``), or None when logging is
            disabled.
        """
        if not self.enabled:
            return None
        if self._last is not None:  # and where the last applied input took the robot
            self._xy.append(self._last.x_next[list(self._scenario.plant.position)])
            self._send_map()
            self._send_series()
            self._road(max(p[0] for p in self._xy) + 30.0)
        self.rec.flush()
        data = self._stream.read(flush=True)
        self.rec.disconnect()
        self._finalizer.detach()
        # left to the OS to flush, like the record's other files: summary.json's checksums
        self.sha256 = write_owned(self.path, data or b"", durable=False)
        return self.path

"""run.rrd: written by a short run, read back with the pinned SDK's CLI and RRD reader."""

from __future__ import annotations

import gc
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import make_cfg, make_problem
from rerun.chunk import RrdReader

from mgmpc.closed_loop.loop import run_closed_loop
from mgmpc.closed_loop.rerun_log import RRD, SERIES, RunLog
from mgmpc.pipeline import run

RERUN = Path(sys.executable).parent / "rerun"
STEPS = 5


def rerun_cli(*args: str) -> str:
    out = subprocess.run([str(RERUN), *args], capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    return out.stdout + out.stderr  # `verify` reports on stderr


def entities(path: Path) -> dict[str, dict[str, list]]:
    """entity -> {"static": [record batches], "temporal": [record batches]} of the recording."""
    out: dict[str, dict[str, list]] = {}
    for chunk in RrdReader(path).stream().to_chunks():
        kind = "static" if chunk.is_static else "temporal"
        entry = out.setdefault(chunk.entity_path, {"static": [], "temporal": []})
        entry[kind].append(chunk.to_record_batch())
    return out


def temporal(ent: dict, column: str) -> pd.DataFrame:
    """Rows of ``column`` on the ``step`` timeline, sorted by step."""
    frames = [
        pd.DataFrame({"step": rb.column("step").to_pylist(), column: rb.column(column).to_pylist()})
        for rb in ent["temporal"]
        if column in rb.schema.names
    ]
    return pd.concat(frames).sort_values("step", ignore_index=True)


@pytest.fixture(scope="module")
def proposed_run(tmp_path_factory):
    """A 5-step run of the proposed row through ``mgmpc.pipeline.run`` (logging on)."""
    run_dir = tmp_path_factory.mktemp("proposed")
    cfg = make_cfg("controller=proposed", f"closed_loop.steps={STEPS}", "logging.rerun=true")
    summary = run(cfg, run_dir)
    return run_dir, summary, entities(run_dir / RRD)


def test_run_writes_a_verified_recording_with_the_expected_entities(proposed_run):
    run_dir, _, _ = proposed_run
    rrd = run_dir / RRD
    assert rrd.is_file() and not list(run_dir.glob(f".{RRD}.*"))  # renamed, no temp left
    assert "verified without error" in rerun_cli("rrd", "verify", str(rrd))
    printed = rerun_cli("rrd", "print", str(rrd))
    paths = set(re.findall(r" - (/\S+) - data columns", printed))
    expected = {
        "/world",
        "/world/obstacles/circle",
        "/world/obstacles/ellipse",
        "/world/corridor",
        "/world/start",
        "/world/target",
        "/world/robot",
        "/world/path",
        "/world/input",
        "/world/ci_set",
        "/world/prediction/segment_0",
        "/world/prediction/segment_1",
        "/objective/segment_0",
        "/objective/segment_1",
        *(f"/{p}" for p in SERIES),
    }
    assert expected <= paths, expected - paths
    assert "/world/prediction/segment_2" not in paths


@pytest.mark.parametrize(("segment", "n_points"), [(0, 10 + 1), (1, 3 + 1)])
def test_one_prediction_per_step_and_segment(proposed_run, segment, n_points):
    run_dir, _, ents = proposed_run
    ent = ents[f"/world/prediction/segment_{segment}"]
    points = temporal(ent, "Points2D:positions")
    strips = temporal(ent, "LineStrips2D:strips")
    assert points["step"].tolist() == list(range(STEPS))
    assert [len(p) for p in points["Points2D:positions"]] == [n_points] * STEPS  # markers
    assert [len(s[0]) for s in strips["LineStrips2D:strips"]] == [n_points] * STEPS  # one line
    # the same positions as predictions.parquet, node by node (float32 in the recording)
    pred = pd.read_parquet(run_dir / "predictions.parquet")
    for step, pos in zip(points["step"], points["Points2D:positions"], strict=True):
        rows = pred[(pred.step == step) & (pred.segment == segment)].sort_values("node")
        np.testing.assert_allclose(pos, rows[["p_x", "p_y"]].to_numpy(), atol=1e-5)
    colors = {tuple(rb.column("Points2D:colors").to_pylist()[0]) for rb in ent["static"]}
    assert len(colors) == 1


def test_segments_have_different_colours(proposed_run):
    _, _, ents = proposed_run
    colors = [
        ents[f"/world/prediction/segment_{j}"]["static"][0].column("Points2D:colors").to_pylist()
        for j in (0, 1)
    ]
    assert colors[0] != colors[1]


def test_scalar_series_have_one_value_per_step(proposed_run):
    run_dir, summary, ents = proposed_run
    steps = pd.read_parquet(run_dir / "steps.parquet")
    values = {}
    for path in [*SERIES, "objective/segment_0", "objective/segment_1"]:
        df = temporal(ents[f"/{path}"], "Scalars:scalars")
        assert df["step"].tolist() == list(range(STEPS)), path
        assert all(len(v) == 1 for v in df["Scalars:scalars"]), path
        values[path] = np.array([v[0] for v in df["Scalars:scalars"]])
    np.testing.assert_allclose(values["metrics/stage_cost"], steps["stage_cost"])
    np.testing.assert_allclose(values["metrics/cost_cumulative"][-1], summary["cost"])
    np.testing.assert_allclose(values["solver/solve_ms"], 1e3 * steps["solve_time_s"])
    np.testing.assert_array_equal(values["solver/iterations"], steps["iterations"])
    np.testing.assert_array_equal(values["solver/success"], steps["success"].astype(float))
    for j in (0, 1):
        np.testing.assert_allclose(
            values[f"objective/segment_{j}"], steps[f"objective_segment_{j}"]
        )


def test_static_scene_name_and_config_properties(proposed_run):
    _, summary, ents = proposed_run
    for name in ("circle", "ellipse"):
        ent = ents[f"/world/obstacles/{name}"]
        assert not ent["temporal"] and ent["static"]
        rb = ent["static"][0]
        assert rb.column("LineStrips2D:labels").to_pylist() == [[name]]
        strip = np.array(rb.column("LineStrips2D:strips").to_pylist()[0][0])
        np.testing.assert_allclose(strip[0], strip[-1], atol=1e-6)  # a closed outline
    corridor = ents["/world/corridor"]["static"][0].column("LineStrips2D:strips").to_pylist()[0]
    assert sorted({p[1] for strip in corridor for p in strip}) == [-5.0, 5.0]
    name = ents["/__properties"]["static"]
    names = [
        rb.column("RecordingInfo:name").to_pylist()
        for rb in name
        if "RecordingInfo:name" in rb.schema.names
    ]
    assert names == [[[f"proposed [shifted] {summary['config_hash'][:8]}"]]]
    run_props = ents["/__properties/run"]["static"][0]
    assert run_props.column("config_hash").to_pylist() == [[summary["config_hash"]]]
    config = ents["/__properties/config"]["static"][0]
    assert config.column("controller.name").to_pylist() == [["proposed"]]
    assert config.column("closed_loop.steps").to_pylist() == [[str(STEPS)]]


@pytest.mark.parametrize("how", ["config", "env"])
def test_logging_off_writes_no_file(tmp_path, monkeypatch, how):
    overrides = ["controller=standard_n10", "closed_loop.steps=2"]
    if how == "config":
        overrides.append("logging.rerun=false")
    else:
        monkeypatch.setenv("RERUN", "off")
    run(make_cfg(*overrides), tmp_path)
    assert json.loads((tmp_path / "summary.json").read_text())["complete"] is True
    assert not (tmp_path / RRD).exists()
    assert not list(tmp_path.glob(f".{RRD}*"))


def test_unfinished_log_leaves_no_run_rrd(tmp_path):
    """The recording is encoded in memory: nothing is on disk before finish() writes it whole."""
    cfg, scenario, horizon, ocp = make_problem("controller=proposed", "logging.rerun=true")
    log = RunLog(cfg, scenario, horizon, tmp_path, 0.2)
    run_closed_loop(ocp, scenario, 2, 0.2, on_step=log.on_step)  # a run that dies before finish()
    assert not list(tmp_path.iterdir())
    del log
    gc.collect()
    assert not list(tmp_path.iterdir())


def test_recording_carries_the_default_blueprint(proposed_run):
    run_dir, _, _ = proposed_run
    reader = RrdReader(run_dir / RRD)
    (bp,) = reader.blueprints()
    assert bp.application_id == reader.recordings()[0].application_id == "mgmpc"
    views, shares, timeline = {}, None, None
    for chunk in reader.stream(store=bp).to_chunks():
        rb = chunk.to_record_batch()
        cols = rb.schema.names
        if "ViewBlueprint:class_identifier" in cols:
            kind = rb.column("ViewBlueprint:class_identifier").to_pylist()[0][0]
            origin = rb.column("ViewBlueprint:space_origin").to_pylist()[0][0]
            views.setdefault(kind, set()).add(origin)
        if "ContainerBlueprint:col_shares" in cols:
            shares = rb.column("ContainerBlueprint:col_shares").to_pylist()[0]
        if "TimePanelBlueprint:timeline" in cols:
            timeline = rb.column("TimePanelBlueprint:timeline").to_pylist()[0][0]
    assert views["2D"] == {"/"}  # above /world, so the view applies the flip logged there
    assert views["TimeSeries"] == {f"/{p}" for p in SERIES} | {"/objective"}
    assert shares == [3.0, 2.0]  # the map takes the larger column
    assert timeline == "step"


def test_vehicle_recording_moves_the_cars_and_draws_the_road(tmp_path):
    cfg = make_cfg("scenario=vehicle", "controller=vehicle/proposed", "closed_loop.steps=3",
                   "logging.rerun=true")  # fmt: skip
    run(cfg, tmp_path)
    ents = entities(tmp_path / RRD)
    assert ents["/world/road"]["static"] and not ents["/world/road"]["temporal"]
    for name in ("/world/obstacles/A", "/world/vehicles/A", "/world/ego"):
        assert ents[name]["temporal"] and not ents[name]["static"], name
    # car A drives at 18 m/s: its outline moves 3.6 m in x per 0.2 s step
    strips = temporal(ents["/world/obstacles/A"], "LineStrips2D:strips")
    centres = [np.mean(np.asarray(s[0])[:-1, 0]) for s in strips["LineStrips2D:strips"]]
    np.testing.assert_allclose(np.diff(centres), 18.0 * 0.2, atol=1e-6)


def _drawn_y(ents: dict, entity: str, column: str) -> np.ndarray:
    """Screen-down coordinate of an entity's points as Rerun's 2D view draws them: the logged
    y through the scale of every Transform3D logged on the entity's ancestors."""
    rb = ents[entity]["static"][0]
    pts = np.array([p for strip in rb.column(column).to_pylist()[0] for p in strip], float)
    y_scale = 1.0
    parts = entity.strip("/").split("/")
    for i in range(len(parts)):
        parent = ents.get("/" + "/".join(parts[: i + 1]), {"static": []})
        for batch in parent["static"]:
            if "Transform3D:scale" in batch.schema.names:
                y_scale *= batch.column("Transform3D:scale").to_pylist()[0][0][1]
    return y_scale * pts[:, 1]


def test_map_is_drawn_with_p_y_up(proposed_run):
    """Read from the recording: what lies higher in p_y is drawn higher (smaller screen y) in the
    2D view, as in the paper's Fig. 2; the logged values themselves stay (p_x, p_y)."""
    _, _, ents = proposed_run
    circle = _drawn_y(ents, "/world/obstacles/circle", "LineStrips2D:strips")
    ellipse = _drawn_y(ents, "/world/obstacles/ellipse", "LineStrips2D:strips")
    assert ellipse.mean() < circle.mean()  # the ellipse (centre p_y = 1.3) above the circle
    corridor = ents["/world/corridor"]["static"][0]
    labels = corridor.column("LineStrips2D:labels").to_pylist()[0]
    drawn = _drawn_y(ents, "/world/corridor", "LineStrips2D:strips").reshape(2, 2)[:, 0]
    top = labels[int(np.argmin(drawn))]
    assert top == "p_y = 5"
    logged = np.array(corridor.column("LineStrips2D:strips").to_pylist()[0])[:, 0, 1]
    assert sorted(logged) == [-5.0, 5.0]  # values as p_y, only the drawing is flipped

"""Mistakes a newcomer makes on the command line, each answered by mgmpc's own one line (exit 2,
before any work) that says what would work: a mistyped key with the closest valid keys, a
segment appended key by key with the whole list written out, a controller of another
scenario's models, a preset started without -m."""

from __future__ import annotations

import re

import pytest
from conftest import run_python

import mgmpc
from mgmpc.config import ConfigError

PROPOSED = (
    "{model: detailed, dt: 0.2, steps: 10, terminal_set: ci}, "
    "{model: coarse, dt: 0.4, steps: 3, terminal_set: ci, Q: [2.0, 10.0], R: [0.02, 0.02]}"
)
VEHICLE_ROWS = (
    "vehicle/gran, vehicle/nush, vehicle/proposed, vehicle/standard_long, vehicle/standard_short"
)
MISTAKES = {
    "mistyped-key": (
        ["controller.segmens.1.dt=0.6"],
        "controller.segmens: unknown key; did you mean controller.segments? controller has "
        "name, label, segments, scale_weights, boundary_stage_cost, scenario_parameters, "
        "transcription, boundary_input, params",
    ),
    "third-segment-by-key": (
        ["controller=proposed", "controller.segments.2.dt=0.8"],
        "controller.segments.2: the horizon has 2 segments (0 to 1), and a segment is not added "
        f"key by key: give the whole list, 'controller.segments=[{PROPOSED}, "
        "{model: <model>, steps: <steps>, dt: 0.8}]'",
    ),
    "third-segment-appended": (
        ["controller=proposed", "+controller.segments.2={model: coarse, dt: 0.8, steps: 2}"],
        "controller.segments.2: the horizon has 2 segments (0 to 1), and a segment is not added "
        f"key by key: give the whole list, 'controller.segments=[{PROPOSED}, "
        "{model: coarse, dt: 0.8, steps: 2}]'",
    ),
    "controller-of-the-paper-on-the-motorway": (
        ["scenario=vehicle", "controller=proposed"],
        "controller=proposed is a controller of the paper's scenario (scenario=paper), not of "
        f"scenario=vehicle: scenario=vehicle's controllers are {VEHICLE_ROWS}",
    ),
    "vehicle-controller-in-the-paper": (
        ["controller=vehicle/proposed"],
        "controller=vehicle/proposed is a controller of scenario=vehicle, not of scenario=paper: "
        "scenario=paper's controllers are gran, h_gran, h_proposed, h_standard, nush, proposed, "
        "proposed_6x04, standard_n10, standard_n13, standard_n16, standard_n8_dt04",
    ),
    "new-key-of-a-free-mapping": (
        ["solver.options.max_cpu_time=10"],
        "solver.options.max_cpu_time: not in the composed config; did you mean "
        "solver.options.max_iter? solver.options has max_iter, tol, acceptable_tol, mu_strategy; "
        "a new key of this mapping is added with +solver.options.max_cpu_time=10",
    ),
}


@pytest.mark.parametrize("name", sorted(MISTAKES))
def test_a_mistake_gets_one_line_saying_what_works(name, tmp_path):
    overrides, line = MISTAKES[name]
    proc = run_python("-m", "mgmpc", *overrides, f"hydra.run.dir={tmp_path}/run")
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == f"mgmpc: error: {line}\n"
    assert not (tmp_path / "run" / "steps.parquet").exists()


def test_the_list_the_segment_line_gives_composes_to_three_segments():
    line = MISTAKES["third-segment-appended"][1]
    override = re.search(r"'(controller\.segments=.*)'$", line).group(1)
    cfg = mgmpc.compose("controller=proposed", override)
    assert [s.dt for s in cfg.controller.segments] == [0.2, 0.4, 0.8]


def test_the_api_refuses_a_controller_of_another_scenario_too():
    with pytest.raises(ConfigError, match=r"^controller=proposed is a controller of the paper"):
        mgmpc.compose("scenario=vehicle", "controller=proposed")
    cfg = mgmpc.compose("scenario=vehicle", "controller=vehicle/proposed")
    assert cfg.controller.name == "v_proposed" and "hydra" not in cfg


def test_a_preset_without_minus_m_runs_as_the_sweep_it_is(tmp_path):
    # a bad value every job shares is refused once, before any job of the parallel launcher
    # starts (mgmpc.callbacks.SweepCheck): enough to see that it is a sweep
    proc = run_python(
        "-m", "mgmpc", "experiment=weights", "closed_loop.steps=0", f"hydra.sweep.dir={tmp_path}"
    )
    assert proc.returncode == 2, proc.stderr
    assert f"sweep of 24 runs into {tmp_path}" in proc.stdout + proc.stderr
    assert proc.stderr == "mgmpc: error: closed_loop.steps: must be >= 1 and <= 10000, got 0\n"
    assert not list(tmp_path.glob("*/.hydra")), "a job was launched"

import numpy as np
import pytest
from conftest import make_cfg, make_problem
from omegaconf import OmegaConf

from mgmpc.config import ConfigError
from mgmpc.mpc.horizon import build_horizon
from mgmpc.problem.scenario import build_scenario


def test_projection_takes_positions_and_velocities():
    _, _scenario, horizon, _ = make_problem("controller=proposed")
    P = horizon.projections[0]
    x, u = np.array([1.0, 2.0, 3.0, 4.0]), np.array([5.0, 6.0])
    np.testing.assert_array_equal(P(np.concatenate([x, u])), [1.0, 3.0, 2.0, 4.0])
    # the lift back restores the detailed state and sets the force to zero
    np.testing.assert_allclose(horizon.map_joint([1.0, 3.0, 2.0, 4.0], 1, 0), [1, 2, 3, 4, 0, 0])


def test_coarse_reference_follows_from_projection():
    _, _, horizon, _ = make_problem("controller=gran")
    np.testing.assert_array_equal(horizon.segments[1].ref, [20.0, 0.0])


def test_dt_scaled_weights_equal_the_printed_proposed_weights():
    _, _, explicit, _ = make_problem("controller=proposed")
    _, _, scaled, _ = make_problem(
        "controller=proposed", "controller.segments.1.Q=null", "controller.segments.1.R=null"
    )
    for h in (explicit, scaled):
        np.testing.assert_allclose(h.segments[1].Q, [2.0, 10.0])
        np.testing.assert_allclose(h.segments[1].R, [0.02, 0.02])
    np.testing.assert_allclose(explicit.segments[1].terminal_weight, [1.0, 5.0])  # unscaled V_f


def test_nush_second_segment_weights_doubled_and_scaling_switch():
    _, _, h, _ = make_problem("controller=nush")
    np.testing.assert_allclose(h.segments[1].Q, [2, 0, 10, 0])
    np.testing.assert_allclose(h.segments[1].R, [0.2, 0.2])
    assert h.segments[0].terminal_weight is None
    _, _, h_off, _ = make_problem("controller=nush", "controller.scale_weights=false")
    np.testing.assert_allclose(h_off.segments[1].Q, [1, 0, 5, 0])


def test_gran_weights_unscaled_with_equal_steps():
    _, _, h, _ = make_problem("controller=gran")
    np.testing.assert_allclose(h.segments[1].Q, [1.0, 5.0])


@pytest.mark.parametrize(
    "row, start, covered",
    [
        ("standard_n10", [0, 10], 2.0),
        ("proposed", [0, 10, 13], 3.2),
        ("gran", [0, 10, 16], 3.2),
        ("nush", [0, 10, 13], 3.2),
        ("standard_n8_dt04", [0, 8], 3.2),
    ],
)
def test_node_grid(row, start, covered):
    _, _, h, _ = make_problem(f"controller={row}")
    np.testing.assert_array_equal(h.start, start)
    assert h.times[-1] == pytest.approx(covered)
    if len(start) == 3:
        ks = start[1]
        assert h.segment_of_node(ks) == 0 and h.segment_after_node(ks) == 1
        assert h.is_boundary(ks) and not h.is_boundary(ks - 1)


def test_three_segments_are_accepted():
    _, _, h, ocp = make_problem(
        "controller=proposed",
        "controller.segments=[{model: detailed, dt: 0.2, steps: 10, terminal_set: ci},"
        "{model: coarse, dt: 0.4, steps: 3}, {model: coarse, dt: 0.8, steps: 2, terminal_set: ci}]",
    )
    assert len(h.segments) == 3
    assert h.times[-1] == pytest.approx(2.0 + 1.2 + 1.6)
    plan = ocp.unpack(np.zeros(ocp.n_vars))
    assert [len(s) for s in plan.states] == [11, 4, 3]


def test_node_membership_of_the_proposed_grid():
    _, _, h, _ = make_problem("controller=proposed")
    assert h.n_nodes == 14
    assert [h.segment_of_node(k) for k in range(14)] == [0] * 11 + [1] * 3
    assert [h.segment_after_node(k) for k in range(13)] == [0] * 10 + [1] * 3
    assert [k for k in range(14) if h.is_boundary(k)] == [10]
    np.testing.assert_allclose(h.times, [0.2 * k for k in range(11)] + [2.4, 2.8, 3.2])
    for frozen_array in (h.start, h.times):
        with pytest.raises(ValueError, match="read-only"):
            frozen_array[0] = 1.0


def test_map_joint_across_three_segments():
    _, _, h, _ = make_problem(
        "controller=proposed",
        "controller.segments=[{model: detailed, dt: 0.2, steps: 2},"
        "{model: coarse, dt: 0.4, steps: 2}, {model: coarse, dt: 0.8, steps: 2}]",
    )
    xu = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    np.testing.assert_array_equal(h.map_joint(xu, 0, 2), [1.0, 3.0, 2.0, 4.0])
    np.testing.assert_allclose(h.map_joint([1.0, 3.0, 2.0, 4.0], 2, 0), [1, 2, 3, 4, 0, 0])
    np.testing.assert_allclose(h.map_joint([1.0, 3.0, 2.0, 4.0], 1, 0), [1, 2, 3, 4, 0, 0])
    np.testing.assert_array_equal(h.map_joint([1, 3, 2, 4], 1, 2), [1.0, 3.0, 2.0, 4.0])
    np.testing.assert_array_equal(h.map_joint(xu, 0, 0), xu)
    assert h.map_joint([1, 2, 3, 4, 5, 6], 0, 0).dtype == np.float64  # lists of ints too


def test_boundaries_of_one_step_segments():
    _, _, h, _ = make_problem(
        "controller=proposed",
        "controller.segments=[{model: detailed, dt: 0.2, steps: 1},"
        "{model: coarse, dt: 0.4, steps: 2}, {model: coarse, dt: 0.8, steps: 1}]",
    )
    # nodes 0 | 1 (k_s) | 2 | 3 (boundary) | 4: a boundary right after the first node and right
    # before the last one
    assert h.n_nodes == 5 and [k for k in range(5) if h.is_boundary(k)] == [1, 3]
    assert [h.segment_of_node(k) for k in range(5)] == [0, 0, 1, 1, 2]
    assert [h.segment_after_node(k) for k in range(4)] == [0, 1, 1, 2]


@pytest.mark.parametrize(
    "row, described",
    [
        ("standard_n10", (10, 0.2, 0, None, None, 2.0)),
        ("standard_n8_dt04", (8, 0.4, 0, None, None, 3.2)),
        ("proposed", (10, 0.2, 3, 0.4, "coarse", 3.2)),
        ("gran", (10, 0.2, 6, 0.2, "coarse", 3.2)),
        ("nush", (10, 0.2, 3, 0.4, "detailed", 3.2)),
    ],
)
def test_describe_gives_the_report_columns(row, described):
    _, _, h, _ = make_problem(f"controller={row}")
    keys = ("k_s", "dt1", "n_long", "dt2", "long_model", "covered_s")
    d = h.describe()
    assert tuple(d) == keys
    assert tuple(d.values()) == pytest.approx(described)


def test_segment_flags_follow_the_config():
    _, _, h, _ = make_problem("controller=proposed")
    first, coarse = h.segments
    assert (first.ci, coarse.ci) == (True, True) and (first.dt, coarse.dt) == (0.2, 0.4)
    np.testing.assert_array_equal(first.terminal_weight, [1.0, 0.0, 5.0, 0.0])  # V_s at k_s
    np.testing.assert_array_equal(first.ref, [20.0, 0.0, 0.0, 0.0])
    assert h.boundary_stage_cost
    _, _, off, _ = make_problem("controller=proposed", "controller.boundary_stage_cost=false")
    assert not off.boundary_stage_cost
    _, _, none, _ = make_problem("controller=proposed", "controller.segments.0.terminal_set=none")
    assert not none.segments[0].ci and none.segments[1].ci
    _, _, q, _ = make_problem("controller=gran", "controller.segments.0.Q=[2,0,7,0]",
                              "controller.segments.1.R=[0.5,0.25]")  # fmt: skip
    np.testing.assert_array_equal(q.segments[0].Q, [2.0, 0.0, 7.0, 0.0])
    np.testing.assert_array_equal(q.segments[0].R, [0.1, 0.1])  # the model's, scale 1
    np.testing.assert_array_equal(q.segments[1].R, [0.5, 0.25])  # explicit, not the coarse 0.01
    np.testing.assert_array_equal(q.segments[1].Q, [1.0, 5.0])


def paper_scenario():
    return build_scenario(make_cfg().scenario)


def test_a_plain_mapping_gets_the_controller_defaults_and_checks():
    scenario = paper_scenario()
    segments = [
        {"model": "detailed", "dt": 0.2, "steps": 10, "terminal_set": "ci"},
        {"model": "coarse", "dt": 0.4, "steps": 3},
    ]
    h = build_horizon({"segments": segments}, scenario)
    np.testing.assert_array_equal(h.start, [0, 10, 13])
    first, coarse = h.segments
    # scale_weights defaults to true: the coarse base weights times dt2 / dt1 = 2
    np.testing.assert_allclose(coarse.Q, [2.0, 10.0])
    np.testing.assert_allclose(coarse.R, [0.02, 0.02])
    # terminal_cost defaults to true (the unscaled base weight), terminal_set to "none"
    np.testing.assert_array_equal(coarse.terminal_weight, [1.0, 5.0])
    assert first.ci and not coarse.ci and h.boundary_stage_cost
    np.testing.assert_array_equal(coarse.ref, [20.0, 0.0])
    off = build_horizon({"segments": segments, "scale_weights": False}, scenario)
    np.testing.assert_allclose(off.segments[1].Q, [1.0, 5.0])
    bad = [{"model": "nope", "dt": 0.2, "steps": 10}]
    with pytest.raises(
        ConfigError, match=r"^controller\.segments\[0\]\.model: unknown model 'nope'"
    ):
        build_horizon({"segments": bad}, scenario)
    with pytest.raises(ConfigError, match=r"^controller\.segments\[1\]\.dt: must be finite"):
        build_horizon({"segments": [segments[0], {**segments[1], "dt": -0.4}]}, scenario)


def test_explicit_weights_are_float_arrays_from_a_node_without_the_schema():
    scenario = paper_scenario()
    node = OmegaConf.create(
        {
            "segments": [
                {"model": "detailed", "dt": 0.2, "steps": 2, "terminal_set": "none",
                 "terminal_cost": False, "Q": [2, 0, 7, 0], "R": [1, 3]},
            ],
            "scale_weights": True,
            "boundary_stage_cost": True,
        }
    )  # fmt: skip
    (seg,) = build_horizon(node, scenario).segments
    assert seg.Q.dtype == np.float64 and seg.R.dtype == np.float64
    np.testing.assert_array_equal(seg.Q, [2.0, 0.0, 7.0, 0.0])
    np.testing.assert_array_equal(seg.R, [1.0, 3.0])
    assert seg.terminal_weight is None


@pytest.mark.parametrize(
    "overrides",
    [
        ["controller=standard_n10"],
        ["controller=proposed"],
        ["controller=gran", "controller.transcription=single_shooting"],
        ["scenario=vehicle", "controller=vehicle/proposed"],
        ["controller=nush", "controller.boundary_input=free"],
        ["controller=proposed", "controller.boundary_input=free",
         "controller.transcription=single_shooting"],
    ],
    ids=["one-segment", "two-models", "single-shooting", "vehicle", "free-v_ks",
         "free-v_ks-single-shooting"],
)  # fmt: skip
def test_the_variable_count_before_building_is_the_ocps(overrides):
    """What validation checks against a backend's size limit is the OCP's real size."""
    from conftest import make_problem

    from mgmpc.mpc.horizon import variable_count

    cfg, scenario, _horizon, ocp = make_problem(*overrides)
    assert variable_count(cfg.controller, scenario) == ocp.n_vars


DET = {"model": "detailed", "dt": 0.2, "steps": 10, "terminal_set": "ci"}
COARSE = {"model": "coarse", "dt": 0.4, "steps": 3}
# A controller as a plain mapping, and the whole line its refusal must be (the key named, the
# limits and the choices spelt out)
REFUSALS = [
    ([], {}, "controller.segments: at least one segment is required"),
    ([DET, {**COARSE, "steps": 1001}], {},
     "controller.segments[1].steps: must be >= 1 and <= 1000, got 1001"),
    ([DET, {**COARSE, "terminal_cost": 3}], {},
     "controller.segments[1].terminal_cost: must be true or false, got 3"),
    ([DET, {**COARSE, "terminal_set": "maybe"}], {},
     "controller.segments[1].terminal_set: unknown 'maybe', expected one of ('none', 'ci')"),
    ([DET, {**COARSE, "Q": [1.0]}], {}, "controller.segments[1].Q: expected 2 entries, got 1"),
    ([DET, {**COARSE, "R": [1.0, 1.0, 1.0]}], {},
     "controller.segments[1].R: expected 2 entries, got 3"),
    ([COARSE, DET], {},
     "controller.segments[1].model: no projection from 'coarse' to 'detailed' in "
     "scenario.projections"),
    ([DET, COARSE, {**DET, "steps": 2}], {},
     "controller.segments[2].model: no projection from 'coarse' to 'detailed' in "
     "scenario.projections"),
    ([DET], {"transcription": "collocation"},
     "controller.transcription: unknown 'collocation', expected one of ('multiple_shooting', "
     "'single_shooting')"),
    ([DET], {"boundary_input": "fixed"},
     "controller.boundary_input: unknown 'fixed', expected one of ('projected', 'free')"),
    ([{**DET, "steps": 1000}, {**COARSE, "steps": 501}], {},
     "controller.segments: 1501 horizon steps in all, at most 1500"),
    ([COARSE], {},
     "controller.segments[0].model: the first segment must use the plant's states and inputs "
     "(the plant model 'detailed'), got 'coarse'"),
]  # fmt: skip


@pytest.mark.parametrize("segments, extra, line", REFUSALS)
def test_each_refusal_of_a_controller_is_its_own_whole_line(segments, extra, line):
    with pytest.raises(ConfigError) as info:
        build_horizon({"segments": segments, **extra}, paper_scenario())
    assert str(info.value) == line


def test_a_horizon_of_exactly_the_most_steps_is_taken():
    segments = [{**DET, "steps": 1000}, {**COARSE, "steps": 500}]
    assert build_horizon({"segments": segments}, paper_scenario()).n_nodes == 1501


def test_the_boundary_input_is_free_only_when_asked_and_only_at_a_boundary():
    scenario = paper_scenario()
    projected = build_horizon({"segments": [DET, COARSE]}, scenario)
    free = build_horizon({"segments": [DET, COARSE], "boundary_input": "free"}, scenario)
    assert not projected.free_boundary_input and free.free_boundary_input
    assert [free.free_input_of(k) for k in (9, 10, 11)] == [None, 1, None]
    assert projected.free_input_of(10) is None

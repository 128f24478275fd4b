"""Bad values are rejected before any solve with one line naming the key."""

import pytest
from conftest import ROWS, make_cfg
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

from mgmpc.config import ConfigError, config_hash
from mgmpc.pipeline import validate


@pytest.mark.parametrize("row", ROWS)
def test_every_row_validates(row):
    validate(make_cfg(f"controller={row}"))


BAD = [
    (
        "controller.segments.0.dt=0",
        "controller.segments[0].dt: must be finite and >= 1e-06 and <= 10000",
    ),
    (
        "controller.segments.0.dt=-0.2",
        "controller.segments[0].dt: must be finite and >= 1e-06 and <= 10000",
    ),
    (
        "controller.segments.0.dt=nan",
        "controller.segments[0].dt: must be finite and >= 1e-06 and <= 10000",
    ),
    ("controller.segments.0.steps=0", "controller.segments[0].steps: must be >= 1"),
    (
        "controller.segments.0.model=coarse",
        "controller.segments[0].model: the first segment must use the plant's states and inputs",
    ),
    ("controller.segments.0.model=bogus", "controller.segments[0].model: unknown model 'bogus'"),
    (
        "controller.segments.0.terminal_set=maybe",
        "controller.segments[0].terminal_set: unknown 'maybe'",
    ),
    (
        "controller.segments.0.Q=[1,0,-5,0]",
        "controller.segments[0].Q: weight must be positive semi-definite",
    ),
    ("controller.segments.0.Q=[1,0]", "controller.segments[0].Q: expected 4 entries, got 2"),
    ("solver.name=fmincon", "solver.name: unknown solver 'fmincon'"),
    ("guess.strategy=psychic", "guess.strategy: unknown 'psychic'"),
    ("closed_loop.steps=0", "closed_loop.steps: must be >= 1"),
    ("closed_loop.dt=inf", "closed_loop.dt: must be finite and >= 1e-06 and <= 10000"),
    (
        "closed_loop.dt=1e308",
        "closed_loop.dt: must be finite and >= 1e-06 and <= 10000, got 1e+308",
    ),
    ("controller.segments.0.dt=1e308", "controller.segments[0].dt: must be finite and >= 1e-06"),
    ("controller.segments.0.dt=1e-300", "controller.segments[0].dt: must be finite and >= 1e-06"),
    (
        "scenario.obstacles.0.a=1e308",
        "scenario.obstacles[0].a: must be finite and > 0 and <= 1e+06",
    ),
    ("scenario.obstacles.0.vx=1e300", "scenario.obstacles[0].vx: must be finite and >= -1e+06"),
    ("scenario.obstacles.1.y=nan", "scenario.obstacles[1].y: must be finite"),
    ("scenario.x_ref=[1e300,0,0,0]", "scenario.x_ref[0]: 1e+300 lies outside [-1e+06, 1e+06]"),
    (
        "scenario.perturbation.obstacle_dvx=1e300",
        "perturbation.obstacle_dvx: must be finite and >= 0",
    ),
    ("scenario.perturbation.start_dx=1e300", "scenario.perturbation.start_dx: must be finite"),
    ("scenario.reach_tol=1e300", "scenario.reach_tol: must be finite and > 0 and <= 1e+06"),
    ("guess.speed=1e300", "guess.speed: must be finite and > 0 and <= 1e+06"),
    ("scenario.models.detailed.Q=[1e300,0,5,0]", "scenario.models.detailed.Q[0]: 1e+300 lies"),
    ("controller.segments.0.terminal_cost=3", "controller.segments[0].terminal_cost: must be true"),
    ("controller.scale_weights=0", "controller.scale_weights: must be true or false, got 0"),
    ("scenario.perturbation.enabled=1", "scenario.perturbation.enabled: must be true or false"),
    (
        "scenario.models.detailed.input_lower=[4,-0.5]",
        "scenario.models.detailed.input_lower[0]: lower bound 4.0 exceeds upper bound 3.0",
    ),
    (
        "scenario.models.detailed.R=[0.1,-0.1]",
        "scenario.models.detailed.R: weight must be positive semi-definite",
    ),
    ("scenario.models.detailed.mass=0", "scenario.models.detailed.mass: must be finite and > 0"),
    ("scenario.obstacles.0.a=0", "scenario.obstacles[0].a: semi-axis must be > 0"),
    ("scenario.obstacles.1.b=-1.4", "scenario.obstacles[1].b: semi-axis must be > 0"),
    (
        "scenario.x0=[10,0,0,0]",
        "scenario.x0: position [10.0, 0.0] lies inside scenario.obstacles[0]",
    ),
    ("scenario.x0=[0,0,6,0]", "scenario.x0[2]: 6.0 lies outside the state bounds [-5.0, 5.0]"),
    ("scenario.x_ref=[20,0,0]", "scenario.x_ref: expected 4 entries, got 3"),
    ("scenario.x_ref=[20,0,7,0]", "scenario.x_ref[2]: 7.0 lies outside the state bounds"),
    (
        "scenario.models.detailed.ci_lower=[-inf,0,6,0]",
        "scenario.models.detailed.ci_lower[2]: lower bound 6.0 exceeds upper bound 5.0",
    ),
    # looser than X: fine, X still applies
    ("scenario.models.detailed.ci_upper=[inf,0,9,0]", None),
    (
        "scenario.models.detailed.ci_lower=[-inf,0,5.5,0] "
        "scenario.models.detailed.ci_upper=[inf,0,6,0]",
        "scenario.models.detailed.ci_lower[2]: control-invariant set [5.5, 6.0] does not meet",
    ),
    (
        "scenario.projections.0.matrix=[[1.0,0.0,0.0,0.0,0.0,0.0]]",
        "scenario.projections[0].matrix: expected shape (4, 6)",
    ),
    ("scenario.plant_model=coarse", "scenario.x0: expected 2 entries, got 4"),
    (
        "scenario.models.coarse._target_=mgmpc.problem.models.Spline",
        "scenario.models.coarse._target_: cannot import 'mgmpc.problem.models.Spline'",
    ),
]


@pytest.mark.parametrize("override, message", BAD, ids=[b[0] for b in BAD])
def test_bad_value_is_one_line_naming_the_key(override, message):
    cfg = make_cfg("controller=proposed", *override.split(" "))
    if message is None:
        validate(cfg)
        return
    with pytest.raises(ConfigError) as info:
        validate(cfg)
    text = str(info.value)
    assert message in text
    assert "\n" not in text


@pytest.mark.parametrize(
    "override, fragment",
    [
        ("controller=nonexistent", "controller/nonexistent"),
        ("controller.segments.0.dtt=0.2", "dtt"),
        ("controller.segments.0.steps=ten", "steps"),
        ("solver.options=5", "options"),
    ],
)
def test_composition_rejects_unknown_names_keys_and_types(override, fragment):
    with pytest.raises(ConfigCompositionException) as info:
        make_cfg(override)
    assert fragment in str(info.value) + str(info.value.__cause__)


# Every kind of value that can change a result: each must change the hash
RESULT_CHANGES = [
    "controller.segments.0.steps=11",
    "controller.segments.0.dt=0.25",
    "controller.scale_weights=false",
    "controller.boundary_stage_cost=false",
    "controller.transcription=single_shooting",
    "scenario.obstacles.0.x=10.5",
    "scenario.x0=[0.5,0,0,0]",
    "scenario.models.coarse.ci_input_zero=true",
    "+scenario.plant_overrides.mass=0.6",
    "scenario.perturbation.enabled=true",
    "solver=fatrop",
    "solver.options.tol=1e-7",
    "guess.strategy=hold",
    "guess.jitter=1e-3",
    "closed_loop.steps=49",
    "closed_loop.fallback=solver_output",
    "analysis.global_reference=true",
    "analysis.exact_feasibility=true",
    "controller.boundary_input=free",
]
# ... and what cannot: logging, and defaults written out that older records left implicit
NO_RESULT_CHANGES = [
    "logging.rerun=false",
    "controller.transcription=multiple_shooting",
    "scenario.perturbation.index=5",  # the perturbation is off: its settings change nothing
    "analysis.solver.options.polish=false",  # the ground truth is off
    "hydra.run.dir=elsewhere",
]


@pytest.mark.parametrize("override", RESULT_CHANGES)
def test_config_hash_changes_with_every_value_that_changes_a_result(override):
    assert config_hash(make_cfg(override)) != config_hash(make_cfg())


@pytest.mark.parametrize("override", NO_RESULT_CHANGES)
def test_config_hash_ignores_what_cannot_change_a_result(override):
    assert config_hash(make_cfg(override)) == config_hash(make_cfg())


def test_config_hash_is_independent_of_key_order_and_of_the_composed_form():
    cfg = make_cfg("controller=proposed")
    data = OmegaConf.to_container(cfg, resolve=True)
    shuffled = {k: data[k] for k in reversed(list(data))}
    assert config_hash(shuffled) == config_hash(cfg) == config_hash(data)


def test_new_defaults_keep_every_config_hash():
    """boundary_input=projected and exact_feasibility=false are dropped from the hash: a config
    hashes as it did before the keys existed (test_layers pins one such hash)."""
    from omegaconf import OmegaConf

    def without(cfg, *keys):
        data = OmegaConf.to_container(cfg, resolve=True)
        for section, key in keys:
            data[section].pop(key)
        return data

    for row in ("proposed", "gran"):
        cfg = make_cfg(f"controller={row}")
        old = without(cfg, ("controller", "boundary_input"), ("analysis", "exact_feasibility"))
        assert config_hash(cfg) == config_hash(old)
        assert config_hash(make_cfg(f"controller={row}", "reading=vks_free")) != config_hash(cfg)
        exact = make_cfg(f"controller={row}", "analysis.exact_feasibility=true")
        assert config_hash(exact) != config_hash(cfg)
    gt = make_cfg("controller=gran", "analysis.global_reference=true")
    assert config_hash(gt) == config_hash(without(gt, ("analysis", "exact_feasibility")))


def test_unknown_boundary_input_is_one_line():
    with pytest.raises(ConfigError, match=r"^controller.boundary_input: unknown 'fixed'"):
        validate(make_cfg("controller.boundary_input=fixed"))


def test_a_run_is_named_by_the_values_of_the_keys_its_sweep_varies(monkeypatch):
    from omegaconf import OmegaConf

    from mgmpc.config import SWEPT_ENV, run_name, swept_keys, swept_values

    params = {"controller": "proposed,gran", "controller.scale_weights": "true,false",
              "controller.segments.1.Q": "null"}  # fmt: skip
    task = ["experiment=weights", "guess.strategy=shifted,multistart", "solver.options.tol=1e-6"]
    swept = swept_keys(params, task)
    assert swept == ["controller", "controller.scale_weights", "guess.strategy"]
    job = ["controller=gran", "controller.scale_weights=False", "controller.segments.1.Q=null",
           "guess.strategy=hold", "solver.options.tol=1e-6"]  # fmt: skip
    assert swept_values(job, swept) == ["scale_weights=False"]
    both = ["controller.segments.0.terminal_set", "controller.segments.1.terminal_set"]
    assert swept_values([f"{k}=ci" for k in both], both) == [
        "segments.0.terminal_set=ci", "segments.1.terminal_set=ci"
    ]  # fmt: skip
    monkeypatch.setenv(SWEPT_ENV, '["controller", "controller.scale_weights", "guess.strategy"]')
    root = OmegaConf.create({"controller": {"name": "gran"}, "guess": {"strategy": "hold"},
                             "hydra": {"overrides": {"task": job}}})  # fmt: skip
    assert run_name(_root_=root) == "gran_hold_scale_weights=False"
    monkeypatch.setenv(SWEPT_ENV, '["controller", "guess.strategy"]')  # Table I: as ever
    assert run_name(_root_=root) == "gran_hold"

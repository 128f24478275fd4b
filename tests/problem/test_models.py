import casadi as ca
import numpy as np
import pytest
from conftest import make_problem

from mgmpc.config import ConfigError
from mgmpc.problem.models import (
    DoubleIntegrator,
    KinematicBicycle,
    LinearModel,
    Model,
    SingleIntegrator,
)


@pytest.mark.parametrize("dt", [0.2, 0.4])
def test_detailed_model_matches_paper_equation(dt):
    _, scenario, _, _ = make_problem()
    m = scenario.models["detailed"]
    A = np.array([[1, dt, 0, 0], [0, 1, 0, 0], [0, 0, 1, dt], [0, 0, 0, 1]])
    B = np.array([[0, 0], [dt / 0.5, 0], [0, 0], [0, dt / 0.5]])
    np.testing.assert_allclose(m.A(dt), A)
    np.testing.assert_allclose(m.B(dt), B)
    x, u = np.array([1.0, 2.0, -1.0, 0.5]), np.array([0.3, -0.2])
    np.testing.assert_allclose(np.asarray(m.discrete()(x, u, dt)).ravel(), A @ x + B @ u)


def test_coarse_model_matches_paper_equation():
    _, scenario, _, _ = make_problem()
    m = scenario.models["coarse"]
    np.testing.assert_allclose(m.A(0.4), np.eye(2))
    np.testing.assert_allclose(m.B(0.4), 0.4 * np.eye(2))


def test_bounds_as_in_section_v():
    _, scenario, _, _ = make_problem()
    m = scenario.models["detailed"]
    np.testing.assert_array_equal(m.state_upper, [np.inf, 3, 5, 3])
    np.testing.assert_array_equal(m.input_upper, [3, 0.5])
    np.testing.assert_array_equal(m.ci_lower, [-np.inf, 0, -5, 0])


def test_brake_stops_within_input_bounds():
    _, scenario, _, _ = make_problem()
    m = scenario.models["detailed"]
    u = m.ci_input(np.array([0.0, 0.1, 0.0, -0.05]), 0.2)
    np.testing.assert_allclose(u, [-0.25, 0.125])  # F = -m v / dt
    x_next = m.step(np.array([0.0, 0.1, 0.0, -0.05]), u, 0.2)
    np.testing.assert_allclose(x_next[[1, 3]], 0.0, atol=1e-12)
    u_fast = m.ci_input(np.array([0.0, 3.0, 0.0, 3.0]), 0.2)
    np.testing.assert_allclose(u_fast, [-3.0, -0.5])  # clipped to the input bounds


def test_velocity_index_and_brake_law():
    _, scenario, _, _ = make_problem()
    det, coarse = scenario.models["detailed"], scenario.models["coarse"]
    assert [det.velocity_index(i) for i in range(4)] == [1, None, 3, None]
    assert [coarse.velocity_index(i) for i in range(2)] == [None, None]
    assert (det.nx, det.nu, coarse.nx, coarse.nu) == (4, 2, 2, 2)
    K, c = det.brake_law(0.2)  # u = K x + c sets v_x+ = v_y+ = 0: F = -m v / dt
    np.testing.assert_allclose(K, [[0, -2.5, 0, 0], [0, 0, 0, -2.5]], atol=1e-12)
    np.testing.assert_allclose(c, 0.0, atol=1e-12)
    K, c = coarse.brake_law(0.4)  # nothing fixed in Z_CI: no input needed
    assert not K.any() and not c.any() and K.shape == (2, 2)
    np.testing.assert_array_equal(coarse.ci_input(np.array([1.0, 2.0]), 0.4), [0.0, 0.0])


def test_brake_reaches_a_fixed_value_that_is_not_zero():
    """A CI set fixing v_x = 1 m/s: the brake law's offset drives v_x there in one step."""
    _, scenario, _, _ = make_problem(
        "scenario.models.detailed.ci_lower=[-inf,1.0,-5,0]",
        "scenario.models.detailed.ci_upper=[inf,1.0,5,0]",
    )
    m = scenario.models["detailed"]
    K, c = m.brake_law(0.4)
    np.testing.assert_allclose(c, [1.25, 0.0], atol=1e-12)  # m / dt * 1 m/s
    np.testing.assert_allclose(K, [[0, -1.25, 0, 0], [0, 0, 0, -1.25]], atol=1e-12)
    x = np.array([3.0, 0.2, 1.0, 0.4])
    u = m.ci_input(x, 0.4)
    np.testing.assert_allclose(u, [1.0, -0.5])  # F_y = -1.25 * 0.4 = -0.5: just at its bound
    np.testing.assert_allclose(m.step(x, u, 0.4), [3.08, 1.0, 1.16, 0.0])


def test_models_from_config_carry_names_and_readings():
    _, scenario, _, _ = make_problem("scenario.models.coarse.ci_input_zero=true")
    det, coarse = scenario.models["detailed"], scenario.models["coarse"]
    assert (det.name, coarse.name) == ("detailed", "coarse") and scenario.plant is det
    assert det.state_names == ("p_x", "v_x", "p_y", "v_y") and det.input_names == ("F_x", "F_y")
    assert coarse.state_names == ("p_x", "p_y") and coarse.input_names == ("v_x", "v_y")
    assert (det.position, coarse.position) == ((0, 2), (0, 1))
    assert coarse.ci_input_zero is True and det.ci_input_zero is False
    for m in (det, coarse):
        arrays = (m.state_lower, m.state_upper, m.input_lower, m.input_upper, m.Q, m.R)
        assert all(a.dtype == np.float64 for a in (*arrays, m.ci_lower, m.ci_upper))
    np.testing.assert_array_equal(coarse.R, [0.01, 0.01])
    np.testing.assert_array_equal(coarse.ci_upper, [np.inf, 5.0])


def test_brake_is_clipped_at_both_bounds():
    _, scenario, _, _ = make_problem()
    m = scenario.models["detailed"]
    np.testing.assert_allclose(m.ci_input(np.array([0.0, -3.0, 0.0, -3.0]), 0.2), [3.0, 0.5])
    np.testing.assert_allclose(m.ci_input(np.array([0.0, -0.4, 0.0, 0.1]), 0.2), [1.0, -0.25])


# Models built here, not from the config: a scenario's models are built once per process
# (mgmpc.problem.scenario caches them), so only a fresh instance runs the constructors' checks.
INF = float("inf")
DI_NAMES = {"state_names": ["p_x", "v_x", "p_y", "v_y"], "input_names": ["F_x", "F_y"]}


def point(**kw) -> Model:
    """A bare model with 2 states and 1 input (its checks and defaults are Model's own)."""
    args = {
        "state_names": ["p_x", "p_y"], "input_names": ["u"], "position": [0, 1],
        "Q": [1.0, 2.0], "R": [0.5],
    }  # fmt: skip
    return Model(**{**args, **kw})


def double_integrator(**kw) -> DoubleIntegrator:
    """The paper's detailed model (Section V), built by hand."""
    args = {
        **DI_NAMES, "mass": 0.5, "position": [0, 2], "Q": [1, 0, 5, 0], "R": [0.1, 0.1],
        "state_lower": [-INF, -3, -5, -3], "state_upper": [INF, 3, 5, 3],
        "input_lower": [-3, -0.5], "input_upper": [3, 0.5], "ci_lower": [-INF, 0, -5, 0],
        "ci_upper": [INF, 0, 5, 0],
    }  # fmt: skip
    return DoubleIntegrator(**{**args, **kw})


def point_args() -> dict:
    """Arguments of a model with 2 states and 1 input (LinearModel: Ac 2 x 2, Bc 2 x 1)."""
    return {
        "state_names": ["p", "v"],
        "input_names": ["a"],
        "position": [0, 1],
        "Q": [1, 1],
        "R": [1],
    }


def bicycle(**kw) -> KinematicBicycle:
    args = {
        "state_names": ["p_x", "p_y", "psi", "v"], "input_names": ["a", "delta"],
        "position": [0, 1], "Q": [0, 1, 1, 1], "R": [1, 1], "input_lower": [-6.0, -0.05],
        "input_upper": [2.5, 0.05],
    }  # fmt: skip
    return KinematicBicycle(**{**args, **kw})


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"Q": None}, "Q: required, 2 entries"),
        ({"Q": ["a", 1]}, "Q: expected 2 numbers, got ['a', 1]"),
        ({"Q": [1, 2, 3]}, "Q: expected 2 entries, got 3"),
        ({"Q": [np.nan, 1]}, "Q: must be finite, got NaN in [nan, 1.0]"),
        ({"Q": [INF, 1]}, "Q: must be finite, got inf in [inf, 1.0]"),
        ({"Q": [1e13, 1]}, "Q[0]: 1e+13 lies outside [-1e+12, 1e+12]"),
        ({"state_lower": [np.nan, 0]}, "state_lower: must not be NaN, got NaN in [nan, 0.0]"),
        ({"R": [-1.0]}, "R: weight must be positive semi-definite (diagonal >= 0), got [-1.0]"),
        ({"R": [1, 2]}, "R: expected 1 entries, got 2"),
        ({"state_lower": [0, 0, 0]}, "state_lower: expected 2 entries, got 3"),
        ({"state_upper": [0]}, "state_upper: expected 2 entries, got 1"),
        ({"input_lower": [0, 0]}, "input_lower: expected 1 entries, got 2"),
        ({"input_upper": [0, 0]}, "input_upper: expected 1 entries, got 2"),
        ({"state_lower": [0, 3], "state_upper": [1, 2]},
         "state_lower[1]: lower bound 3.0 exceeds upper bound 2.0"),
        ({"state_lower": [2, 3], "state_upper": [1, 2]},  # the first offending entry
         "state_lower[0]: lower bound 2.0 exceeds upper bound 1.0"),
        ({"input_lower": [1.0], "input_upper": [0.0]},
         "input_lower[0]: lower bound 1.0 exceeds upper bound 0.0"),
        ({"ci_lower": [0, 1], "ci_upper": [1, 0]},
         "ci_lower[1]: lower bound 1.0 exceeds upper bound 0.0"),
        ({"state_lower": [0, 0], "state_upper": [0, 1], "ci_lower": [-INF, 2],
          "ci_upper": [INF, 3]},
         "ci_lower[1]: control-invariant set [2.0, 3.0] does not meet the state bounds [0.0, 1.0]"),
        ({"state_names": []}, "state_names, input_names: need at least one each, got 0, 1"),
        ({"input_names": []}, "state_names, input_names: need at least one each, got 2, 0"),
        ({"state_names": ["p"], "Q": [1]}, "position: indices must lie in [0, 1), got [0, 1]"),
        ({"state_names": ["a", "a"]}, "state_names: names must be distinct, got ['a', 'a']"),
        ({"input_names": ["u", "u"], "R": [1, 1]},
         "input_names: names must be distinct, got ['u', 'u']"),
        ({"position": [0]}, "position: expected 2 entries, got 1"),
        ({"position": [0, 2]}, "position: indices must lie in [0, 2), got [0, 2]"),
        ({"position": [0.0, 1]}, "position: indices must lie in [0, 2), got [0.0, 1]"),
        ({"position": [1, 1]}, "position: p_x and p_y must be distinct states, got [1, 1]"),
    ],
)  # fmt: skip
def test_model_refuses_a_bad_argument_naming_it(kw, message):
    with pytest.raises(ConfigError) as err:
        point(**kw)
    assert str(err.value) == message


def test_model_reads_its_arguments_as_floats():
    m = Model(
        state_names=["a", "b", "c"], input_names=["u", "w"], position=[2, 0], Q=[1, 0, 2],
        R=[0, 3], state_lower=[-1, -2, -3], state_upper=[1, 2, 3], input_lower=[-4, 0],
        input_upper=[4, 1], ci_input_zero=True, name="m1",
    )  # fmt: skip
    assert (m.name, repr(m), m.position, m.ci_input_zero) == (
        "m1",
        "Model('m1', nx=3, nu=2)",
        (2, 0),
        True,
    )
    expected = {
        "Q": [1, 0, 2], "R": [0, 3], "state_lower": [-1, -2, -3], "state_upper": [1, 2, 3],
        "input_lower": [-4, 0], "input_upper": [4, 1], "ci_lower": [-1, -2, -3],
        "ci_upper": [1, 2, 3],  # the CI set defaults to the state bounds
    }  # fmt: skip
    for key, values in expected.items():
        arr = getattr(m, key)
        assert arr.dtype == np.float64, key
        np.testing.assert_array_equal(arr, values, err_msg=key)
    bare = point()
    assert (bare.name, repr(bare), bare.ci_input_zero) == (
        "model",
        "Model('model', nx=2, nu=1)",
        False,
    )
    np.testing.assert_array_equal([*bare.state_lower, *bare.input_lower], -INF)
    np.testing.assert_array_equal([*bare.ci_upper, *bare.input_upper], INF)


def test_default_ci_input_is_zero_clipped_to_the_bounds_for_numpy_and_casadi():
    m = point(input_names=["u", "w"], R=[1, 1], input_lower=[0.5, -2], input_upper=[2, -0.5])
    u = m.ci_input(np.zeros(2), 0.1)
    assert isinstance(u, np.ndarray)
    np.testing.assert_array_equal(u, [0.5, -0.5])
    sym = m.ci_input(ca.SX.sym("x", 2), 0.1)
    assert isinstance(sym, ca.SX)
    np.testing.assert_array_equal(np.asarray(ca.evalf(sym)).ravel(), [0.5, -0.5])


def test_state_on_path_and_at_rest_of_a_linear_model():
    m = double_integrator()
    out = m.state_on_path([0, 0, 0, 0], np.array([1.5, -2.5]), np.array([0.25, 0.75]))
    np.testing.assert_array_equal(out, [1.5, 0.25, -2.5, 0.75])  # a list of ints is a state
    np.testing.assert_array_equal(m.at_rest(np.array([1.0, 2.0, 3.0, 4.0])), [1, 0, 3, 0])
    bare = point()  # no velocity known: only the position is placed
    np.testing.assert_array_equal(bare.state_on_path([0, 0], [1.5, 2.5], [1.0, 1.0]), [1.5, 2.5])


def test_at_rest_asks_state_on_path_for_the_planar_position_and_zero_velocity():
    calls = []

    class Recorded(DoubleIntegrator):
        def state_on_path(self, x, position, velocity):
            calls.append((np.array(position), np.array(velocity)))
            return super().state_on_path(x, position, velocity)

    m = Recorded(**DI_NAMES, position=[0, 2], Q=[1, 0, 1, 0], R=[1, 1])
    np.testing.assert_array_equal(m.at_rest(np.array([1.0, 2.0, 3.0, 4.0])), [1, 0, 3, 0])
    ((position, velocity),) = calls
    np.testing.assert_array_equal(position, [1.0, 3.0])
    np.testing.assert_array_equal(velocity, [0.0, 0.0])


def test_double_integrator_built_by_hand():
    m = double_integrator()
    Ac = [[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]]
    np.testing.assert_array_equal(m.Ac, Ac)
    np.testing.assert_array_equal(m.Bc, [[0, 0], [2, 0], [0, 0], [0, 2]])  # 1 / mass
    assert m.mass == 0.5
    x, u, dt = np.array([1.0, 2.0, -1.0, 0.5]), np.array([0.3, -0.2]), 0.4
    hand = [1.0 + 0.4 * 2.0, 2.0 + 0.4 * 0.6, -1.0 + 0.4 * 0.5, 0.5 - 0.4 * 0.4]
    np.testing.assert_allclose(np.asarray(m.discrete()(x, u, dt)).ravel(), hand, rtol=1e-15)
    unit = DoubleIntegrator(**DI_NAMES, position=[0, 2], Q=[1, 0, 1, 0], R=[1, 1])
    assert unit.mass == 1.0
    np.testing.assert_array_equal(unit.Bc, [[0, 0], [1, 0], [0, 0], [0, 1]])


def test_discrete_function_carries_the_documented_names():
    f = double_integrator(name="det").discrete()
    assert (f.name(), f.name_in(), f.name_out()) == ("f_det", ["x", "u", "dt"], ["x_next"])
    assert [str(f.sx_in(i)) for i in range(3)] == [
        "[x_0, x_1, x_2, x_3]", "[u_0, u_1]", "dt"
    ]  # fmt: skip
    out = f(x=[0, 1, 0, 0], u=[1, 0], dt=0.5)["x_next"]
    np.testing.assert_allclose(np.asarray(out).ravel(), [0.5, 2.0, 0.0, 0.0])


def test_linear_ci_input_on_casadi_symbols_matches_numpy():
    m = double_integrator(ci_lower=[-INF, 1.0, -5, 0], ci_upper=[INF, 1.0, 5, 0])  # v_x -> 1
    xs = ca.SX.sym("x", 4)
    f = ca.Function("brake", [xs], [m.ci_input(xs, 0.4)])
    for x, u in (
        ([3.0, 0.2, 1.0, 0.4], [1.0, -0.5]),  # c = (1.25, 0): F_x = 1.25 (1 - 0.2)
        ([0.0, 5.0, 0.0, -3.0], [-3.0, 0.5]),  # clipped at both bounds
        ([0.0, -3.0, 0.0, 3.0], [3.0, -0.5]),
    ):
        np.testing.assert_allclose(np.asarray(f(x)).ravel(), u, atol=1e-12)
        np.testing.assert_allclose(m.ci_input(np.array(x), 0.4), u, atol=1e-12)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"Ac": [1, 2]}, "Ac: must be a 2 x 2 matrix of numbers"),
        ({"Bc": [[1], ["a"]]}, "Bc: must be a 2 x 1 matrix of numbers"),
        ({"Ac": [[0, 1, 0], [0, 0, 0]]}, "Ac: expected shape (2, 2), got (2, 3)"),
        ({"Bc": [[0, 1], [0, 0]]}, "Bc: expected shape (2, 1), got (2, 2)"),
        ({"Ac": [[0, INF], [0, 0]]}, "Ac: must be finite"),
        ({"Bc": [[0], [np.nan]]}, "Bc: must be finite"),
    ],
)
def test_linear_model_refuses_a_bad_matrix_naming_it(kw, message):
    with pytest.raises(ConfigError) as err:
        LinearModel(**{"Ac": [[0, 1], [0, 0]], "Bc": [[0], [1]], **kw}, **point_args())
    assert str(err.value) == message


def test_linear_model_reads_integer_matrices_as_floats():
    m = LinearModel(Ac=[[0, 1], [0, 0]], Bc=[[0], [2]], **point_args())
    assert m.Ac.dtype == m.Bc.dtype == np.float64
    np.testing.assert_array_equal(m.Bc, [[0.0], [2.0]])
    np.testing.assert_allclose(m.step(np.array([1.0, 1.0]), np.array([0.5]), 0.5), [1.5, 1.5])


@pytest.mark.parametrize("mass", [0.0, -1.0, INF, np.nan, 1e7])
def test_double_integrator_refuses_a_bad_mass(mass):
    with pytest.raises(ConfigError) as err:
        double_integrator(mass=mass)
    assert str(err.value) == f"mass: must be finite and > 0 and <= 1e+06, got {mass}"


@pytest.mark.parametrize(
    ("cls", "message"),
    [
        (DoubleIntegrator, "DoubleIntegrator has 4 states and 2 inputs, got 3 and 1"),
        (SingleIntegrator, "SingleIntegrator has 2 states and 2 inputs, got 3 and 1"),
        (KinematicBicycle, "KinematicBicycle has 4 states and 2 inputs, got 3 and 1"),
    ],
)
def test_fixed_dimension_models_refuse_other_dimensions(cls, message):
    with pytest.raises(ConfigError) as err:
        cls(state_names=["a", "b", "c"], input_names=["u"], position=[0, 1], Q=[1, 1, 1], R=[1])
    assert str(err.value) == message


def test_bicycle_derivative_at_a_chosen_state():
    m = bicycle(wheelbase=2.5)
    assert (m.wheelbase, bicycle().wheelbase, m.heading_index) == (2.5, 2.7, 2)
    x, u = [1.0, 2.0, 0.3, 2.0], [0.5, 0.1]
    hand = [2 * np.cos(0.3), 2 * np.sin(0.3), 2 * np.tan(0.1) / 2.5, 0.5]
    np.testing.assert_allclose(np.asarray(m.ode(ca.DM(x), ca.DM(u))).ravel(), hand, rtol=1e-15)


@pytest.mark.parametrize("wheelbase", [0.0, -1.0, INF, np.nan, 1e300])
def test_bicycle_refuses_a_bad_wheelbase(wheelbase):
    with pytest.raises(ConfigError) as err:
        bicycle(wheelbase=wheelbase)
    assert str(err.value) == f"wheelbase: must be finite and > 0 and <= 1e+06, got {wheelbase}"


def test_bicycle_accepts_a_short_wheelbase():
    assert bicycle(wheelbase=0.5).wheelbase == 0.5


@pytest.mark.parametrize(
    ("v", "dt", "a"),
    [(1.0, 0.5, -2.0), (25.0, 0.2, -6.0), (-1.0, 0.2, 2.5)],  # stops in the step, or clipped
)
def test_bicycle_brakes_straight_for_numpy_and_casadi(v, dt, a):
    m = bicycle()  # a in [-6, 2.5], delta in [-0.05, 0.05]
    x = [3.0, 1.0, 0.1, v]
    u = m.ci_input(np.array(x), dt)
    assert u.shape == (2,)
    np.testing.assert_allclose(u, [a, 0.0], rtol=1e-15)
    xs = ca.SX.sym("x", 4)
    sym = m.ci_input(xs, dt)
    assert sym.shape == (2, 1)
    np.testing.assert_allclose(np.asarray(ca.Function("f", [xs], [sym])(x)).ravel(), [a, 0.0])


def test_bicycle_on_a_path_points_along_the_velocity():
    m = bicycle()
    out = m.state_on_path([0, 0, 0, 0], np.array([1.5, 2.5]), np.array([3.0, 4.0]))
    np.testing.assert_allclose(out, [1.5, 2.5, np.arctan2(4.0, 3.0), 5.0], rtol=1e-15)
    still = m.state_on_path(np.array([0.0, 0.0, 0.1, 7.0]), [1.0, 2.0], np.array([0.0, 1e-9]))
    np.testing.assert_array_equal(still, [1.0, 2.0, 0.1, 7.0])  # no heading from a standstill
    slow = m.state_on_path(np.array([0.0, 0.0, 0.1, 7.0]), [1.0, 2.0], np.array([0.0, 0.5]))
    np.testing.assert_allclose(slow, [1.0, 2.0, np.pi / 2, 0.5], rtol=1e-15)  # 0.5 m/s north
    rest = m.at_rest([1, 2, 3, 4])
    assert rest.dtype == np.float64
    np.testing.assert_array_equal(rest, [1.0, 2.0, 3.0, 0.0])

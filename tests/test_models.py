import numpy as np
import pytest
from conftest import make_problem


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

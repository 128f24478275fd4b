"""Projections between models: the map, its lift, its checks and Assumption 3 (linear: exact
intervals; nonlinear: corners and samples)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from mgmpc.config import ConfigError
from mgmpc.problem.models import DoubleIntegrator, NonlinearModel, SingleIntegrator
from mgmpc.problem.projection import (
    SAMPLE_RANGE,
    SAMPLES,
    LinearProjection,
    Projection,
    VehicleToPoint,
    _box_samples,
    check_assumption3,
    identity,
)

INF = float("inf")
PAPER_P = [[1, 0, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 0, 1, 0, 0]]


def detailed(**kw):
    args = dict(
        mass=0.5, state_names=["p_x", "v_x", "p_y", "v_y"], input_names=["F_x", "F_y"],
        position=[0, 2], Q=[1, 0, 5, 0], R=[0.1, 0.1], state_lower=[-INF, -3, -5, -3],
        state_upper=[INF, 3, 5, 3], ci_lower=[-INF, 0, -5, 0], ci_upper=[INF, 0, 5, 0],
        input_lower=[-1, -1], input_upper=[1, 1], name="detailed",
    )  # fmt: skip
    return DoubleIntegrator(**{**args, **kw})


def coarse(**kw):
    args = dict(
        state_names=["p_x", "p_y"], input_names=["v_x", "v_y"], position=[0, 1], Q=[1, 5],
        R=[0.01, 0.01], state_lower=[-INF, -5], state_upper=[INF, 5], name="coarse",
    )  # fmt: skip
    return SingleIntegrator(**{**args, **kw})


def point(**kw):
    return SingleIntegrator(**{**dict(state_names=["p_x", "p_y"], input_names=["v_x", "v_y"],
        position=[0, 1], Q=[1, 1], R=[0.1, 0.1], name="point"), **kw})  # fmt: skip


def vehicle(**kw):
    """A unicycle [p_x, p_y, psi, v], [a, w]: the dimensions VehicleToPoint maps."""
    return NonlinearModel(**{**dict(
        ode=lambda x, u: ca.vertcat(x[3] * ca.cos(x[2]), x[3] * ca.sin(x[2]), u[1], u[0]),
        state_names=["p_x", "p_y", "psi", "v"], input_names=["a", "w"], position=[0, 1],
        Q=[1, 1, 0, 0], R=[0.1, 0.1], input_lower=[-1, -1], input_upper=[1, 1], name="veh",
    ), **kw})  # fmt: skip


def test_paper_projection_maps_and_lifts_by_hand():
    p = LinearProjection(PAPER_P).bind(detailed(), coarse())
    assert p.linear and not Projection().linear
    xu = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])  # p_x, v_x, p_y, v_y, F_x, F_y
    np.testing.assert_array_equal(p(xu), [1.0, 3.0, 2.0, 4.0])
    np.testing.assert_array_equal(
        p(np.column_stack([xu, 2 * xu])), [[1, 2], [3, 6], [2, 4], [4, 8]]
    )
    sym = p(ca.SX.sym("xu", 6))
    assert isinstance(sym, ca.SX) and sym.shape == (4, 1)
    np.testing.assert_allclose(p.lift(np.array([1.0, 3.0, 2.0, 4.0])), [1, 2, 3, 4, 0, 0])
    with pytest.raises(ValueError):
        p._pinv[0, 0] = 1.0  # the lift is read-only


def test_identity_is_the_identity():
    m = coarse()
    p = identity(m)
    assert p.source is m and p.target is m
    np.testing.assert_array_equal(p.matrix, np.eye(4))


@pytest.mark.parametrize(
    ("matrix", "message"),
    [
        ([[1, 0, 0, 0, 0, 0]], r"matrix: expected shape \(4, 6\) mapping detailed \(x, u\) onto "
         r"coarse \(z, v\), got \(1, 6\)"),
        ([[1, 0, 0, 0, 0, 0]] * 2 + PAPER_P[2:],
         r"matrix: must be surjective \(rank 4\), got rank 3"),
        (5, "matrix: must be a list of rows"),
        ([[1, "a"]], "matrix: entries must be numbers, rows of one length"),
        ([[1, 2], [3]], "matrix: entries must be numbers, rows of one length"),
        ([[INF] * 6] * 4, "matrix: must be finite"),
    ],
)  # fmt: skip
def test_bad_matrices_are_refused_in_one_line(matrix, message):
    with pytest.raises(ConfigError, match=f"^{message}$"):
        LinearProjection(matrix).bind(detailed(), coarse())


def test_vehicle_to_point_maps_speed_and_heading_to_velocity_and_lifts_back():
    p = VehicleToPoint().bind(vehicle(), point())
    assert not p.linear
    xu = np.array([1.0, -2.0, np.pi / 6, 2.0, 0.3, 0.4])
    zv = p(xu)
    np.testing.assert_allclose(zv, [1.0, -2.0, np.sqrt(3), 1.0], atol=1e-15)
    np.testing.assert_allclose(p.lift(zv), [1.0, -2.0, np.pi / 6, 2.0, 0.0, 0.0], atol=1e-15)
    cols = p(np.column_stack([xu, xu]))
    assert cols.shape == (4, 2)
    np.testing.assert_allclose(cols[:, 1], zv)
    f = ca.Function("f", [s := ca.SX.sym("xu", 6)], [p(s)])
    np.testing.assert_allclose(np.asarray(f(xu)).ravel(), zv, atol=1e-15)


def test_a_function_of_the_wrong_size_is_refused_in_one_line():
    with pytest.raises(ConfigError, match=r"^maps veh \(x, u\) onto 4 entries, detailed"):
        VehicleToPoint().bind(vehicle(), detailed())
    line = NonlinearModel(
        ode=lambda x, u: u,
        state_names=["p", "q"],
        input_names=["v"],
        position=[0, 1],
        Q=[1, 1],
        R=[1],
    )
    with pytest.raises(ConfigError, match=r"^cannot be evaluated on 3 entries \(") as err:
        VehicleToPoint().bind(line, point())
    assert "\n" not in str(err.value) and err.value.__cause__ is None


def test_box_samples_are_the_corners_then_uniform_draws_infinite_bounds_cut():
    lo, hi = np.array([-INF, 0.0, 1.0]), np.array([INF, 2.0, INF])
    s = _box_samples(lo, hi, np.random.default_rng(0))
    assert s.shape == (8 + SAMPLES, 3)
    corners = {tuple(r) for r in s[:8]}
    want = {
        (a, b, c) for a in (-SAMPLE_RANGE, SAMPLE_RANGE) for b in (0, 2) for c in (1, SAMPLE_RANGE)
    }
    assert corners == want
    draws = s[8:]
    assert (draws >= [-SAMPLE_RANGE, 0, 1]).all() and (
        draws <= [SAMPLE_RANGE, 2, SAMPLE_RANGE]
    ).all()
    assert draws.std(axis=0).min() > 0.3  # spread over the box, not one point
    # a lower bound above -SAMPLE_RANGE with an infinite upper bound: cut above the lower
    far = _box_samples(np.array([500.0]), np.array([INF]), np.random.default_rng(0))
    assert far[:2].ravel().tolist() == [500.0, 500.0] and (far >= 500.0).all()
    wide = _box_samples(np.zeros(11), np.ones(11), np.random.default_rng(0))
    assert wide.shape == (SAMPLES, 11)  # no corners beyond ten dimensions


def test_assumption3_of_a_nonlinear_projection_names_the_sample_outside():
    tight = point(state_lower=[-INF, -1], state_upper=[INF, 1])
    # the vehicle's CI set: speed in [0, 0] (at rest), p_y within [-3, 3]
    veh = vehicle(state_lower=[-INF, -3, -INF, -INF], state_upper=[INF, 3, INF, INF],
                  ci_lower=[-INF, -3, -INF, 0], ci_upper=[INF, 3, INF, 0])  # fmt: skip
    with pytest.raises(ConfigError, match=r"^Assumption 3 fails: .* of 'veh' at \(x, u\) = .* "
                       r"gives z\[1\] = -3, outside Z_CI of 'point' \[-1.0, 1.0\]$"):  # fmt: skip
        check_assumption3(VehicleToPoint().bind(veh, tight))
    inside = vehicle(state_lower=[-INF, -1, -INF, -INF], state_upper=[INF, 1, INF, INF],
                     ci_lower=[-INF, -1, -INF, 0], ci_upper=[INF, 1, INF, 0])  # fmt: skip
    check_assumption3(VehicleToPoint().bind(inside, tight))  # holds: nothing raised
    check_assumption3(VehicleToPoint().bind(inside, point(state_lower=[-INF, -1 + 1e-10],
                      state_upper=[INF, 1]), ), tol=1e-9)  # fmt: skip
    with pytest.raises(ConfigError):
        check_assumption3(VehicleToPoint().bind(inside, point(state_lower=[-INF, -1 + 1e-8],
                          state_upper=[INF, 1])), tol=1e-9)  # fmt: skip


def test_assumption3_of_a_linear_projection_by_intervals():
    P = LinearProjection(PAPER_P).bind(detailed(), coarse())
    check_assumption3(P)
    # the coarse p_y bound just inside the detailed one: |p_y| <= 5 maps beyond 4.9
    with pytest.raises(ConfigError, match=r"z\[1\] in \[-5.0, 5.0\], outside Z_CI of 'coarse' "
                       r"\[-4.9, 4.9\]$"):  # fmt: skip
        check_assumption3(LinearProjection(PAPER_P).bind(detailed(), coarse(
            state_lower=[-INF, -4.9], state_upper=[INF, 4.9])))  # fmt: skip
    # the same through the coarse CI set instead of its state bounds
    with pytest.raises(ConfigError, match=r"z\[1\] in \[-5.0, 5.0\]"):
        check_assumption3(LinearProjection(PAPER_P).bind(detailed(), coarse(
            ci_lower=[-INF, -4.9], ci_upper=[INF, 4.9])))  # fmt: skip
    # a tolerance: 1e-10 outside passes at the default 1e-9, fails at 1e-11
    near = coarse(state_lower=[-INF, -5 + 1e-10], state_upper=[INF, 5 - 1e-10])
    check_assumption3(LinearProjection(PAPER_P).bind(detailed(), near))
    with pytest.raises(ConfigError):
        check_assumption3(LinearProjection(PAPER_P).bind(detailed(), near), tol=1e-11)


def test_assumption3_of_a_linear_projection_fails_on_one_side():
    # |p_y| <= 5 maps into [-5, 5]: inside the lower bound -5, beyond the upper 4.9
    with pytest.raises(ConfigError, match=r"z\[1\] in \[-5.0, 5.0\], outside Z_CI of 'coarse' "
                       r"\[-5.0, 4.9\]$"):  # fmt: skip
        check_assumption3(LinearProjection(PAPER_P).bind(detailed(), coarse(
            state_lower=[-INF, -5], state_upper=[INF, 4.9])))  # fmt: skip
    with pytest.raises(ConfigError, match=r"z\[1\] in \[-5.0, 5.0\], outside Z_CI of 'coarse' "
                       r"\[-4.9, 5.0\]$"):  # fmt: skip
        check_assumption3(LinearProjection(PAPER_P).bind(detailed(), coarse(
            state_lower=[-INF, -4.9], state_upper=[INF, 5])))  # fmt: skip


def test_assumption3_of_a_nonlinear_image_on_the_bounds_holds_without_tolerance():
    # p_y of the vehicle's CI set in [-1, 1], the corners map exactly onto the point's bounds
    inside = vehicle(state_lower=[-INF, -1, -INF, -INF], state_upper=[INF, 1, INF, INF],
                     ci_lower=[-INF, -1, -INF, 0], ci_upper=[INF, 1, INF, 0])  # fmt: skip
    tight = point(state_lower=[-INF, -1], state_upper=[INF, 1])
    check_assumption3(VehicleToPoint().bind(inside, tight), tol=0.0)  # closed sets: holds


def box(nx, nu):
    """A model whose joint (x, u) ranges over the unit box [0, 1]^(nx + nu)."""
    return NonlinearModel(
        ode=lambda x, u: ca.vertcat(u, ca.SX.zeros(nx - nu)),
        state_names=[f"x{i}" for i in range(nx)], input_names=[f"u{i}" for i in range(nu)],
        position=[0, 1], Q=[1] * nx, R=[1] * nu, state_lower=[0] * nx, state_upper=[1] * nx,
        input_lower=[0] * nu, input_upper=[1] * nu, name="box",
    )  # fmt: skip


class Squares(Projection):
    """z = (sum of the squares of (x, u), x_0), v = (x_1, x_2)."""

    def forward(self, xu):
        n = self.source.nx + self.source.nu
        out = [sum(xu[i] ** 2 for i in range(n)), xu[0], xu[1], xu[2]]
        return ca.vertcat(*out) if isinstance(xu, ca.SX) else np.array(out)


def test_assumption3_checks_the_corners_of_ten_entries():
    # only the corner (1, ..., 1) of [0, 1]^10 reaches a sum of squares above 9.5
    p = Squares().bind(box(5, 5), point(state_upper=[9.5, INF]))
    with pytest.raises(ConfigError, match=r"at \(x, u\) = \[1\.0(, 1\.0){9}\] gives z\[0\] = 10,"):
        check_assumption3(p)


def test_assumption3_reports_the_first_seeded_sample_every_time():
    # eleven entries: no corners, and every sample of the box violates z_0 <= -1; the first of
    # the generator seeded with 0 is named, the same on every build
    p = Squares().bind(box(6, 5), point(state_upper=[-1, INF]))
    first = np.random.default_rng(0).random((SAMPLES, 11))[0]
    message = (
        f"Assumption 3 fails: the projection of X_CI of 'box' at (x, u) = "
        f"{np.round(first, 6).tolist()} gives z[0] = {np.sum(first**2):.6g}, outside Z_CI of "
        "'point' [-inf, -1.0]"
    )
    for _ in range(2):
        with pytest.raises(ConfigError) as err:
            check_assumption3(p)
        assert str(err.value) == message


def test_a_forward_that_refuses_symbols_is_quoted_with_the_joint_symbol():
    class NumbersOnly(Projection):
        def forward(self, xu):
            raise TypeError(f"numbers only, got {xu}")

    with pytest.raises(ConfigError, match=r"^cannot be evaluated on 6 entries \(numbers only, "
                       r"got \[xu_0, xu_1, xu_2, xu_3, xu_4, xu_5\]\)$"):  # fmt: skip
        NumbersOnly().bind(vehicle(), point())


def test_numbers_of_any_real_dtype_are_mapped_in_double_precision():
    xu = np.array([1.0, -2.0, 0.5, 2.0, 0.0, 0.0])
    want = [1.0, -2.0, 2 * np.cos(0.5), 2 * np.sin(0.5)]
    p = VehicleToPoint()
    for value in (xu.astype(np.float32), xu.astype(np.longdouble)):
        zv = p(value)
        assert zv.dtype == np.float64
        np.testing.assert_allclose(zv, want, rtol=1e-15)  # float32 cos is off by ~1e-8
        cols = p(np.column_stack([value, value]))
        assert cols.dtype == np.float64
        np.testing.assert_allclose(cols, np.column_stack([want, want]), rtol=1e-15)
    lifted = p.lift(np.array([1.0, -2.0, 3.0, 4.0], np.float32))
    assert lifted.dtype == np.float64
    np.testing.assert_allclose(lifted, [1.0, -2.0, np.arctan2(4.0, 3.0), 5.0, 0, 0], rtol=1e-15)
    # a numeric CasADi value is NumPy to both kinds: a column
    col = p(ca.DM(xu))
    assert isinstance(col, np.ndarray) and col.shape == (4, 1)
    np.testing.assert_allclose(col.ravel(), want, rtol=1e-15)
    lin = LinearProjection(PAPER_P)
    col = lin(ca.DM(xu))
    assert isinstance(col, np.ndarray)
    np.testing.assert_array_equal(col, [[1.0], [0.5], [-2.0], [2.0]])
    assert lin(xu.astype(np.longdouble)).dtype == np.float64
    assert lin([1, 2, 3, 4, 5, 6]).dtype == np.float64


def test_vehicle_forward_is_numpy_in_numpy_out_and_takes_columns():
    xu = np.array([1.0, -2.0, 0.5, 2.0, 0.0, 0.0])
    p = VehicleToPoint()
    zv = p.forward(xu)
    assert isinstance(zv, np.ndarray) and zv.dtype == np.float64
    assert p.forward(xu.astype(np.float32)).dtype == np.float64
    cols = np.column_stack([xu, 2 * xu])
    np.testing.assert_allclose(p.forward(cols), p(cols), rtol=1e-15)


def test_a_forward_in_single_precision_still_gives_float64():
    class Single(Projection):  # e.g. a learned map evaluated in float32
        def forward(self, xu):
            return np.asarray(xu[:4], np.float32)

    xu = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    one = Single()(xu)
    assert one.dtype == np.float64 and one.shape == (4,)
    cols = Single()(np.column_stack([xu, xu]))
    assert cols.dtype == np.float64 and cols.shape == (4, 2)
    np.testing.assert_array_equal(cols[:, 1], [1.0, 2.0, 3.0, 4.0])

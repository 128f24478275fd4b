"""Prediction models: a discrete map x+ = f(x, u, dt) with names, bounds, weights and a CI set.

:class:`Model` is the interface everything downstream uses: the OCP takes the discrete map
(:meth:`Model.discrete`), the plant steps it (:meth:`Model.step`), the certificate and the
fallback use the CI-keeping input (:meth:`Model.ci_input`), the initial guesses place the model
on a path (:meth:`Model.state_on_path`, :meth:`Model.at_rest`). A model knows nothing of horizons.

- :class:`LinearModel`: x+ = A(dt) x + B(dt) u with A(dt) = I + dt A_c, B(dt) = dt B_c, the
  forward-Euler form of a continuous pair (A_c, B_c), as both models of the paper (eqs.
  sim_model_det, sim_model_cor): :class:`DoubleIntegrator`, :class:`SingleIntegrator`.
- :class:`NonlinearModel`: a continuous-time ODE x' = ode(x, u) integrated by explicit RK4
  (default) or Euler over ``substeps`` sub-steps of each step, or a discrete map given as is:
  :class:`KinematicBicycle` for the vehicle scenario; a user subclasses it (or passes ``ode``).

A config entry instantiates a model by ``_target_``
(:func:`mgmpc.problem.scenario.instantiate_model`); every argument is checked here, and a bad one
raises :class:`~mgmpc.config.ConfigError` naming the argument in one line.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import casadi as ca
import numpy as np

from mgmpc.checks import check_size, check_vector, check_weights
from mgmpc.config import ConfigError

SYMBOLIC = (ca.SX, ca.MX)


def _bound(name: str, values, n: int, default: float) -> np.ndarray:
    """A bound: ``n`` entries, infinite ones meaning none (the default)."""
    if values is None:
        return np.full(n, float(default))
    return check_vector(name, values, n, limit=None, allow_inf=True)


def _bounds(key: str, lower, upper, n: int) -> tuple[np.ndarray, np.ndarray]:
    lo = _bound(f"{key}_lower", lower, n, -np.inf)
    hi = _bound(f"{key}_upper", upper, n, np.inf)
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        i = int(bad[0])
        raise ConfigError(f"{key}_lower[{i}]: lower bound {lo[i]} exceeds upper bound {hi[i]}")
    return lo, hi


@runtime_checkable
class PredictionModel(Protocol):
    """The contract of a model, as the horizon, the OCP, the guesses, the loop and Theorem 1's
    check use it. :class:`Model` implements it; a model of your own subclasses :class:`Model`
    (configs may name only its subclasses by ``_target_``) or one of its children and
    implements :meth:`discrete_expr`."""

    name: str
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    position: tuple[int, int]  # indices of (p_x, p_y) in the state
    state_lower: np.ndarray
    state_upper: np.ndarray
    input_lower: np.ndarray
    input_upper: np.ndarray
    Q: np.ndarray  # diagonal of the base stage weight of the state
    R: np.ndarray  # ... of the input
    ci_lower: np.ndarray  # the control-invariant set as bounds on the state
    ci_upper: np.ndarray
    ci_input_zero: bool  # the CI set also fixes the segment's last input to zero

    @property
    def nx(self) -> int: ...

    @property
    def nu(self) -> int: ...

    def discrete(self) -> ca.Function:
        """``f(x, u, dt) -> x_next`` as a CasADi Function (numbers and symbols alike)."""
        ...

    def step(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        """One step in NumPy (the plant)."""
        ...

    def ci_input(self, x, dt: float):
        """An input within bounds that keeps (or drives) the state in the CI set."""
        ...

    def state_on_path(self, x: np.ndarray, position: np.ndarray, velocity: np.ndarray):
        """The state at a planar position with a planar velocity (homotopy guesses)."""
        ...

    def at_rest(self, x: np.ndarray) -> np.ndarray:
        """``x`` at rest where it is."""
        ...


class Model:
    """A prediction model (or plant): dimensions, bounds, base weights, CI set, discrete map.

    Parameters
    ----------
    state_names, input_names : sequence of str
        Names of the states and inputs (their number fixes nx and nu).
    position : sequence of int
        Indices of (p_x, p_y) in the state: where obstacles and the side are measured.
    state_lower, state_upper, input_lower, input_upper : sequence of float, optional
        Bounds (default unbounded).
    Q, R : sequence of float
        Diagonals of the base stage weights (paper eq. cost_s).
    ci_lower, ci_upper : sequence of float, optional
        The control-invariant set as bounds on the state (default: the state bounds).
    ci_input_zero : bool
        The CI set also fixes the last input of a segment to zero ("standstill" reading).
    name : str
        Name in the scenario (set by :func:`mgmpc.problem.scenario.build_scenario`).

    Notes
    -----
    Subclasses implement :meth:`discrete_expr`; they may refine :meth:`ci_input`,
    :meth:`state_on_path` and :meth:`at_rest`.
    """

    def __init__(
        self,
        state_names: Sequence[str],
        input_names: Sequence[str],
        position: Sequence[int],
        Q: Sequence[float],
        R: Sequence[float],
        state_lower: Sequence[float] | None = None,
        state_upper: Sequence[float] | None = None,
        input_lower: Sequence[float] | None = None,
        input_upper: Sequence[float] | None = None,
        ci_lower: Sequence[float] | None = None,
        ci_upper: Sequence[float] | None = None,
        ci_input_zero: bool = False,
        name: str = "model",
    ):
        self.name = str(name)
        self.state_names = tuple(str(s) for s in state_names)
        self.input_names = tuple(str(s) for s in input_names)
        nx, nu = len(self.state_names), len(self.input_names)
        if nx < 1 or nu < 1:
            raise ConfigError(f"state_names, input_names: need at least one each, got {nx}, {nu}")
        for key, names in (("state_names", self.state_names), ("input_names", self.input_names)):
            if len(set(names)) != len(names):
                raise ConfigError(f"{key}: names must be distinct, got {list(names)}")
        pos = list(position)
        if len(pos) != 2:
            raise ConfigError(f"position: expected 2 entries, got {len(pos)}")
        if any(not isinstance(i, int | np.integer) or not 0 <= i < nx for i in pos):
            raise ConfigError(f"position: indices must lie in [0, {nx}), got {pos}")
        if pos[0] == pos[1]:
            raise ConfigError(f"position: p_x and p_y must be distinct states, got {pos}")
        self.position = (int(pos[0]), int(pos[1]))
        self.state_lower, self.state_upper = _bounds("state", state_lower, state_upper, nx)
        self.input_lower, self.input_upper = _bounds("input", input_lower, input_upper, nu)
        self.Q, self.R = check_weights("Q", Q, nx), check_weights("R", R, nu)
        c_lo, c_hi = _bounds(
            "ci",
            self.state_lower if ci_lower is None else ci_lower,
            self.state_upper if ci_upper is None else ci_upper,
            nx,
        )
        lo, hi = np.maximum(self.state_lower, c_lo), np.minimum(self.state_upper, c_hi)
        if (lo > hi).any():
            i = int(np.flatnonzero(lo > hi)[0])
            raise ConfigError(
                f"ci_lower[{i}]: control-invariant set [{c_lo[i]}, {c_hi[i]}] does not meet "
                f"the state bounds [{self.state_lower[i]}, {self.state_upper[i]}]"
            )
        self.ci_lower, self.ci_upper = c_lo, c_hi
        self.ci_input_zero = bool(ci_input_zero)
        self._discrete: ca.Function | None = None

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, nx={self.nx}, nu={self.nu})"

    @property
    def nx(self) -> int:
        return len(self.state_names)

    @property
    def nu(self) -> int:
        return len(self.input_names)

    def discrete_expr(self, x: ca.SX, u: ca.SX, dt: ca.SX) -> ca.SX:
        """x+ as a CasADi expression of the symbols ``x``, ``u`` and ``dt``."""
        raise NotImplementedError

    def discrete(self) -> ca.Function:
        """CasADi function ``f(x, u, dt) -> x_next`` (built once)."""
        if self._discrete is None:
            x, u, dt = ca.SX.sym("x", self.nx), ca.SX.sym("u", self.nu), ca.SX.sym("dt")
            xn = self.discrete_expr(x, u, dt)
            self._discrete = ca.Function(
                f"f_{self.name}", [x, u, dt], [xn], ["x", "u", "dt"], ["x_next"]
            )
        return self._discrete

    def step(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        """One step of the model in NumPy (the plant)."""
        return np.asarray(self.discrete()(x, u, dt), float).ravel()

    def ci_input(self, x, dt: float):
        """An input within bounds that keeps (or drives) the state in the CI set, for NumPy or
        CasADi ``x``: the fallback's brake and the extension of Theorem 1's candidate. The
        default is zero (clipped to the bounds): right for a kinematic model, whose state stays
        where it is."""
        zero = np.clip(np.zeros(self.nu), self.input_lower, self.input_upper)
        return ca.SX(zero) if isinstance(x, SYMBOLIC) else zero

    def velocity_index(self, i: int) -> int | None:
        """The state that state ``i`` integrates (p_x -> v_x), or None (unknown, or kinematic)."""
        return None

    def state_on_path(self, x: np.ndarray, position: np.ndarray, velocity: np.ndarray):
        """The state at planar ``position`` moving with planar ``velocity`` (homotopy guesses):
        ``x`` with the position components replaced, and the velocity components where known."""
        out = np.array(x, float)
        for axis, ip in enumerate(self.position):
            out[ip] = position[axis]
            iv = self.velocity_index(ip)
            if iv is not None:
                out[iv] = velocity[axis]
        return out

    def at_rest(self, x: np.ndarray) -> np.ndarray:
        """``x`` at rest where it is: velocity components zero (the ``hold`` guess's ``rest``)."""
        return self.state_on_path(x, np.asarray(x, float)[list(self.position)], np.zeros(2))


class LinearModel(Model):
    """x+ = (I + dt A_c) x + dt B_c u: the forward-Euler form of (A_c, B_c).

    Parameters
    ----------
    Ac, Bc : array_like
        Continuous-time matrices (nx x nx, nx x nu).
    **kwargs
        Those of :class:`Model`.
    """

    def __init__(self, Ac, Bc, **kwargs):
        super().__init__(**kwargs)
        self.Ac = _matrix("Ac", Ac, (self.nx, self.nx))
        self.Bc = _matrix("Bc", Bc, (self.nx, self.nu))

    def A(self, dt: float) -> np.ndarray:
        """Discrete state matrix for step ``dt``."""
        return np.eye(self.nx) + dt * self.Ac

    def B(self, dt: float) -> np.ndarray:
        """Discrete input matrix for step ``dt``."""
        return dt * self.Bc

    def discrete_expr(self, x, u, dt):
        return (ca.DM.eye(self.nx) + dt * ca.DM(self.Ac)) @ x + dt * ca.DM(self.Bc) @ u

    def step(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        return self.A(dt) @ np.asarray(x, float) + self.B(dt) @ np.asarray(u, float)

    def velocity_index(self, i: int) -> int | None:
        row = np.flatnonzero(self.Ac[i])
        return int(row[0]) if row.size else None

    def brake_law(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Gain ``K`` and offset ``c`` of :meth:`ci_input` before clipping: u = K x + c."""
        fixed = np.flatnonzero(self.ci_lower == self.ci_upper)
        K, c = np.zeros((self.nu, self.nx)), np.zeros(self.nu)
        if fixed.size:
            S = np.eye(self.nx)[fixed]
            # least-squares (minimum-norm) input reaching S x+ = ci_lower[fixed]
            pinv = np.linalg.pinv(S @ self.B(dt))
            K, c = -pinv @ S @ self.A(dt), pinv @ self.ci_lower[fixed]
        return K, c

    def ci_input(self, x, dt: float):
        """The input that drives the CI-fixed components (velocities) towards their fixed values
        in one step, in the least-squares sense, clipped to the bounds; zero if none are fixed."""
        K, c = self.brake_law(dt)
        if isinstance(x, SYMBOLIC):
            return ca.fmin(ca.fmax(ca.DM(K) @ x + c, self.input_lower), self.input_upper)
        return np.clip(K @ np.asarray(x, float) + c, self.input_lower, self.input_upper)


class DoubleIntegrator(LinearModel):
    """Planar point mass, x = [p_x, v_x, p_y, v_y], u = [F_x, F_y] (paper eq. sim_model_det).

    Parameters
    ----------
    mass : float
        Mass (kg), > 0.
    **kwargs
        Those of :class:`Model` (4 state names, 2 input names).
    """

    def __init__(self, mass: float = 1.0, **kwargs):
        mass = check_size("mass", mass)
        _dims("DoubleIntegrator", kwargs, 4, 2)
        Ac = np.zeros((4, 4))
        Ac[0, 1] = Ac[2, 3] = 1.0
        Bc = np.zeros((4, 2))
        Bc[1, 0] = Bc[3, 1] = 1.0 / mass
        self.mass = mass
        super().__init__(Ac, Bc, **kwargs)


class SingleIntegrator(LinearModel):
    """Planar kinematic point, z = [p_x, p_y], v = [v_x, v_y] (paper eq. sim_model_cor)."""

    def __init__(self, **kwargs):
        _dims("SingleIntegrator", kwargs, 2, 2)
        super().__init__(np.zeros((2, 2)), np.eye(2), **kwargs)


class NonlinearModel(Model):
    """x+ from a continuous-time ODE by explicit RK4 (or Euler), or from a discrete map.

    Parameters
    ----------
    ode : callable, optional
        ``ode(x, u) -> x'`` on CasADi symbols; or override the method :meth:`ode`.
    discrete_map : callable, optional
        ``discrete_map(x, u, dt) -> x+`` on CasADi symbols, used as is (no integrator).
    integrator : {"rk4", "euler"}
        Integration of ``ode`` over each step.
    substeps : int
        Integration steps per model step (>= 1).
    **kwargs
        Those of :class:`Model`.
    """

    INTEGRATORS = ("rk4", "euler")

    def __init__(
        self,
        ode: Callable | None = None,
        discrete_map: Callable | None = None,
        integrator: str = "rk4",
        substeps: int = 1,
        **kwargs,
    ):
        super().__init__(**kwargs)
        if integrator not in self.INTEGRATORS:
            raise ConfigError(
                f"integrator: unknown '{integrator}', expected one of {self.INTEGRATORS}"
            )
        if not (isinstance(substeps, int | np.integer) and 1 <= substeps <= 1000):
            raise ConfigError(f"substeps: must be an integer in [1, 1000], got {substeps}")
        if ode is not None and discrete_map is not None:
            raise ConfigError("ode, discrete_map: give one, not both")
        self._ode, self._map = ode, discrete_map
        self.integrator, self.substeps = integrator, int(substeps)
        if discrete_map is None and ode is None and type(self).ode is NonlinearModel.ode:
            raise ConfigError(
                "ode: required (an ode(x, u) callable, a discrete_map, or a subclass)"
            )
        self._check_dimensions()

    def ode(self, x, u):
        """x' = ode(x, u) on CasADi symbols."""
        return self._ode(x, u)

    def _check_dimensions(self) -> None:
        x, u, dt = ca.SX.sym("x", self.nx), ca.SX.sym("u", self.nu), ca.SX.sym("dt")
        try:
            out = self.discrete_expr(x, u, dt)
        except Exception as exc:  # a user's function with the wrong arity or indexing
            why = f"{type(exc).__name__}: {exc}".splitlines()[0]
            raise ConfigError(
                f"ode: cannot be evaluated on {self.nx} states, {self.nu} inputs ({why})"
            ) from None
        if out.shape != (self.nx, 1):
            raise ConfigError(f"ode: returns shape {out.shape}, expected ({self.nx}, 1)")

    def discrete_expr(self, x, u, dt):
        if self._map is not None:
            return ca.vertcat(self._map(x, u, dt))
        h = dt / self.substeps
        for _ in range(self.substeps):
            if self.integrator == "euler":
                x = x + h * ca.vertcat(self.ode(x, u))
                continue
            k1 = ca.vertcat(self.ode(x, u))
            k2 = ca.vertcat(self.ode(x + h / 2 * k1, u))
            k3 = ca.vertcat(self.ode(x + h / 2 * k2, u))
            k4 = ca.vertcat(self.ode(x + h * k3, u))
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x


class KinematicBicycle(NonlinearModel):
    """Kinematic bicycle at the rear axle: x = [p_x, p_y, psi, v], u = [a, delta].

    p_x' = v cos psi, p_y' = v sin psi, psi' = v tan(delta) / wheelbase, v' = a.

    Parameters
    ----------
    wheelbase : float
        Distance between the axles (m), > 0.
    **kwargs
        Those of :class:`NonlinearModel` (4 state names, 2 input names; no ``ode``).

    Notes
    -----
    The CI-keeping input steers straight and brakes as hard as the bounds allow towards
    standstill: from a state with psi = 0 it keeps psi = 0 and reaches v = 0 (see
    :meth:`ci_input`).
    """

    heading_index = 2  # the state the car points along (drawn as an oriented box)

    def __init__(self, wheelbase: float = 2.7, **kwargs):
        wheelbase = check_size("wheelbase", wheelbase)
        _dims("KinematicBicycle", kwargs, 4, 2)
        self.wheelbase = wheelbase
        super().__init__(**kwargs)

    def ode(self, x, u):
        return ca.vertcat(
            x[3] * ca.cos(x[2]), x[3] * ca.sin(x[2]), x[3] * ca.tan(u[1]) / self.wheelbase, u[0]
        )

    def ci_input(self, x, dt: float):
        """Steering zero, and the deceleration that stops the car within the step if the bounds
        allow it, else the hardest braking (never a negative speed)."""
        lo, hi = self.input_lower[0], self.input_upper[0]
        if isinstance(x, SYMBOLIC):
            return ca.vertcat(ca.fmin(ca.fmax(-x[3] / dt, lo), hi), 0.0)
        return np.array([float(np.clip(-x[3] / dt, lo, hi)), 0.0])

    def state_on_path(self, x, position, velocity):
        out = np.array(x, float)
        out[list(self.position)] = position
        speed = float(np.hypot(*velocity))
        if speed > 1e-9:
            out[2], out[3] = float(np.arctan2(velocity[1], velocity[0])), speed
        return out

    def at_rest(self, x):
        out = np.array(x, float)
        out[3] = 0.0
        return out


def _matrix(name: str, values, shape: tuple[int, int]) -> np.ndarray:
    try:
        arr = np.asarray([list(r) for r in values], dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: must be a {shape[0]} x {shape[1]} matrix of numbers") from None
    if arr.shape != shape:
        raise ConfigError(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ConfigError(f"{name}: must be finite")
    return arr


def _dims(cls: str, kwargs: dict, nx: int, nu: int) -> None:
    got = len(list(kwargs.get("state_names", []))), len(list(kwargs.get("input_names", [])))
    if got != (nx, nu):
        raise ConfigError(f"{cls} has {nx} states and {nu} inputs, got {got[0]} and {got[1]}")

"""Projections between the models of consecutive segments: (z, v) = P(x, u) at a boundary.

A :class:`Projection` maps the joint (state, input) vector of the source model onto the joint
vector of the target model (paper eq. sim_projection), as a function on NumPy and CasADi values,
and lifts a target vector back (:meth:`Projection.lift`), which the shifted initial guess needs
when a value from a later segment falls into an earlier one. :class:`LinearProjection` is a
matrix P with the least-norm lift pinv(P); a nonlinear projection subclasses :class:`Projection`
(e.g. :class:`VehicleToPoint`).

:func:`check_assumption3` checks the paper's Assumption 3 numerically at build time: the
projection of the source's CI set (with inputs in their bounds) lies in the target's CI set.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from mgmpc.config import ConfigError
from mgmpc.problem.models import SYMBOLIC, Model

# Where a bound is infinite, samples of a set are drawn within this range instead (m, m/s, ...).
SAMPLE_RANGE = 100.0
SAMPLES = 256


class Projection:
    """(z, v) = P(x, u) from ``source`` onto ``target``; subclasses implement :meth:`forward`
    and :meth:`lift`."""

    def __init__(self, source: Model | None = None, target: Model | None = None):
        self.source, self.target = source, target

    @property
    def linear(self) -> bool:
        """Whether the map is a matrix (then guesses are linear operators, built once)."""
        return False

    def bind(self, source: Model, target: Model) -> Projection:
        """Attach the two models (their dimensions are checked by :meth:`check`)."""
        self.source, self.target = source, target
        self.check()
        return self

    def check(self) -> None:
        """Raise :class:`ConfigError` unless the map fits the two models."""
        n_in = self.source.nx + self.source.nu
        xu = ca.SX.sym("xu", n_in)
        try:
            out = ca.vertcat(self.forward(xu))
        except Exception as exc:
            raise ConfigError(
                f"cannot be evaluated on {n_in} entries ({exc})".splitlines()[0]
            ) from None
        n_out = self.target.nx + self.target.nu
        if out.shape != (n_out, 1):
            raise ConfigError(
                f"maps {self.source.name} (x, u) onto {out.shape[0]} entries, {self.target.name} "
                f"(z, v) has {n_out}"
            )

    def forward(self, xu):
        """The joint (z, v) of the target for the joint (x, u) of the source."""
        raise NotImplementedError

    def lift(self, zv: np.ndarray) -> np.ndarray:
        """A joint (x, u) of the source that projects onto ``zv`` (NumPy; trailing axes are
        columns)."""
        raise NotImplementedError

    def __call__(self, xu):
        if isinstance(xu, SYMBOLIC):
            return self.forward(xu)
        xu = np.asarray(xu, float)
        if xu.ndim == 1:
            return np.asarray(self.forward(xu), float).ravel()
        return np.column_stack([np.asarray(self.forward(c), float).ravel() for c in xu.T])


class LinearProjection(Projection):
    """(z, v) = P (x, u) for a matrix P (rows: target entries, columns: source entries)."""

    def __init__(self, matrix, source: Model | None = None, target: Model | None = None):
        super().__init__(source, target)
        try:
            self.matrix = np.asarray([list(r) for r in matrix], dtype=float)
        except TypeError:
            raise ConfigError("matrix: must be a list of rows") from None
        except ValueError:
            raise ConfigError("matrix: entries must be numbers, rows of one length") from None
        if not np.isfinite(self.matrix).all():
            raise ConfigError("matrix: must be finite")
        self._pinv = np.linalg.pinv(self.matrix)
        self._pinv.setflags(write=False)

    @property
    def linear(self) -> bool:
        return True

    def check(self) -> None:
        rows = self.target.nx + self.target.nu
        cols = self.source.nx + self.source.nu
        if self.matrix.shape != (rows, cols):
            raise ConfigError(
                f"matrix: expected shape ({rows}, {cols}) mapping {self.source.name} (x, u) onto "
                f"{self.target.name} (z, v), got {self.matrix.shape}"
            )
        rank = np.linalg.matrix_rank(self.matrix)
        if rank < rows:
            raise ConfigError(f"matrix: must be surjective (rank {rows}), got rank {rank}")

    def forward(self, xu):
        if isinstance(xu, SYMBOLIC):
            return ca.DM(self.matrix) @ xu
        return self.matrix @ xu

    def __call__(self, xu):
        return self.forward(xu if isinstance(xu, SYMBOLIC) else np.asarray(xu, float))

    def lift(self, zv):
        """The least-norm lift pinv(P) zv: for the paper's P it restores positions and
        velocities and sets the force to zero."""
        return self._pinv @ zv


class VehicleToPoint(Projection):
    """A planar vehicle [p_x, p_y, heading, speed] (a kinematic bicycle, a unicycle) onto a planar
    kinematic point [p_x, p_y], [v_x, v_y]: positions kept, the velocity vector v (cos psi,
    sin psi) becomes the point's input. The lift takes heading and speed from the velocity (zero
    inputs)."""

    def forward(self, xu):
        f = ca.cos if isinstance(xu, SYMBOLIC) else np.cos
        g = ca.sin if isinstance(xu, SYMBOLIC) else np.sin
        out = [xu[0], xu[1], xu[3] * f(xu[2]), xu[3] * g(xu[2])]
        return ca.vertcat(*out) if isinstance(xu, SYMBOLIC) else np.array(out, float)

    def lift(self, zv):
        zv = np.asarray(zv, float)
        heading = np.arctan2(zv[3], zv[2])
        speed = np.hypot(zv[2], zv[3])
        zero = np.zeros_like(speed)
        return np.stack([zv[0], zv[1], heading, speed, zero, zero])


def identity(model: Model) -> LinearProjection:
    """The identity from ``model`` onto itself (consecutive segments of one model)."""
    return LinearProjection(np.eye(model.nx + model.nu), model, model)


def _box_samples(lo: np.ndarray, hi: np.ndarray, rng) -> np.ndarray:
    """Corners and uniform samples of the box [lo, hi], infinite bounds cut at SAMPLE_RANGE."""
    lo = np.where(np.isfinite(lo), lo, np.minimum(-SAMPLE_RANGE, hi))
    hi = np.where(np.isfinite(hi), hi, np.maximum(SAMPLE_RANGE, lo))
    n = lo.size
    corners = (
        np.array(np.meshgrid(*[[a, b] for a, b in zip(lo, hi, strict=True)])).reshape(n, -1).T
        if n <= 10
        else np.empty((0, n))
    )
    return np.vstack([corners, lo + (hi - lo) * rng.random((SAMPLES, n))])


def check_assumption3(p: Projection, tol: float = 1e-9) -> None:
    """Raise :class:`ConfigError` unless P maps X_CI (inputs within bounds) into Z_CI.

    Exact interval arithmetic for a linear projection; corners and random samples of the sets
    (infinite bounds cut at ``SAMPLE_RANGE``) for a nonlinear one.
    """
    src, tgt = p.source, p.target
    lo = np.concatenate([np.maximum(src.ci_lower, src.state_lower), src.input_lower])
    hi = np.concatenate([np.minimum(src.ci_upper, src.state_upper), src.input_upper])
    z_lo = np.maximum(tgt.ci_lower, tgt.state_lower)
    z_hi = np.minimum(tgt.ci_upper, tgt.state_upper)
    nz = tgt.nx
    if p.linear:
        P = p.matrix[:nz]
        with np.errstate(invalid="ignore"):  # 0 * inf: an entry that P does not read
            ends = np.stack([P * lo, P * hi])
        ends = np.where(P == 0, 0.0, ends)
        low, high = ends.min(axis=0).sum(axis=1), ends.max(axis=0).sum(axis=1)
        bad = np.flatnonzero((low < z_lo - tol) | (high > z_hi + tol))
        if bad.size:
            i = int(bad[0])
            raise ConfigError(
                f"Assumption 3 fails: the projection of X_CI of '{src.name}' reaches "
                f"z[{i}] in [{low[i]}, {high[i]}], outside Z_CI of '{tgt.name}' "
                f"[{z_lo[i]}, {z_hi[i]}]"
            )
        return
    samples = _box_samples(lo, hi, np.random.default_rng(0))
    z = p(samples.T)[:nz].T
    out = (z < z_lo - tol) | (z > z_hi + tol)
    if out.any():
        k, i = (int(v[0]) for v in np.nonzero(out))
        raise ConfigError(
            f"Assumption 3 fails: the projection of X_CI of '{src.name}' at (x, u) = "
            f"{np.round(samples[k], 6).tolist()} gives z[{i}] = {z[k, i]:.6g}, outside Z_CI of "
            f"'{tgt.name}' [{z_lo[i]}, {z_hi[i]}]"
        )

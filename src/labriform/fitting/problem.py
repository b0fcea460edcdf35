"""The least-squares problem in internal coordinates: residuals and the batched Jacobian."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..params import ParameterError
from .settings import _NAN_RESIDUAL, BatchModel


class _Problem:
    """Internal coordinates, residuals and the batched central-difference Jacobian."""

    def __init__(self, model: BatchModel, y, sigma, log, scale, lower_z, upper_z, fd_step):
        self.model, self.y, self.sigma = model, y, sigma
        self.log, self.scale = log, scale
        self.lz, self.uz, self.h = lower_z, upper_z, fd_step
        self.nfev = 0
        self.n_points = 0
        self._cache: tuple[bytes, np.ndarray] | None = None

    def to_x(self, z: np.ndarray) -> np.ndarray:
        z = np.asarray(z, dtype=float)
        return np.where(self.log, np.exp(z), z * self.scale)

    def to_z(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.log, np.log(np.where(self.log, x, 1.0)), x / self.scale)

    def predict(self, Z: np.ndarray) -> np.ndarray:
        """Model predictions (k, m) at k internal points (k, p)."""
        Z = np.atleast_2d(Z)
        F = np.asarray(self.model(self.to_x(Z)), dtype=float).reshape(Z.shape[0], -1)
        if F.shape[1] != self.y.size:
            raise ParameterError(f"the model returned {F.shape[1]} predictions for "
                                 f"{self.y.size} measurements")
        self.nfev += 1
        self.n_points += Z.shape[0]
        return F

    def residuals_of(self, F: np.ndarray) -> np.ndarray:
        R = (F - self.y) / self.sigma
        return np.where(np.isfinite(R), R, _NAN_RESIDUAL)

    def fun(self, z: np.ndarray) -> np.ndarray:
        key = np.asarray(z, dtype=float).tobytes()
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        r = self.residuals_of(self.predict(z[None, :]))[0]
        self._cache = (key, r)
        return r

    def jac(self, z: np.ndarray) -> np.ndarray:
        """Central differences (one-sided next to a bound), all columns in one model batch."""
        z = np.asarray(z, dtype=float)
        p = z.size
        plus, minus = z + self.h, z - self.h
        fwd = plus > self.uz            # would step over the upper bound: backward difference
        bwd = minus < self.lz           # over the lower bound: forward difference
        pts, cols = [], []
        for j in range(p):
            a = z.copy()
            b = z.copy()
            if fwd[j] and not bwd[j]:
                b[j] = minus[j]
                denom = self.h
            elif bwd[j] and not fwd[j]:
                a[j] = plus[j]
                denom = self.h
            else:
                a[j], b[j] = plus[j], minus[j]
                denom = 2 * self.h
            pts += [a, b]
            cols.append(denom)
        need_centre = any(np.array_equal(q, z) for q in pts)
        R = self.residuals_of(self.predict(np.array(pts)))
        if need_centre:
            r0 = self.fun(z)
            for k, q in enumerate(pts):
                if np.array_equal(q, z):
                    R[k] = r0
        J = np.empty((self.y.size, p))
        for j in range(p):
            J[:, j] = (R[2 * j] - R[2 * j + 1]) / cols[j]
        return J


def _as_batch(model: Callable, vectorized: bool) -> BatchModel:
    if vectorized:
        return model
    return lambda X: np.array([np.asarray(model(x), dtype=float) for x in X])

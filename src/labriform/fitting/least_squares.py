"""The fit itself (:func:`fit`) and the propagation of its covariance (:func:`predict`)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np
from scipy import optimize

from ..params import ParameterError
from .problem import _as_batch, _Problem
from .results import FitResult
from .settings import DEFAULT_BOUND_FACTOR, FD_STEP
from .statistics import _bootstrap, _statistics


def fit(model: Callable, y: Sequence[float], sigma: Sequence[float] | None = None, *,
        names: Sequence[str], x0: Sequence[float],
        bounds: Sequence[tuple[float, float]] | None = None,
        log: bool | Sequence[bool] = True, absolute_sigma: bool = True,
        vectorized: bool = False, fd_step: float = FD_STEP, labels: Sequence[str] = (),
        bootstrap: int = 0, bootstrap_method: str | None = None, seed: int | None = 0,
        max_nfev: int | None = None, xtol: float = 1e-8, ftol: float = 1e-10,
        gtol: float = 1e-10, extra_warnings: Sequence[str] = ()) -> FitResult:
    """Weighted nonlinear least squares of ``model`` to ``y`` with standard deviations ``sigma``.

    Parameters
    ----------
    model
        ``model(x) -> (m,)`` predictions for a parameter vector ``x`` (p,), natural units; with
        ``vectorized=True`` ``model(X) -> (k, m)`` for k parameter vectors ``X`` (k, p), so a
        whole Jacobian (2 p vectors) is one call. NaN predictions are allowed (they are given
        a huge residual, so the optimiser steps away from them).
    y, sigma
        measurements (m,) and their standard deviations (m,), > 0; ``sigma=None`` means 1.
    names, x0
        parameter names (for messages) and the start (p,).
    bounds
        ``[(lo, hi), ...]`` per parameter; default ``x0 / 1e3 .. x0 * 1e3`` for a log-space
        parameter, unbounded otherwise. ``x0`` is clipped into the bounds.
    log
        per parameter (or one bool for all): fit ``log x`` (the parameter must be positive).
    absolute_sigma
        True: ``sigma`` are true standard deviations; False: relative weights, so the
        covariance is scaled by ``chi2_reduced`` (errors estimated from the scatter).
    fd_step
        central-difference step in internal coordinates (``log x``, or ``x / |x0|``); must be
        large next to the model's own noise (the fast engine: ~1e-4 relative).
    bootstrap, bootstrap_method, seed
        number of bootstrap refits (0: none); ``"parametric"`` (default when
        ``absolute_sigma``) or ``"residual"``; seed of the resampling.

    Returns
    -------
    FitResult
    """
    t_start = time.perf_counter()
    names = tuple(names)
    p = len(names)
    x0 = np.asarray(x0, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float).reshape(-1)
    m = y.size
    sigma = np.ones(m) if sigma is None else np.asarray(sigma, dtype=float).reshape(-1)
    if x0.size != p:
        raise ParameterError(f"fit: {x0.size} start values for {p} parameters {names}")
    if p == 0:
        raise ParameterError("fit: no parameters to fit")
    if m == 0:
        raise ParameterError("fit: no measurements")
    if sigma.size != m or not np.all(np.isfinite(sigma)) or np.any(sigma <= 0):
        raise ParameterError("fit: sigma must be m finite positive numbers")
    if not np.all(np.isfinite(y)):
        raise ParameterError("fit: measurements must be finite")
    logs = np.array([bool(log)] * p if isinstance(log, (bool, np.bool_)) else
                    [bool(v) for v in log])
    if logs.size != p:
        raise ParameterError(f"fit: log has {logs.size} entries for {p} parameters")
    for j in range(p):
        if not math.isfinite(x0[j]):
            raise ParameterError(f"{names[j]}: start value {x0[j]!r} is not finite")
        if logs[j] and x0[j] <= 0:
            raise ParameterError(f"{names[j]}: start value {x0[j]:g} is invalid: a log-space "
                                 "fit needs a positive start")
    lo = np.empty(p)
    hi = np.empty(p)
    for j in range(p):
        if bounds is not None and bounds[j] is not None:
            lo[j], hi[j] = (float(b) for b in bounds[j])
        elif logs[j]:
            lo[j], hi[j] = x0[j] / DEFAULT_BOUND_FACTOR, x0[j] * DEFAULT_BOUND_FACTOR
        else:
            lo[j], hi[j] = -np.inf, np.inf
        if not lo[j] < hi[j]:
            raise ParameterError(f"{names[j]}: bounds ({lo[j]:g}, {hi[j]:g}) are invalid: the "
                                 "lower bound must be below the upper one")
        if logs[j] and lo[j] <= 0:
            raise ParameterError(f"{names[j]}: lower bound {lo[j]:g} is invalid: a log-space "
                                 "parameter needs a positive lower bound")
    scale = np.where(logs, 1.0, np.where(np.abs(x0) > 0, np.abs(x0), 1.0))
    batch = _as_batch(model, vectorized)
    prob = _Problem(batch, y, sigma, logs, scale, np.zeros(p), np.zeros(p), fd_step)
    lz, uz = prob.to_z(lo), prob.to_z(hi)
    prob.lz, prob.uz = lz, uz
    z0 = prob.to_z(x0)
    # start strictly inside the bounds (least_squares requires it)
    width = np.where(np.isfinite(uz - lz), uz - lz, np.inf)
    margin = np.minimum(1e-6 * np.where(np.isfinite(width), width, 1.0), fd_step)
    z0 = np.clip(z0, lz + margin, uz - margin)
    sol = optimize.least_squares(prob.fun, z0, jac=prob.jac, bounds=(lz, uz), method="trf",
                                 x_scale=1.0, xtol=xtol, ftol=ftol, gtol=gtol,
                                 max_nfev=max_nfev or 50 * (p + 1))
    z = sol.x
    r = prob.fun(z)
    J = prob.jac(z)
    res = _statistics(prob, names, logs, lo, hi, x0, z, r, J, absolute_sigma, sol,
                      tuple(labels), extra_warnings)
    if bootstrap:
        boot = _bootstrap(prob, res, z, bootstrap, bootstrap_method, seed,
                          dict(xtol=xtol, ftol=ftol, gtol=gtol,
                               max_nfev=max_nfev or 50 * (p + 1)))
        res = replace(res, bootstrap=boot)
    return replace(res, elapsed_s=time.perf_counter() - t_start, nfev=prob.nfev,
                   n_model_points=prob.n_points)


def predict(result: FitResult, model: Callable, *, vectorized: bool = False,
            fd_step: float = FD_STEP) -> tuple[np.ndarray, np.ndarray]:
    """Predictions of ``model`` (same parameter vector as the fit) at the fitted values and
    their linearised standard deviations ``sqrt(diag(G C G^T))``, G the central-difference
    gradient in the fit's internal coordinates. Returns ``(values (q,), std (q,))``."""
    batch = _as_batch(model, vectorized)
    logs = np.array(result.log)
    x = result.values
    scale = np.where(logs, 1.0, np.where(np.abs(result.start) > 0, np.abs(result.start), 1.0))
    dxdz = np.where(logs, x, scale)
    p = x.size
    X = [x]
    for j in range(p):
        for sgn in (+1, -1):
            zj = np.log(x[j]) + sgn * fd_step if logs[j] else x[j] / scale[j] + sgn * fd_step
            xj = x.copy()
            xj[j] = math.exp(zj) if logs[j] else zj * scale[j]
            X.append(xj)
    F = np.asarray(batch(np.array(X)), dtype=float)
    F = F.reshape(len(X), -1)
    G = np.stack([(F[1 + 2 * j] - F[2 + 2 * j]) / (2 * fd_step) for j in range(p)], axis=1)
    with np.errstate(invalid="ignore"):
        cov_z = result.covariance / np.outer(dxdz, dxdz)
        cov_z = np.where(np.isfinite(cov_z), cov_z, 0.0)
        var = np.einsum("qi,ij,qj->q", G, cov_z, G)
    std = np.sqrt(np.clip(var, 0.0, None))
    if not np.all(np.isfinite(result.std)):
        std = np.where(np.any(G[:, ~np.isfinite(result.std)] != 0, axis=1), np.inf, std)
    return F[0], std

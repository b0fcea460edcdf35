"""Generic bounded, weighted nonlinear least squares with linearised and bootstrap statistics.

:func:`fit` fits any model given as a function of a parameter vector
(``scipy.optimize.least_squares``, trust-region reflective, bounded, with positive parameters
in log space) and returns a :class:`FitResult`: fitted values, linearised standard errors and
correlations from the Jacobian at the optimum, residuals, reduced chi-square, identifiability
warnings and, optionally, bootstrap intervals (:class:`BootstrapResult`). :func:`predict`
propagates the fit's covariance to other predictions of the same parameters. Nothing here
knows about fish (the labriform model as such a function is
:class:`labriform.identify.MeasurementModel`), so the statistics are tested against cheap
analytic models (``tests/test_fitting.py``).

Statistics (notation: ``r_i = (f_i(x) - y_i) / sigma_i``, ``z`` the internal coordinates,
``z = log x`` for a log-space parameter, ``z = x / scale`` otherwise):

* covariance ``C_z = (J^T J)^-1`` with ``J = dr/dz`` at the optimum by central differences
  (step :data:`FD_STEP` in ``z``: 2 % of a log-space parameter, well above the fast engine's
  ~1e-4 relative accuracy); with ``absolute_sigma=False`` (no stds given) it is scaled by
  ``chi2_reduced``, as ``scipy.optimize.curve_fit`` does. Natural-unit errors follow by the
  delta method, ``std(x) = x std(z)`` for log-space parameters; the correlation matrix is the
  same in both coordinates.
* ``chi2_reduced = sum r_i^2 / (m - p)``; with honest stds it should be near 1.
* A parameter is reported as *not identified* (``identified`` False, a warning, and a
  standard error that is infinite or large rather than a confident-looking number) when the
  Jacobian is singular in its direction, its relative standard error exceeds
  :data:`REL_STD_LIMIT`, or it ends at a bound. Correlations above :data:`CORR_LIMIT` are
  warned about: the data then determine a combination of parameters better than either one.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import optimize, stats

from .params import ParameterError

__all__ = ["FD_STEP", "REL_STD_LIMIT", "CORR_LIMIT", "SINGULAR_RTOL", "DEFAULT_BOUND_FACTOR",
           "CHI2_P_LIMIT", "BatchModel", "FitResult", "BootstrapResult", "fit", "predict"]


#: finite-difference step in internal coordinates (log space: 2 % of the value)
FD_STEP = 0.02
#: relative standard error above which a parameter counts as not identified (100 %)
REL_STD_LIMIT = 1.0
#: |correlation| above which a pair of parameters is warned about
CORR_LIMIT = 0.99
#: singular values below this fraction of the largest are treated as zero (no information)
SINGULAR_RTOL = 1e-9
#: default bounds of a log-space parameter: start / factor .. start * factor
DEFAULT_BOUND_FACTOR = 1e3
#: chi-square p-value below which the fit is reported as inconsistent with the stds
CHI2_P_LIMIT = 1e-3
#: a model prediction that is NaN (a design that cannot run) costs this normalised residual
_NAN_RESIDUAL = 1e6

BatchModel = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class BootstrapResult:
    """Bootstrap of a fit: ``samples`` (n_ok, p) of refitted values, their spread and intervals.

    method : ``"parametric"`` (data resampled as fitted model + sigma * N(0, 1)) or
        ``"residual"`` (fitted model + sigma * resampled normalised residuals).
    std : (p,) standard deviation of the samples; ci68, ci95 : (p, 2) percentile intervals.
    n_failed : replicas whose refit raised or did not converge (excluded).
    """

    method: str
    samples: np.ndarray
    std: np.ndarray
    ci68: np.ndarray
    ci95: np.ndarray
    n_requested: int
    n_failed: int

    def to_dict(self, names: Sequence[str]) -> dict:
        return {"method": self.method, "n": int(self.samples.shape[0]),
                "n_failed": self.n_failed,
                "parameters": {n: {"std": float(self.std[j]),
                                   "ci68": [float(v) for v in self.ci68[j]],
                                   "ci95": [float(v) for v in self.ci95[j]]}
                               for j, n in enumerate(names)}}


@dataclass(frozen=True)
class FitResult:
    """A weighted least-squares fit and its linearised statistics (see the module docstring).

    Arrays: ``values``, ``std``, ``rel_std``, ``lower``, ``upper`` (p,); ``covariance``,
    ``correlation`` (p, p) in natural units; ``y``, ``sigma``, ``prediction``, ``residuals``
    (= prediction - y) and ``normalized`` (= residuals / sigma) (m,). ``std`` is ``inf`` for a
    parameter the data carry no information about.
    """

    names: tuple[str, ...]
    values: np.ndarray
    std: np.ndarray
    rel_std: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    log: tuple[bool, ...]
    lower: np.ndarray
    upper: np.ndarray
    start: np.ndarray
    y: np.ndarray
    sigma: np.ndarray
    prediction: np.ndarray
    residuals: np.ndarray
    normalized: np.ndarray
    chi2: float
    dof: int
    chi2_reduced: float
    chi2_p: float
    absolute_sigma: bool
    singular_values: np.ndarray
    condition: float
    at_bound: tuple[bool, ...]
    identified: tuple[bool, ...]
    warnings: tuple[str, ...]
    success: bool
    message: str
    nfev: int
    n_model_points: int
    elapsed_s: float
    labels: tuple[str, ...] = ()
    bootstrap: BootstrapResult | None = None
    jacobian: np.ndarray = field(default=None, repr=False)  # (m, p) dr/dz at the optimum

    @property
    def identifiable(self) -> bool:
        """True if every parameter is identified (no singular direction, none at a bound)."""
        return all(self.identified)

    def value(self, name: str) -> float:
        return float(self.values[self.names.index(name)])

    def error(self, name: str) -> float:
        return float(self.std[self.names.index(name)])

    def parameters(self) -> dict[str, dict]:
        """``{name: {"value", "std", "rel_std", "identified", "at_bound", "start", "bounds"}}``."""
        out = {}
        for j, n in enumerate(self.names):
            out[n] = {"value": float(self.values[j]), "std": float(self.std[j]),
                      "rel_std": float(self.rel_std[j]), "identified": bool(self.identified[j]),
                      "at_bound": bool(self.at_bound[j]), "start": float(self.start[j]),
                      "bounds": [float(self.lower[j]), float(self.upper[j])],
                      "log": bool(self.log[j])}
        return out

    def residual_table(self) -> list[dict]:
        """One dict per measurement: label, value, sigma, model, residual, normalised residual."""
        labels = self.labels or tuple(str(i) for i in range(self.y.size))
        return [{"label": labels[i], "value": float(self.y[i]), "sigma": float(self.sigma[i]),
                 "model": float(self.prediction[i]), "residual": float(self.residuals[i]),
                 "normalized": float(self.normalized[i])} for i in range(self.y.size)]

    def to_dict(self) -> dict:
        """JSON-ready summary (non-finite floats are left for the caller to map to null)."""
        d = {"parameters": self.parameters(),
             "correlation": [[float(v) for v in row] for row in self.correlation],
             "residuals": self.residual_table(),
             "chi2": self.chi2, "dof": self.dof, "chi2_reduced": self.chi2_reduced,
             "chi2_p": self.chi2_p, "absolute_sigma": self.absolute_sigma,
             "condition_number": self.condition, "identifiable": self.identifiable,
             "warnings": list(self.warnings), "success": self.success,
             "message": self.message, "nfev": self.nfev,
             "n_model_points": self.n_model_points, "elapsed_s": self.elapsed_s}
        if self.bootstrap is not None:
            d["bootstrap"] = self.bootstrap.to_dict(self.names)
        return d


def _fmt(v: float) -> str:
    return f"{v:.3g}"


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


def _statistics(prob: _Problem, names, logs, lo, hi, x0, z, r, J, absolute_sigma, sol, labels,
                extra_warnings) -> FitResult:
    p, m = len(names), r.size
    x = prob.to_x(z)
    F = np.where(np.abs(r) >= _NAN_RESIDUAL, math.nan, prob.y + prob.sigma * r)
    chi2 = float(np.sum(r ** 2))
    dof = m - p
    chi2_red = chi2 / dof if dof > 0 else math.nan
    warnings: list[str] = list(extra_warnings)
    # --- covariance from the SVD of the weighted Jacobian in internal coordinates
    if not np.all(np.isfinite(J)):
        J = np.where(np.isfinite(J), J, 0.0)
        warnings.append("the model could not run at some finite-difference points: the "
                        "standard errors are unreliable")
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    svals = np.zeros(p)
    svals[:s.size] = s
    smax = svals.max() if svals.size else 0.0
    null = svals <= SINGULAR_RTOL * smax if smax > 0 else np.ones(p, bool)
    V = Vt.T if Vt.shape[0] == p else np.eye(p)
    if Vt.shape[0] < p:  # fewer measurements than parameters: complete the basis
        Q, _ = np.linalg.qr(np.hstack([Vt.T, np.eye(p)]))
        V = Q[:, :p]
        V[:, :Vt.shape[0]] = Vt.T
    inv2 = np.where(null, 0.0, 1.0 / np.where(null, 1.0, svals) ** 2)
    cov_z = (V * inv2) @ V.T
    loading = np.abs(V[:, null]).max(axis=1) if null.any() else np.zeros(p)
    undetermined = loading > 1e-6
    cond = float(smax / svals.min()) if svals.min() > 0 else math.inf
    if not absolute_sigma:
        if dof > 0:
            cov_z = cov_z * chi2_red
        else:
            cov_z = cov_z * math.nan
            warnings.append("no standard deviations given and no more measurements than "
                            "parameters: the standard errors cannot be estimated")
    std_z = np.sqrt(np.clip(np.diag(cov_z), 0.0, None))
    std_z = np.where(undetermined, np.inf, std_z)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov_z / np.outer(std_z, std_z)
    corr = np.where(np.outer(undetermined, undetermined) | ~np.isfinite(corr), math.nan, corr)
    np.fill_diagonal(corr, 1.0)
    corr = np.clip(corr, -1.0, 1.0)
    dxdz = np.where(logs, x, prob.scale)
    cov_x = cov_z * np.outer(dxdz, dxdz)
    std_x = np.where(undetermined, np.inf, std_z * np.abs(dxdz))
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = np.where(logs, std_z, std_x / np.abs(x))
    # --- bounds: active constraints or within a finite-difference step of a bound
    lz, uz = prob.lz, prob.uz
    at_bound = tuple(bool(sol.active_mask[j] != 0 or z[j] - lz[j] < 0.5 * prob.h
                          or uz[j] - z[j] < 0.5 * prob.h) for j in range(p))
    identified = []
    if null.any():
        k = int(np.argmin(svals))
        comb = " ".join(f"{V[j, k]:+.2f} {'log ' if logs[j] else ''}{names[j]}"
                        for j in range(p) if abs(V[j, k]) > 0.05)
        warnings.append(f"the data cannot identify all parameters: the Jacobian has rank "
                        f"{int((~null).sum())} for {p} parameters (no information on "
                        f"{comb.strip()}); the affected standard errors are infinite")
    elif cond > 1e6:
        warnings.append(f"the Jacobian is near-singular (condition number {cond:.2g}): some "
                        "parameter combinations are barely determined")
    for j, n in enumerate(names):
        ok = True
        if undetermined[j]:
            ok = False
        elif not np.isfinite(rel[j]) or rel[j] > REL_STD_LIMIT:
            ok = False
            warnings.append(f"{n} is not identified by these data: its relative standard "
                            f"error is {100 * rel[j]:.3g} % (limit {100 * REL_STD_LIMIT:g} %)")
        if at_bound[j]:
            ok = False
            side = "lower" if z[j] - lz[j] < uz[j] - z[j] else "upper"
            bnd = lo[j] if side == "lower" else hi[j]
            warnings.append(f"{n} = {_fmt(x[j])} is at its {side} bound {_fmt(bnd)}: the data "
                            "push it outside the allowed range and its standard error is not "
                            "meaningful")
        identified.append(ok)
    for a in range(p):
        for b in range(a + 1, p):
            c = corr[a, b]
            if np.isfinite(c) and abs(c) > CORR_LIMIT:
                warnings.append(f"{names[a]} and {names[b]} are strongly correlated "
                                f"(r = {c:+.4f}): the data determine a combination of them "
                                "much better than either one")
    chi2_p = math.nan
    if dof > 0:
        chi2_p = float(stats.chi2.sf(chi2, dof))
        if absolute_sigma and chi2_p < CHI2_P_LIMIT:
            warnings.append(f"the model does not fit the data within their standard "
                            f"deviations (chi2_reduced = {chi2_red:.3g}, p = {chi2_p:.2g}): the "
                            "stds may be too small or the model may miss something; the "
                            "standard errors are then too optimistic")
    elif dof == 0:
        warnings.append("as many parameters as measurements: the fit is exact and chi-square "
                        "cannot test it")
    else:
        warnings.append(f"fewer measurements ({m}) than parameters ({p})")
    if np.any(np.abs(r) >= _NAN_RESIDUAL):
        warnings.append("the model cannot run some measured conditions at the fitted values "
                        "(NaN predictions)")
    if not sol.success or sol.status == 0:
        warnings.append(f"the optimiser did not converge: {sol.message}")
    return FitResult(
        names=tuple(names), values=x, std=std_x, rel_std=rel, covariance=cov_x,
        correlation=corr, log=tuple(bool(v) for v in logs), lower=lo, upper=hi,
        start=np.asarray(x0, dtype=float), y=prob.y, sigma=prob.sigma, prediction=F,
        residuals=F - prob.y, normalized=(F - prob.y) / prob.sigma, chi2=chi2, dof=dof,
        chi2_reduced=chi2_red, chi2_p=chi2_p, absolute_sigma=bool(absolute_sigma),
        singular_values=svals, condition=cond, at_bound=at_bound,
        identified=tuple(identified), warnings=tuple(dict.fromkeys(warnings)),
        success=bool(sol.success), message=str(sol.message), nfev=prob.nfev,
        n_model_points=prob.n_points, elapsed_s=0.0, labels=labels, jacobian=J)


def _bootstrap(prob: _Problem, res: FitResult, z_hat: np.ndarray, n: int, method: str | None,
               seed: int | None, tol: dict) -> BootstrapResult:
    """Refit ``n`` resampled data sets from the optimum (see :class:`BootstrapResult`)."""
    method = method or ("parametric" if res.absolute_sigma else "residual")
    if method not in ("parametric", "residual"):
        raise ParameterError(f"bootstrap method {method!r} is invalid: valid choices are "
                             "parametric, residual")
    if int(n) < 2:
        raise ParameterError(f"bootstrap = {n!r} is invalid: need at least 2 replicas")
    rng = np.random.default_rng(seed)
    m = res.y.size
    scale = 1.0 if res.absolute_sigma or not math.isfinite(res.chi2_reduced) else \
        math.sqrt(res.chi2_reduced)
    resid = res.normalized - res.normalized.mean()
    if res.dof > 0:
        resid = resid * math.sqrt(m / res.dof)
    samples, failed = [], 0
    y_orig = prob.y
    try:
        for _ in range(int(n)):
            if method == "parametric":
                eps = rng.standard_normal(m) * scale
            else:
                eps = rng.choice(resid, size=m, replace=True)
            prob.y = res.prediction + res.sigma * eps
            prob._cache = None
            try:
                sol = optimize.least_squares(prob.fun, z_hat, jac=prob.jac,
                                             bounds=(prob.lz, prob.uz), method="trf", **tol)
            except (ValueError, ParameterError, FloatingPointError):
                failed += 1
                continue
            if sol.status <= 0:
                failed += 1
                continue
            samples.append(prob.to_x(sol.x))
    finally:
        prob.y = y_orig
        prob._cache = None
    S = np.array(samples).reshape(-1, z_hat.size)
    if S.shape[0] >= 2:
        std = S.std(axis=0, ddof=1)
        ci68 = np.percentile(S, [15.865, 84.135], axis=0).T
        ci95 = np.percentile(S, [2.5, 97.5], axis=0).T
    else:
        std = np.full(z_hat.size, math.nan)
        ci68 = ci95 = np.full((z_hat.size, 2), math.nan)
    return BootstrapResult(method, S, std, ci68, ci95, int(n), failed)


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

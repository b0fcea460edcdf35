"""Statistics at the optimum: covariance, identifiability warnings, chi-square; the bootstrap."""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize, stats

from ..params import ParameterError
from .problem import _Problem
from .results import BootstrapResult, FitResult, _fmt
from .settings import _NAN_RESIDUAL, CHI2_P_LIMIT, CORR_LIMIT, REL_STD_LIMIT, SINGULAR_RTOL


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

"""The generic fitter (:mod:`labriform.fitting`): its statistics against cheap analytic models
(no fish: bounded weighted least squares, standard errors, correlations, identifiability
warnings, bootstrap, prediction)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from labriform import fitting
from labriform.params import ParameterError

# --------------------------------------------------------------------------------------------
# analytic stand-ins: y = a exp(-k t) (two positive parameters, well identified on t in 0..3)

T = np.linspace(0.0, 3.0, 10)


def decay(x, t=T):
    a, k = x
    return a * np.exp(-k * t)


def decay_batch(X, t=T):
    X = np.atleast_2d(X)
    return X[:, :1] * np.exp(-X[:, 1:2] * t[None, :])


TRUE = np.array([2.0, 0.7])


def test_noise_free_recovery_is_exact():
    y = decay(TRUE)
    res = fitting.fit(decay, y, 0.01 * np.ones_like(y), names=("a", "k"), x0=(1.0, 0.2))
    assert res.success
    np.testing.assert_allclose(res.values, TRUE, rtol=1e-7)
    assert res.chi2 < 1e-10
    assert res.identifiable and not res.warnings
    assert res.dof == 8


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_noisy_recovery_within_reported_sigma(seed):
    rng = np.random.default_rng(seed)
    sig = 0.05 * np.ones(T.size)
    y = decay(TRUE) + sig * rng.standard_normal(T.size)
    res = fitting.fit(decay, y, sig, names=("a", "k"), x0=(1.0, 0.2))
    pulls = (res.values - TRUE) / res.std
    assert np.all(np.abs(pulls) < 3.5), pulls
    assert res.identifiable


def test_pulls_are_standard_normal_over_many_seeds():
    """The reported standard errors are honest: (fit - true) / std ~ N(0, 1), and chi2_reduced
    averages 1. 300 noisy data sets; a mean off by 0.2 or a spread off by 15 % would fail."""
    sig = 0.03 * np.ones(T.size)
    pulls, chi2r = [], []
    rng = np.random.default_rng(42)
    for _ in range(300):
        y = decay(TRUE) + sig * rng.standard_normal(T.size)
        res = fitting.fit(decay_batch, y, sig, names=("a", "k"), x0=(1.0, 0.2), vectorized=True)
        pulls.append((res.values - TRUE) / res.std)
        chi2r.append(res.chi2_reduced)
    pulls = np.array(pulls)
    assert np.all(np.abs(pulls.mean(axis=0)) < 0.2)
    assert np.all(np.abs(pulls.std(axis=0) - 1.0) < 0.15)
    inside = np.mean(np.abs(pulls) < 1.0, axis=0)
    assert np.all(np.abs(inside - 0.683) < 0.08)
    assert abs(np.mean(chi2r) - 1.0) < 0.1


def test_linear_parameter_and_relative_weights():
    """absolute_sigma=False: the covariance is scaled by chi2_reduced (errors from the
    scatter), so rescaling all sigmas by 10 leaves the standard errors unchanged."""
    rng = np.random.default_rng(5)
    y = decay(TRUE) * (1 + 0.02 * rng.standard_normal(T.size))
    kw = dict(names=("a", "k"), x0=(1.0, 0.2), log=(False, True), absolute_sigma=False)
    r1 = fitting.fit(decay, y, np.abs(y), **kw)
    r2 = fitting.fit(decay, y, 10 * np.abs(y), **kw)
    np.testing.assert_allclose(r1.values, r2.values, rtol=1e-6)
    np.testing.assert_allclose(r1.std, r2.std, rtol=1e-4)
    assert np.all(np.abs(r1.values - TRUE) < 4 * r1.std)


def test_correlation_matrix_matches_analytic_linear_case():
    """For y = c0 + c1 t (linear parameters) the covariance is exactly (A^T W A)^-1."""
    t = np.linspace(0, 1, 8)
    A = np.stack([np.ones_like(t), t], axis=1)
    sig = 0.1 + 0.05 * t
    y = A @ np.array([1.0, 2.0]) + 0.01 * np.sin(7 * t)
    res = fitting.fit(lambda x: A @ x, y, sig, names=("c0", "c1"), x0=(0.5, 1.0), log=False)
    cov = np.linalg.inv(A.T @ (A / sig[:, None] ** 2))
    np.testing.assert_allclose(res.covariance, cov, rtol=1e-6)
    c = cov[0, 1] / math.sqrt(cov[0, 0] * cov[1, 1])
    np.testing.assert_allclose(res.correlation, [[1, c], [c, 1]], rtol=1e-6)


def test_product_only_is_unidentifiable():
    """y = a b t determines only a b: reported as not identified, std infinite, a warning."""
    y = 1.5 * T
    res = fitting.fit(lambda x: x[0] * x[1] * T, y, 0.01 * np.ones(T.size), names=("a", "b"),
                  x0=(1.0, 1.0))
    assert not res.identifiable
    assert res.identified == (False, False)
    assert np.all(np.isinf(res.std))
    assert any("cannot identify" in w for w in res.warnings)
    np.testing.assert_allclose(res.values.prod(), 1.5, rtol=1e-6)  # the combination is fitted


def test_single_condition_two_parameters_is_unidentifiable():
    """Two parameters from repeats of one condition (cf. K_S, K_D from one frequency)."""
    y = np.full(5, decay(TRUE, np.array([1.0]))[0]) + 0.01 * np.arange(5)
    res = fitting.fit(lambda x: decay(x, np.ones(5)), y, 0.02 * np.ones(5), names=("a", "k"),
                  x0=(1.0, 0.2))
    assert not res.identifiable
    assert any("rank 1 for 2" in w for w in res.warnings)


def test_strong_correlation_is_warned_about():
    """a exp(-k t) on t in [2, 2.1]: a and k nearly degenerate -> huge correlation."""
    t = np.linspace(2.0, 2.1, 6)
    y = 2.0 * np.exp(-0.7 * t)
    res = fitting.fit(lambda x: decay(x, t), y, 1e-4 * np.ones(t.size), names=("a", "k"),
                  x0=(1.0, 0.2))
    assert abs(res.correlation[0, 1]) > fitting.CORR_LIMIT
    assert any("strongly correlated" in w for w in res.warnings)


def test_weakly_determined_parameter_is_not_identified():
    """Large noise: k's relative error exceeds the limit -> identified False with a warning."""
    rng = np.random.default_rng(0)
    t = np.linspace(0, 0.3, 6)
    y = 2.0 * np.exp(-0.7 * t) + 0.5 * rng.standard_normal(t.size)
    res = fitting.fit(lambda x: decay(x, t), np.abs(y), 0.5 * np.ones(t.size), names=("a", "k"),
                  x0=(2.0, 0.7))
    assert res.identified[1] is False
    assert any("k is not identified" in w or "k = " in w for w in res.warnings)


def test_parameter_at_bound_is_reported():
    y = decay(TRUE)
    res = fitting.fit(decay, y, 0.01 * np.ones(T.size), names=("a", "k"), x0=(1.0, 0.2),
                  bounds=[(0.1, 10.0), (0.01, 0.4)])
    assert res.at_bound == (False, True)
    assert res.identified[1] is False
    assert any("upper bound" in w for w in res.warnings)


def test_bad_fit_is_warned_about():
    """Data the model cannot follow: chi2 test fails, with a warning."""
    y = decay(TRUE) + 0.3 * np.sin(5 * T)
    res = fitting.fit(decay, y, 0.01 * np.ones(T.size), names=("a", "k"), x0=(1.0, 0.2))
    assert res.chi2_reduced > 10
    assert any("does not fit" in w for w in res.warnings)


def test_jacobian_is_one_batched_call():
    calls = []

    def model(X):
        calls.append(np.atleast_2d(X).shape[0])
        return decay_batch(X)
    res = fitting.fit(model, decay(TRUE), 0.01 * np.ones(T.size), names=("a", "k"), x0=(1.0, 0.2),
                  vectorized=True)
    assert set(calls) <= {1, 4}          # residuals: 1 vector; Jacobian: 2 p = 4 vectors
    assert res.nfev == len(calls)
    assert res.n_model_points == sum(calls)


def test_nan_predictions_are_avoided():
    """A model that cannot run for k > 1 (NaN): the optimiser stays where it can."""
    def model(x):
        return decay(x) if x[1] <= 1.0 else np.full(T.size, np.nan)
    res = fitting.fit(model, decay(TRUE), 0.01 * np.ones(T.size), names=("a", "k"), x0=(1.0, 0.9))
    np.testing.assert_allclose(res.values, TRUE, rtol=1e-5)


def test_bootstrap_agrees_with_linearised_errors():
    rng = np.random.default_rng(3)
    sig = 0.03 * np.ones(T.size)
    y = decay(TRUE) + sig * rng.standard_normal(T.size)
    res = fitting.fit(decay_batch, y, sig, names=("a", "k"), x0=(1.0, 0.2), vectorized=True,
                  bootstrap=200, seed=1)
    b = res.bootstrap
    assert b.method == "parametric" and b.n_failed == 0 and b.samples.shape == (200, 2)
    np.testing.assert_allclose(b.std, res.std, rtol=0.2)
    for j in range(2):
        assert b.ci95[j, 0] < res.values[j] < b.ci95[j, 1]
        assert b.ci68[j, 0] > b.ci95[j, 0] and b.ci68[j, 1] < b.ci95[j, 1]
    again = fitting.fit(decay_batch, y, sig, names=("a", "k"), x0=(1.0, 0.2), vectorized=True,
                    bootstrap=20, seed=1)
    again2 = fitting.fit(decay_batch, y, sig, names=("a", "k"), x0=(1.0, 0.2), vectorized=True,
                     bootstrap=20, seed=1)
    np.testing.assert_array_equal(again.bootstrap.samples, again2.bootstrap.samples)
    rb = fitting.fit(decay_batch, y, sig, names=("a", "k"), x0=(1.0, 0.2), vectorized=True,
                 bootstrap=50, bootstrap_method="residual", absolute_sigma=False)
    assert rb.bootstrap.method == "residual"
    assert np.all(np.isfinite(rb.bootstrap.std))


def test_predict_propagates_uncertainty():
    """Prediction std by the delta method matches the spread of predictions over fits."""
    sig = 0.03 * np.ones(T.size)
    t_new = np.array([4.0, 5.0])
    res = fitting.fit(decay, decay(TRUE), sig, names=("a", "k"), x0=(1.0, 0.2))
    val, std = fitting.predict(res, lambda x: decay(x, t_new))
    np.testing.assert_allclose(val, decay(TRUE, t_new), rtol=1e-6)
    rng = np.random.default_rng(9)
    preds = []
    for _ in range(200):
        y = decay(TRUE) + sig * rng.standard_normal(T.size)
        r = fitting.fit(decay_batch, y, sig, names=("a", "k"), x0=(1.0, 0.2), vectorized=True)
        preds.append(decay(r.values, t_new))
    np.testing.assert_allclose(np.std(preds, axis=0), std, rtol=0.2)


def test_fit_input_errors():
    y = decay(TRUE)
    with pytest.raises(ParameterError, match="positive start"):
        fitting.fit(decay, y, None, names=("a", "k"), x0=(0.0, 0.2))
    with pytest.raises(ParameterError, match="sigma"):
        fitting.fit(decay, y, -np.ones(T.size), names=("a", "k"), x0=(1.0, 0.2))
    with pytest.raises(ParameterError, match="bounds"):
        fitting.fit(decay, y, None, names=("a", "k"), x0=(1.0, 0.2), bounds=[(2, 1), None])
    with pytest.raises(ParameterError, match="returned 3 predictions"):
        fitting.fit(lambda x: np.ones(3), y, None, names=("a", "k"), x0=(1.0, 0.2))


def test_to_dict_shape():
    res = fitting.fit(decay, decay(TRUE), 0.01 * np.ones(T.size), names=("a", "k"), x0=(1.0, 0.2),
                  labels=[f"t={t:g}" for t in T])
    d = res.to_dict()
    assert set(d["parameters"]) == {"a", "k"}
    assert {"value", "std"} <= set(d["parameters"]["a"])
    assert len(d["correlation"]) == 2 and len(d["residuals"]) == T.size
    assert d["residuals"][0]["label"] == "t=0"
    assert "chi2_reduced" in d

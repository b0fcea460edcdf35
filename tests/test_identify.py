"""Identification (paper section 4.2): the statistics of the fitting core against cheap analytic
models, then parameter recovery with the labriform model itself (fast engine)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from labriform import identify as idf
from labriform.measurements import Measurement, MeasurementSet
from labriform.params import FeatheringJoint, ParameterError, paper_fish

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
    res = idf.fit(decay, y, 0.01 * np.ones_like(y), names=("a", "k"), x0=(1.0, 0.2))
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
    res = idf.fit(decay, y, sig, names=("a", "k"), x0=(1.0, 0.2))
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
        res = idf.fit(decay_batch, y, sig, names=("a", "k"), x0=(1.0, 0.2), vectorized=True)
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
    r1 = idf.fit(decay, y, np.abs(y), **kw)
    r2 = idf.fit(decay, y, 10 * np.abs(y), **kw)
    np.testing.assert_allclose(r1.values, r2.values, rtol=1e-6)
    np.testing.assert_allclose(r1.std, r2.std, rtol=1e-4)
    assert np.all(np.abs(r1.values - TRUE) < 4 * r1.std)


def test_correlation_matrix_matches_analytic_linear_case():
    """For y = c0 + c1 t (linear parameters) the covariance is exactly (A^T W A)^-1."""
    t = np.linspace(0, 1, 8)
    A = np.stack([np.ones_like(t), t], axis=1)
    sig = 0.1 + 0.05 * t
    y = A @ np.array([1.0, 2.0]) + 0.01 * np.sin(7 * t)
    res = idf.fit(lambda x: A @ x, y, sig, names=("c0", "c1"), x0=(0.5, 1.0), log=False)
    cov = np.linalg.inv(A.T @ (A / sig[:, None] ** 2))
    np.testing.assert_allclose(res.covariance, cov, rtol=1e-6)
    c = cov[0, 1] / math.sqrt(cov[0, 0] * cov[1, 1])
    np.testing.assert_allclose(res.correlation, [[1, c], [c, 1]], rtol=1e-6)


def test_product_only_is_unidentifiable():
    """y = a b t determines only a b: reported as not identified, std infinite, a warning."""
    y = 1.5 * T
    res = idf.fit(lambda x: x[0] * x[1] * T, y, 0.01 * np.ones(T.size), names=("a", "b"),
                  x0=(1.0, 1.0))
    assert not res.identifiable
    assert res.identified == (False, False)
    assert np.all(np.isinf(res.std))
    assert any("cannot identify" in w for w in res.warnings)
    np.testing.assert_allclose(res.values.prod(), 1.5, rtol=1e-6)  # the combination is fitted


def test_single_condition_two_parameters_is_unidentifiable():
    """Two parameters from repeats of one condition (cf. K_S, K_D from one frequency)."""
    y = np.full(5, decay(TRUE, np.array([1.0]))[0]) + 0.01 * np.arange(5)
    res = idf.fit(lambda x: decay(x, np.ones(5)), y, 0.02 * np.ones(5), names=("a", "k"),
                  x0=(1.0, 0.2))
    assert not res.identifiable
    assert any("rank 1 for 2" in w for w in res.warnings)


def test_strong_correlation_is_warned_about():
    """a exp(-k t) on t in [2, 2.1]: a and k nearly degenerate -> huge correlation."""
    t = np.linspace(2.0, 2.1, 6)
    y = 2.0 * np.exp(-0.7 * t)
    res = idf.fit(lambda x: decay(x, t), y, 1e-4 * np.ones(t.size), names=("a", "k"),
                  x0=(1.0, 0.2))
    assert abs(res.correlation[0, 1]) > idf.CORR_LIMIT
    assert any("strongly correlated" in w for w in res.warnings)


def test_weakly_determined_parameter_is_not_identified():
    """Large noise: k's relative error exceeds the limit -> identified False with a warning."""
    rng = np.random.default_rng(0)
    t = np.linspace(0, 0.3, 6)
    y = 2.0 * np.exp(-0.7 * t) + 0.5 * rng.standard_normal(t.size)
    res = idf.fit(lambda x: decay(x, t), np.abs(y), 0.5 * np.ones(t.size), names=("a", "k"),
                  x0=(2.0, 0.7))
    assert res.identified[1] is False
    assert any("k is not identified" in w or "k = " in w for w in res.warnings)


def test_parameter_at_bound_is_reported():
    y = decay(TRUE)
    res = idf.fit(decay, y, 0.01 * np.ones(T.size), names=("a", "k"), x0=(1.0, 0.2),
                  bounds=[(0.1, 10.0), (0.01, 0.4)])
    assert res.at_bound == (False, True)
    assert res.identified[1] is False
    assert any("upper bound" in w for w in res.warnings)


def test_bad_fit_is_warned_about():
    """Data the model cannot follow: chi2 test fails, with a warning."""
    y = decay(TRUE) + 0.3 * np.sin(5 * T)
    res = idf.fit(decay, y, 0.01 * np.ones(T.size), names=("a", "k"), x0=(1.0, 0.2))
    assert res.chi2_reduced > 10
    assert any("does not fit" in w for w in res.warnings)


def test_jacobian_is_one_batched_call():
    calls = []

    def model(X):
        calls.append(np.atleast_2d(X).shape[0])
        return decay_batch(X)
    res = idf.fit(model, decay(TRUE), 0.01 * np.ones(T.size), names=("a", "k"), x0=(1.0, 0.2),
                  vectorized=True)
    assert set(calls) <= {1, 4}          # residuals: 1 vector; Jacobian: 2 p = 4 vectors
    assert res.nfev == len(calls)
    assert res.n_model_points == sum(calls)


def test_nan_predictions_are_avoided():
    """A model that cannot run for k > 1 (NaN): the optimiser stays where it can."""
    def model(x):
        return decay(x) if x[1] <= 1.0 else np.full(T.size, np.nan)
    res = idf.fit(model, decay(TRUE), 0.01 * np.ones(T.size), names=("a", "k"), x0=(1.0, 0.9))
    np.testing.assert_allclose(res.values, TRUE, rtol=1e-5)


def test_bootstrap_agrees_with_linearised_errors():
    rng = np.random.default_rng(3)
    sig = 0.03 * np.ones(T.size)
    y = decay(TRUE) + sig * rng.standard_normal(T.size)
    res = idf.fit(decay_batch, y, sig, names=("a", "k"), x0=(1.0, 0.2), vectorized=True,
                  bootstrap=200, seed=1)
    b = res.bootstrap
    assert b.method == "parametric" and b.n_failed == 0 and b.samples.shape == (200, 2)
    np.testing.assert_allclose(b.std, res.std, rtol=0.2)
    for j in range(2):
        assert b.ci95[j, 0] < res.values[j] < b.ci95[j, 1]
        assert b.ci68[j, 0] > b.ci95[j, 0] and b.ci68[j, 1] < b.ci95[j, 1]
    again = idf.fit(decay_batch, y, sig, names=("a", "k"), x0=(1.0, 0.2), vectorized=True,
                    bootstrap=20, seed=1)
    again2 = idf.fit(decay_batch, y, sig, names=("a", "k"), x0=(1.0, 0.2), vectorized=True,
                     bootstrap=20, seed=1)
    np.testing.assert_array_equal(again.bootstrap.samples, again2.bootstrap.samples)
    rb = idf.fit(decay_batch, y, sig, names=("a", "k"), x0=(1.0, 0.2), vectorized=True,
                 bootstrap=50, bootstrap_method="residual", absolute_sigma=False)
    assert rb.bootstrap.method == "residual"
    assert np.all(np.isfinite(rb.bootstrap.std))


def test_predict_propagates_uncertainty():
    """Prediction std by the delta method matches the spread of predictions over fits."""
    sig = 0.03 * np.ones(T.size)
    t_new = np.array([4.0, 5.0])
    res = idf.fit(decay, decay(TRUE), sig, names=("a", "k"), x0=(1.0, 0.2))
    val, std = idf.predict(res, lambda x: decay(x, t_new))
    np.testing.assert_allclose(val, decay(TRUE, t_new), rtol=1e-6)
    rng = np.random.default_rng(9)
    preds = []
    for _ in range(200):
        y = decay(TRUE) + sig * rng.standard_normal(T.size)
        r = idf.fit(decay_batch, y, sig, names=("a", "k"), x0=(1.0, 0.2), vectorized=True)
        preds.append(decay(r.values, t_new))
    np.testing.assert_allclose(np.std(preds, axis=0), std, rtol=0.2)


def test_fit_input_errors():
    y = decay(TRUE)
    with pytest.raises(ParameterError, match="positive start"):
        idf.fit(decay, y, None, names=("a", "k"), x0=(0.0, 0.2))
    with pytest.raises(ParameterError, match="sigma"):
        idf.fit(decay, y, -np.ones(T.size), names=("a", "k"), x0=(1.0, 0.2))
    with pytest.raises(ParameterError, match="bounds"):
        idf.fit(decay, y, None, names=("a", "k"), x0=(1.0, 0.2), bounds=[(2, 1), None])
    with pytest.raises(ParameterError, match="returned 3 predictions"):
        idf.fit(lambda x: np.ones(3), y, None, names=("a", "k"), x0=(1.0, 0.2))


def test_to_dict_shape():
    res = idf.fit(decay, decay(TRUE), 0.01 * np.ones(T.size), names=("a", "k"), x0=(1.0, 0.2),
                  labels=[f"t={t:g}" for t in T])
    d = res.to_dict()
    assert set(d["parameters"]) == {"a", "k"}
    assert {"value", "std"} <= set(d["parameters"]["a"])
    assert len(d["correlation"]) == 2 and len(d["residuals"]) == T.size
    assert d["residuals"][0]["label"] == "t=0"
    assert "chi2_reduced" in d


# --------------------------------------------------------------------------------------------
# the labriform wiring, without running the model


def _rows(*specs):
    return MeasurementSet(tuple(Measurement(*s) for s in specs), "test")


def test_parse_names():
    assert idf.parse_names("K_S, K_D") == ("K_S", "K_D")
    with pytest.raises(ParameterError, match="unknown parameter 'K_X'"):
        idf.parse_names("K_S,K_X")
    with pytest.raises(ParameterError, match="gait"):
        idf.parse_names("freq")
    with pytest.raises(ParameterError, match="twice"):
        idf.parse_names("C_D,C_D")
    with pytest.raises(ParameterError, match="no parameters"):
        idf.parse_names(" , ")


def test_model_joint_rules():
    base = paper_fish("JF1")
    assert idf.model_joint("JF1", base) is base.joint
    assert idf.model_joint("rigid", base).name == "rigid"
    assert idf.model_joint("jf2", base).name == "JF2"
    assert idf.model_joint("my joint", base) is base.joint


def test_joint_parameters_need_one_flexible_joint():
    data = _rows(("forward", "rigid", 1.0, 25, 2, "speed_m_s", 0.01, 0.001))
    with pytest.raises(ParameterError, match="rigid"):
        idf.MeasurementModel(data, ["K_S"])
    data2 = _rows(("forward", "JF1", 1.0, 25, 1, "speed_m_s", 0.01, 0.001),
                  ("forward", "JF2", 1.0, 25, 1, "speed_m_s", 0.01, 0.001))
    with pytest.raises(ParameterError, match="several"):
        idf.MeasurementModel(data2, ["K_S"])
    m = idf.MeasurementModel(data2, ["C_D"])   # a body parameter may span joints
    assert [g.joint for g in m.groups] == ["JF1", "JF2"]
    data3 = _rows(("forward", "JF1", 1.0, 25, 1, "speed_m_s", 0.01, 0.001),
                  ("forward", "rigid", 1.0, 25, 2, "speed_m_s", 0.01, 0.001))
    m = idf.MeasurementModel(data3, ["C_D", "K_S"])   # rigid rows take the body ones only
    assert m._names_for == {"JF1": ("C_D", "K_S"), "rigid": ("C_D",)}
    np.testing.assert_allclose(m.start(), [0.42, paper_fish("JF1").joint.K_S])


def test_measurement_model_groups_and_maps_rows(monkeypatch):
    """One evaluate_points call per (experiment, joint), covering k vectors x conditions."""
    import labriform.sweep as sweep
    from labriform import designspace
    import xarray as xr
    calls = []

    def fake(cols, *, fish, gait, options, experiment, engine):
        calls.append((experiment, fish.joint.name, len(cols["freq"])))
        v = cols["C_D"] * 10 + cols["freq"] + 100 * cols["pr"]
        data = {q: ("design", v + i) for i, q in enumerate(designspace.METRICS[experiment])}
        return xr.Dataset(data)
    monkeypatch.setattr(sweep, "evaluate_points", fake)
    data = _rows(("forward", "rigid", 1.0, 25, 2, "speed_m_s", 1, 0.1),
                 ("turning", "rigid", 1.0, 25, 2, "turning_period_s", 1, 0.1),
                 ("forward", "rigid", 2.0, 25, 2, "speed_m_s", 1, 0.1),
                 ("turning", "rigid", 1.0, 25, 2, "turning_radius_m", 1, 0.1),
                 ("forward", "rigid", 1.0, 25, 2, "speed_m_s", 1.1, 0.1))
    m = idf.MeasurementModel(data, ["C_D"], fish=paper_fish("rigid"))
    assert m.n_conditions == 3
    out = m(np.array([[0.1], [0.2]]))
    assert calls == [("forward", "rigid", 4), ("turn", "rigid", 2)]
    # turn metrics: turning_radius_m (+0), turning_period_s (+1)
    np.testing.assert_allclose(out, [[202, 203, 203, 202, 202], [203, 204, 204, 203, 203]])


def test_measurement_sigma_rules():
    full = _rows(("forward", "JF1", 1.0, 25, 1, "speed_m_s", 0.01, 0.001),
                 ("forward", "JF1", 2.0, 25, 1, "speed_m_s", 0.02, 0.004))
    s, absolute, notes = idf.measurement_sigma(full)
    np.testing.assert_allclose(s, [0.001, 0.004])
    assert absolute and not notes
    none = full.with_stds([math.nan, math.nan])
    s, absolute, notes = idf.measurement_sigma(none)
    np.testing.assert_allclose(s, [0.01, 0.02])
    assert not absolute and "no standard deviations" in notes[0]
    mixed = full.with_stds([0.001, math.nan])
    s, absolute, notes = idf.measurement_sigma(mixed)
    np.testing.assert_allclose(s, [0.001, 0.002])
    assert absolute and "give no std" in notes[0]


# --------------------------------------------------------------------------------------------
# recovery with the labriform model itself (fast engine; paper section 4.2's two cases)

#: the "tank": away from the presets (paper: C_D 0.42, C_L 4.86, C_M 7.6e-4; JF1 K_S 1.31e-4,
#: K_D 4.64e-5)
TANK = {"C_D": 0.50, "C_L": 4.2, "C_M": 9.0e-4, "K_S": 1.8e-4, "K_D": 3.5e-5}
F_RIGID = (1 / 1.5, 1 / 0.9)          # P/R = 2, power stroke T_p = 0.5 s and 0.3 s
F_JOINT = (1.0, 1.5, 2.0)


def _fast_or_skip(fish, experiment):
    from labriform.engine import fast
    from labriform.params import ModelOptions
    if not fast.supports(fish, ModelOptions(), experiment):
        pytest.skip("needs the fast engine (the reference path is too slow for fits)")


def _synthetic(rows, fish, rel_std, seed=None):
    """Measurements made by the model (fast engine) at ``fish``: exact, or with noise."""
    empty = MeasurementSet(tuple(Measurement(e, j, f, 25.0, pr, q, 1.0, 1.0)
                                 for e, j, f, pr, q in rows), "synthetic")
    exact = idf.MeasurementModel(empty, ["C_D"], fish=fish)([[fish.body.C_D]])[0]
    std = rel_std * np.abs(exact)
    noise = 0.0 if seed is None else np.random.default_rng(seed).standard_normal(exact.size)
    return empty.with_values(exact + std * noise).with_stds(std)


def _joint_data(seed=None):
    fish = paper_fish(FeatheringJoint(K_S=TANK["K_S"], K_D=TANK["K_D"], name="JF1"))
    _fast_or_skip(fish, "forward")
    rows = [("forward", "JF1", f, 1.0, "speed_m_s") for f in F_JOINT]
    return _synthetic(rows, fish, 0.02, seed)


def _body_data(seed=None):
    fish = paper_fish("rigid").replace(C_D=TANK["C_D"], C_L=TANK["C_L"], C_M=TANK["C_M"])
    _fast_or_skip(fish, "turn")
    rows = ([("forward", "rigid", f, 2.0, "speed_m_s") for f in F_RIGID]
            + [("turning", "rigid", f, 2.0, q) for f in F_RIGID
               for q in ("turning_radius_m", "turning_period_s")])
    return _synthetic(rows, fish, 0.03, seed)


def test_joint_recovery_noise_free():
    """K_S, K_D from JF1 forward speeds at 1, 1.5, 2 Hz, started at the JF1 preset."""
    res = idf.identify(_joint_data(), "K_S,K_D", fish=paper_fish("JF1"))
    f = res.fit
    assert f.success and f.identifiable and not f.warnings
    np.testing.assert_allclose(f.values, [TANK["K_S"], TANK["K_D"]], rtol=2e-3)
    assert np.all(np.abs(f.values - [TANK["K_S"], TANK["K_D"]]) < 0.05 * f.std)
    assert f.chi2 < 1e-3
    assert res.fish.joint.K_S == f.values[0] and res.fish.joint.name == "JF1"
    assert f.elapsed_s < 30


def test_joint_recovery_noisy_within_reported_sigma():
    """20 noisy data sets (2 % speed noise): every fit within 3.5 std of the truth, and the
    pulls (fit - true) / std spread like N(0, 1) (loosely: 20 samples, a nonlinear model)."""
    pulls, ok = [], []
    for seed in range(20):
        f = idf.identify(_joint_data(seed), "K_S,K_D", fish=paper_fish("JF1")).fit
        ok.append(f.identifiable)
        pulls.append((f.values - [TANK["K_S"], TANK["K_D"]]) / f.std)
    pulls = np.array(pulls)
    # a noise draw may push K_S where the speed hardly depends on it: then the fit must say
    # so (not identified) rather than claim a small error; most draws are identified
    assert np.mean(ok) >= 0.8
    assert np.all(np.abs(pulls) < 3.5), pulls
    assert np.mean(np.abs(pulls) < 2.0) >= 0.8
    assert 0.5 < np.std(pulls) < 1.6


def test_body_recovery_noise_free_and_C_L_unidentifiable():
    """C_D, C_L, C_M from rigid P/R = 2 forward + turning runs. In this model C_L hardly moves
    the turning radius (elasticity ~0.01) and not the period, so the fit recovers C_D and C_M
    and reports C_L as not identified, instead of a confident-looking number."""
    data = _body_data()
    f = idf.identify(data, "C_D,C_M", fish=paper_fish("rigid")).fit
    assert f.identifiable and not f.warnings
    np.testing.assert_allclose(f.values, [TANK["C_D"], TANK["C_M"]], rtol=1e-3)
    f3 = idf.identify(data, "C_D,C_L,C_M", fish=paper_fish("rigid")).fit
    assert f3.identified == (True, False, True)
    assert any("C_L is not identified" in w for w in f3.warnings)
    np.testing.assert_allclose(f3.values[[0, 2]], [TANK["C_D"], TANK["C_M"]], rtol=1e-3)


@pytest.mark.parametrize("seed", range(5))
def test_body_recovery_noisy_within_reported_sigma(seed):
    data = _body_data(seed)
    f = idf.identify(data, "C_D,C_L,C_M", fish=paper_fish("rigid")).fit
    truth = np.array([TANK["C_D"], TANK["C_M"]])
    pulls = (f.values[[0, 2]] - truth) / f.std[[0, 2]]
    assert np.all(np.abs(pulls) < 3.5), (pulls, f.warnings)
    # C_L: flagged, so its (linearised) error claims nothing
    assert f.identified[0] and f.identified[2] and not f.identified[1]


def test_real_model_single_frequency_is_unidentifiable():
    """K_S and K_D from repeats at one frequency: only one combination is determined."""
    data = _joint_data(seed=1)
    one = MeasurementSet(tuple(m for m in data if m.freq_hz == 1.5) * 3, "one frequency")
    f = idf.identify(one, "K_S,K_D", fish=paper_fish("JF1")).fit
    assert not f.identifiable
    assert any("cannot identify" in w for w in f.warnings)
    assert any("only 1 distinct measured condition" in w for w in f.warnings)


def test_real_model_bootstrap_and_prediction():
    data = _joint_data(seed=4)
    res = idf.identify(data, "K_S,K_D", fish=paper_fish("JF1"), bootstrap=20, seed=0)
    b = res.fit.bootstrap
    assert b.n_failed == 0
    np.testing.assert_allclose(b.std, res.fit.std, rtol=0.6)
    rows = [Measurement("forward", "JF1", 1.25, 25.0, 1.0, "speed_m_s", 0.0)]
    val, std = idf.predict(res.fit, lambda X: res.model.predict_conditions(X, rows),
                           vectorized=True)
    assert val.shape == (1,) and 0 < std[0] < 0.1 * val[0]


def test_bundled_data_two_stage_recovers_truth():
    """The documented example's two stages on the bundled data set: the truth within 3 std."""
    from labriform.io import load_config
    from labriform.measurements import bundled_path, load_measurements
    from labriform.params import joint_preset
    from dataclasses import replace
    _fast_or_skip(paper_fish("rigid"), "turn")
    data = load_measurements(bundled_path())
    truth = load_config(bundled_path("paper_synthetic_truth.toml")).fish
    body_rows = MeasurementSet(tuple(m for m in data if m.joint == "rigid" and m.pr == 2), "")
    body = idf.identify(body_rows, "C_D,C_L,C_M", fish=paper_fish("rigid"))
    assert body.fit.identified == (True, False, True)
    for n in ("C_D", "C_M"):
        assert abs(body.fit.value(n) - getattr(truth.body, n)) < 3 * body.fit.error(n)
    joint_rows = data.select(joint="JF1", experiment="forward")
    joint = idf.identify(joint_rows, "K_S,K_D", fish=replace(body.fish, joint=joint_preset("JF1")))
    assert joint.fit.identifiable
    for n in ("K_S", "K_D"):
        assert abs(joint.fit.value(n) - getattr(truth.joint, n)) < 3 * joint.fit.error(n)


def test_paper_example_runs(capsys):
    import runpy
    from pathlib import Path
    _fast_or_skip(paper_fish("rigid"), "turn")
    path = Path(__file__).resolve().parents[1] / "examples" / "paper_identification.py"
    if not path.is_file():
        pytest.skip("examples/ not shipped")
    assert runpy.run_path(str(path))["main"]([]) == 0
    out = capsys.readouterr().out
    assert "stage 1" in out and "stage 2" in out and "prediction of held-out rows" in out
    assert "C_L is not identified" in out

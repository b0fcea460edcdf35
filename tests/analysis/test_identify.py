"""Identification (paper section 4.2), the fish-specific layer over :mod:`labriform.fitting`
(whose statistics are tested against analytic models in test_fitting.py): the wiring of the
labriform model into the fitter, then parameter recovery with the model itself (fast engine)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from labriform import fitting
from labriform import identify as idf
from labriform.measurements import Measurement, MeasurementSet
from labriform.params import FeatheringJoint, ParameterError, paper_fish


def test_generic_names_are_reexported():
    """``labriform.identify`` keeps the fitter's names its callers import from it."""
    for name in ("FD_STEP", "REL_STD_LIMIT", "CORR_LIMIT", "DEFAULT_BOUND_FACTOR", "FitResult",
                 "BootstrapResult", "fit", "predict"):
        assert name in idf.__all__ and getattr(idf, name) is getattr(fitting, name)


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


def _fake_sweep(monkeypatch):
    """evaluate_points replaced by a cheap closed form in C_D and the gait."""
    import xarray as xr

    import labriform.sweep as sweep
    from labriform import designspace

    def fake(cols, *, fish, gait, options, experiment, engine):
        v = cols["C_D"] * 10 + cols["freq"] ** 2 + 100 * cols["pr"]
        return xr.Dataset({q: ("design", v + i)
                           for i, q in enumerate(designspace.METRICS[experiment])})
    monkeypatch.setattr(sweep, "evaluate_points", fake)


def test_curves_hold_what_the_plot_draws(monkeypatch, tmp_path):
    """Identification.curves: measured vs fitted per series, and the model over frequency with
    its band where a series has several frequencies (the fast engine covers rigid fins)."""
    import xarray as xr
    _fake_sweep(monkeypatch)
    data = _rows(("forward", "rigid", 1.0, 25, 2, "speed_m_s", 204.0, 1.0),
                 ("turning", "rigid", 1.0, 25, 2, "turning_radius_m", 205.0, 1.0),
                 ("forward", "rigid", 2.0, 25, 2, "speed_m_s", 207.0, 1.0),
                 ("forward", "rigid", 1.5, 30, 2, "speed_m_s", 205.0, 1.0))
    res = idf.identify(data, "C_D", fish=paper_fish("rigid"))
    ds = res.curves(n_curve=5)
    assert ds.sizes == {"measurement": 4, "series": 3, "point": 5, "parameter": 1}
    # panels in data order (forward speed, turning radius), series within them
    assert list(ds["experiment"].values) == ["forward", "forward", "turning"]
    assert list(ds["amplitude_deg"].values) == [25.0, 30.0, 25.0]
    assert list(ds["series_index"].values) == [0, 2, 0, 1]
    np.testing.assert_array_equal(ds["model"].values, res.fit.prediction)
    np.testing.assert_array_equal(ds["value"].values, res.fit.y)
    np.testing.assert_allclose(ds["curve_freq_hz"].values[0], np.linspace(1.0, 2.0, 5))
    rows = [Measurement("forward", "rigid", float(f), 25.0, 2.0, "speed_m_s", 0.0)
            for f in np.linspace(1.0, 2.0, 5)]
    val, std = idf.predict(res.fit, lambda X: res.model.predict_conditions(X, rows),
                           vectorized=True)
    np.testing.assert_array_equal(ds["curve_model"].values[0], val)
    np.testing.assert_array_equal(ds["curve_std"].values[0], std)
    assert np.all(np.isnan(ds["curve_model"].values[1:]))   # one frequency: no curve
    assert list(ds["parameter"].values) == ["C_D"]
    assert ds["fitted_value"].values[0] == res.fit.values[0]
    ds.to_netcdf(tmp_path / "curves.nc")                    # plain data: it can be saved
    xr.testing.assert_allclose(xr.load_dataset(tmp_path / "curves.nc"), ds)
    fig = res.plot()
    assert sum(ax.get_visible() for ax in fig.axes) == 2


def test_plot_identification_draws_a_dataset_alone():
    """The plot takes the curves Dataset only (no result, no model): two panels, error bars,
    crosses, and a curve with its band where the Dataset has one."""
    import xarray as xr

    from labriform.plots import plot_identification
    nan = math.nan
    ds = xr.Dataset(
        {"value": ("measurement", [0.01, 0.02, 0.1]), "sigma": ("measurement", [1e-3] * 3),
         "model": ("measurement", [0.011, 0.019, 0.1]),
         "freq_hz": ("measurement", [1.0, 2.0, 1.0]), "series_index": ("measurement", [0, 0, 1]),
         "curve_freq_hz": (("series", "point"), [[1.0, 1.5, 2.0], [nan] * 3]),
         "curve_model": (("series", "point"), [[0.011, 0.015, 0.019], [nan] * 3]),
         "curve_std": (("series", "point"), [[1e-3] * 3, [nan] * 3]),
         "fitted_value": ("parameter", [0.4]), "fitted_std": ("parameter", [math.inf])},
        coords={"parameter": ["C_D"], "experiment": ("series", ["forward", "turning"]),
                "quantity": ("series", ["speed_m_s", "turning_radius_m"]),
                "joint": ("series", ["rigid", "rigid"]),
                "amplitude_deg": ("series", [25.0, 25.0]), "pr": ("series", [2.0, 2.0])},
        attrs={"chi2_reduced": 1.2})
    fig = plot_identification(ds)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in axes] == ["forward", "turning"]
    assert [len(ax.collections) for ax in axes] == [2, 1]   # error bars (+ the band)
    assert "C_D = 0.4 ± inf" in fig._suptitle.get_text()
    np.testing.assert_allclose(axes[0].lines[-1].get_ydata(), [1.1, 1.5, 1.9])  # cm/s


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
    path = Path(__file__).resolve().parents[2] / "examples" / "paper_identification.py"
    if not path.is_file():
        pytest.skip("examples/ not shipped")
    assert runpy.run_path(str(path))["main"]([]) == 0
    out = capsys.readouterr().out
    assert "stage 1" in out and "stage 2" in out and "prediction of held-out rows" in out
    assert "C_L is not identified" in out

"""Typed results: metrics, labelled time series and figures (issue 2, experiments)."""
import numpy as np
import pytest

import labriform as lf

SHORT = dict(settle=3.0, n_cycles=2)


@pytest.mark.parametrize("fn, kw", [(lf.forward, SHORT), (lf.turn, SHORT),
                                    (lf.anchored, dict(n_cycles=2))])
def test_result_series_plot_and_terms(fn, kw):
    r = fn(lf.paper_fish("JF2"), lf.Gait.from_deg(1.5, 25.0), **kw)
    ds = r.to_xarray()
    assert ds.time.attrs["units"] == "s" and ds.V_x.attrs["units"] == "m/s"
    for k, v in r.metrics().items():
        assert ds.attrs[k] == v
    fig = r.plot()
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert all(labels) and any("(" in s for s in labels)  # every axis labelled, with units
    f = r.forces()
    assert set(f.fin.values) == {"left", "right"} and f.sizes["time"] == ds.sizes["time"]


def test_anchored_reports_every_cycle():
    a = lf.anchored(lf.paper_fish("JF1"), lf.Gait.from_deg(1.0, 25.0), n_cycles=3)
    assert a.max_feathering_per_cycle_deg.shape == (3,)
    # with the reset stopper every recovery starts from the same state: identical cycles
    np.testing.assert_allclose(a.max_feathering_per_cycle_deg, a.max_feathering_deg, rtol=1e-7)
    assert a.mean_thrust_n > 0


def test_forces_need_the_series():
    r = lf.anchored(lf.paper_fish("JF1"), lf.Gait(), n_cycles=1, keep_series=False)
    with pytest.raises(ValueError, match="keep_series"):
        r.forces()


def test_forces_know_a_fin_held_on_the_upper_stop():
    """With the optional upper stop (fabrication limit) a held fin has no feathering acceleration."""
    import math
    from dataclasses import replace
    fish = lf.paper_fish("JF3")
    fish = replace(fish, joint=replace(fish.joint, max_feathering=math.radians(10.0)))
    r = lf.anchored(fish, lf.Gait.from_deg(2.0, 25.0), n_cycles=1)
    lam = r.series.Lambda_left.values
    assert lam.max() == pytest.approx(math.radians(10.0), abs=1e-12)
    f = r.forces()
    at = lam == math.radians(10.0)
    assert at.any()
    # held on the stop: the net moment pushes the fin onto it (>= 0), it is not accelerated
    assert np.all(f.damper_power.values[at, 0] == 0.0)

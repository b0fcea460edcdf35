"""Wide sweeps (issue 9, "Must show" 4): K_S 1e-7..1e-1, K_D 1e-7..1e-1, freq 0.1..5, both
stoppers, forward and turn. No map holds inf; every NaN has a non-ok status; and on a sample of
each map, a design that is ok on the reference path is ok on the fast engine with metrics that
agree within the engines' stated agreement (speed 0.2 %, efficiency 0.5 %, feathering 0.2 deg,
turning 0.5 %). The reference part takes several seconds a design, so it is ``slow``."""
from __future__ import annotations

import numpy as np
import pytest

import labriform as lf
from labriform import designspace as dsp

N = 8
K = np.geomspace(1e-7, 1e-1, N)
FREQ = np.geomspace(0.1, 5.0, N)
#: the maps: name -> grid (K_S alone keeps the joint's kappa; with K_D both are free)
MAPS = {"K_S x freq": {"K_S": K, "freq": FREQ},
        "K_S x K_D": {"K_S": K, "K_D": K},
        "K_D x freq": {"K_D": K, "freq": FREQ}}
CASES = [(m, stopper, experiment) for m in MAPS for stopper in ("reset", "contact")
         for experiment in ("forward", "turn")]
#: the engines' stated agreement: metric -> (relative, absolute) tolerance
AGREE = {"speed_m_s": (2e-3, 1e-7), "speed_bl_s": (2e-3, 1e-6), "strouhal": (2e-3, 0.0),
         "efficiency": (5e-3, 1e-9), "froude_efficiency": (5e-3, 1e-9),
         "cost_of_transport": (5e-3, 0.0), "max_feathering_deg": (0.0, 0.2),
         "turning_radius_m": (5e-3, 0.0), "turning_period_s": (5e-3, 0.0)}
_OK = dsp.STATUS_CODES["ok"]
_maps: dict = {}


def _map(name, stopper, experiment):
    key = (name, stopper, experiment)
    if key not in _maps:
        _maps[key] = lf.evaluate(MAPS[name], options=lf.ModelOptions(stopper=stopper),
                                 experiment=experiment)
    return _maps[key]


@pytest.mark.parametrize("name, stopper, experiment", CASES)
def test_wide_map_has_no_inf_and_every_nan_has_a_status(name, stopper, experiment):
    ds = _map(name, stopper, experiment)
    status = ds["status"].values
    assert status.dtype == np.int8 and set(np.unique(status)) <= set(dsp.STATUS)
    assert not (status == dsp.STATUS_CODES["pending"]).any()
    for k in dsp.METRICS[experiment]:
        v = ds[k].values
        assert not np.isinf(v).any(), f"{k} is inf at {np.argwhere(np.isinf(v)).tolist()}"
        bad = np.isnan(v) & (status == _OK)
        assert not bad.any(), f"{k} is NaN with status ok at {np.argwhere(bad).tolist()}"
    # an ok design has every metric defined
    for k in dsp.METRICS[experiment]:
        assert np.isfinite(ds[k].values[status == _OK]).all()


def _sample(name, experiment, k=2):
    """``k`` designs of a map, the same every run (one drawn from the whole map, one from its
    lower-K half where the fin feathers most)."""
    rng = np.random.default_rng(sum(map(ord, name + experiment)))
    return [tuple(int(i) for i in rng.integers(0, N, size=2)),
            (int(rng.integers(0, N // 2)), int(rng.integers(0, N)))][:k]


@pytest.mark.slow
@pytest.mark.parametrize("name, stopper, experiment", CASES)
def test_fast_agrees_with_reference_on_a_sample(name, stopper, experiment):
    ds = _map(name, stopper, experiment)
    dims = list(MAPS[name])
    findings = []
    for idx in _sample(name, experiment):
        point = {d: [float(ds[d].values[i])] for d, i in zip(dims, idx)}
        ref = lf.evaluate_points(point, options=lf.ModelOptions(stopper=stopper),
                                 experiment=experiment, engine="reference")
        rs = int(ref["status"].values[0])
        fs = int(ds["status"].values[idx])
        where = ", ".join(f"{d}={v[0]:.3g}" for d, v in point.items())
        if rs == _OK and fs != _OK:
            findings.append(f"{where}: reference ok, fast {dsp.STATUS[fs][0]}")
            continue
        if rs != _OK:
            continue
        for k in dsp.METRICS[experiment]:
            r, f = float(ref[k].values[0]), float(ds[k].values[idx])
            rel, ab = AGREE[k]
            if not abs(f - r) <= max(rel * abs(r), ab):
                findings.append(f"{where}: {k} fast {f:.6g}, reference {r:.6g}")
    assert not findings, "; ".join(findings)

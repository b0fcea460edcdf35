"""Convergence of the metrics under quadrature refinement and solver tolerance.

The quadrature default (``ModelOptions.n_span = n_chord = 8``) comes from this study: at 8x8
Gauss-Legendre points every metric is within 1e-5 (relative) of the 32x32 value, on the slow
(1 Hz) and fast (3 Hz) ends of the paper's range and for both angle-of-attack readings; 4x4 is
already within 1e-3.
"""
import pytest

import labriform as lf


def _anchored(freq, aoa, n, **kw):
    a = lf.anchored(lf.paper_fish("JF1"), lf.Gait.from_deg(freq, 25.0),
                    lf.ModelOptions(aoa=aoa, n_span=n, n_chord=n), n_cycles=2, **kw)
    return {"max_feathering_deg": a.max_feathering_deg, "mean_thrust_n": a.mean_thrust_n,
            "fin_work": float(a.run.acc[-1, 0])}


@pytest.mark.parametrize("freq", [1.0, 3.0])
@pytest.mark.parametrize("aoa", ["paper", "3d"])
def test_quadrature_default_is_converged(freq, aoa):
    fine = _anchored(freq, aoa, 32)
    default = _anchored(freq, aoa, 8)
    coarse = _anchored(freq, aoa, 4)
    for k, v in fine.items():
        assert default[k] == pytest.approx(v, rel=1e-5), k
        assert coarse[k] == pytest.approx(v, rel=1e-3), k


def test_metrics_stable_under_solver_tolerance():
    """Forward swimming metrics at rtol 1e-6 and 1e-8 agree with rtol 1e-10 to 2e-5 / 5e-6.

    (Measured: 4e-6 and 8e-7 for the efficiency, the most sensitive metric.) The reference
    default, rtol 1e-8, is thus far tighter than the 0.2 % the fast engine is held to.
    """
    fish, g = lf.paper_fish("JF1"), lf.Gait.from_deg(2.0, 25.0)
    kw = dict(settle=4.0, n_cycles=2, keep_series=False)
    res = {rtol: lf.forward(fish, g, rtol=rtol, atol=rtol * 1e-3, **kw).metrics()
           for rtol in (1e-6, 1e-8, 1e-10)}
    for k, v in res[1e-10].items():
        assert res[1e-8][k] == pytest.approx(v, rel=5e-6), k
        assert res[1e-6][k] == pytest.approx(v, rel=2e-5), k


def test_steady_state_reached_by_the_measurement_window():
    """V_mean over cycles 30 s on equals V_mean over later cycles: the window is steady."""
    fish, g = lf.paper_fish("JF1"), lf.Gait.from_deg(1.0, 25.0)
    a = lf.forward(fish, g, keep_series=False)
    b = lf.forward(fish, g, settle=45.0, keep_series=False)
    assert a.speed_m_s == pytest.approx(b.speed_m_s, rel=1e-3)

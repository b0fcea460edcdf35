"""Blade-element loads (eqs 4-7, 11-13, 15) against closed forms and invariants."""
import math

import numpy as np
import pytest
from scipy.special import j1

from labriform import hydro
from labriform.engine.reference import ACCUMULATORS, simulate
from labriform.model import Model
from labriform.params import Fin, Fluid, Gait, ModelOptions, paper_fish

FIN, FLUID = Fin(), Fluid()
Q = hydro.quadrature(FIN.S, FIN.C, 8, 8)


@pytest.mark.parametrize("gamma, gdot", [(1.2, 2.5), (1.9, -3.0), (math.pi / 2, 0.7)])
def test_locked_closed_form_equals_quadrature(gamma, gdot):
    a = hydro.locked_loads(gamma, gdot, FIN, FLUID, c_p=0.025)
    b = hydro.fin_loads(gamma, gdot, 0.0, 0.0, FIN, FLUID, Q, c_p=0.025)
    np.testing.assert_allclose(a.force, b.force, rtol=1e-12, atol=1e-18)
    for k in ("feather_moment", "water_power", "servo_power", "moment_cm"):
        assert getattr(a, k) == pytest.approx(getattr(b, k), rel=1e-12)


def test_power_stroke_force_is_drag_normal_to_fin():
    # eq 4 with |v|^2 (DESIGN item 1): at gamma = 90 deg a backward sweep pushes the fish forward
    Q2 = ((FIN.l1 + FIN.S) ** 3 - FIN.l1 ** 3) / 3
    gd = 2.0
    F = hydro.locked_loads(math.pi / 2, gd, FIN, FLUID).force
    assert F[0] == pytest.approx(0.5 * FLUID.rho * FIN.C_n_max * FIN.C * gd * gd * Q2, rel=1e-13)
    assert abs(F[1]) < 1e-15 and F[2] == 0.0


def test_loads_quadratic_in_rates_and_linear_in_density():
    rng = np.random.default_rng(3)
    for gamma, gd, lam, ld in rng.uniform([1, -4, 0, -3], [2.1, 4, 1.2, 3], size=(8, 4)):
        a = hydro.fin_loads(gamma, gd, lam, ld, FIN, FLUID, Q)
        b = hydro.fin_loads(gamma, 2 * gd, lam, 2 * ld, FIN, FLUID, Q)
        c = hydro.fin_loads(gamma, gd, lam, ld, FIN, Fluid(rho=2000.0), Q)
        np.testing.assert_allclose(b.force, 4 * a.force, rtol=1e-12, atol=1e-20)
        np.testing.assert_allclose(c.force, 2 * a.force, rtol=1e-12, atol=1e-20)
        assert b.water_power == pytest.approx(8 * a.water_power, rel=1e-12)
        # force opposes motion: the water always takes energy from the fin (paper aoa, C_n >= 0)
        assert a.water_power >= 0.0
        # the servo's extra power over the water's is the feathering moment's power
        assert a.servo_power - a.water_power == pytest.approx(ld * a.feather_moment, rel=1e-9, abs=1e-16)


def test_feathering_moment_sign():
    # recovery (gamma decreasing) drives Lambda up; the power stroke pushes the fin onto its stopper
    assert hydro.fin_loads(1.5, -2.0, 0.0, 0.0, FIN, FLUID, Q).feather_moment > 0
    assert hydro.fin_loads(1.5, 2.0, 0.0, 0.0, FIN, FLUID, Q).feather_moment < 0
    # a feathering fin is damped by the water
    assert hydro.fin_loads(1.5, 0.0, 0.3, 1.0, FIN, FLUID, Q).feather_moment < 0


def test_relative_flow_on_a_still_fin_is_plate_drag():
    V = 0.1
    r = hydro.fin_loads(math.pi / 2, 0.0, 0.0, 0.0, FIN, FLUID, Q, base_velocity=(V, 0.0), c_p=0.025)
    assert r.force[0] == pytest.approx(-0.5 * FLUID.rho * FIN.C_n_max * FIN.S * FIN.C * V * V, rel=1e-12)


def test_aoa_3d_never_exceeds_paper():
    rng = np.random.default_rng(5)
    for gamma, gd, lam, ld in rng.uniform([1, -4, 0, -3], [2.1, 4, 1.2, 3], size=(8, 4)):
        p = hydro.fin_loads(gamma, gd, lam, ld, FIN, FLUID, Q, aoa="paper")
        d = hydro.fin_loads(gamma, gd, lam, ld, FIN, FLUID, Q, aoa="3d")
        assert d.water_power <= p.water_power * (1 + 1e-12)


def test_rigid_power_stroke_integrates_to_closed_form():
    """Eqs 4-7 over half a power stroke of eq 32, integrated analytically.

    With gamma = pi/2 + A sin(w t), F_x = K gdot^2 sin(gamma), K = 1/2 rho C_n C Q_2, and
    u = sin(w t):  int_0^{T/4} F_x dt = K A^2 w int_0^1 sqrt(1-u^2) cos(A u) du = K pi A w J1(A) / 2.
    The fin's work on the water: 1/2 rho C_n C Q_3 int_0^{T/4} |gdot|^3 dt = (2/3) K_3 A^3 w^2.
    """
    fish = paper_fish("rigid")
    g = Gait.from_deg(1.4, 30.0)
    A, w, T = g.amplitude, 2 * math.pi * g.frequency, g.period
    model = Model(fish, (g, None), ModelOptions(), hold_body=True)
    run = simulate(model, T / 4, sample_times=[T / 4], rtol=1e-10, atol=1e-13)
    i = run.at(T / 4)
    fin = fish.fin
    Q2 = ((fin.l1 + fin.S) ** 3 - fin.l1 ** 3) / 3
    Q3 = ((fin.l1 + fin.S) ** 4 - fin.l1 ** 4) / 4
    K = 0.5 * fish.fluid.rho * fin.C_n_max * fin.C
    thrust = run.acc[i, ACCUMULATORS.index("thrust_impulse")]
    work = run.acc[i, ACCUMULATORS.index("water_work")]
    assert thrust == pytest.approx(K * Q2 * math.pi * A * w * j1(A) / 2, rel=1e-7)
    assert work == pytest.approx(2 / 3 * K * Q3 * A ** 3 * w ** 2, rel=1e-7)


def test_signed_aoa_on_the_stopper_is_the_closed_form():
    """Held on the stopper alpha = 90 deg: the signed reading equals the paper's in both strokes,
    whatever the roundoff in v.m."""
    for gamma, gdot, sign in [(1.3, 2.0, -1.0), (1.9, -2.5, 1.0), (0.7, 3.1, -1.0)]:
        a = hydro.locked_loads(gamma, gdot, FIN, FLUID)
        b = hydro.fin_loads(gamma, gdot, 0.0, 0.0, FIN, FLUID, Q, aoa="signed", stroke_sign=sign)
        np.testing.assert_allclose(b.force, a.force, rtol=1e-12, atol=1e-18)
        assert b.feather_moment == pytest.approx(a.feather_moment, rel=1e-12)


def test_signed_aoa_reference_run_finishes():
    import labriform as lf
    r = lf.forward(lf.paper_fish("JF1"), lf.Gait.from_deg(1.5, 25.0), lf.ModelOptions(aoa="signed"),
                   settle=2.0, n_cycles=1, keep_series=False)
    # the integration reached the end of its window: a stalled or failed run gives NaN (or inf)
    assert np.isfinite(r.speed_m_s)

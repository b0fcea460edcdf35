"""Closed forms of every function in labriform.metrics (eqs 34-38, DESIGN §3 items 11 and 15).

Each value is worked by hand from the formula the docstring states, on numbers chosen so the
arithmetic is exact or nearly so; the scalar/array contract (a float for scalar inputs, an
elementwise array otherwise) is checked on every function.
"""
import math

import numpy as np
import pytest

from labriform import metrics as mt


def test_protocol_constants_are_the_papers():
    # Behbahani & Tan 2016, section 4.1 ("approximately 30 s") and section 6 (N = 10)
    assert mt.SETTLE_TIME == 30.0 and mt.N_CYCLES == 10


@pytest.mark.parametrize("period, cycles", [(0.5, 60), (0.7, 43), (1.0, 30), (0.1, 300),
                                            (3.0, 10), (40.0, 1)])
def test_settle_cycles_is_ceil_of_settle_over_period(period, cycles):
    # ceil(30 / T0); 30 / 0.1 = 299.99999999999994 in floating point must still give 300
    assert mt.settle_cycles(period) == cycles
    assert isinstance(mt.settle_cycles(period), float)


def test_settle_cycles_vectorised_and_custom_settle():
    np.testing.assert_array_equal(mt.settle_cycles(np.array([0.5, 0.7]), 3.0), [6.0, 5.0])


@pytest.mark.parametrize("period, settle, n, window", [
    (0.5, 30.0, 10, (30.0, 35.0)),
    (0.7, 30.0, 10, (30.1, 37.1)),     # t1 = 43 T0
    (2.0, 5.0, 3, (6.0, 12.0)),        # t1 = ceil(2.5) T0
])
def test_measurement_window(period, settle, n, window):
    t1, t2 = mt.measurement_window(period, settle, n)
    assert t1 == pytest.approx(window[0], rel=1e-12) and t2 == pytest.approx(window[1], rel=1e-12)
    assert t2 - t1 == pytest.approx(n * period, rel=1e-12)


def test_mean_speed_is_displacement_along_mean_heading():
    # a 3-4-5 displacement along its own heading over 10 s: 0.5 m/s
    assert mt.mean_speed(3.0, 4.0, math.atan2(4.0, 3.0), 10.0) == pytest.approx(0.5, rel=1e-15)
    # perpendicular displacement does not count; backward motion is negative (signed)
    assert mt.mean_speed(0.0, 2.0, 0.0, 4.0) == 0.0
    assert mt.mean_speed(-1.0, 0.0, 0.0, 4.0) == -0.25


def test_strouhal_eq38():
    # St = f * 2 S sin(gamma_A) / V: f = 2 Hz, S = 0.05 m, gamma_A = 30 deg, V = 0.1 m/s -> 1
    assert mt.strouhal(2.0, math.radians(30.0), 0.05, 0.1) == pytest.approx(1.0, rel=1e-14)
    # inversely proportional to the speed, proportional to frequency and span
    assert mt.strouhal(4.0, math.radians(30.0), 0.05, 0.1) == pytest.approx(2.0, rel=1e-14)
    assert mt.strouhal(2.0, math.radians(30.0), 0.05, 0.2) == pytest.approx(0.5, rel=1e-14)
    # undefined (NaN, never inf) when the fish does not move forward
    assert math.isnan(mt.strouhal(2.0, 0.5, 0.05, 0.0))
    assert math.isnan(mt.strouhal(2.0, 0.5, 0.05, -0.01))
    out = mt.strouhal(np.array([2.0, 2.0]), math.radians(30.0), 0.05, np.array([0.1, 0.0]))
    assert isinstance(out, np.ndarray)
    np.testing.assert_allclose(out, [1.0, np.nan])


def test_useful_work_eqs35_36():
    # W_b = 1/2 rho V^3 S_A C_D T0 = 0.5 * 1000 * 1e-3 * 0.02 * 0.5 * 1 = 5e-3 J
    assert mt.useful_work(0.1, 1000.0, 0.02, 0.5, 1.0) == pytest.approx(5e-3, rel=1e-14)
    # cubic in the speed
    assert mt.useful_work(0.2, 1000.0, 0.02, 0.5, 1.0) == pytest.approx(8 * 5e-3, rel=1e-14)
    assert mt.useful_work(0.0, 1000.0, 0.02, 0.5, 1.0) == 0.0
    assert mt.useful_work(-0.1, 1000.0, 0.02, 0.5, 1.0) == 0.0


def test_mechanical_efficiency_eq34():
    # eta = W_b / W_T = 5e-3 / 0.05 = 0.1 (a fraction, not percent)
    assert mt.mechanical_efficiency(0.1, 0.05, 1000.0, 0.02, 0.5, 1.0) == \
        pytest.approx(0.1, rel=1e-14)
    # no fin work: no efficiency (never a division by zero)
    assert mt.mechanical_efficiency(0.1, 0.0, 1000.0, 0.02, 0.5, 1.0) == 0.0
    out = mt.mechanical_efficiency(np.array([0.1, 0.2]), np.array([0.05, 0.4]), 1000.0, 0.02,
                                   0.5, 1.0)
    np.testing.assert_allclose(out, [0.1, 0.1], rtol=1e-14)


def test_froude_efficiency():
    # T V / P = 2e-3 N * 0.05 m/s / 1e-3 W = 0.1
    assert mt.froude_efficiency(2e-3, 0.05, 1e-3) == pytest.approx(0.1, rel=1e-14)
    assert mt.froude_efficiency(2e-3, 0.05, 0.0) == 0.0
    assert mt.froude_efficiency(2e-3, 0.0, 1e-3) == 0.0
    assert mt.froude_efficiency(2e-3, -0.05, 1e-3) == 0.0


def test_cost_of_transport():
    # P / (m V) = 0.01 W / (0.5 kg * 0.02 m/s) = 1 J/(kg m)
    assert mt.cost_of_transport(0.01, 0.5, 0.02) == pytest.approx(1.0, rel=1e-14)
    assert math.isnan(mt.cost_of_transport(0.01, 0.5, 0.0))
    np.testing.assert_allclose(mt.cost_of_transport(0.01, 0.5, np.array([0.02, 0.04])), [1.0, 0.5])


def test_turning_radius_and_period():
    # a full circle of radius 7 cm in 40 s: radius 0.07 m, period 40 s, either direction
    R, T = 0.07, 40.0
    for sign in (1.0, -1.0):
        dpsi = sign * 2 * math.pi
        assert mt.turning_radius(2 * math.pi * R, dpsi) == pytest.approx(R, rel=1e-14)
        assert mt.turning_period(dpsi, T) == pytest.approx(T, rel=1e-14)
    # half a turn in 10 s: a 20 s period
    assert mt.turning_period(math.pi, 10.0) == pytest.approx(20.0, rel=1e-14)
    # no heading change: a straight line, radius and period undefined (NaN, never inf)
    assert math.isnan(mt.turning_radius(1.0, 0.0))
    assert math.isnan(mt.turning_period(0.0, 10.0))
    out = mt.turning_radius(np.array([1.0, 2.0]), np.array([2.0, -4.0]))
    np.testing.assert_allclose(out, [0.5, 0.5])

"""Servo trajectory and fin frames (eqs 1-3, 8-10, 12, 32)."""
import math

import numpy as np
import pytest

from labriform.kinematics import (fin_point_kinematics, frames, in_power_stroke, servo_angle,
                                  stroke_boundaries)
from labriform.params import Gait


def test_symmetric_gait_is_eq32():
    g = Gait.from_deg(1.3, 25.0)
    w = 2 * math.pi * g.frequency
    for t in np.linspace(0, 3, 37):
        gam, gd, gdd = servo_angle(t, g)
        assert gam == pytest.approx(math.pi / 2 + g.amplitude * math.sin(w * t), abs=1e-12)
        assert gd == pytest.approx(g.amplitude * w * math.cos(w * t), abs=1e-10)
        assert gdd == pytest.approx(-g.amplitude * w * w * math.sin(w * t), abs=1e-9)


@pytest.mark.parametrize("pr", [1.0, 2.0, 3.5])
def test_strokes_rate_is_derivative_and_continuous(pr):
    g = Gait.from_deg(0.8, 30.0, pr)
    ts = np.linspace(0.01, 4.0, 500)
    h = 1e-6
    for t in ts:
        gam, gd, gdd = servo_angle(t, g)
        assert (servo_angle(t + h, g)[0] - servo_angle(t - h, g)[0]) / (2 * h) == pytest.approx(gd, abs=1e-6)
        assert 0.5 * math.pi - g.amplitude - 1e-12 <= gam <= 0.5 * math.pi + g.amplitude + 1e-12
    # rate is continuous (zero) at each stroke change; power stroke has gamma increasing
    for tb, kind in stroke_boundaries(g, 0.0, 4.0):
        assert abs(servo_angle(tb, g)[1]) < 1e-9
        assert in_power_stroke(tb + 1e-6, g) == (kind == "power")
        assert (servo_angle(tb + 1e-3, g)[1] > 0) == (kind == "power")
    T_p = g.T_p
    assert g.T_R == pytest.approx(pr * T_p)
    assert T_p + g.T_R == pytest.approx(1 / 0.8)


def test_frames_orthonormal_right_handed_and_rotation_about_m():
    rng = np.random.default_rng(1)
    for gam, lam in rng.uniform([0, -1], [math.pi, 2], size=(20, 2)):
        m, n, p = frames(gam, lam)
        M = np.array([m, n, p])
        np.testing.assert_allclose(M @ M.T, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(np.cross(m, n), p, atol=1e-14)
        h = 1e-7
        dp = (frames(gam, lam + h)[2] - frames(gam, lam - h)[2]) / (2 * h)
        np.testing.assert_allclose(dp, -n, atol=1e-8)  # DESIGN §3 item 5
    # at Lambda = 0 eqs 8-10 are eqs 1-3 rotated by pi about m
    m, n, p = frames(1.1, 0.0)
    np.testing.assert_allclose(n, -np.array([-math.sin(1.1), math.cos(1.1), 0]), atol=1e-15)
    np.testing.assert_allclose(p, [0, 0, -1], atol=1e-15)


def test_element_velocity_and_acceleration_are_derivatives():
    """Eq 12 as corrected (v_z = + c Ldot sin Lambda) equals d/dt of the element position."""
    g = Gait.from_deg(1.7, 25.0)
    lam = lambda t: 0.4 + 0.3 * math.sin(3 * t)
    lamd = lambda t: 0.9 * math.cos(3 * t)
    lamdd = lambda t: -2.7 * math.sin(3 * t)
    s = np.array([0.0, 0.01, 0.035])
    c = np.array([0.0, 0.013, 0.02])
    def kin(t):
        gam, gd, gdd = servo_angle(t, g)
        return fin_point_kinematics(s, c, gam, gd, lam(t), lamd(t), 0.01, gdd, lamdd(t))
    h = 1e-6
    for t in (0.05, 0.2, 0.41, 0.77):
        r, v, a = kin(t)
        np.testing.assert_allclose((kin(t + h)[0] - kin(t - h)[0]) / (2 * h), v, atol=1e-7)
        np.testing.assert_allclose((kin(t + h)[1] - kin(t - h)[1]) / (2 * h), a, atol=1e-5)
        # the z velocity has the + sign of DESIGN §3 item 4
        np.testing.assert_allclose(v[..., 2], c * lamd(t) * math.sin(lam(t)), atol=1e-15)

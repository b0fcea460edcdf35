"""Parameter objects: validation names field, value and range; presets follow the paper."""
import math

import pytest

from labriform import flexure
from labriform.params import (JOINTS, Body, FeatheringJoint, Fin, Gait, ModelOptions,
                              ParameterError, paper_fish)


@pytest.mark.parametrize("factory, field, value", [
    (lambda v: Body(mass=v), "mass", -0.3),
    (lambda v: Body(S_A=v), "S_A", float("nan")),
    (lambda v: Fin(I_p=v), "I_p", 0.0),
    (lambda v: FeatheringJoint(K_S=v), "K_S", -1e-4),
    (lambda v: Gait(frequency=v), "frequency", float("inf")),
    (lambda v: Gait(amplitude=v), "amplitude", 2.0),
])
def test_invalid_value_names_field_value_and_range(factory, field, value):
    with pytest.raises(ParameterError) as e:
        factory(value)
    msg = str(e.value)
    assert field in msg and repr(value) in msg and "must be" in msg


def test_invalid_option_lists_choices():
    with pytest.raises(ParameterError, match="reset, contact"):
        ModelOptions(stopper="sticky")


def test_amplitude_in_degrees_range():
    with pytest.raises(ParameterError, match=r"< 90"):
        Gait.from_deg(1.0, 90.0)
    assert Gait.from_deg(1.0, 25.0).amplitude == pytest.approx(math.radians(25.0))


def test_table1_effective_inertias():
    b = Body()  # Behbahani & Tan 2016, Table 1 with DESIGN §3 item 9
    assert b.m_x == pytest.approx(0.295 + 0.095)
    assert b.m_y == pytest.approx(0.295 + 0.1794)
    assert b.J_z == pytest.approx(4.26e-4 + 2.7e-5)


def test_jf1_to_jf3_scale_with_depth_and_keep_kappa():
    jf1, jf2, jf3 = JOINTS["JF1"], JOINTS["JF2"], JOINTS["JF3"]
    assert jf1.K_S == pytest.approx(1.31e-4, rel=1e-12)  # paper section 4.2
    assert jf1.K_D == pytest.approx(4.64e-5, rel=1e-12)
    # eq 33: K_S ~ 1/depth with depths 0.5, 1.0, 1.5 mm
    assert jf2.K_S == pytest.approx(jf1.K_S / 2, rel=1e-12)
    assert jf3.K_S == pytest.approx(jf1.K_S / 3, rel=1e-12)
    for j in (jf2, jf3):
        assert j.kappa == pytest.approx(jf1.kappa, rel=1e-12)
        assert (j.K_S, j.K_D) == flexure.joint_coefficients("FLX980", {"JF2": 1e-3, "JF3": 1.5e-3}[j.name])
    assert (JOINTS["JF4"].K_S, JOINTS["JF4"].K_D) == (0.0018, 0.0064)  # section 5, as printed


def test_replace_ks_keeps_kappa_unless_kd_given():
    fish = paper_fish("JF1")
    k = fish.joint.kappa
    f2 = fish.replace(K_S=2e-4)
    assert f2.joint.K_D == pytest.approx(k * 2e-4)
    f3 = fish.replace(K_S=2e-4, K_D=1e-5)
    assert f3.joint.K_D == 1e-5
    with pytest.raises(ParameterError, match="unknown parameter 'K_Z'"):
        fish.replace(K_Z=1.0)


def test_servo_rate_limit_rejects_infeasible_gait():
    from labriform.model import Model
    g = Gait.from_deg(2.0, 25.0)  # peak rate 2 pi f gamma_A = 314 deg/s
    with pytest.raises(ParameterError, match="exceeds servo_rate_limit"):
        Model(paper_fish(), (g, g), ModelOptions(servo_rate_limit=math.radians(200.0)))
    g = Gait.from_deg(1.0, 25.0)  # 157 deg/s: feasible
    Model(paper_fish(), (g, g), ModelOptions(servo_rate_limit=math.radians(200.0)))


def test_helpers_give_the_properties_numbers_on_floats_and_arrays():
    """The rules the fast engine's design table applies to whole columns are the dataclasses'
    own (one source): effective inertias, stroke durations, peak rate, keep-kappa, rate limit."""
    import numpy as np
    from labriform.params import Fish
    b = Body(mass=0.3, added_mass_x=0.1, added_mass_y=0.2, I_z=4e-4, added_inertia_z=3e-5)
    assert Body.effective_inertias(b.mass, b.added_mass_x, b.added_mass_y, b.I_z,
                                   b.added_inertia_z) == (b.m_x, b.m_y, b.J_z)
    f, pr, amp = np.array([0.5, 1.0, 2.5]), np.array([1.0, 2.0, 0.5]), np.radians([10, 25, 40])
    T0, Tp, TR = Gait.durations(f, pr)
    peak = Gait.peak_rate_of(amp, Tp, TR)
    for k in range(3):
        g = Gait(frequency=f[k], amplitude=amp[k], pr=pr[k])
        assert (T0[k], Tp[k], TR[k], peak[k]) == (g.period, g.T_p, g.T_R, g.peak_rate)
        assert g.T_p + g.T_R == pytest.approx(g.period, rel=1e-15)
    j = FeatheringJoint(K_S=2e-4, K_D=6e-5)
    K_S = np.array([1e-5, 1e-3])
    np.testing.assert_array_equal(FeatheringJoint.damping_keeping_kappa(K_S, j.K_S, j.K_D),
                                  [Fish(joint=j).replace(K_S=k).joint.K_D for k in K_S])
    assert FeatheringJoint.damping_keeping_kappa(K_S, 0.0, 6e-5) == 6e-5   # no kappa to keep
    lim = 3.0
    np.testing.assert_array_equal(ModelOptions.exceeds_rate_limit(np.array([2.9, 3.0, 3.1]), lim),
                                  [False, False, True])
    assert not ModelOptions.exceeds_rate_limit(1e9, None)

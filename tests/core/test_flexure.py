"""Joint design (labriform.design): eq 33 against hand calculations, the back-computed
materials, the paper joints JF1–JF4, and the joint's own time scales."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from labriform import flexure
from labriform.params import JOINTS

# Behbahani & Tan 2016, section 4.2: JF1 identified as K_S = 1.31e-4 N m, K_D = 4.64e-5 N m s
JF1_KS, JF1_KD = 1.31e-4, 4.64e-5
# section 5: JF4 identified as K_S = 0.0018 N m, K_D = 0.0064 N m s
JF4_KS, JF4_KD = 0.0018, 0.0064


def test_eq33_by_hand():
    # E = 2e5 Pa, d = 4 mm, h = 1 mm, l = 0.5 mm:
    # K_S = 2e5 * 4e-3 * (1e-3)^3 / (12 * 0.5e-3) = 8e-7 / 6e-3 = 1.3333e-4 N m
    assert flexure.spring_constant(2e5, 0.5e-3, 4e-3, 1e-3) == pytest.approx(1.3333333e-4,
                                                                           rel=1e-7)
    # E = 1 MPa, d = 2 mm, h = 2 mm, l = 1 mm: 1e6 * 2e-3 * 8e-9 / 12e-3 = 1.3333e-3
    assert flexure.spring_constant(1e6, 1e-3, 2e-3, 2e-3) == pytest.approx(1.3333333e-3,
                                                                         rel=1e-7)


def test_eq33_scaling_in_each_dimension():
    k = flexure.spring_constant(3e5, 1e-3)
    assert flexure.spring_constant(3e5, 2e-3) == pytest.approx(k / 2)       # 1 / l
    assert flexure.spring_constant(6e5, 1e-3) == pytest.approx(2 * k)       # E
    assert flexure.spring_constant(3e5, 1e-3, width=8e-3) == pytest.approx(2 * k)      # d
    assert flexure.spring_constant(3e5, 1e-3, thickness=2e-3) == pytest.approx(8 * k)  # h^3


def test_materials_back_computed_from_jf1_and_jf4():
    # E = 12 l K_S / (d h^3) = 12 * 0.5e-3 * 1.31e-4 / (4e-3 * 1e-9) = 196 500 Pa
    assert flexure.FLX980.E == pytest.approx(196_500.0, rel=1e-12)
    assert flexure.FLX980.kappa == pytest.approx(JF1_KD / JF1_KS, rel=1e-12)
    # 12 * 0.5e-3 * 0.0018 / 4e-12 = 2.7 MPa; kappa = 0.0064 / 0.0018 = 3.556 s
    assert flexure.DM9850.E == pytest.approx(2.7e6, rel=1e-12)
    assert flexure.DM9850.kappa == pytest.approx(3.5555556, rel=1e-7)
    assert "back-computed" in flexure.FLX980.source and "JF1" in flexure.FLX980.source
    assert "JF4" in flexure.DM9850.source and "misprint" in flexure.DM9850.source


def test_paper_joints_from_geometry_equal_the_presets():
    assert flexure.paper_joint_coefficients("JF1") == pytest.approx((JF1_KS, JF1_KD), rel=1e-12)
    assert flexure.paper_joint_coefficients("JF4") == pytest.approx((JF4_KS, JF4_KD), rel=1e-12)
    # depth 1 mm and 1.5 mm: K_S = JF1's / 2 and / 3, same kappa (section 5)
    assert flexure.paper_joint_coefficients("JF2") == pytest.approx((JF1_KS / 2, JF1_KD / 2))
    assert flexure.paper_joint_coefficients("JF3") == pytest.approx((JF1_KS / 3, JF1_KD / 3))
    for name in ("JF1", "JF2", "JF3", "JF4"):
        ks, kd = flexure.paper_joint_coefficients(name)
        assert JOINTS[name].K_S == pytest.approx(ks, rel=1e-12)
        assert JOINTS[name].K_D == pytest.approx(kd, rel=1e-12)


def test_joint_design_names_the_paper_joint_and_inverts():
    jd = flexure.joint_design("FLX980", 1.0e-3)
    assert jd.paper_joint == "JF2"
    assert (jd.K_S, jd.K_D) == pytest.approx((JF1_KS / 2, JF1_KD / 2))
    assert flexure.joint_design("DM9850", 0.5e-3).paper_joint == "JF4"
    assert flexure.joint_design("FLX980", 0.7e-3).paper_joint is None
    assert flexure.joint_design("FLX980", 0.5e-3, width=5e-3).paper_joint is None
    d = flexure.joint_design("FLX980", 0.8e-3, width=3e-3, thickness=1.2e-3)
    assert d.K_S == pytest.approx(196_500.0 * 3e-3 * 1.2e-3**3 / (12 * 0.8e-3))
    assert flexure.depth_for_spring_constant("FLX980", d.K_S, 3e-3, 1.2e-3) == \
        pytest.approx(0.8e-3)
    assert d.as_dict()["material"] == "FLX980" and d.as_dict()["K_D"] == d.K_D


@pytest.mark.parametrize("call, word", [
    (lambda: flexure.spring_constant(2e5, -1e-3), "depth"),
    (lambda: flexure.spring_constant(2e5, 1e-3, width=0.0), "width"),
    (lambda: flexure.spring_constant(float("nan"), 1e-3), "E"),
    (lambda: flexure.joint_design("rubber", 1e-3), "FLX980"),
    (lambda: flexure.depth_for_spring_constant("nope", 1e-4), "valid choices"),
    (lambda: flexure.paper_joint_coefficients("JF9"), "JF1"),
    (lambda: flexure.damping_ratio(1e-4, -1.0, 3e-6), "K_D"),
])
def test_invalid_inputs_raise_a_clear_error(call, word):
    with pytest.raises(ValueError, match=word):
        call()


def test_joint_time_scales():
    # JF1 with Table 1's I_p = 3.32e-6 kg m^2: sqrt(1.31e-4 / 3.32e-6) = 6.2816 rad/s = 0.99974 Hz
    assert flexure.natural_frequency(JF1_KS, 3.32e-6) == pytest.approx(0.99974, rel=1e-4)
    # zeta = 4.64e-5 / (2 sqrt(1.31e-4 * 3.32e-6)) = 4.64e-5 / 4.1708e-5 = 1.1125
    assert flexure.damping_ratio(JF1_KS, JF1_KD, 3.32e-6) == pytest.approx(1.1125, rel=1e-3)


def test_design_module_is_pure():
    tree = ast.parse(Path(flexure.__file__).read_text())
    imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imported |= {("." * n.level) + (n.module or "") for n in ast.walk(tree)
                 if isinstance(n, ast.ImportFrom)}
    assert imported <= {"__future__", "math", "dataclasses"}, imported

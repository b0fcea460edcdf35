"""The Lagrangian fin (labriform.fin) on the reference path: the state layout, both stoppers,
both flows, all three experiments, rigid joints with a flexible fin, and a cross-check of the
general code path against the paper's (DESIGN §7 items 2-4; issue 10 must-show 3-4)."""
from dataclasses import replace

import numpy as np
import pytest

import labriform as lf
from labriform.body import kinetic_energy
from labriform.engine.reference import ACCUMULATORS as A
from labriform.engine.reference import simulate
from labriform.joint import FREE
from labriform.model import Model, fin_terms
from labriform.params import ParameterError

GAIT = lf.Gait.from_deg(2.0, 25.0)
SHORT = dict(settle=0.5, n_cycles=1)
JF1 = lf.paper_fish("JF1")


class _GeneralPaperModel(Model):
    """The paper's fin routed through labriform.fin (inertia "paper", no strip): a second,
    independent code path for the same equations (eq 17, eq 14 at the centroid)."""

    @property
    def general_fin(self) -> bool:
        return True


def test_general_path_with_the_paper_inertia_equals_the_paper_path():
    """M = I_p, the inertial load -m_p a_c, the blade-element quadrature on the stopper in
    place of the closed form, the stopper jumps of labriform.fin: the same trajectory."""
    for opts in (lf.ModelOptions(), lf.ModelOptions(stopper="contact")):
        a = simulate(Model(JF1, (GAIT, GAIT), opts), 2.0)
        b = simulate(_GeneralPaperModel(JF1, (GAIT, GAIT), opts), 2.0)
        assert len(a.jumps) == len(b.jumps) > 0
        scale = np.max(np.abs(a.y), axis=0) + 1e-30
        assert np.max(np.abs(a.y - b.y) / scale) < 1e-6
        for ja, jb in zip(a.jumps, b.jumps):
            assert jb.time == pytest.approx(ja.time, abs=1e-9)
            assert jb.energy_removed == pytest.approx(ja.energy_removed, rel=1e-5, abs=1e-14)
            np.testing.assert_allclose(jb.impulse[:2], ja.impulse[:2], rtol=1e-5, atol=1e-12)
        np.testing.assert_allclose(b.acc[-1], a.acc[-1], rtol=1e-6, atol=1e-12)


def _energy(run, i):
    md, t, y = run.model, run.t[i], run.y[i]
    m = replace(md, modes=(FREE, FREE))
    return sum(fin_terms(t, y, m, s).general.kinetic + fin_terms(t, y, m, s).general.spring
               for s in (0, 1))


def _acc(run, name):
    return float(run.acc[-1, A.index(name)])


CASES = [("JF1", lf.ModelOptions(fin_inertia="full")),
         ("JF1", lf.ModelOptions(fin_added_mass="strip", stopper="contact")),
         ("JF1", lf.ModelOptions(fin_added_mass="strip", fin_inertia="full")),
         ("JF1", lf.ModelOptions(fin_segments=2)),
         ("JF1", lf.ModelOptions(fin_segments=2, fin_added_mass="strip", stopper="contact")),
         ("rigid", lf.ModelOptions(fin_segments=2))]


@pytest.mark.parametrize("joint, opts", CASES)
def test_fin_and_body_energy_audits_close(joint, opts):
    """Fin (anchored flow): servo work (continuous + impulsive) = water work + both dampers +
    change of the kinetic (solid and water) and spring energy + energy removed at resets and
    impacts (each >= 0), to 1e-7; body: fin work + impulse work = drag + kinetic energy."""
    fish = lf.paper_fish(joint)
    r = lf.forward(fish, GAIT, opts, **SHORT)
    run = r.run
    servo = _acc(run, "servo_work") + sum(j.servo_work for j in run.jumps)
    removed = [j.energy_removed for j in run.jumps]
    dE = _energy(run, -1) - _energy(run, 0)
    resid = servo - _acc(run, "water_work") - _acc(run, "damper_work") - dE - sum(removed)
    assert abs(resid) < 1e-7 * abs(_acc(run, "servo_work"))
    assert all(e >= 0.0 for e in removed)
    if joint == "JF1":
        assert sum(removed) > 1e3 * abs(resid)
    y = run.y[-1]
    imp = sum(j.body_work for j in run.jumps)
    body_in = _acc(run, "fin_body_work") + imp
    resid_b = body_in - _acc(run, "drag_dissipation") - kinetic_energy(y[3], y[4], y[5],
                                                                        fish.body)
    assert abs(resid_b) < 1e-7 * abs(body_in)


@pytest.mark.parametrize("opts", [lf.ModelOptions(fin_segments=2),
                                  lf.ModelOptions(fin_segments=2, fin_added_mass="strip",
                                                  flow="relative", stopper="contact")])
def test_mirror_symmetry_of_a_flexible_fin(opts):
    """A symmetric gait: no yaw, no lateral drift. To round-off, not bitwise: the implicit
    method (BDF, N >= 2) solves its Newton iterations with a finite-difference Jacobian whose
    left and right columns differ in the last bits (measured: |Y| ~ 1e-31 m)."""
    r = lf.forward(JF1, GAIT, opts, **SHORT)
    ds = r.series
    for v, ref in (("Y", "X"), ("psi", None), ("V_y", "V_x"), ("omega", None)):
        scale = float(np.max(np.abs(ds[ref].values))) if ref else 1.0
        assert float(np.max(np.abs(ds[v].values))) < 1e-12 * scale, v
    for v in ("theta", "Lambda"):
        np.testing.assert_allclose(ds[f"{v}_left"].values, ds[f"{v}_right"].values,
                                   rtol=0, atol=1e-12)
    assert float(np.max(np.abs(ds["theta_left"].values))) > 1e-3   # it bends


def test_a_mirrored_pair_lifts_off_its_stopper_together():
    """Both fins of a symmetric gait lift off the contact stopper at the same instant: the
    second lift-off is taken with the first (engine.reference._lift_offs). Under the relative
    flow a held fin that missed it stayed on the stopper until the next stroke change (61 ms
    at 1.56 s here), the pair split by 0.29 rad and the fish yawed (found against the fast
    engine, whose mirrored pair swam 3 % faster)."""
    opts = lf.ModelOptions(fin_segments=1, flow="relative", stopper="contact", aoa="3d")
    r = lf.forward(JF1, lf.Gait(frequency=2.0), opts, settle=2.0, n_cycles=1)
    ds = r.series
    assert float(np.max(np.abs(ds["omega"].values))) < 1e-12
    np.testing.assert_allclose(ds["Lambda_left"].values, ds["Lambda_right"].values, rtol=0,
                               atol=1e-12)


def test_series_carry_the_bending_angles_and_anchored_reports_the_tip_deflection():
    N = 3
    a = lf.anchored(JF1, GAIT, lf.ModelOptions(fin_segments=N), n_cycles=1)
    th = a.series["theta_left"]
    assert th.dims == ("time", "segment")
    np.testing.assert_array_equal(a.series["segment"].values, np.arange(1, N + 1))
    # the tip deflection: the largest |sum ds sin Theta_k| over the last cycle, at least the
    # samples' largest, and small against the span
    ds = JF1.fin.S / N
    Th = np.cumsum(th.values, axis=1)
    samples = np.max(np.abs(ds * np.sin(Th).sum(axis=1)))
    assert samples <= a.max_tip_deflection_m < 1.05 * samples
    assert 1e-5 < a.max_tip_deflection_m < 0.2 * JF1.fin.S
    rigid = lf.anchored(JF1, GAIT, n_cycles=1)
    assert rigid.max_tip_deflection_m == 0.0 and "theta_left" not in rigid.series


def test_rigid_joint_with_a_flexible_fin_holds_lambda_and_bends():
    fish = lf.paper_fish("rigid")
    r = lf.turn(fish, lf.Gait.from_deg(2.0, 25.0, pr=2.0), lf.ModelOptions(fin_segments=2),
                **SHORT)
    ds = r.series
    assert float(np.max(np.abs(ds["Lambda_left"].values))) == 0.0
    assert float(np.max(np.abs(ds["theta_left"].values))) > 1e-3
    # the resting right fin bends too (the body's motion does not reach it in the anchored
    # flow, its servo rests): it stays straight
    assert float(np.max(np.abs(ds["theta_right"].values))) == 0.0
    assert r.yaw_rate < 0


def test_state_layout_grows_per_fin_and_keeps_the_paper_layout_at_n0():
    m0 = Model(JF1, (GAIT, GAIT), lf.ModelOptions(fin_inertia="full"))
    assert (m0.n_state, m0.lam_index(0), m0.ldot_index(0), m0.lam_index(1)) == (10, 6, 7, 8)
    m4 = Model(JF1, (GAIT, GAIT), lf.ModelOptions(fin_segments=4))
    assert (m4.n_state, m4.lam_index(0), m4.ldot_index(0), m4.lam_index(1),
            m4.ldot_index(1)) == (26, 6, 11, 16, 21)


def test_strip_with_too_small_a_fin_mass_is_refused_at_construction():
    fish = replace(JF1, fin=replace(JF1.fin, m_p=0.005))
    with pytest.raises(ParameterError, match="m_p.*strip"):
        Model(fish, (GAIT, GAIT), lf.ModelOptions(fin_added_mass="strip"))
    fish = replace(JF1, fin=replace(JF1.fin, I_p=1e-7))
    with pytest.raises(ParameterError, match="I_p"):
        Model(fish, (GAIT, GAIT), lf.ModelOptions(fin_segments=2))
    Model(fish, (GAIT, GAIT), lf.ModelOptions(fin_inertia="full"))  # rigid: I_p > 0 suffices

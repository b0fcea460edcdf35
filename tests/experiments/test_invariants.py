"""Invariants of the assembled model: mirror symmetry, rigid-gait thrust, energy audits (DESIGN §6)."""
import numpy as np
import pytest

import labriform as lf
from labriform.body import kinetic_energy
from labriform.engine.reference import ACCUMULATORS as A
from labriform.joint import joint_energy

SHORT = dict(settle=6.0, n_cycles=3)  # the invariants hold at any time; keep the runs short


def _acc(run, name):
    return float(run.acc[-1, A.index(name)])


def body_audit(run, model):
    """Work of fin loads and impulses + Coriolis exchange - drag dissipation - change of KE [J]."""
    y = run.y[-1]
    dKE = kinetic_energy(y[3], y[4], y[5], model.fish.body)  # starts from rest
    imp = sum(j.body_work for j in run.jumps)
    return (_acc(run, "fin_body_work") + imp + _acc(run, "coriolis_work")
            - _acc(run, "drag_dissipation") - dKE), _acc(run, "fin_body_work") + imp


def fin_audit(run, model):
    """Servo work - water work - damper - joint energy change - energy removed at jumps [J]."""
    y = run.y[-1]
    Ej = sum(joint_energy(y[i], y[i + 1], model.fish.joint, model.fish.fin) for i in (6, 8)) \
        if model.flexible else 0.0
    removed = sum(j.energy_removed for j in run.jumps)
    return (_acc(run, "servo_work") - _acc(run, "water_work") - _acc(run, "damper_work")
            - Ej - removed), _acc(run, "servo_work")


@pytest.mark.parametrize("opts", [
    lf.ModelOptions(),
    lf.ModelOptions(stopper="contact", body_moment="full"),
    lf.ModelOptions(flow="relative", aoa="3d"),
])
def test_symmetric_gait_has_no_yaw_and_no_lateral_drift(opts):
    r = lf.forward(lf.paper_fish("JF1"), lf.Gait.from_deg(1.5, 25.0), opts, **SHORT)
    ds = r.series
    for v in ("Y", "psi", "V_y", "omega"):
        assert float(np.max(np.abs(ds[v].values))) == 0.0, v
    np.testing.assert_array_equal(ds["Lambda_left"].values, ds["Lambda_right"].values)


def test_rigid_joint_needs_asymmetric_strokes():
    fish = lf.paper_fish("rigid")
    sym = lf.forward(fish, lf.Gait.from_deg(1.0, 25.0, pr=1.0))
    asym = lf.forward(fish, lf.Gait.from_deg(1.0, 25.0, pr=2.0))
    assert asym.speed_m_s > 0.005  # P/R = 2 swims forward (section 4.2)
    # P/R = 1: thrust of power and recovery strokes cancel; the fish only oscillates in place
    assert abs(sym.speed_m_s) < 1e-3 * asym.speed_m_s
    assert abs(sym.mean_thrust_n) < 1e-9


def test_flexible_joint_swims_with_symmetric_strokes():
    r = lf.forward(lf.paper_fish("JF1"), lf.Gait.from_deg(1.5, 25.0), **SHORT)
    assert r.speed_m_s > 0 and r.mean_thrust_n > 0 and r.max_feathering_deg > 5


def test_mirror_turning_turns_the_other_way():
    g = lf.Gait.from_deg(1.5, 25.0)
    left = lf.turn(lf.paper_fish("JF1"), g, side="left", **SHORT)
    right = lf.turn(lf.paper_fish("JF1"), g, side="right", **SHORT)
    assert left.yaw_rate < 0 < right.yaw_rate  # the left fin pushes the left side: a right turn
    assert right.yaw_rate == pytest.approx(-left.yaw_rate, rel=1e-9)
    assert right.turning_radius_m == pytest.approx(left.turning_radius_m, rel=1e-9)
    np.testing.assert_allclose(right.series["Y"].values, -left.series["Y"].values, atol=1e-12)


@pytest.mark.parametrize("experiment", ["forward", "turn"])
@pytest.mark.parametrize("opts", [lf.ModelOptions(), lf.ModelOptions(stopper="contact"),
                                  lf.ModelOptions(flow="relative")])
def test_body_energy_audit_closes(experiment, opts):
    """Body: fin work + impulse work (+ Coriolis exchange) = drag dissipation + KE change.

    Exact for straight swimming; in turning the Coriolis terms of eqs 23-24 exchange energy
    between surge and sway because eq 25 has no Munk moment; included, the audit closes.
    """
    fn = lf.forward if experiment == "forward" else lf.turn
    r = fn(lf.paper_fish("JF1"), lf.Gait.from_deg(1.5, 25.0), opts, **SHORT)
    resid, scale = body_audit(r.run, r.model)
    assert abs(resid) < 1e-7 * abs(scale)
    if experiment == "forward":
        assert _acc(r.run, "coriolis_work") == 0.0
    else:
        assert abs(_acc(r.run, "coriolis_work")) > 1e3 * abs(resid)  # the exchange is real


@pytest.mark.parametrize("joint, opts", [("JF1", lf.ModelOptions()),
                                         ("JF1", lf.ModelOptions(stopper="contact")),
                                         ("JF4", lf.ModelOptions()),
                                         ("JF3", lf.ModelOptions(aoa="3d"))])
def test_fin_energy_audit_closes(joint, opts):
    """Fin (anchored flow): servo work = work on water + damper dissipation + change of the
    joint's kinetic and spring energy + energy removed at resets and impacts."""
    r = lf.forward(lf.paper_fish(joint), lf.Gait.from_deg(1.5, 25.0), opts, **SHORT)
    resid, scale = fin_audit(r.run, r.model)
    assert abs(resid) < 1e-7 * scale
    if joint != "JF4":
        assert sum(j.energy_removed for j in r.run.jumps) > 1e3 * abs(resid)


def test_fin_momentum_inertial_load_has_zero_mean():
    """The fin's inertial load plus its impulses averages to zero over a cycle (DESIGN §3 item 7)."""
    fish = lf.paper_fish("JF1")
    g = lf.Gait.from_deg(1.5, 25.0)
    a = lf.anchored(fish, g, n_cycles=3, samples_per_second=6000)
    r = a.run
    from labriform.model import Model, terms
    T0 = g.period
    t0 = 1 * T0 + 0.5 * g.T_p
    idx = np.flatnonzero((r.t >= t0) & (r.t <= t0 + T0))
    # integrate the inertial x force on the samples (trapezoid) and add the reset impulses
    from labriform.joint import AT_STOP, FREE
    fx = []
    for i in idx:
        y = r.y[i]
        mode = FREE if (y[6] > 0 or y[7] != 0) else AT_STOP
        fx.append(terms(r.t[i], y, Model(fish, (g, g), hold_body=True, modes=(mode, mode))).fins[0].inertial[0])
    fx = np.array(fx)
    tt = r.t[idx]
    I_cont = float(np.sum(0.5 * (fx[1:] + fx[:-1]) * np.diff(tt)))
    I_jump = sum(j.impulse[0] for j in r.jumps if t0 < j.time <= t0 + T0 and j.side == 0)
    # without the reset impulse the balance would not close
    assert abs(I_cont + I_jump) < 0.02 * abs(I_jump)


def test_force_terms_recomputed_from_states_match_the_running_integrals():
    """forces() (terms recomputed from saved states) integrates to the carried integrals."""
    r = lf.anchored(lf.paper_fish("JF1"), lf.Gait.from_deg(1.5, 25.0), n_cycles=2,
                    samples_per_second=4000)
    f = r.forces()
    t = f.time.values
    P = f.water_power.sum("fin").values
    W = float(np.sum(0.5 * (P[1:] + P[:-1]) * np.diff(t)))
    assert W == pytest.approx(_acc(r.run, "water_work"), rel=2e-4)
    # transmitted = hydrodynamic + inertial, term by term
    np.testing.assert_allclose(f.F_A1_x.values, f.F_hp_x.values + f.inertial_x.values, atol=1e-15)

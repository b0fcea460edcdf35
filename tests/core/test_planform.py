"""Planforms on the reference path under the paper inertia (DESIGN §7 item 1; issue 10 must-show
2, the reference side): the rectangle's limits, the power stroke's closed forms, quadrature
convergence, mirror symmetry and both energy audits for every planform."""
import math
from dataclasses import replace

import numpy as np
import pytest

import labriform as lf
from labriform import hydro, planform
from labriform.body import kinetic_energy
from labriform.engine.reference import ACCUMULATORS as A
from labriform.engine.reference import simulate
from labriform.model import Model, terms

JF1 = lf.paper_fish("JF1")
FIN = JF1.fin
C, S, L1 = FIN.C, FIN.S, FIN.l1
PLANFORMS = {
    "trapezoid": replace(FIN, planform="trapezoid", C_root=0.026, C_tip=0.012),
    "ellipse": replace(FIN, planform="ellipse", C_root=0.025),
    "table": replace(FIN, planform="table",
                     chord_table=((0.0, 0.02), (0.015, 0.026), (0.035, 0.01))),
    "areal": replace(FIN, planform="trapezoid", C_root=0.026, C_tip=0.012,
                     areal_density=0.45),
}
GAIT = lf.Gait.from_deg(1.5, 25.0)
SHORT = dict(settle=2.0, n_cycles=2)


def _fish(fin, joint="JF1"):
    return replace(lf.paper_fish(joint), fin=fin)


def _rel(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.mark.parametrize("fin", [replace(FIN, planform="table", chord_table=((0.0, C), (S, C))),
                                 replace(FIN, planform="trapezoid", C_root=C, C_tip=C)],
                         ids=["table", "trapezoid"])
def test_constant_chord_planforms_equal_the_rectangle(fin):
    """A table with a constant chord and a trapezoid with C_root = C_tip run a different code
    path (planform quadrature, planform integrals, the centroid from the integrals) and equal
    the rectangle to 1e-12: loads, forward and anchored metrics."""
    fl = JF1.fluid
    for state in ((1.2, 2.5, 0.0, 0.0), (1.9, -2.0, 0.6, 1.5)):
        a = hydro.fin_loads(*state, FIN, fl, planform.quadrature(FIN, 8, 8))
        b = hydro.fin_loads(*state, fin, fl, planform.quadrature(fin, 8, 8))
        for x, y in ((a.force, b.force), (a.feather_moment, b.feather_moment),
                     (a.water_power, b.water_power), (a.servo_power, b.servo_power)):
            assert _rel(y, x) < 1e-12
    t = 0.05   # power stroke, on the stopper: the closed forms
    ta = terms(t, np.zeros(10), Model(JF1, (GAIT, GAIT)))
    tb = terms(t, np.zeros(10), Model(_fish(fin), (GAIT, GAIT)))
    assert _rel(tb.fins[0].transmitted, ta.fins[0].transmitted) < 1e-12
    assert _rel(tb.fins[0].loads.feather_moment, ta.fins[0].loads.feather_moment) < 1e-12
    for fn, kw in ((lf.forward, SHORT), (lf.anchored, dict(n_cycles=2))):
        ra, rb = fn(JF1, GAIT, **kw), fn(_fish(fin), GAIT, **kw)
        ma, mb = ra.metrics(), rb.metrics()
        for k in ma:
            assert mb[k] == pytest.approx(ma[k], rel=1e-12, abs=1e-15), k


def _trapezoid_moment(c0, c1, k):
    """int_0^S (c0 + (c1 - c0) s / S) (l1 + s)^k ds, by x = l1 + s (c = a + b x)."""
    b = (c1 - c0) / S
    a = c0 - b * L1
    X0, X1 = L1, L1 + S
    return (a * (X1 ** (k + 1) - X0 ** (k + 1)) / (k + 1)
            + b * (X1 ** (k + 2) - X0 ** (k + 2)) / (k + 2))


def test_trapezoid_power_stroke_force_and_work_equal_the_closed_forms():
    """Rigid power stroke of a trapezoid: F = 1/2 rho C_n gdot|gdot| int c (l1+s)^2 ds and
    the work of a power stroke 1/2 rho C_n int c (l1+s)^3 ds int |gdot|^3 dt (= 4/3 A^3 w^2
    for eq 32), to 1e-7 (the work is the reference path's running integral)."""
    fin = PLANFORMS["trapezoid"]
    fish = _fish(fin, "rigid")
    rho, Cn = fish.fluid.rho, fin.C_n_max
    Q2 = _trapezoid_moment(fin.C_root, fin.C_tip, 2)
    Q3 = _trapezoid_moment(fin.C_root, fin.C_tip, 3)
    model = Model(fish, (GAIT, GAIT), hold_body=True)
    for t in (0.02, 0.11):
        from labriform.kinematics import servo_angle
        g, gd, _ = servo_angle(t, GAIT)
        ft = terms(t, np.zeros(10), model).fins[0]
        k = 0.5 * rho * Cn * gd * abs(gd)
        np.testing.assert_allclose(ft.loads.force[:2], [k * Q2 * math.sin(g),
                                                        -k * Q2 * math.cos(g)], rtol=1e-12)
        # the blade-element quadrature on the stopper gives the same (exact for polynomials)
        q = hydro.fin_loads(g, gd, 0.0, 0.0, fin, fish.fluid, planform.quadrature(fin, 8, 8))
        np.testing.assert_allclose(q.force[:2], ft.loads.force[:2], rtol=1e-12)
    T0, Tp = GAIT.period, GAIT.T_p
    t0, t1 = T0 - 0.5 * Tp, T0 + 0.5 * Tp          # the second power stroke
    run = simulate(model, t1, sample_times=np.array([t0, t1]))
    W = run.acc[run.at(t1), A.index("water_work")] - run.acc[run.at(t0), A.index("water_work")]
    w = 2 * math.pi * GAIT.frequency
    W_closed = 2 * 0.5 * rho * Cn * Q3 * (4.0 / 3.0) * GAIT.amplitude ** 3 * w ** 2  # 2 fins
    assert W == pytest.approx(W_closed, rel=1e-7)


@pytest.mark.parametrize("name", ["rectangle", "trapezoid", "ellipse", "table"])
def test_quadrature_converges_for_every_planform(name):
    """The recovery-stroke loads of a feathered fin converge with the quadrature (n x n
    points) for every planform. Observed: algebraic, about n^-2.5 to n^-3 overall, irregular
    from doubling to doubling (C_n = C_n_max |sin alpha| has a kink along the line where
    v . n changes sign, which crosses the fin); measured at n = 32: 1e-6 to 3e-7."""
    fin = FIN if name == "rectangle" else PLANFORMS[name]
    fl = JF1.fluid
    state = (1.3, -2.0, 0.5, 1.5)
    ref = hydro.fin_loads(*state, fin, fl, planform.quadrature(fin, 256, 256))
    ns = np.array([2, 4, 8, 16, 32])
    errs = np.array([abs(hydro.fin_loads(*state, fin, fl, planform.quadrature(fin, n, n))
                         .water_power / ref.water_power - 1.0) for n in ns])
    slope = np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert slope < -2.0, (errs, slope)
    assert errs[-1] < 1e-5


@pytest.mark.parametrize("name", list(PLANFORMS))
def test_mirror_symmetry_for_every_planform(name):
    r = lf.forward(_fish(PLANFORMS[name]), GAIT, **SHORT)
    for v in ("Y", "psi", "V_y", "omega"):
        assert float(np.max(np.abs(r.series[v].values))) == 0.0, v
    np.testing.assert_array_equal(r.series["Lambda_left"].values,
                                  r.series["Lambda_right"].values)
    assert r.speed_m_s > 0


def _acc(run, name):
    return float(run.acc[-1, A.index(name)])


@pytest.mark.parametrize("name", list(PLANFORMS))
@pytest.mark.parametrize("opts", [lf.ModelOptions(), lf.ModelOptions(stopper="contact")],
                         ids=["reset", "contact"])
def test_both_energy_audits_close_for_every_planform(name, opts):
    """Body: fin work + impulse work = drag dissipation + kinetic energy; fin: servo work =
    water work + damper + joint energy (with the planform's effective I_p) + energy removed
    at resets and impacts (each >= 0)."""
    r = lf.forward(_fish(PLANFORMS[name]), GAIT, opts, **SHORT)
    run, model = r.run, r.model
    y = run.y[-1]
    imp = sum(j.body_work for j in run.jumps)
    body_in = _acc(run, "fin_body_work") + imp
    resid_b = body_in - _acc(run, "drag_dissipation") - kinetic_energy(y[3], y[4], y[5],
                                                                        model.fish.body)
    assert abs(resid_b) < 1e-7 * abs(body_in)
    m_p, I_p = model.fin_mass
    K_S = model.fish.joint.K_S
    Ej = sum(0.5 * I_p * y[i + 1] ** 2 + 0.5 * K_S * y[i] ** 2 for i in (6, 8))
    removed = [j.energy_removed for j in run.jumps]
    assert min(removed) >= 0.0 and sum(removed) > 0
    resid_f = (_acc(run, "servo_work") - _acc(run, "water_work") - _acc(run, "damper_work")
               - Ej - sum(removed))
    assert abs(resid_f) < 1e-7 * _acc(run, "servo_work")
    if name == "areal":   # the areal density sets the effective mass (DESIGN §7 item 1)
        assert (m_p, I_p) != (FIN.m_p, FIN.I_p)

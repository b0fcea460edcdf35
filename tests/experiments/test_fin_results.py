"""Results of the Lagrangian fin (DESIGN §7 items 2-4): the force terms recomputed from the
saved states, and the momentum bookkeeping of the fin's inertial load and its impulses."""
import numpy as np
import pytest

import labriform as lf
from labriform import fin as F
from labriform.engine.reference import ACCUMULATORS as A
from labriform.joint import FREE
from labriform.kinematics import servo_angle
from labriform.model import fin_q

GAIT = lf.Gait.from_deg(2.0, 25.0)


@pytest.mark.parametrize("opts", [lf.ModelOptions(fin_inertia="full"),
                                  lf.ModelOptions(fin_added_mass="strip", fin_segments=1)])
def test_inertial_load_is_minus_the_rate_of_the_fin_momentum(opts):
    """Over a recovery stroke (no jump) the fin's inertial load on the arm (solid and strip
    water) integrated in time is minus the change of the fin's and its water's linear
    momentum (labriform.fin.momenta): the body receives what the fin loses. At the resets the
    impulse is that momentum's jump (labriform.fin.stopper_jump), so the two add up to zero
    over a periodic cycle."""
    a = lf.anchored(lf.paper_fish("JF1"), GAIT, opts, n_cycles=2, samples_per_second=8000)
    run, md = a.run, a.model
    f = a.forces()
    t = f.time.values
    T0, Tp = GAIT.period, GAIT.T_p
    # inside the second recovery stroke (a sample at its start would be read as held)
    t0, t1 = T0 + 0.5 * Tp + 0.01, T0 + 0.5 * Tp + 0.1
    sel = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    assert not any(t0 < j.time < t1 for j in run.jumps)

    def P(i):
        q, qd = fin_q(run.y[i], md, 0, FREE)
        g, gd, _ = servo_angle(run.t[i], GAIT)
        return F.momenta(md.fin_geometry, g, gd, q, qd)["P"][:2]

    i0, i1 = np.flatnonzero(sel)[[0, -1]]
    dP = P(i1) - P(i0)
    for k in (0, 1):
        fk = f.inertial_x.values[sel, 0] if k == 0 else None
        if k == 1:   # the y component from the transmitted force minus the hydrodynamic one
            fk = (f.F_A1_y.values - f.F_hp_y.values)[sel, 0]
        I_cont = float(np.sum(0.5 * (fk[1:] + fk[:-1]) * np.diff(t[sel])))
        assert abs(dP[k]) > 1e-6
        assert I_cont == pytest.approx(-dP[k], rel=1e-5)
    assert any(j.side == 0 and j.kind == "reset" and abs(j.impulse[0]) > 0 for j in run.jumps)


def test_force_terms_of_a_flexible_fin_integrate_to_the_running_integrals():
    a = lf.anchored(lf.paper_fish("JF1"), GAIT, lf.ModelOptions(fin_segments=2), n_cycles=1,
                    samples_per_second=4000)
    f = a.forces()
    t = f.time.values
    for name, acc in (("water_power", "water_work"), ("damper_power", "damper_work"),
                      ("servo_power", "servo_work")):
        P = f[name].sum("fin").values
        W = float(np.sum(0.5 * (P[1:] + P[:-1]) * np.diff(t)))
        assert W == pytest.approx(float(a.run.acc[-1, A.index(acc)]), rel=3e-3), name

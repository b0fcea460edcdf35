"""The commanded servo schedules (labriform.servo, DESIGN §7 item 6): steady strokes equal the
gait's, the servo never jumps, the rules of the state machine, the reference path's dispatch."""

from __future__ import annotations

import math

import numpy as np
import pytest

from labriform import servo as sv
from labriform.kinematics import in_power_stroke, servo_angle, stroke_boundaries
from labriform.params import Gait

D = math.radians


def _state():
    s = np.zeros(sv.N_SV)
    sv.rest_state(s, 0.0)
    return s


def _command(s, gait=None):
    """A pending command (None: rest)."""
    s[sv.SV_PEND] = 1.0
    if gait is None:
        s[sv.SV_PREST] = 1.0
        return
    s[sv.SV_PREST] = 0.0
    s[sv.SV_PA], s[sv.SV_PTP], s[sv.SV_PTR] = gait.amplitude, gait.T_p, gait.T_R


def _schedule(s, t_end, limit=0.0, commands=()):
    """Run the state machine to ``t_end``, giving ``commands`` ``[(t, gait | None)]`` at their
    times (a resting fin starts then); the pieces and which of them are restarts."""
    pieces, restarts = [sv.Piece.of_state(s)], [False]
    cmds = sorted(commands, key=lambda c: c[0])
    k = 0
    while True:
        e = sv.piece_end(s)
        if k < len(cmds) and cmds[k][0] <= min(e, t_end):
            tc, g = cmds[k]
            k += 1
            _command(s, g)
            if sv.wake(s, tc):
                pieces.append(sv.Piece.of_state(s))
                restarts.append(True)
            continue
        if e > t_end:
            break
        r = sv.reversal(s, limit)
        pieces.append(sv.Piece.of_state(s))
        restarts.append(r)
    return pieces, restarts


@pytest.mark.parametrize("gait", [Gait(2.0, D(25), 1.0), Gait(0.7, D(40), 2.5),
                                  Gait(3.0, D(10), 0.4)])
def test_steady_schedule_is_the_gait(gait):
    """A fin commanded from rest at t = 0 follows the gait's servo trajectory (eq 32 / DESIGN
    §3 item 14) exactly: angle, rate, power stroke and stroke boundaries."""
    s = _state()
    pieces, _ = _schedule(s, 10.0, commands=[(0.0, gait)])
    sched = sv.ServoSchedule(pieces[1:])
    for t in np.random.default_rng(0).uniform(0.0, 10.0, 500):
        a, b = servo_angle(t, sched), servo_angle(t, gait)
        assert a == pytest.approx(b, rel=0, abs=1e-9)
        assert in_power_stroke(t, sched) == in_power_stroke(t, gait)
    bs, bg = stroke_boundaries(sched, 0.3, 9.0), stroke_boundaries(gait, 0.3, 9.0)
    assert [k for _, k in bs] == [k for _, k in bg]
    assert np.allclose([t for t, _ in bs], [t for t, _ in bg], rtol=0, atol=1e-12)
    assert sched.peak_rate == pytest.approx(gait.peak_rate, rel=1e-12)


def test_servo_never_jumps_and_rate_is_zero_at_reversals():
    """Random command sequences: at every piece boundary the angle is continuous (1e-12 rad),
    and the rate too (0 at every reversal), except at a restart (from rest at 90 deg, rising
    at the gait's mid-stroke rate, DESIGN §2); every command takes effect at a reversal."""
    rng = np.random.default_rng(7)
    for trial in range(20):
        cmds = []
        for t in np.sort(rng.uniform(0.0, 20.0, 12)):
            g = None if rng.random() < 0.25 else Gait(rng.uniform(0.3, 3.0), D(rng.uniform(5, 60)),
                                                       rng.uniform(0.3, 3.0))
            cmds.append((float(t), g))
        cmds.insert(0, (0.0, Gait(1.0, D(25), 1.0)))
        pieces, restarts = _schedule(_state(), 25.0, commands=cmds)
        for p, q, r in zip(pieces[:-1], pieces[1:], restarts[1:]):
            gp, gdp, _ = sv.piece_servo(q.t0 - p.t0, p.mid, p.amp, p.T, p.ph)
            gq, gdq, _ = sv.piece_servo(0.0, q.mid, q.amp, q.T, q.ph)
            assert gq == pytest.approx(gp, abs=1e-12)
            if p.kind != sv.IDLE:
                assert gdp == pytest.approx(0.0, abs=1e-9)       # a reversal (or rest start)
            if r:
                assert gq == pytest.approx(math.pi / 2, abs=1e-15) and gdq > 0
            else:
                assert gdq == pytest.approx(0.0, abs=1e-9)
            # every half-stroke ends at 90 deg or at an extreme of the gait it follows
            if q.kind != sv.IDLE and not r:
                assert abs(q.mid + q.amp - math.pi / 2) <= math.pi / 2


def test_rules_of_the_state_machine():
    """Amplitude change at the next reversal to the new extreme with the new half-period; a
    rest command finishes with one half-stroke to 90 deg; a resting fin starts at once."""
    g1, g2 = Gait(1.0, D(30), 1.0), Gait(2.0, D(10), 1.0)
    s = _state()
    _command(s, g1)
    assert sv.wake(s, 1.0)                              # starts at once, mid power stroke
    assert s[sv.SV_G1] == pytest.approx(math.pi / 2 + D(30))
    assert sv.piece_end(s) == pytest.approx(1.25)
    _command(s, g2)                                     # pending until the reversal
    assert not sv.reversal(s, 0.0)
    # from 120 deg down to 80 deg over the new T_R = 0.25 s
    assert (s[sv.SV_T0], s[sv.SV_DUR]) == pytest.approx((1.25, 0.25))
    assert s[sv.SV_G1] == pytest.approx(math.pi / 2 - D(10))
    assert s[sv.SV_KIND] == sv.RECOVERY
    _command(s, None)
    sv.reversal(s, 0.0)                                 # the sweep to rest: 80 -> 90 deg
    assert s[sv.SV_G1] == pytest.approx(math.pi / 2) and s[sv.SV_KIND] == sv.POWER
    assert s[sv.SV_DUR] == pytest.approx(g2.T_p)
    sv.reversal(s, 0.0)
    assert s[sv.SV_KIND] == sv.IDLE and math.isinf(sv.piece_end(s))


def test_half_stroke_lengthened_by_the_rate_limit():
    mid, amp, T = sv.half_stroke(D(50), D(100), 0.2, D(200))
    assert (mid, amp) == pytest.approx((D(75), D(25)))
    assert T == pytest.approx(math.pi * D(50) / (2 * D(200)), rel=1e-15)
    assert sv.half_stroke(D(50), D(100), 0.2, 0.0)[2] == 0.2           # no limit
    assert sv.half_stroke(D(80), D(100), 0.2, D(200))[2] == 0.2        # within it
    s = _state()
    _command(s, Gait(0.5, D(40), 1.0))
    sv.wake(s, 0.0)
    _command(s, Gait(2.5, D(10), 1.0))
    sv.reversal(s, D(200))
    sv.reversal(s, D(200))
    assert s[sv.SV_NLEN] == 1.0
    assert s[sv.SV_XTIME] == pytest.approx(math.pi * D(50) / (2 * D(200)) - 0.2)


def test_reference_path_runs_a_schedule_as_its_gait():
    """engine.reference.simulate with ServoSchedules in place of Gaits (kinematics dispatch):
    a steady schedule gives the gait's run (to the integrator's tolerance)."""
    from labriform.engine.reference import simulate
    from labriform.model import Model
    from labriform.params import Fish
    g = Gait(2.0, D(25), 1.0)
    pieces, _ = _schedule(_state(), 3.0, commands=[(0.0, g)])
    sched = sv.ServoSchedule(pieces[1:])
    a = simulate(Model(Fish(), (g, None)), 1.5, samples_per_second=20)
    b = simulate(Model(Fish(), (sched, None)), 1.5, samples_per_second=20)
    # solve_ivp at rtol 1e-8 (measured: 1e-7 of Y's range, 1e-8 of omega's, 1e-12 of Lambda's)
    scale = np.abs(a.y).max(axis=0) + 1e-12
    assert (np.abs(a.y - b.y).max(axis=0) <= 1e-6 * scale).all()
    assert [j.kind for j in a.jumps] == [j.kind for j in b.jumps]

"""The stepped simulation on the fast engine (issue 11, must show 2 and 4; DESIGN §7 item 6).

Cross-checks against the fast engine's experiments (a constant command from a reset is the
experiments' protocol), invariants (batch independence, continuity of the servo, the rate
limit), the engine's own consistency (one long advance against several short ones) and the
refusals of the command API. The comparison with the reference path is in
``test_stepping_reference.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from labriform import metrics as mt
from labriform.control import Simulation, replay
from labriform.engine.fast import evaluate_points
from labriform.params import Fish, Gait, ModelOptions, ParameterError

D = math.radians
OPTIONS = {"paper": ModelOptions(), "relative": ModelOptions(flow="relative"),
           "contact": ModelOptions(stopper="contact")}


def _window_run(sim, period):
    """Advance a fish commanded at a reset through the experiments' protocol (DESIGN §3 item
    15); its pose, path length at the window's ends."""
    t1, t2 = mt.measurement_window(period)
    sim.advance(t1)
    p1, a1 = sim.pose[0].copy(), sim.path_length[0]
    sim.advance(t2 - t1)
    return t2 - t1, p1, sim.pose[0].copy(), a1, sim.path_length[0]


@pytest.mark.parametrize("reading", ["paper", "relative", "contact"])
@pytest.mark.parametrize("freq", [1.0, 2.0])
def test_constant_command_reproduces_forward(reading, freq):
    """Both fins at one gait from a reset = the forward experiment (body at rest, fins moving at
    t = 0): V_mean within the fast engine's stated agreement (0.2 %, engine.fast docs)."""
    opt = OPTIONS[reading]
    sim = Simulation(n=1, options=opt)
    sim.command(freq, D(25), 1.0)
    dur, p1, p2, _, _ = _window_run(sim, 1.0 / freq)
    psi = 0.5 * (p1[2] + p2[2])      # both fins alike: no yaw, psi stays 0
    V = ((p2[0] - p1[0]) * math.cos(psi) + (p2[1] - p1[1]) * math.sin(psi)) / dur
    ref = evaluate_points({"freq": np.array([freq])}, 1, fish=Fish(), gait=Gait(),
                          options=opt, experiment="forward")["speed_m_s"][0]
    assert V == pytest.approx(ref, rel=2e-3)


@pytest.mark.parametrize("reading", ["paper", "relative"])
def test_constant_command_reproduces_turn(reading):
    """The left fin beating, the right resting = the turning experiment (section 4.2): radius
    and period within the fast engine's stated agreement (0.5 %)."""
    opt = OPTIONS[reading]
    sim = Simulation(n=1, options=opt)
    sim.command(2.0, D(25), 1.0, rest=[[False, True]])
    dur, p1, p2, a1, a2 = _window_run(sim, 0.5)
    dpsi = p2[2] - p1[2]
    ref = evaluate_points({"freq": np.array([2.0])}, 1, fish=Fish(), gait=Gait(), options=opt,
                          experiment="turn")
    assert float(mt.turning_radius(a2 - a1, dpsi)) == pytest.approx(
        ref["turning_radius_m"][0], rel=5e-3)
    assert float(mt.turning_period(dpsi, dur)) == pytest.approx(
        ref["turning_period_s"][0], rel=5e-3)


def _drive(sim, F, A, k0, k1, rows):
    """A fixed command schedule: (F, A) for k0 control periods, then mirrored with P/R 1.5 and
    the left fins of the fish of even ``rows`` (their global numbers) resting, for k1 more."""
    sim.command(F, A, 1.0)
    for _ in range(k0):
        sim.advance()
    rest = np.zeros(F.shape, dtype=bool)
    rest[:, 0] = np.asarray(rows) % 2 == 0
    sim.command(F[:, ::-1], A, 1.5, rest=rest)
    for _ in range(k1):
        sim.advance()


def test_fish_bitwise_independent_of_batch():
    """A fish's numbers are bitwise the same alone (serial kernel) and in batches of other
    sizes and neighbours (parallel kernel): C's vector environment relies on it."""
    rng = np.random.default_rng(3)
    n = 13
    F = rng.uniform(0.5, 3.0, (n, 2))
    A = np.radians(rng.uniform(10.0, 40.0, (n, 2)))
    big = Simulation(n=n)
    _drive(big, F, A, 3, 3, np.arange(n))
    other = Simulation(n=n - 2)         # other neighbours: a different batch
    _drive(other, F[2:], A[2:], 3, 3, np.arange(2, n))
    for i in (2, 7, 12):
        one = Simulation(n=1)
        _drive(one, F[i:i + 1], A[i:i + 1], 3, 3, [i])
        for name in ("pose", "velocity", "gamma", "gamma_dot", "feathering", "servo_work",
                     "path_length"):
            a = getattr(one, name)[0]
            assert np.array_equal(a, getattr(big, name)[i]), name
            assert np.array_equal(a, getattr(other, name)[i - 2]), name


def test_one_long_advance_equals_short_ones():
    """One advance of 2 s equals four of 0.5 s, and eight of 0.25 s, bitwise: the step grid is
    set by the fins' reversals only, the state is kept on it and observed at an advance's end
    from a copy carried over the rest of the step (engine.fast.stepping). Commands that only
    take effect at reversals do not cut it either; a resting fin's start does (by design)."""
    sims = [Simulation(n=1) for _ in range(3)]
    for s in sims:
        s.command([[1.3, 2.1]], [[D(30), D(20)]], [[1.0, 1.7]])
        s.advance(0.75)              # dyadic durations: the times add up exactly
        s.command([[2.6, 0.9]], [[D(15), D(35)]], 1.0)
    sims[0].advance(2.0)
    for _ in range(4):
        sims[1].advance(0.5)
    for _ in range(8):
        sims[2].advance(0.25)
    a = sims[0]
    for b in sims[1:]:
        assert a.t[0] == b.t[0] == 2.75
        for name in ("pose", "velocity", "gamma", "gamma_dot", "feathering", "servo_work",
                     "path_length"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_servo_angle_continuous_through_commands():
    """Sampled every 2 ms through amplitude and frequency changes, a rest and a restart, the
    servo angle never jumps: |delta gamma| <= max |gamma_dot| dt."""
    sim = Simulation(n=1)
    plan = {0: (2.0, D(25), 1.0, False), 150: (1.0, D(40), 2.0, False),
            400: (3.0, D(10), 1.0, False), 600: (2.0, D(25), 1.0, True),
            900: (1.5, D(30), 0.5, False)}
    dt = 0.002
    g = [sim.gamma[0].copy()]
    gd = [sim.gamma_dot[0].copy()]
    for k in range(1200):
        if k in plan:
            sim.command(*plan[k])
        sim.advance(dt)
        g.append(sim.gamma[0].copy())
        gd.append(sim.gamma_dot[0].copy())
    g, gd = np.array(g), np.array(gd)
    peak = max(math.pi * a / min(Gait(f, a, p).T_p, Gait(f, a, p).T_R)
               for f, a, p, _ in plan.values())
    assert np.abs(np.diff(g, axis=0)).max() <= peak * dt * (1 + 1e-9)
    assert np.abs(gd).max() <= peak * (1 + 1e-9)
    # it did rest (at 90 deg) and restart
    assert np.any(np.all(np.abs(g[700:900] - math.pi / 2) < 1e-15, axis=1))
    assert np.ptp(g[1000:]) > D(50)


def test_rate_limited_transition_is_lengthened_and_reported():
    """From 40 deg at 0.5 Hz to 10 deg at 2.5 Hz under a 200 deg/s servo (both feasible in
    steady state): the power stroke from 50 to 100 deg would peak at pi 50 / (2 * 0.2) = 393
    deg/s; it is lengthened to pi 50 / (2 * 200) s and reported, and the servo never exceeds
    the limit."""
    lim = D(200.0)
    sim = Simulation(n=1, options=ModelOptions(servo_rate_limit=lim))
    sim.command(0.5, D(40), 1.0)
    sim.advance(0.5)                    # rising to 130 deg until t = 0.5 s
    sim.command(2.5, D(10), 1.0)
    lengthened, extra, rates = np.zeros(2, dtype=int), np.zeros(2), []
    for _ in range(300):
        info = sim.advance(0.01)
        lengthened += info.lengthened[0]
        extra += info.extra_time[0]
        rates.append(np.abs(sim.gamma_dot[0]).max())
    # the recovery from 130 to 80 deg (T_R = 0.2 s at 2.5 Hz) and the power stroke from 80
    # to 100 deg fit; the first half-stroke, 50 deg in 0.2 s, does not
    T_eff = math.pi * D(50) / (2 * lim)
    assert lengthened.tolist() == [1, 1]
    assert extra == pytest.approx(np.full(2, T_eff - 0.2), rel=1e-12)
    assert max(rates) <= lim * (1 + 1e-12)


def test_reset_index_restarts_only_those_fish():
    """reset(index=...) (autoreset): the other fish go on untouched; the reset fish equals a
    fresh simulation's fish under the same commands, bitwise, at its pose."""
    sim = Simulation(n=3)
    sim.command(2.0, D(25), 1.0)
    sim.advance()
    keep = sim.pose[[0, 2]].copy()
    sim.reset(pose=[[0.1, -0.2, 1.0]], index=[1])
    assert np.array_equal(sim.pose[[0, 2]], keep)
    assert sim.t.tolist() == [0.5, 0.0, 0.5]
    assert np.array_equal(sim.pose[1], [0.1, -0.2, 1.0])
    assert not sim.beating[1].any() and sim.beating[0].all()
    sim.command(1.5, D(30), 1.0, index=[1])
    sim.advance()
    fresh = Simulation(n=1)
    fresh.reset(pose=[[0.1, -0.2, 1.0]])
    fresh.command(1.5, D(30), 1.0)
    fresh.advance()
    assert np.array_equal(fresh.pose[0], sim.pose[1])
    assert np.array_equal(fresh.servo_work[0], sim.servo_work[1])


def test_replay_matches_stepping_by_hand():
    """replay() is the Simulation driven at the timeline's times (the same numbers)."""
    tl = [(0.0, None, 2.0, D(25), 1.0, False), (0.75, 0, 1.0, D(30), 1.0, True)]
    tr = replay(None, None, tl, 1.5, sample_period=0.25)
    sim = Simulation(n=1)
    sim.command(2.0, D(25), 1.0)
    sim.advance(0.25), sim.advance(0.25), sim.advance(0.25)
    sim.command(1.0, D(30), 1.0, rest=True, fins=0)
    sim.advance(0.25), sim.advance(0.25), sim.advance(0.25)
    assert tr.times.tolist() == [0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5]
    assert np.array_equal(tr.pose[-1], sim.pose[0])
    assert sim.beating[0].tolist() == [False, True]


# ----------------------------------------------------------------------------------------------
# refusals (must show 4)

@pytest.mark.parametrize("kw, words", [
    ({"frequency": [[1.0, 25.0]], "amplitude": D(25)},
     ["frequency = 25.0 Hz", "fish 0, right fin", "[0.05, 20] Hz"]),
    ({"frequency": 1.0, "amplitude": [[D(100), D(25)]]},
     ["amplitude = ", "100 deg", "left fin", "[0.5, 85] deg"]),
    ({"frequency": 1.0, "amplitude": D(25), "pr": 20.0},
     ["pr = 20.0", "[0.1, 10]"]),
    ({"frequency": [[1.0, math.nan]], "amplitude": D(25)},
     ["frequency = nan", "right fin", "[0.05, 20] Hz"]),
    ({"frequency": 1.0, "amplitude": math.nan, "rest": True}, ["amplitude = nan"]),
    ({"frequency": np.ones((3, 2)), "amplitude": D(25)}, ["frequency", "(2, 2)"]),
])
def test_command_refusals_name_field_value_range(kw, words):
    sim = Simulation(n=2)
    with pytest.raises(ParameterError) as e:
        sim.command(**kw)
    for w in words:
        assert w in str(e.value)


def test_command_infeasible_in_steady_state_is_refused():
    sim = Simulation(n=1, options=ModelOptions(servo_rate_limit=D(200)))
    sim.command(1.0, D(25), 1.0)           # peak 157 deg/s: fine
    with pytest.raises(ParameterError, match=r"frequency = 2.0 Hz.*servo_rate_limit 200 deg/s"):
        sim.command(2.0, D(25), 1.0)        # peak 314 deg/s
    sim.command(2.0, D(25), 1.0, rest=True)  # a fin told to rest never reaches it


def test_command_index_names_the_fish():
    sim = Simulation(n=5)
    with pytest.raises(ParameterError, match=r"fish 3, left fin"):
        sim.command([[0.01, 1.0]], D(25), index=[3])


def test_current_shifts_ground_trajectory_by_U_t():
    """Under flow="relative" (the same body_lift in both runs) a uniform current moves a fish
    started at rest in the water by exactly U t over ground and changes nothing relative to
    the water (DESIGN §7 item 5, Galilean invariance); the fast kernel's arithmetic relative to
    the water is the same in both runs, so to rounding: 1e-12 m."""
    from labriform.params import Fluid
    if not hasattr(Fluid(), "current_x"):
        pytest.skip("no ambient current in this tree")
    U = (0.01, -0.004)
    opt = ModelOptions(flow="relative", body_lift="crossflow")
    still = Simulation(n=1, options=opt)
    moving = Simulation(Fish(fluid=Fluid(current_x=U[0], current_y=U[1])), 1, opt)
    for s in (still, moving):
        s.reset(pose=[[0.0, 0.0, 0.4]], at_rest="water")
        s.command([[2.0, 1.0]], D(25), 1.0)
    for k in range(8):
        if k == 4:
            for s in (still, moving):
                s.command([[1.0, 2.5]], [[D(30), D(15)]], 1.0)
        still.advance()
        moving.advance()
        t = moving.t[0]
        assert np.allclose(moving.pose[0, :2] - still.pose[0, :2], np.multiply(U, t),
                           rtol=0, atol=1e-12)
        assert moving.pose[0, 2] == pytest.approx(still.pose[0, 2], abs=1e-13)
        assert np.allclose(moving.feathering, still.feathering, rtol=0, atol=1e-13)

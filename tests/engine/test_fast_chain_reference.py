"""The fast engine's segmented fin against the reference path (issue 10, must-show 5).

Two independent derivations of the chain (DESIGN §7 item 4): the reference path's
:mod:`labriform.fin` (point masses on the blade-element rule, Jacobians, scipy's ``solve_ivp``
with events) and the fast engine's :mod:`labriform.engine.fast.chain` (rigid segments by
Kane's form in the fin frame, ETDRK4 in modal coordinates, the fin's orbit then the body).
Measured (2 Hz, anchored experiment, reset stopper): max feathering within 3e-9 relative for
N = 1, 2, 4 and 2e-8 for N = 8, mean thrust within 4e-7 (N = 1, 2, 4) and 7e-6 (N = 8);
turning, N = 2, reset, 2 Hz: radius 3e-7, period 4e-6, max feathering 5e-8.
Tolerance 1e-4 relative (a metric near zero -- the contact stopper's mean thrust at 2 Hz, the
speed of a design of no net thrust -- is compared with the scale of the same metric under the
reset stopper). The default suite runs one case (~10 s); the rest is marked slow (the
reference integrates 30 s of a stiff chain: minutes per forward or turning design).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from labriform import experiments as ex
from labriform.engine.fast import flexfin as ff
from labriform.params import Fish, Gait, ModelOptions, RigidJoint

#: the metrics compared, with the scale a near-zero value is measured against
_SCALE = {"max_feathering_deg": 30.0, "mean_thrust_n": 5e-3, "speed_m_s": 2e-2,
          "efficiency": 2e-2, "turning_radius_m": 0.1, "turning_period_s": 10.0}
TOL = 1e-4


def _compare(exp: str, N: int, stopper: str, freq: float, fish: Fish | None = None,
             flow: str = "anchored", options: dict | None = None, **proto):
    fish = fish or Fish()
    opt = ModelOptions(fin_segments=N, stopper=stopper, flow=flow, **(options or {}))
    gait = Gait(frequency=freq)
    ref = ex.run(exp, fish, gait, opt, keep_series=False, **proto).metrics()
    got = ff.evaluate_points({"freq": np.array([freq])}, 1, fish=fish, gait=Gait(),
                             options=opt, experiment=exp, **proto)
    assert got["status"][0] == 0
    checked = 0
    for k, scale in _SCALE.items():
        if k in ref and k in got:
            a, b = float(got[k][0]), float(ref[k])
            assert abs(a - b) <= TOL * max(abs(b), scale), (k, a, b)
            checked += 1
    assert checked >= 2


def test_one_segment_anchored_agrees_with_the_reference():
    _compare("anchored", 1, "reset", 2.0)


def _limited(lam_max: float = 0.25) -> Fish:
    base = Fish()
    return replace(base, joint=replace(base.joint, max_feathering=lam_max))


@pytest.mark.parametrize("stopper", ["reset", "contact"])
def test_the_upper_stop_agrees_with_the_reference(stopper):
    # max_feathering 0.25 rad (14.3 deg, the free fin's maximum 34-45 deg at 2 Hz): impacts on
    # the upper stop and rests at it (measured: max feathering exact, mean thrust 5e-6 (reset)
    # and 7e-7 (contact); ~3 s each on the reference with N = 1; with N >= 2 the reference
    # takes more than 5 minutes per design at the stop)
    _compare("anchored", 1, stopper, 2.0, _limited())


def test_the_relative_flow_agrees_with_the_reference_on_a_short_run():
    # flow = "relative", forward: the fins see the body's surge, chain and body marched
    # together (chainmarch.relative_march); the speed falls from 2.3 to 0.99 cm/s against the
    # anchored flow here (measured: speed 1.4e-6, efficiencies <= 4.4e-6, max feathering
    # 1.4e-7; the reference ~5 s)
    _compare("forward", 1, "reset", 2.0, flow="relative", settle=3.0, n_cycles=2)


@pytest.mark.slow
@pytest.mark.parametrize("N,stopper,freq", [(2, "contact", 1.5), (4, "reset", 2.0)])
def test_the_relative_flow_agrees_with_the_reference(N, stopper, freq):
    # (measured, short runs: N = 2 contact 1.5 Hz <= 9.2e-7, the reference 31 s; N = 4 reset
    # 2 Hz: speed 3.6e-5, efficiency 1.1e-4 of its 0.16 %, within 1e-4 of the scale 2 %,
    # the reference 41 s)
    _compare("forward", N, stopper, freq, flow="relative", settle=3.0, n_cycles=2)


def test_a_current_and_the_upper_stop_agree_with_the_reference_on_a_short_run():
    # a current across the heading (the body marched over every cycle's table) and the
    # upper stop, forward, on a short protocol (the start at rest over ground still alive;
    # measured: speed 2.8e-5, efficiency 8.3e-5, radius 2.8e-5, period 3.3e-5)
    base = _limited(0.3)
    fish = replace(base, fluid=replace(base.fluid, current_x=0.002, current_y=-0.004))
    _compare("forward", 1, "reset", 2.0, fish, settle=3.0, n_cycles=2)
    _compare("turn", 1, "reset", 2.0, fish, settle=3.0, n_cycles=2)


STRIP = {"fin_added_mass": "strip"}


def _table() -> Fish:
    base = Fish()
    return replace(base, fin=replace(base.fin, planform="table",
                                     chord_table=((0.0, 0.018), (0.02, 0.024), (0.035, 0.01))))


@pytest.mark.slow
def test_a_kinked_chord_table_agrees_with_the_reference():
    # the table's kink at s = 20 mm inside a segment: the blade elements on each piece, as the
    # reference's (before, one Gauss rule across the kink: mean thrust 3e-3 off with N = 2 and
    # the contact stopper at 1.5 Hz, 1e-6 after; the default suite holds the rule's exactness,
    # test_fast_chain.py)
    _compare("anchored", 1, "reset", 2.0, _table())


@pytest.mark.slow
def test_an_ellipse_with_the_strip_water_agrees_with_the_reference():
    # the ellipse's chord (a square-root zero at the tip) is not polynomial: the plate's mass
    # and the strips are taken at the blade elements' span nodes, the reference's own rule
    # (with exact integrals instead: mean thrust 9.6e-4 off at N = 4; 5.4e-5 now; the
    # reference ~50 s)
    base = Fish()
    fish = replace(base, fin=replace(base.fin, planform="ellipse", C_root=0.025))
    _compare("anchored", 4, "reset", 2.0, fish, options=STRIP)


@pytest.mark.slow
@pytest.mark.parametrize("am", ["none", "strip"])
def test_a_kinked_chord_table_agrees_with_the_reference_at_the_contact_stopper(am):
    # (measured: mean thrust 1.0e-6 (none) and 3.6e-7 (strip), max feathering 6e-7, 3e-8;
    # the reference ~60 s each)
    _compare("anchored", 2, "contact", 1.5, _table(), options={"fin_added_mass": am})


def test_the_strip_water_agrees_with_the_reference():
    # fin_added_mass = "strip" on the chain: Kirchhoff's loads per strip (engine/fast/chain.py)
    # against the reference's Lagrange terms of T_strip (labriform.fin), N = 1, 2 Hz (measured:
    # max feathering 9e-9, mean thrust 7e-7; the reference ~5 s)
    _compare("anchored", 1, "reset", 2.0, options=STRIP)


@pytest.mark.slow
def test_the_full_body_moment_of_a_segmented_fin_agrees_with_the_reference():
    # body_moment = "full" in a turn: the segments' angular momentum about the servo base,
    # their spin included, and the strip water's r_mid x P with the moment its folding misses
    # (measured, short run: radius 3.7e-5 (none) and 2.1e-5 (strip), period 7e-6 and 6e-6;
    # before the spin was counted the radius was 2.2 % off; the reference ~5 and ~10 s; the
    # default suite holds the momentum channels to labriform.fin.momenta instead,
    # test_fast_chain.py)
    for am in ("none", "strip"):
        _compare("turn", 1, "reset", 2.0, options={"body_moment": "full",
                                                   "fin_added_mass": am},
                 settle=3.0, n_cycles=2)


@pytest.mark.slow
@pytest.mark.parametrize("exp,N,stopper,freq,flow,opts", [
    ("anchored", 2, "reset", 2.0, "anchored", STRIP),
    ("anchored", 2, "contact", 2.0, "anchored", STRIP),
    ("forward", 1, "reset", 2.0, "anchored", STRIP),
    ("forward", 1, "reset", 2.0, "relative", STRIP),
    ("turn", 2, "reset", 2.0, "anchored", {"fin_added_mass": "strip", "body_moment": "full"}),
    ("forward", 4, "reset", 2.0, "anchored", STRIP),
])
def test_the_strip_water_agrees_with_the_reference_everywhere(exp, N, stopper, freq, flow,
                                                              opts):
    # (measured, short runs: N = 2 anchored 1.5e-7; N = 1 forward: speed 1.0e-5, efficiency
    # 2.8e-5; relative flow: speed 8.8e-6, efficiency 2.4e-5)
    proto = {} if exp == "anchored" else {"settle": 3.0, "n_cycles": 2}
    _compare(exp, N, stopper, freq, flow=flow, options=opts, **proto)


@pytest.mark.slow
@pytest.mark.parametrize("N,stopper", [(2, "reset"), (4, "reset"), (8, "reset"),
                                       (4, "contact")])
def test_anchored_agrees_with_the_reference(N, stopper):
    # (the contact stopper with N = 1 at 2 Hz is an ill-conditioned impact oscillator: the
    # reference's own cycle maxima move by 0.13 deg between rtol 1e-8 and 1e-10; at 1e-10 its
    # last cycle's is the fast engine's to 2e-9)
    _compare("anchored", N, stopper, 2.0)


@pytest.mark.slow
@pytest.mark.parametrize("N", [1, 4])
def test_rigid_joint_agrees_with_the_reference(N):
    _compare("anchored", N, "reset", 2.0, Fish(joint=RigidJoint()))
    _compare("forward", N, "reset", 1.5, Fish(joint=RigidJoint()))


@pytest.mark.slow
@pytest.mark.parametrize("exp,N,stopper,freq", [("forward", 1, "reset", 2.0),
                                                ("forward", 4, "reset", 2.0),
                                                ("forward", 8, "reset", 1.0),
                                                ("forward", 2, "contact", 1.5),
                                                ("turn", 2, "reset", 2.0),
                                                ("turn", 4, "contact", 1.0)])
def test_forward_and_turn_agree_with_the_reference(exp, N, stopper, freq):
    _compare(exp, N, stopper, freq)


def _in_current(fish: Fish | None = None) -> Fish:
    base = fish or Fish()
    return replace(base, fluid=replace(base.fluid, current_x=0.002, current_y=-0.004))


def test_the_relative_turn_agrees_with_the_reference_on_a_short_run():
    # flow = "relative" in a turn: both fins' chains and the planar body marched together
    # (chainpair.pair_march): the body's sway and yaw in every blade element's velocity, the
    # resting fin pushed on and off its stopper by them (measured, N = 1, 2 Hz: radius 4.0e-5,
    # period 1.6e-5, max feathering 1.1e-6; the reference ~5 s)
    _compare("turn", 1, "reset", 2.0, flow="relative", settle=3.0, n_cycles=2)


def test_the_relative_flow_in_a_current_agrees_with_the_reference_on_a_short_run():
    # a current across the heading: the fins' flows differ, both chains marched (measured,
    # N = 1, 2 Hz: forward speed 8.3e-7, efficiency 2.8e-7; the anchored experiment's held
    # body in the current, mean thrust 3.2e-7; the reference ~4 and ~2 s)
    _compare("forward", 1, "reset", 2.0, _in_current(), flow="relative", settle=3.0,
             n_cycles=2)
    _compare("anchored", 1, "reset", 2.0, _in_current(), flow="relative")


@pytest.mark.slow
@pytest.mark.parametrize("exp,N,stopper,freq,current,opts", [
    ("turn", 2, "contact", 1.5, False, {}),
    ("turn", 4, "reset", 2.0, False, {}),
    ("turn", 2, "reset", 2.0, True, {}),
    ("turn", 1, "reset", 2.0, False, {"fin_added_mass": "strip", "body_moment": "full"}),
    ("forward", 2, "contact", 1.5, True, {}),
])
def test_both_chains_agree_with_the_reference(exp, N, stopper, freq, current, opts):
    # (measured, short runs: see the closing notes of issue 10 for each case)
    fish = _in_current() if current else None
    _compare(exp, N, stopper, freq, fish, flow="relative", options=opts, settle=3.0,
             n_cycles=2)

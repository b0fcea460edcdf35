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

import numpy as np
import pytest

from labriform import experiments as ex
from labriform.engine.fast import flexfin as ff
from labriform.params import Fish, Gait, ModelOptions, RigidJoint

#: the metrics compared, with the scale a near-zero value is measured against
_SCALE = {"max_feathering_deg": 30.0, "mean_thrust_n": 5e-3, "speed_m_s": 2e-2,
          "efficiency": 2e-2, "turning_radius_m": 0.1, "turning_period_s": 10.0}
TOL = 1e-4


def _compare(exp: str, N: int, stopper: str, freq: float, fish: Fish | None = None):
    fish = fish or Fish()
    opt = ModelOptions(fin_segments=N, stopper=stopper)
    gait = Gait(frequency=freq)
    ref = ex.run(exp, fish, gait, opt, keep_series=False).metrics()
    got = ff.evaluate_points({"freq": np.array([freq])}, 1, fish=fish, gait=Gait(),
                             options=opt, experiment=exp)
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

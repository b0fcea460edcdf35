"""Order of accuracy of the fast engine's integrator (DESIGN §4, §6; STYLE: "RK order from a
slope").

The fast path advances the feathering joint by ETDRK4 (Cox & Matthews 2002) and the body by
classical RK4 on the same stages (:mod:`labriform.engine.fast.step`). On a smooth problem its
error against a fine-step solution must fall like ``h^4``: the fitted log-log slope of error
against step count is checked to lie near -4.

The smooth problem: a fin feathering freely through one recovery stroke (no stopper contact:
:func:`~labriform.engine.fast.step.step` alone, which handles no events), with the ``signed``
angle-of-attack reading, whose blade-element loads are smooth in the state (the ``paper`` and
``3d`` readings take ``|v.n|``, which has a kink at every quadrature node where ``v.n``
changes sign and would cap the order at 2). Measured slopes (2026-12): 3.85 to 4.05 for the
joint JF1, 3.99 and 4.7 for the body's position and momentum when coupled.

A stiff joint (JF4 as printed, ``K_D / I_p ~ 1900 1/s``, so ``h |lambda|`` from 20 down to
5 over the step counts used) shows ETDRK4's stiff order reduction (Hochbruck & Ostermann
2005: the Cox-Matthews scheme is of stiff order 2 in the worst case): measured slopes 1.7 to
2.9 over 12 to 192 steps (1.4 for Lambda when 6 steps are included, ``h |lambda| ~ 40``). The
test asserts convergence at no less than order 1.5 there -- the step is set by the
stroke, not the damper, and the scheme stays stable and convergent.
"""
from __future__ import annotations

import numpy as np
import pytest

from labriform.engine import fast
from labriform.engine.fast import etd, loads, step
from labriform.engine.fast import layout as L
from labriform.params import Gait, ModelOptions, paper_fish

STEPS = (6, 12, 24, 48, 96)
FINE = 3072


def _recovery_stroke(joint: str, n: int, coupled: bool) -> np.ndarray:
    """State after one recovery stroke in ``n`` fixed steps, fin free from Lambda = 0.3 rad.

    Returns ``[Lambda, Lambda_dot, fin work, thrust impulse, P_x, X]`` (the body entries only
    move when ``coupled``; the body starts at 0.05 m/s).
    """
    P, opts = fast.design_table({}, 1, fish=paper_fish(joint), gait=Gait.from_deg(1.0, 25.0),
                                options=ModelOptions(aoa="signed"), experiment="forward")
    prm = P[0]
    xs, ws = np.polynomial.legendre.leggauss(8)
    Q = loads.quad_nodes(prm, xs, ws, xs, ws)
    h = prm[L.P_TR] / n
    coef = np.zeros(etd.N_COEF)
    etd.etd_coefficients(-prm[L.P_KS] / prm[L.P_IP], -prm[L.P_KD] / prm[L.P_IP], h, coef,
                         np.zeros(etd.EXPM_SCRATCH))
    ctx = np.array([1.0, 2.0, 0.0])            # one fin, mirrored pair, anchored flow
    strokes = np.full(2, L.RECOVERY, dtype=np.int64)
    modes = np.zeros(2, dtype=np.int64)        # FREE
    fy = np.array([[0.3, 0.0], [0.0, 0.0]])
    Y = np.zeros(L.N_BODY)
    if coupled:
        Y[L.B_PX] = prm[L.P_MX] * 0.05
    fy_new, Y_new = np.zeros((2, 2)), np.zeros(L.N_BODY)
    Fst, Nst = np.zeros((4, L.N_CH)), np.zeros((4, 2))
    tmp, Gst = np.zeros(L.N_TMP), np.zeros((4, L.N_BODY))
    for j in range(n):
        step.step(ctx, opts, prm, Q, strokes, j * h, h, coef, fy, modes, Y, coupled, fy_new,
                  Y_new, Fst, Nst, tmp, Gst)
        fy[:] = fy_new
        Y[:] = Y_new
    return np.array([fy[0, 0], fy[0, 1], Y[L.B_WORK], Y[L.B_THRUST], Y[L.B_PX], Y[L.B_X]])


def _slopes(joint: str, coupled: bool, columns, steps=STEPS) -> np.ndarray:
    ref = _recovery_stroke(joint, FINE, coupled)
    err = np.array([np.abs(_recovery_stroke(joint, n, coupled) - ref) for n in steps])
    err = err[:, columns]
    assert np.all(err > 0)                         # still above round-off at the finest count
    assert np.all(np.diff(err, axis=0) < 0)        # error falls with every halving of h
    return np.array([np.polyfit(np.log(steps), np.log(e), 1)[0] for e in err.T])


@pytest.mark.parametrize("coupled, columns", [(False, [0, 1, 2, 3]), (True, [0, 1, 2, 3, 4, 5])])
def test_fourth_order_on_a_smooth_problem(coupled, columns):
    s = _slopes("JF1", coupled, columns)
    assert np.all((s < -3.6) & (s > -5.0)), s


def test_stiff_joint_converges_with_etdrk4_s_stiff_order():
    s = _slopes("JF4", False, [0, 1, 2, 3], steps=(12, 24, 48, 96, 192))
    assert np.all((s < -1.5) & (s > -5.0)), s

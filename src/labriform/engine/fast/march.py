"""The general path: fins and body marched together through the whole protocol.

Used where the periodic shortcut (:mod:`.periodic`) is not exact: the ``relative`` flow (fin
loads depend on the body's motion) where its section map (:mod:`.coupled`) does not apply or is
not believed, and the ``contact`` stopper (no reset) off its fin orbit, or on request.
The protocol is the reference path's: rest at t = 0, window ``[ceil(30 s / T0) T0, + N T0]``.
"""

from __future__ import annotations

import math

import numpy as np

from ...joint import AT_LIMIT, AT_STOP, FREE
from .jit import kernel
from .layout import (B_ARC, B_PSI, B_PSIINT, B_THRUST, B_WORK, B_X, B_Y, EXP_ANCHORED, EXP_TURN,
                     FLOW_RELATIVE, IDLE, N_BODY, N_TAB, O_EXPERIMENT, O_FLOW, O_NCYCLES,
                     O_STOPPER, P_FLEX, P_K, P_LMAX, P_T0, P_UX, P_UY, PATH_MARCH, POWER, R_ARC, R_DPSI, R_DUR,
                     R_LMAX, R_PATH, R_SPEED, R_THRUST, R_WORK, STOPPER_RESET)
from .step import advance, new_state, reset_fin, segment, start_momenta

__all__ = ["body_window", "march"]


@kernel
def march(prm, opts, Q, coef_p, coef_r, out):
    """Integrate fins and body together from rest over the experiment's whole protocol.

    Used where the periodic shortcut is not exact: the ``relative`` flow (fin loads depend on
    the body's motion) and the ``contact`` stopper (no reset, the fin's cycle is not
    restarted), an ambient current (it breaks the straight line's symmetry), or on request
    (``O_METHOD``).

    With a current under the relative flow the fins see the water's motion, and a held body
    (the anchored experiment) sees the current alone (:func:`.loads.stage`); a current across
    the heading makes the two fins' flows differ, so both are computed (no mirror pair).
    """
    exp = opts[O_EXPERIMENT]
    current = prm[P_UX] != 0.0 or prm[P_UY] != 0.0
    relative = opts[O_FLOW] == FLOW_RELATIVE and (exp != EXP_ANCHORED or current)
    T0 = prm[P_T0]
    N = opts[O_NCYCLES]
    K = int(prm[P_K])
    flex = prm[P_FLEX] != 0.0
    reset = opts[O_STOPPER] == STOPPER_RESET
    if exp == EXP_TURN:
        nf = 2 if relative else 1     # anchored: the resting fin feels nothing, stays held
        mult = 1.0
    elif relative and current:
        nf = 2                        # the fins see different flows: both computed
        mult = 1.0
    else:
        nf = 1                        # mirror symmetry: one fin, counted twice
        mult = 2.0
    ctx = np.array([float(nf), mult, 1.0 if relative else 0.0])
    coupled = exp != EXP_ANCHORED
    w, fy, modes, Y, strokes, forced = new_state()
    track = np.array([0.0, 0.0])
    notab = np.zeros((0, N_TAB))
    ntab = np.zeros(1, dtype=np.int64)
    # window: forward/turn [K T0, (K+N) T0]; anchored: the last of N cycles from recovery starts
    if exp == EXP_ANCHORED:
        kw0, sw0 = N - 1, 1
        kw1, sw1 = N, 1
    else:
        kw0, sw0 = K, 0
        kw1, sw1 = K + N, 0
    Yw0 = np.zeros(N_BODY)
    strokes[0] = POWER
    strokes[1] = POWER if exp != EXP_TURN else IDLE
    start_momenta(ctx, opts, prm, Q, strokes, Y, w)
    k = 0
    seg = 0
    while True:
        if k == kw0 and seg == sw0:
            for q in range(N_BODY):
                Yw0[q] = Y[q]
            track[1] = 1.0
            track[0] = 0.0
            for i in range(nf):
                v = fy[i, 0] if modes[i] == FREE else (prm[P_LMAX] if modes[i] == AT_LIMIT else 0.0)
                track[0] = max(track[0], v)
        if k == kw1 and seg == sw1:
            break
        stroke, tau0, dur, nst, _ = segment(prm, seg)
        for i in range(nf):
            if exp == EXP_TURN and i == 1:
                strokes[i] = IDLE
                forced[i] = not flex
            else:
                strokes[i] = stroke
                forced[i] = (reset and stroke == POWER) or not flex
            if seg == 2 and reset and strokes[i] == POWER and modes[i] != AT_STOP:
                reset_fin(fy, modes, i)
        H = dur / nst
        cf = coef_p if stroke == POWER else coef_r
        for j in range(nst):
            # a constant flag each (the step is compiled for coupled True and False, .jit)
            if coupled:
                advance(ctx, opts, prm, Q, strokes, forced, tau0 + j * H, H, cf, fy, modes,
                         Y, True, track, w, notab, ntab)
            else:
                advance(ctx, opts, prm, Q, strokes, forced, tau0 + j * H, H, cf, fy, modes,
                         Y, False, track, w, notab, ntab)
        seg += 1
        if seg == 3:
            seg = 0
            k += 1
    dur = (N * T0) if exp != EXP_ANCHORED else T0
    out[R_LMAX] = track[0]
    out[R_WORK] = (Y[B_WORK] - Yw0[B_WORK]) / N if exp != EXP_ANCHORED else Y[B_WORK] - Yw0[B_WORK]
    out[R_THRUST] = (Y[B_THRUST] - Yw0[B_THRUST]) / dur
    body_window(Y, Yw0, dur, out)
    out[R_PATH] = PATH_MARCH


@kernel(_nrt=False)
def body_window(Y, Yw0, dur, out):
    """The body's window metrics from its states at the window's start ``Yw0`` and end ``Y``
    over ``dur`` [s]: heading change, path length, and the speed along the window's mean
    heading (the reference protocol's, :mod:`labriform.metrics`)."""
    out[R_DPSI] = Y[B_PSI] - Yw0[B_PSI]
    out[R_ARC] = Y[B_ARC] - Yw0[B_ARC]
    out[R_DUR] = dur
    psi_mean = (Y[B_PSIINT] - Yw0[B_PSIINT]) / dur
    dX = Y[B_X] - Yw0[B_X]
    dY = Y[B_Y] - Yw0[B_Y]
    out[R_SPEED] = (dX * math.cos(psi_mean) + dY * math.sin(psi_mean)) / dur

"""The contact stopper in the anchored flow: the fin's own periodic orbit, then the body.

Under the anchored-body assumption the fin subsystem never depends on the body, whatever the
stopper (DESIGN §4). With ``stopper="contact"`` (DESIGN §3 item 6) nothing restarts the fin at
the power stroke, so its loads are periodic only once the fin is on a periodic orbit. The fin is
an impact oscillator: it may have subharmonic or coexisting orbits. So the orbit is not solved
for in isolation; the fin (with the body) is marched from rest, exactly as the reference
protocol does, one fin-beat cycle at a time, and the fin's state at each cycle start
``(Lambda, Lambda_dot, contact mode)`` is compared with the previous one -- a fixed-point
iteration of the fin's cycle map that starts from rest, so the orbit it finds is by
construction the one a march from rest reaches. It is accepted when the state repeats

* exactly (the fin held on its stopper at the cycle start both times: the cycle map then maps
  every nearby state to that one, a superstable orbit), or
* to :data:`ORBIT_TOL` while still contracting (the difference at most half the previous one),

within :data:`ORBIT_MAXCYC` cycles and before the metric window; the period is then the
fin-beat period T0 (a period-2 or longer orbit never repeats after one cycle). The cycle just
marched is then the forcing table of every later cycle, and the body is driven over it as in
the reset reading (:func:`.periodic.forward_body`, :func:`.periodic.turn_body`: Newton on the
body's cycle map where the transient has provably died, the protocol replayed where not, or
extrapolated once the linearised map predicts the window start: the extrapolated transient),
starting from the body state the march has reached. Otherwise :func:`contact_orbit` returns
False and the caller marches the whole protocol (:func:`.march.march`).

A converged, contracting orbit is well conditioned: roundoff-level changes (a kernel
reassociated differently by another compile) move the metrics by roundoff times the
conditioning of the body's cycle map, not by the 1e-4 a 30-s march with events can accumulate.
"""

from __future__ import annotations

import math

import numpy as np

from ...joint import FREE
from .jit import kernel
from .layout import (B_PX, B_THRUST, B_WORK, EXP_TURN, METHOD_AUTO, N_TAB, O_EXPERIMENT,
                     O_METHOD, P_FLEX, P_K, P_MX,
                     P_NP, P_NR, P_T0, POWER, R_FINCYC, R_LMAX, R_THRUST, R_WORK)
from .periodic import forward_body, surge_table
from .turning import turn_body
from .step import MAX_EVENTS_PER_STEP, advance, new_state, segment, start_momenta

__all__ = ["ORBIT_TOL", "ORBIT_MAXCYC", "contact_orbit"]

#: a free fin's state at a cycle start repeats when it moved by at most this much (Lambda [rad],
#: and Lambda_dot times T0 / 2 pi) since the previous cycle start
ORBIT_TOL = 1e-12
#: at most this many cycles are marched looking for the orbit (and never past the window start)
ORBIT_MAXCYC = 12


@kernel
def contact_orbit(prm, opts, Q, coef_p, coef_r, out, maxcyc):
    """Forward or turning run, contact stopper, anchored flow (module notes); False if the fin
    was not on a period-T0 orbit within ``min(maxcyc, K)`` cycles (nothing is written then)."""
    turn = opts[O_EXPERIMENT] == EXP_TURN
    mult = 1.0 if turn else 2.0       # turning: the left fin only; forward: the mirrored pair
    ctx = np.array([1.0, mult, 0.0])
    T0 = prm[P_T0]
    K = int(prm[P_K])
    flex = prm[P_FLEX] != 0.0
    w, fy, modes, Y, strokes, forced = new_state()
    track = np.array([0.0, 1.0])
    cap = int(prm[P_NP]) + int(prm[P_NR]) + 16 * MAX_EVENTS_PER_STEP
    tab = np.zeros((cap, N_TAB))
    ntab = np.zeros(1, dtype=np.int64)
    strokes[0] = POWER
    start_momenta(ctx, opts, prm, Q, strokes, Y, w)   # as the march starts
    ncyc = min(maxcyc, K)
    prev = math.inf
    found = -1
    work0 = 0.0
    thrust0 = 0.0
    for c in range(ncyc):
        l0 = fy[0, 0]
        d0 = fy[0, 1]
        m0 = modes[0]
        work0 = Y[B_WORK]
        thrust0 = Y[B_THRUST]
        track[0] = l0 if m0 == FREE else 0.0
        ntab[0] = 0
        for seg in range(3):
            stroke, tau0, dur, nst, _ = segment(prm, seg)
            strokes[0] = stroke
            forced[0] = not flex
            H = dur / nst
            cf = coef_p if stroke == POWER else coef_r
            for j in range(nst):
                advance(ctx, opts, prm, Q, strokes, forced, tau0 + j * H, H, cf, fy, modes,
                        Y, True, track, w, tab, ntab)
        if ntab[0] > cap:
            return False
        if modes[0] != m0:
            prev = math.inf
            continue
        if m0 != FREE:
            found = c                 # held at both cycle starts: the same state exactly
            break
        dev = max(abs(fy[0, 0] - l0), abs(fy[0, 1] - d0) * T0 / (2.0 * math.pi))
        if dev == 0.0 or (dev <= ORBIT_TOL and dev <= 0.5 * prev):
            found = c
            break
        prev = dev
    if found < 0:
        return False
    ns = ntab[0]
    K_left = K - (found + 1)
    out[R_FINCYC] = found + 1
    out[R_LMAX] = track[0]
    out[R_WORK] = Y[B_WORK] - work0
    out[R_THRUST] = (Y[B_THRUST] - thrust0) / T0
    extrap = opts[O_METHOD] == METHOD_AUTO    # the extrapolated transient (.periodic)
    if turn:
        turn_body(tab, ns, prm, opts, Y, K_left, out, extrap)
    else:
        st = surge_table(tab, ns, prm)
        forward_body(st, prm, opts, Y[B_PX] / prm[P_MX], K_left, out, extrap)
    return True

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
  or
* at the power stroke's end instead: the fin held on the same stop there in two successive
  cycles (at rest on it: the same state, at the same phase). The second cycle then repeats the
  first from there on, exactly, so it is not marched past its segment 0: the orbit's cycle is
  its segment 0 and the first one's segments 1-2 (a fin that lands back on its stopper only
  after the cycle start, early in the power stroke, is found after 1.25 cycles instead of 2),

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
    # the previous cycle's segments 1-2 (recovery, first half of the power stroke): its table
    # rows [n0p, nsp) of tabp, their work, thrust and largest Lambda, and whether the fin was
    # held on a stop at their start (the end of segment 0, the power stroke's end)
    tabp = np.zeros((cap, N_TAB))
    n0p = 0
    nsp = 0
    wp = 0.0
    tp = 0.0
    lp = 0.0
    modep = FREE          # (FREE: not held there)
    via_power_end = False
    Yc = Y.copy()
    lm_a = 0.0
    for c in range(ncyc):
        l0 = fy[0, 0]
        d0 = fy[0, 1]
        m0 = modes[0]
        work0 = Y[B_WORK]
        thrust0 = Y[B_THRUST]
        for q in range(Y.shape[0]):
            Yc[q] = Y[q]
        track[0] = l0 if m0 == FREE else 0.0
        ntab[0] = 0
        n0 = 0
        w0 = 0.0
        t0 = 0.0
        mode0 = FREE
        for seg in range(3):
            stroke, tau0, dur, nst, _ = segment(prm, seg)
            if seg == 1:
                # the end of segment 0: held on a stop, the fin's state is that stop's, at rest
                n0 = ntab[0]
                w0 = Y[B_WORK]
                t0 = Y[B_THRUST]
                lm_a = track[0]
                mode0 = modes[0]
                if mode0 != FREE and mode0 == modep and n0 <= cap:
                    # held there in this cycle and the last: from there on this cycle repeats
                    # the last one exactly (same state, same phase; the fin never sees the
                    # body), so the orbit's cycle is this segment 0 and the last segments 1-2
                    via_power_end = True
                    break
                track[0] = fy[0, 0] if modes[0] == FREE else 0.0
            strokes[0] = stroke
            forced[0] = not flex
            H = dur / nst
            cf = coef_p if stroke == POWER else coef_r
            for j in range(nst):
                advance(ctx, opts, prm, Q, strokes, forced, tau0 + j * H, H, cf, fy, modes,
                        Y, True, track, w, tab, ntab)
        if via_power_end:
            found = c
            break
        if ntab[0] > cap:
            return False
        if modes[0] == m0 and m0 != FREE:
            found = c                 # held at both cycle starts: the same state exactly
            break
        if modes[0] == m0:
            dev = max(abs(fy[0, 0] - l0), abs(fy[0, 1] - d0) * T0 / (2.0 * math.pi))
            if dev == 0.0 or (dev <= ORBIT_TOL and dev <= 0.5 * prev):
                found = c
                break
            prev = dev
        else:
            prev = math.inf
        # keep this cycle's segments 1-2 for the next cycle's test at the power stroke's end
        for r in range(n0, ntab[0]):
            for q in range(N_TAB):
                tabp[r, q] = tab[r, q]
        n0p = n0
        nsp = ntab[0]
        wp = Y[B_WORK] - w0
        tp = Y[B_THRUST] - t0
        lp = track[0]
        modep = mode0
    if found < 0:
        return False
    if via_power_end:
        # the orbit's cycle: this cycle's segment 0 rows, then the last cycle's segments 1-2;
        # the body continues from this cycle's start, K - found settling cycles left
        ns = n0 + (nsp - n0p)
        if ns > cap:
            return False
        for r in range(n0p, nsp):
            for q in range(N_TAB):
                tab[n0 + r - n0p, q] = tabp[r, q]
        K_left = K - found
        out[R_FINCYC] = found
        out[R_LMAX] = max(lm_a, lp)
        out[R_WORK] = (w0 - work0) + wp
        out[R_THRUST] = ((t0 - thrust0) + tp) / T0
        for q in range(Y.shape[0]):
            Y[q] = Yc[q]
    else:
        ns = ntab[0]
        K_left = K - (found + 1)
        out[R_FINCYC] = found + 1
        out[R_LMAX] = max(lm_a, track[0])
        out[R_WORK] = Y[B_WORK] - work0
        out[R_THRUST] = (Y[B_THRUST] - thrust0) / T0
    extrap = opts[O_METHOD] == METHOD_AUTO    # the extrapolated transient (.periodic)
    if turn:
        turn_body(tab, ns, prm, opts, Y, K_left, out, extrap)
    else:
        st = surge_table(tab, ns, prm)
        forward_body(st, prm, opts, Y[B_PX] / prm[P_MX], K_left, out, extrap)
    return True

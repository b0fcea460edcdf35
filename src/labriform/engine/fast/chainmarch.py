"""One segmented fin's chain marched through a fin-beat cycle (DESIGN §7 item 4, issue 10).

The regular steps of each stroke with every event inside them (an impact on the stopper or
the upper stop, a lift-off), the reset stopper's reset, the per-design modal systems, and the
window's tracking (the largest feathering and tip deflection, the fin work and thrust
impulse); and the relative flow's forward run in still water, one chain (the mirrored pair)
marched with the body's surge through the whole protocol (:func:`relative_march`). The
equations are :mod:`.chain`'s, one ETDRK4 step :mod:`.chainstep`'s; the drivers are
:mod:`.flexfin` (one chain, or the mirrored pair) and :mod:`.chainpair` (both fins' chains
with the body where their flows differ).
"""

from __future__ import annotations

import math

import numpy as np

from ...joint import AT_LIMIT, AT_STOP, FREE, HOLD_TOL
from . import layout as K
from .chain import B_D, B_K, G_DS, G_N, G_SEG, SB, chain_forces, chain_momenta, mass_matrix
from .chainstep import (
    body_surge,
    chain_step,
    modal_coefficients,
    modal_system,
    new_chain,
    solve_active,
    stop_impulse,
    stop_reaction,
)
from .events import hermite_cross, hermite_max, hermite_state
from .jit import held, kernel, stroke_servo
from .layout import (
    B_PX,
    F_PW,
    F_TH,
    N_BODY,
    N_CH,
    N_TAB,
    N_TAB_CH,
    O_NCYCLES,
    O_STOPPER,
    P_AMP,
    P_FLEX,
    P_K,
    P_KD,
    P_KS,
    P_L1,
    P_LMAX,
    P_NP,
    P_NR,
    P_T0,
    P_TP,
    P_TR,
    PATH_MARCH,
    POWER,
    R_LMAX,
    R_THRUST,
    R_WORK,
    STOPPER_RESET,
)
from .march import body_window
from .step import segment

__all__ = ["IMPACT", "LIFT", "MAX_EVENTS", "N_OUT", "N_TRACK", "R_TIP", "T_TIP", "T_TIP_OK",
           "accumulate", "chain_advance", "chain_segment", "chain_setup", "chain_state",
           "falsi_point", "falsi_update", "held_moment", "liftoff_fraction", "relative_march",
           "reset_chain", "tip_of", "track_step", "window_start"]

#: events per regular step before the step is finished without them (chattering guard)
MAX_EVENTS = 40
#: kinds of event inside a step
IMPACT, LIFT = 1, 2
#: output ``max_tip_deflection`` [m], appended to the rigid engine's raw row
R_TIP = K.N_OUT
N_OUT = K.N_OUT + 1

#: ``track`` of :func:`chain_advance`: ``[max Lambda, max |tip|, on]`` and, from
#: :data:`T_TIP`, the tip and its rate at the last step's end (:func:`tip_of`: the next step's
#: start, not computed twice), valid where ``track[T_TIP_OK]`` is nonzero
N_TRACK = 6
T_TIP = 3
T_TIP_OK = 5


@kernel(_nrt=False)
def tip_of(G, q, qd):
    """Tip deflection along n [m] and its rate [m/s]: ``sum ds sin Theta_k``, its derivative."""
    N = int(G[G_N])
    ds = G[G_DS]
    Th = 0.0
    Thd = 0.0
    d = 0.0
    dd = 0.0
    for s in range(N):
        Th += q[s + 1]
        Thd += qd[s + 1]
        d += ds * math.sin(Th)
        dd += ds * math.cos(Th) * Thd
    return d, dd


@kernel(_nrt=False)
def window_start(G, q, qd, mode, acc, track):
    """Start tracking a metric window at the present state: the largest Lambda and tip
    deflection from here (``track``), and ``(work, thrust impulse)`` so far, returned."""
    track[2] = 1.0
    track[0] = q[0]             # (a held fin's q[0] is its stop's angle: 0 or max_feathering)
    d, _ = tip_of(G, q, qd)
    track[1] = abs(d)
    return acc[0], acc[1]


@kernel(_nrt=False)
def track_step(G, track, mode, q, qd, q1, qd1, h):
    """The window's largest Lambda and ``|tip|`` (``track``, while ``track[2]`` is on) over a
    step from ``(q, qd)`` to ``(q1, qd1)`` of length ``h``: the Hermite cubic's maxima (the
    free fin's Lambda; a fin held on the upper stop is at ``q[0]``)."""
    if track[2] == 0.0:
        return
    if mode == FREE:
        track[0] = max(track[0], hermite_max(q[0], qd[0], q1[0], qd1[0], h))
    elif mode == AT_LIMIT:
        track[0] = max(track[0], q[0])
    d0, dd0 = tip_of(G, q, qd)
    d1, dd1 = tip_of(G, q1, qd1)
    tm = max(hermite_max(d0, dd0, d1, dd1, h), hermite_max(-d0, -dd0, -d1, -dd1, h))
    track[1] = max(track[1], tm)


@kernel(_nrt=False)
def accumulate(acc, Fst, h):
    """The step's fin work (positive water power) and thrust impulse into ``acc[0:2]``
    (Simpson's weights over the four stages, as the body's RK4)."""
    h6 = h / 6.0
    acc[0] += h6 * (Fst[0, F_PW] + 2.0 * Fst[1, F_PW] + 2.0 * Fst[2, F_PW] + Fst[3, F_PW])
    acc[1] += h6 * (Fst[0, F_TH] + 2.0 * Fst[1, F_TH] + 2.0 * Fst[2, F_TH] + Fst[3, F_TH])


@kernel(_nrt=False)
def held_moment(G, prm, opts, stroke, t, q, qd, ws, mult, bd, row):
    """Net moment on Lambda of the chain held on a stop (``q[0]`` its angle, ``qd[0] = 0``)
    [N m], positive towards larger Lambda: the fin stays while :func:`labriform.joint.held`
    says so (``<= HOLD_TOL`` on the stopper, ``>= -HOLD_TOL`` on the upper stop). Where a body
    is marched with the chain (``bd`` has rows, :func:`chain_advance`) the fins see its surge,
    from the body state ``bd[row]`` (:func:`.chainstep.body_surge`)."""
    Mm, f, qdd, Lw, wk, eg, sums, ch, _X, _Nst, _qa, _qb, _rhs, _dx = ws
    coupled = bd.shape[0] > 0
    pxb = bd[row, K.B_PX] if coupled else 0.0
    N = int(G[G_N])
    g, gd, gdd = stroke_servo(stroke, t, prm[P_AMP], prm[P_TP], prm[P_TR])
    mass_matrix(G, prm[P_L1], q, Mm, wk, eg)
    cg = math.cos(g)
    sg = math.sin(g)
    ub = body_surge(G, prm, cg, sg, gd, q, qd, wk, mult, coupled, pxb)
    chain_forces(G, prm, opts[K.O_AOA], -1.0 if stroke == POWER else 1.0, cg, sg, gd, gdd, q,
                 qd, f, ch, wk, sums, True, ub, 0.0, 0.0)
    solve_active(Mm, f, 1, N, qdd, Lw)
    return stop_reaction(Mm, f, qdd, N + 1)


@kernel(_nrt=False)
def falsi_point(a, b, ga, gb):
    """Regula falsi's next point in the bracket ``[a, b]`` (its midpoint where round-off puts
    the chord's root outside)."""
    c = (a * gb - b * ga) / (gb - ga)
    return c if a < c < b else 0.5 * (a + b)


@kernel(_nrt=False)
def falsi_update(a, b, ga, gb, side, c, gc):
    """The Illinois update of the bracket ``[a, b]`` (``g(a) <= 0 < g(b)``) with ``g(c) = gc``:
    the end kept twice in a row has its value halved (superlinear, never stalls)."""
    if gc > 0.0:
        if side == -1:
            ga *= 0.5
        return a, c, ga, gc, -1
    if side == 1:
        gb *= 0.5
    return c, b, gc, gb, 1


@kernel
def liftoff_fraction(G, prm, opts, stroke, tau, h, mode, m0, m1, q, qd, q1, qd1, ws, mult, bd):
    """Fraction of the step ``[tau, tau + h]`` at which the held chain's net moment at its stop
    crosses the hold threshold (``HOLD_TOL`` on the stopper, ``-HOLD_TOL`` on the upper stop),
    from ``m0`` (held) at the start to ``m1`` (not held) at the end: regula falsi (Illinois)
    on the moment of the state on the step's cubic Hermite interpolant (the body's, where one
    is marched, interpolated linearly into ``bd[6]``), to 1e-12 of the step. (The chord
    between the step's ends, first order in the step, put a contact stopper's metrics 1.4e-6
    off the located lift-off.)"""
    N = int(G[G_N])
    sg = 1.0 if mode == AT_STOP else -1.0
    thr = HOLD_TOL if mode == AT_STOP else -HOLD_TOL
    ga = sg * (m0 - thr)
    gb = sg * (m1 - thr)
    if ga > 0.0:
        return 0.0
    coupled = bd.shape[0] > 0
    qi = np.zeros(N + 1)
    qdi = np.zeros(N + 1)
    a = 0.0
    b = 1.0
    side = 0
    for _ in range(60):
        c = falsi_point(a, b, ga, gb)
        for j in range(N + 1):
            qi[j], qdi[j] = hermite_state(q[j], qd[j], q1[j], qd1[j], h, c)
        if coupled:
            for k in range(K.N_BODY):
                bd[6, k] = (1.0 - c) * bd[0, k] + c * bd[1, k]
        gc = sg * (held_moment(G, prm, opts, stroke, tau + c * h, qi, qdi, ws, mult, bd, 6)
                   - thr)
        a, b, ga, gb, side = falsi_update(a, b, ga, gb, side, c, gc)
        if b - a < 1e-12:
            break
    return b


@kernel
def chain_advance(G, prm, opts, stroke, forced, tau0, H, sysd, coefH, coefF, q, qd, mode, acc,
                  track, tab, ntab, mult, ws, q1, qd1, Fst, bd):
    """Advance one regular step ``[tau0, tau0 + H]`` of a stroke with every event inside
    (impact on the stopper, lift-off), as :func:`.step.advance` does for the rigid fin.

    ``mode[0]``: FREE, AT_STOP or AT_LIMIT (on the upper stop, ``q[0] = max_feathering``,
    ``prm[P_LMAX]``, inf without one); ``forced``: held whatever the moment (reset stopper in the
    power stroke, or a rigid joint). ``acc``: ``[fin work (positive water power), thrust
    impulse, energy removed at the stop]``; ``track`` (:data:`N_TRACK`): ``[max Lambda, max |tip|,
    on, the last step's end tip and its rate, whether those hold]``. Sub-steps
    are appended to ``tab`` (rows ``[h, F(stage 0..3, channels 0..5)]``) when it has rows.
    ``bd``: the body marched with the chain (:func:`.chainstep.chain_step`; no rows: not coupled),
    its state ``bd[0]`` advanced with the chain's.
    """
    coupled = bd.shape[0] > 0
    PhiH, PsiH, muH, cdH, PhiF, PsiF, muF, cdF = sysd
    Mm = ws[0]
    rhs = ws[12]
    dx = ws[13]
    Lw = ws[3]
    N = int(G[G_N])
    flex = prm[P_FLEX] != 0.0
    done = 0.0
    it = 0
    while True:
        it += 1
        h = H - done
        if h <= 1e-14 * H:
            break
        tau = tau0 + done
        last = it > MAX_EVENTS
        if (flex and mode[0] != FREE and not forced
                and not held(mode[0], held_moment(G, prm, opts, stroke, tau, q, qd, ws, mult,
                                                  bd, 0))):
            mode[0] = FREE
        free = mode[0] == FREE
        if free:
            Phi, Psi, mu, cd, n = PhiF, PsiF, muF, cdF, N + 1
        else:
            Phi, Psi, mu, cd, n = PhiH, PsiH, muH, cdH, N
        if done == 0.0:
            cf = coefF if free else coefH
        else:
            cf = modal_coefficients(mu, cd, h, n)
        chain_step(G, prm, opts, stroke, tau, h, free, Phi, Psi, mu, cd, cf, q, qd, q1, qd1,
                   Fst, mult, ws, bd)
        kind = 0
        th = 2.0
        stop = AT_STOP           # the stop of an impact
        if flex and not last:
            if free:
                if q1[0] < 0.0:
                    th = hermite_cross(q[0], qd[0], q1[0], qd1[0], h, 0.0, 1.0)
                    kind = IMPACT
                elif q1[0] > prm[P_LMAX]:
                    th = hermite_cross(q[0], qd[0], q1[0], qd1[0], h, prm[P_LMAX], -1.0)
                    kind = IMPACT
                    stop = AT_LIMIT
            elif not forced:
                m1 = held_moment(G, prm, opts, stroke, tau + h, q1, qd1, ws, mult, bd, 1)
                if not held(mode[0], m1):
                    m0 = held_moment(G, prm, opts, stroke, tau, q, qd, ws, mult, bd, 0)
                    th = liftoff_fraction(G, prm, opts, stroke, tau, h, mode[0], m0, m1, q, qd,
                                          q1, qd1, ws, mult, bd)
                    kind = LIFT
        if kind != 0 and th * h < 1e-13 * H:
            th = 0.0
        if kind != 0 and th > 0.0:
            h = th * h
            cf = modal_coefficients(mu, cd, h, n)
            chain_step(G, prm, opts, stroke, tau, h, free, Phi, Psi, mu, cd, cf, q, qd, q1,
                       qd1, Fst, mult, ws, bd)
            if free and q1[0] < 0.0:
                q1[0] = 0.0          # the located crossing, to round-off
            elif free and q1[0] > prm[P_LMAX]:
                q1[0] = prm[P_LMAX]
        if kind == 0 or th > 0.0:
            # (track_step and accumulate written out: as calls the map was 8 % slower)
            if track[2] != 0.0:
                if free:
                    track[0] = max(track[0], hermite_max(q[0], qd[0], q1[0], qd1[0], h))
                elif mode[0] == AT_LIMIT:
                    track[0] = max(track[0], q[0])
                # the step's start is the last step's end (the same numbers: q = q1) unless
                # an impulse or a reset came between (they clear track[T_TIP_OK])
                if track[T_TIP_OK] != 0.0:
                    d0 = track[T_TIP]
                    dd0 = track[T_TIP + 1]
                else:
                    d0, dd0 = tip_of(G, q, qd)
                d1, dd1 = tip_of(G, q1, qd1)
                tm = max(hermite_max(d0, dd0, d1, dd1, h), hermite_max(-d0, -dd0, -d1, -dd1, h))
                track[1] = max(track[1], tm)
                track[T_TIP_OK] = 1.0
                track[T_TIP] = d1
                track[T_TIP + 1] = dd1
            else:
                track[T_TIP_OK] = 0.0
            h6 = h / 6.0
            acc[0] += h6 * (Fst[0, F_PW] + 2.0 * Fst[1, F_PW] + 2.0 * Fst[2, F_PW] + Fst[3, F_PW])
            acc[1] += h6 * (Fst[0, F_TH] + 2.0 * Fst[1, F_TH] + 2.0 * Fst[2, F_TH] + Fst[3, F_TH])
            if tab.shape[0] > 0:
                r = ntab[0]
                if r < tab.shape[0]:
                    tab[r, 0] = h
                    for s_ in range(4):
                        for c_ in range(N_TAB_CH):
                            tab[r, 1 + N_TAB_CH * s_ + c_] = Fst[s_, c_]
                ntab[0] = r + 1
            for j in range(N + 1):
                q[j] = q1[j]
                qd[j] = qd1[j]
            if coupled:
                for k in range(K.N_BODY):
                    bd[0, k] = bd[1, k]
            done += h
        if kind == IMPACT:
            # perfectly inelastic along Lambda; the bending momenta conserved (.chain notes:
            # Lambda does not change at the impact, so neither does the servo's coupling)
            q[0] = 0.0 if stop == AT_STOP else prm[P_LMAX]
            mass_matrix(G, prm[P_L1], q, Mm, ws[4], ws[5])
            acc[2] += stop_impulse(Mm, qd, N + 1, rhs, dx, Lw)
            track[T_TIP_OK] = 0.0
            if ((forced and stop == AT_STOP)
                    or held(stop, held_moment(G, prm, opts, stroke, tau0 + done, q, qd, ws, mult,
                                              bd, 0))):
                mode[0] = stop
            else:
                mode[0] = FREE
        elif kind == LIFT:
            mode[0] = FREE
        if kind == 0:
            break


@kernel
def reset_chain(G, prm, q, qd, mode, acc, ws):
    """The reset stopper at a power stroke's start (DESIGN §3 item 6, §7 item 4): Lambda := 0,
    Lambda_dot := 0, the bending momenta conserved."""
    N = int(G[G_N])
    if mode[0] == AT_STOP and q[0] == 0.0 and qd[0] == 0.0:
        return
    q[0] = 0.0
    mass_matrix(G, prm[P_L1], q, ws[0], ws[4], ws[5])
    acc[2] += stop_impulse(ws[0], qd, N + 1, ws[12], ws[13], ws[3])
    mode[0] = AT_STOP


@kernel
def chain_segment(G, prm, opts, seg, sysd, coefs, q, qd, mode, acc, track, tab, ntab, mult,
                  ws, q1, qd1, Fst, bd):
    """Segment ``seg`` (:func:`.step.segment`) of a cycle, the reset at a power stroke's start
    included. ``coefs = (held power, held recovery, free power, free recovery)``."""
    flex = prm[P_FLEX] != 0.0
    reset = opts[O_STOPPER] == STOPPER_RESET
    stroke, tau0, dur, nst, _ = segment(prm, seg)
    forced = (reset and stroke == POWER) or not flex
    if seg == 2 and reset and flex:
        reset_chain(G, prm, q, qd, mode, acc, ws)
        track[T_TIP_OK] = 0.0
    H = dur / nst
    cH = coefs[0] if stroke == POWER else coefs[1]
    cF = coefs[2] if stroke == POWER else coefs[3]
    for j in range(nst):
        chain_advance(G, prm, opts, stroke, forced, tau0 + j * H, H, sysd, cH, cF, q, qd,
                      mode, acc, track, tab, ntab, mult, ws, q1, qd1, Fst, bd)


@kernel
def chain_setup(G, prm):
    """Per design: the modal systems (held, free) and their coefficients for the regular
    power and recovery steps."""
    N = int(G[G_N])
    ws = new_chain(N)
    q0 = np.zeros(N + 1)
    mass_matrix(G, prm[P_L1], q0, ws[0], ws[4], ws[5])
    M0 = ws[0].copy()
    Kd = np.zeros(N + 1)
    Dd = np.zeros(N + 1)
    Kd[0] = prm[P_KS]
    Dd[0] = prm[P_KD]
    for s in range(N):
        Kd[s + 1] = G[G_SEG + SB * s + B_K]
        Dd[s + 1] = G[G_SEG + SB * s + B_D]
    PhiH, PsiH, muH, cdH = modal_system(M0, Kd, Dd, 1, N)
    if prm[P_FLEX] != 0.0:
        PhiF, PsiF, muF, cdF = modal_system(M0, Kd, Dd, 0, N + 1)
    else:
        PhiF, PsiF, muF, cdF = PhiH, PsiH, muH, cdH
    hp = 0.5 * prm[P_TP] / (int(prm[P_NP]) // 2)
    hr = prm[P_TR] / int(prm[P_NR])
    coefs = (modal_coefficients(muH, cdH, hp, N), modal_coefficients(muH, cdH, hr, N),
             modal_coefficients(muF, cdF, hp, N + 1), modal_coefficients(muF, cdF, hr, N + 1))
    return ws, (PhiH, PsiH, muH, cdH, PhiF, PsiF, muF, cdF), coefs


@kernel
def chain_state(N):
    """A run's chain at rest on its stopper and its accumulators: ``(q, qd, q1, qd1, Fst,
    mode, acc, track)`` (:func:`chain_advance`'s arguments)."""
    return (np.zeros(N + 1), np.zeros(N + 1), np.zeros(N + 1), np.zeros(N + 1),
            np.zeros((4, N_CH)), np.full(1, AT_STOP, dtype=np.int64), np.zeros(3),
            np.zeros(N_TRACK))


@kernel
def relative_march(G, prm, opts, ws, sysd, coefs, q, qd, q1, qd1, Fst, mode, acc, track, out):
    """The forward run under ``flow = "relative"`` in still water (the mirrored pair): chain
    and body (momentum form, eqs 23-31) marched together from rest
    (:func:`.chainstep.chain_step`'s ``bd``) over the protocol's ``K + N`` cycles, the metrics
    over the last ``N`` as the rigid engine's march (:func:`.march.march`,
    :func:`.march.body_window`)."""
    T0 = prm[P_T0]
    Nw = opts[O_NCYCLES]
    Kc = int(prm[P_K])
    notab = np.zeros((0, N_TAB))
    ntab = np.zeros(1, dtype=np.int64)
    bd = np.zeros((7, N_BODY))
    # at rest (V = 0) with the fins moving at mid power stroke: P = the fins' momenta
    # (.step.start_momenta), at t = 0, i.e. tau = T_p / 2 of the power stroke
    Mm, wk, eg = ws[0], ws[4], ws[5]
    mass_matrix(G, prm[P_L1], q, Mm, wk, eg)
    g, gd, _gdd = stroke_servo(POWER, 0.5 * prm[P_TP], prm[P_AMP], prm[P_TP], prm[P_TR])
    bd[0, B_PX] = 2.0 * chain_momenta(G, prm, math.cos(g), math.sin(g), gd, q, qd, wk)[0]
    Yw0 = np.zeros(N_BODY)
    a0 = 0.0
    a1 = 0.0
    for c in range(Kc + Nw):
        if c == Kc:
            Yw0[:] = bd[0]
            a0, a1 = window_start(G, q, qd, mode, acc, track)
        for seg in range(3):
            chain_segment(G, prm, opts, seg, sysd, coefs, q, qd, mode, acc, track, notab, ntab,
                          2.0, ws, q1, qd1, Fst, bd)
    out[R_LMAX] = track[0]
    out[R_TIP] = track[1]
    out[R_WORK] = (acc[0] - a0) / Nw
    out[R_THRUST] = (acc[1] - a1) / (Nw * T0)
    body_window(bd[0], Yw0, Nw * T0, out)
    out[K.R_PATH] = PATH_MARCH

"""The relative flow's forward run as a one-dimensional cycle map of the body's surge momentum.

Under ``flow="relative"`` the fins see the body's motion, so no forcing table is periodic and
the reference protocol (rest at t = 0, window ``[K T0, (K + N) T0]``, ``K = ceil(30 s / T0)``)
was marched whole, fins and body together (:mod:`.march`): ~60 coupled cycles per design.

*The section.* With the reset stopper every fin is put back on its stopper at rest at each
power stroke's start (DESIGN §3 item 6), the middle of segment 2 of :func:`.step.segment`'s
cycle. In a forward run from rest in still water the two fins mirror each other, so the
sway momentum, the yaw momentum and the heading stay exactly zero, and the whole state at
that instant is the surge momentum ``P_x`` (the positions and the accumulators do not feed
back). The march is therefore the iteration ``u_(k+1) = g(u_k)`` of one smooth scalar map
from section to section, ``u = P_x`` [kg m/s], and every quantity of the metric window --
distance, fin work, thrust impulse, arc, the largest feathering -- is a sum (or a maximum) of
functions of the ``u_k`` it passes through, split at the cycle boundary ``k T0`` that falls
inside each section-to-section cycle (parts ``a``: segment 2; ``b``: segments 0 and 1 of the
next cycle).

*The window.* With ``s_k`` the section in cycle ``k`` (``u_0`` after segments 0 and 1 of cycle
0 from rest) the window ``[K T0, (K + N) T0]`` is part ``b`` of the cycle from ``s_(K-1)``, then
parts ``a`` and ``b`` of those from ``s_K .. s_(K+N-2)``, then part ``a`` from ``s_(K+N-1)``:
``X = b(u_(K-1)) + sum_(j=K)^(K+N-1) a(u_j) + sum_(j=K)^(K+N-2) b(u_j)`` for each sum, and the
largest feathering the largest of the ``b`` parts' (the fin is held through part ``a``).
Iterating the exact map this way is the march to round-off
(``tests/engine/test_fast_section.py``).

*The shortcut.* The map is evaluated exactly (one coupled cycle each, the march's own steps,
:func:`section_cycle`) at ``u_0``, at ``u_1 = g(u_0)`` and along the secant on ``g(u) - u``
from them to the fixed point ``u*`` (to :data:`SECANT_TOL` of ``|u_1 - u_0|``; a slope at or
beyond :data:`SECANT_LAMMAX` gives up). The polynomials through ``u_0, u_1, u*`` interpolate
``g`` and the window's functions; each function is taken as its exact value at ``u*`` plus the
change of its interpolant, so a settled orbit gives exactly the fixed point's cycle, and the
protocol's ``K + N`` iterations run on them from ``u_0`` (the first two steps are exact: they
are nodes). Where the transient is still visible in the window, nodes are added between those
there (up to :data:`MAX_NODES`) until one more node changes no window sum by more than
:data:`INTERP_TOL` of it; a design whose interpolants do not agree, whose iterates leave the
nodes' interval, or whose section is not of the mirrored form, is marched (:mod:`.march`).
Every map marches a sample of the designs it shortcut
(:func:`labriform.engine.fast.table.check_sections`). Measured on the 2,000-design benchmark
map: 5-9 exact cycles per design, within 7e-8 (speed) and 2e-7 (thrust) of the march.
"""

from __future__ import annotations

import math

import numpy as np

from ...joint import AT_STOP
from .jit import kernel
from .layout import (B_ARC, B_H, B_PSI, B_PX, B_PY, B_THRUST, B_WORK, B_X, N_BODY, N_TAB,
                     O_NCYCLES, P_FLEX, P_K, P_T0, PATH_SECTION, POWER, R_ARC, R_DPSI, R_DUR,
                     R_LAMC, R_LMAX, R_NEWTON, R_PATH, R_SPEED, R_THRUST, R_WORK)
from .step import advance, new_state, segment, start_momenta

__all__ = ["section_cycle", "probe_map", "S_XA", "S_WA", "S_TA", "S_AA", "S_XB", "S_WB",
           "S_TB", "S_AB", "S_LB", "N_SEC", "relative_forward"]

#: one section-to-section cycle's results (:func:`section_cycle`): distance, fin work, thrust
#: impulse and arc over part a (segment 2) and part b (segments 0, 1), the largest Lambda
#: over part b (the fin is held on its stopper through part a)
S_XA, S_WA, S_TA, S_AA, S_XB, S_WB, S_TB, S_AB, S_LB = range(9)
N_SEC = 9
#: the secant on g(u) - u stops when |g(u) - u| is below this fraction of |u_1 - u_0|
SECANT_TOL = 1e-13
SECANT_MAXIT = 12
#: ... and gives up where the map's slope is not contracting by at least this
SECANT_LAMMAX = 0.95
#: two successive interpolants (one node more) must give the same window to this (relative)
INTERP_TOL = 1e-6
#: at most this many interpolation nodes
MAX_NODES = 6


@kernel
def section_cycle(prm, opts, Q, coef_p, coef_r, ctx, u, w, fy, modes, Y,
                  strokes, forced, nodes, vals, m):
    """One cycle of the forward run between sections (module notes), the march's own steps
    (:mod:`.march`); the fins reset on their stoppers at the power stroke's start, the body's
    surge momentum ``u`` [kg m/s], no sway, yaw or heading. Stores node ``m``: ``nodes[m] = u``,
    ``vals[m] = (g(u), the N_SEC results)``; returns ``g(u)``, ``u`` at the next section.

    ``m < 0``: instead the first section from rest (segments 0 and 1 of cycle 0 from t = 0,
    DESIGN §2); returns ``u_0`` and stores nothing. NaN where the state left the section's
    form (it cannot, by the mirror symmetry, but a kernel that broke it must not be
    believed). (One function with one call of :func:`.step.advance`: every compiled caller
    of it costs seconds of compile.)"""
    notab = np.zeros((0, N_TAB))
    ntab = np.zeros(1, dtype=np.int64)
    track = np.array([0.0, 0.0])
    flex = prm[P_FLEX] != 0.0
    rest = m < 0
    if rest:
        strokes[0] = POWER
        strokes[1] = POWER
        start_momenta(ctx, opts, prm, Q, strokes, Y, w)
    else:
        for k in range(N_BODY):
            Y[k] = 0.0
        Y[B_PX] = u
        for i in range(2):
            fy[i, 0] = 0.0
            fy[i, 1] = 0.0
            modes[i] = AT_STOP
    xa = 0.0
    wa = 0.0
    ta = 0.0
    aa = 0.0
    for i in range(2 if rest else 3):
        seg = i if rest else (i + 2) % 3          # from a section: segments 2, 0, 1
        if i == 1 and not rest:
            # the cycle boundary k T0: part a (segment 2) is done
            xa = Y[B_X]
            wa = Y[B_WORK]
            ta = Y[B_THRUST]
            aa = Y[B_ARC]
            track[0] = 0.0        # held on the stopper there
            track[1] = 1.0
        stroke, tau0, dur, nst, _ = segment(prm, seg)
        strokes[0] = stroke
        strokes[1] = stroke
        forced[0] = stroke == POWER or not flex
        forced[1] = forced[0]
        H = dur / nst
        cf = coef_p if stroke == POWER else coef_r
        for j in range(nst):
            advance(ctx, opts, prm, Q, strokes, forced, tau0 + j * H, H, cf, fy, modes, Y,
                    True, track, w, notab, ntab)
    g = Y[B_PX]
    if Y[B_PY] != 0.0 or Y[B_H] != 0.0 or Y[B_PSI] != 0.0:
        g = np.nan
    if not rest:
        nodes[m] = u
        vals[m, 0] = g
        vals[m, 1 + S_XA] = xa
        vals[m, 1 + S_WA] = wa
        vals[m, 1 + S_TA] = ta
        vals[m, 1 + S_AA] = aa
        vals[m, 1 + S_XB] = Y[B_X] - xa
        vals[m, 1 + S_WB] = Y[B_WORK] - wa
        vals[m, 1 + S_TB] = Y[B_THRUST] - ta
        vals[m, 1 + S_AB] = Y[B_ARC] - aa
        vals[m, 1 + S_LB] = track[0]
    return g


@kernel(_nrt=False)
def _lagrange(nodes, vals, m, u, q):
    """Value at ``u`` of the polynomial through ``(nodes[i], vals[i, q])``, ``i < m``."""
    v = 0.0
    for i in range(m):
        li = 1.0
        for j in range(m):
            if j != i:
                li *= (u - nodes[j]) / (nodes[i] - nodes[j])
        v += li * vals[i, q]
    return v


@kernel(_nrt=False)
def _window(nodes, vals, m, istar, u0, K, N, win):
    """The metric window from the interpolants through ``m`` nodes (module notes).

    Every function is its exact value at the fixed point (node ``istar``) plus the change of
    its interpolant, ``f(u) = f(u*) + p(u) - p(u*)``, so that a settled orbit gives exactly
    the fixed point's cycle. ``win``: distance [m], fin work [J], thrust impulse [N s], arc [m]
    over the window, the largest Lambda [rad], and the largest ``|u_k - u*|`` met in it.
    Returns False where an iterate leaves the nodes' interval (the interpolants are not
    believed outside it)."""
    us = nodes[istar]
    lo = nodes[0]
    hi = nodes[0]
    for i in range(m):
        lo = min(lo, nodes[i])
        hi = max(hi, nodes[i])
    slack = 1e-9 * (hi - lo)
    u = u0
    for _ in range(K - 1):
        u = us + (_lagrange(nodes, vals, m, u, 0) - vals[istar, 0])
        if not (lo - slack <= u <= hi + slack):
            return False
    for q in range(4):
        win[q] = vals[istar, 1 + S_XB + q] + (_lagrange(nodes, vals, m, u, 1 + S_XB + q)
                                               - vals[istar, 1 + S_XB + q])
    win[4] = vals[istar, 1 + S_LB] + (_lagrange(nodes, vals, m, u, 1 + S_LB)
                                      - vals[istar, 1 + S_LB])
    win[5] = abs(u - us)
    for j in range(N):
        u = us + (_lagrange(nodes, vals, m, u, 0) - vals[istar, 0])
        if not (lo - slack <= u <= hi + slack):
            return False
        win[5] = max(win[5], abs(u - us))
        for q in range(4):
            win[q] += vals[istar, 1 + S_XA + q] + (_lagrange(nodes, vals, m, u, 1 + S_XA + q)
                                                   - vals[istar, 1 + S_XA + q])
        if j < N - 1:
            for q in range(4):
                win[q] += vals[istar, 1 + S_XB + q] + (
                    _lagrange(nodes, vals, m, u, 1 + S_XB + q) - vals[istar, 1 + S_XB + q])
            lb = vals[istar, 1 + S_LB] + (_lagrange(nodes, vals, m, u, 1 + S_LB)
                                          - vals[istar, 1 + S_LB])
            win[4] = max(win[4], lb)
    return True


@kernel
def relative_forward(prm, opts, Q, coef_p, coef_r, out):
    """The forward run under the relative flow (reset stopper, still water) by the section
    map (module notes); True where accepted and written into ``out``, False where the design
    must be marched (:func:`.march.march`), ``out`` then untouched."""
    ctx = np.array([1.0, 2.0, 1.0])
    w, fy, modes, Y, strokes, forced = new_state()
    K = int(prm[P_K])
    N = opts[O_NCYCLES]
    T0 = prm[P_T0]
    if K < 1:
        return False        # the window starts at t = 0, before the first section
    nodes = np.zeros(SECANT_MAXIT + 4)
    vals = np.zeros((SECANT_MAXIT + 4, 1 + N_SEC))
    u0 = section_cycle(prm, opts, Q, coef_p, coef_r, ctx, 0.0, w, fy, modes, Y,
                       strokes, forced, nodes, vals, -1)
    if not math.isfinite(u0):
        return False
    # exact points: u0 and the orbit's next point, then the secant on g(u) - u (its slope's
    # first guess from them, Steffensen's step); the interpolation keeps u0, u1 and u*
    u1 = section_cycle(prm, opts, Q, coef_p, coef_r, ctx, u0, w, fy, modes, Y,
                       strokes, forced, nodes, vals, 0)
    if not math.isfinite(u1):
        return False
    scale = abs(u1 - u0)
    m = 1
    ua, ha = u0, u1 - u0
    ub = u1
    hb = 0.0
    lam = 0.0
    ok = scale == 0.0
    istar = 0
    if not ok:
        g = section_cycle(prm, opts, Q, coef_p, coef_r, ctx, u1, w, fy, modes, Y,
                          strokes, forced, nodes, vals, 1)
        m = 2
        hb = g - ub
        for _ in range(SECANT_MAXIT):
            if not math.isfinite(hb) or ub == ua or hb == ha:
                break
            lam = 1.0 + (hb - ha) / (ub - ua)
            if not abs(lam) < SECANT_LAMMAX:
                break
            un = ub - hb / (lam - 1.0)
            g = section_cycle(prm, opts, Q, coef_p, coef_r, ctx, un, w, fy, modes, Y,
                              strokes, forced, nodes, vals, m)
            m += 1
            ua, ha = ub, hb
            ub, hb = un, g - un
            if abs(hb) <= SECANT_TOL * scale:
                ok = math.isfinite(hb)
                break
        istar = m - 1
    if not ok:
        return False
    ncyc = m
    # interpolation nodes: u0, u1, u* (the secant's other points crowd u*)
    win = np.zeros(6)
    win4 = np.zeros(6)
    if scale == 0.0:
        # u0 is the fixed point already: every cycle is the same
        if not _window(nodes, vals, 1, 0, u0, K, N, win):
            return False
    else:
        for q in range(1 + N_SEC):
            vals[2, q] = vals[istar, q]
        nodes[2] = nodes[istar]
        if not _window(nodes, vals, 3, 2, u0, K, N, win):
            return False
        # the transient's share of the window: where it is above round-off, more nodes
        # (between those there, towards u*) until two successive interpolants give the same
        # window (the accepted result is the one with more nodes)
        if win[5] > 1e-12 * abs(nodes[2] - u0):
            agreed = False
            for k in range(3, MAX_NODES):
                if k == 3:
                    un = 0.5 * (nodes[1] + nodes[2])
                elif k == 4:
                    un = 0.5 * (nodes[0] + nodes[1])
                else:
                    un = 0.5 * (nodes[3] + nodes[2])
                section_cycle(prm, opts, Q, coef_p, coef_r, ctx, un, w, fy, modes, Y,
                              strokes, forced, nodes, vals, k)
                ncyc += 1
                if not _window(nodes, vals, k + 1, 2, u0, K, N, win4):
                    return False
                bad = abs(win4[4] - win[4]) > INTERP_TOL * max(abs(win4[4]), 1e-3)
                for q in range(4):
                    # each sum held to its own size, floored by its gross (unsigned) size
                    gross = (N + 1) * (abs(vals[2, 1 + S_XA + q]) + abs(vals[2, 1 + S_XB + q]))
                    bad |= abs(win4[q] - win[q]) > INTERP_TOL * max(abs(win4[q]), 1e-6 * gross)
                for q in range(6):
                    win[q] = win4[q]
                if not bad:
                    agreed = True
                    break
            if not agreed:
                return False
    dur = N * T0
    out[R_SPEED] = win[0] / dur
    out[R_WORK] = win[1] / N
    out[R_THRUST] = win[2] / dur
    out[R_ARC] = win[3]
    out[R_LMAX] = win[4]
    out[R_DPSI] = 0.0
    out[R_DUR] = dur
    out[R_PATH] = PATH_SECTION
    out[R_NEWTON] = ncyc       # the exact section cycles evaluated (first section not counted)
    out[R_LAMC] = lam          # the map's slope at the fixed point (the secant's last)
    return True


@kernel
def probe_map(prm, opts, Q, coef_p, coef_r, us, out):
    """Test and study hook: ``out[j] = (g(us[j]), the N_SEC results)`` for each ``us[j]``;
    returns ``u_0``."""
    ctx = np.array([1.0, 2.0, 1.0])
    w, fy, modes, Y, strokes, forced = new_state()
    nodes = np.zeros(max(1, us.shape[0]))
    vals = np.zeros((max(1, us.shape[0]), 1 + N_SEC))
    u0 = section_cycle(prm, opts, Q, coef_p, coef_r, ctx, 0.0, w, fy, modes, Y,
                       strokes, forced, nodes, vals, -1)
    for j in range(us.shape[0]):
        section_cycle(prm, opts, Q, coef_p, coef_r, ctx, us[j], w, fy, modes, Y,
                      strokes, forced, nodes, vals, j)
        for q in range(1 + N_SEC):
            out[j, q] = vals[j, q]
    return u0

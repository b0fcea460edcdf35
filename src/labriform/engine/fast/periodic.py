"""The periodic shortcut: one fin cycle as a forcing table, then the body over the table.

In the anchored flow with the reset stopper the fin restarts from rest at every power stroke,
so its loads are an exactly periodic function of time (DESIGN §4): one cycle is integrated per
design (:func:`fin_cycle_table`), storing the four stage values of the body forcing per step,
and the body's RK4 is then replayed over that table for as many cycles as needed, or its
periodic orbit is found by Newton's method on the cycle map. Replaying the table is the same
discrete scheme as marching fins and body together (tested to roundoff).

*Transient.* The reference protocol starts from rest and measures after ``ceil(30 s / T0)``
cycles; a slow design has not settled by then. The steady state is used only when the
contraction of the cycle map at its fixed point, ``lambda``, makes the remainder of the
transient, ``~2 |V*| lambda^K`` for quadratic drag, smaller than :data:`TRANSIENT_TOL`;
otherwise the protocol is integrated cycle by cycle over the table.

*Extrapolated transient* (``extrapolate``: the contact stopper and turning; the default forward
run keeps the plain replay, bitwise). Where the transient has not died, it is replayed from rest
cycle by cycle, and after each cycle ``k`` the state at the window start is predicted by the
linearised cycle map at its fixed point, ``x_K ~ x* + J^(K-k) (x_k - x*)`` (``J`` the exact
derivative of the discrete map, from the Newton solve). The prediction's error decays
geometrically with ``k`` (it is second order in ``x_k - x*``), so the change of the prediction
from one cycle to the next, ``d_k``, bounds it: the remainder is estimated as
``d_k q / (1 - q)`` with ``q`` the larger of the last two ratios ``d_k / d_(k-1)``. The
prediction is accepted when that estimate is below :data:`EXTRAP_TOL` of the steady state
(measured on the 2,000-design benchmark map: the accepted state within ~EXTRAP_TOL of the
replayed one, ``tests/engine/test_fast_transient.py``); the window is then replayed from it. Where it is
never accepted the transient is replayed to the window start, as without the option.
"""

from __future__ import annotations

import math

import numpy as np

from ...joint import AT_STOP
from .jit import kernel
from .layout import (B_THRUST, B_WORK, F_FX, F_WX, N_TAB, N_TAB_CH, O_NCYCLES, P_CD, P_FLEX,
                     P_K, P_MX, P_NP, P_NR, P_RHO, P_SA, P_T0, PATH_INVALID,
                     PATH_STEADY, PATH_TRANSIENT, POWER, R_LAMC, R_LMAX,
                     R_NEWTON, R_PATH, R_REPLAY, R_SPEED, R_THRUST, R_WORK)
from .step import MAX_EVENTS_PER_STEP, advance, new_state, reset_fin, segment

__all__ = ["TRANSIENT_TOL", "EXTRAP_TOL", "EXTRAP_QMAX", "NEWTON_MAXIT", "accept_prediction", "fin_cycle_table", "surge_table", "speed_margin", "forward_periodic",
           "forward_body", "anchored_periodic"]

#: a transient counts as decayed when its estimated remainder at the window start is below this
#: fraction of the steady state (the metrics' tolerances are 1e-3 and coarser)
TRANSIENT_TOL = 1e-8
NEWTON_MAXIT = 30
#: an extrapolated transient (module notes) is accepted when its estimated error at the window
#: start is below this fraction of the steady state: a thousandth of the engines' measured
#: agreement on these paths (~1e-4, turning and contact), so the shortcut adds nothing visible
#: (it was 1e-9 before; 1e-7 replays ~27 % fewer turning cycles on the benchmark map)
EXTRAP_TOL = 1e-7
#: ... and only while the prediction's changes shrink by at least this ratio per cycle
EXTRAP_QMAX = 0.95


@kernel(_nrt=False)
def accept_prediction(d, d1, d2):
    """Whether a transient prediction has converged (module notes): ``d, d1, d2`` are its last
    three changes (relative to the steady state, signed or all positive; ``inf`` before there
    are three); True when they have one sign (a change of sign: the map is not in its smooth,
    geometric regime, e.g. a drag kink at V = 0 inside the cycle) and the geometric remainder
    ``|d| q / (1 - q)``, ``q = max(|d / d1|, |d1 / d2|)``, is below :data:`EXTRAP_TOL` with
    ``q <`` :data:`EXTRAP_QMAX`, or when the prediction did not move at all twice (the
    remaining transient is below its round-off)."""
    if d == 0.0 and d1 == 0.0:
        return True
    if not (abs(d1) < math.inf and abs(d2) < math.inf) or d1 == 0.0 or d2 == 0.0:
        return False
    if (d > 0.0) != (d1 > 0.0) or (d1 > 0.0) != (d2 > 0.0):
        return False
    q = max(d / d1, d1 / d2)
    return q < EXTRAP_QMAX and abs(d) * q <= EXTRAP_TOL * (1.0 - q)


@kernel
def fin_cycle_table(prm, opts, Q, nf_active, mult, coef_p, coef_r):
    """One cycle of the (anchored, reset) fin from rest at t = 0, as a forcing table.

    Returns ``(tab, ns, work, thrust, lmax)``: rows ``[h, F(stage 0..3, channels 0..5)]``, the
    cycle's positive fin work [J] and thrust impulse [N s] (all fins), the largest Lambda [rad].
    """
    ctx = np.array([float(nf_active), mult, 0.0])
    n_p = int(prm[P_NP])
    n_r = int(prm[P_NR])
    cap = n_p + n_r + 16 * MAX_EVENTS_PER_STEP   # room for event sub-steps
    tab = np.zeros((cap, N_TAB))
    ntab = np.zeros(1, dtype=np.int64)
    w, fy, modes, Y, strokes, forced = new_state()
    track = np.array([0.0, 1.0])
    flex = prm[P_FLEX] != 0.0
    for seg in range(3):
        stroke, tau0, dur, nst, _ = segment(prm, seg)
        for i in range(2):
            strokes[i] = stroke
            forced[i] = (stroke == POWER) or not flex
        if seg == 2:
            for i in range(2):
                if modes[i] != AT_STOP:      # reset at the power stroke's start (item 6)
                    reset_fin(fy, modes, i)
        H = dur / nst
        cf = coef_p if stroke == POWER else coef_r
        for j in range(nst):
            advance(ctx, opts, prm, Q, strokes, forced, tau0 + j * H, H, cf, fy, modes,
                     Y, False, track, w, tab, ntab)
    ns = ntab[0]
    if ns > cap:
        ns = -1
    return tab, ns, Y[B_WORK], Y[B_THRUST], track[0]


@kernel
def surge_table(tab, ns, prm):
    """Compact forcing table of the surge equation in velocity units: rows
    ``[h, F_1/m_x .. F_4/m_x, w_1/m_x .. w_4/m_x]`` (stages 1-4)."""
    mx = prm[P_MX]
    out = np.empty((ns, 9))
    for r in range(ns):
        out[r, 0] = tab[r, 0]
        for st in range(4):
            out[r, 1 + st] = tab[r, 1 + N_TAB_CH * st + F_FX] / mx
            out[r, 5 + st] = tab[r, 1 + N_TAB_CH * st + F_WX] / mx
    return out


@kernel(_nrt=False, literals=("want_deriv",))
def replay_1d(u, st, prm, want_deriv):
    """One cycle of the surge equation over a compact table: ``(u_end, int V dt, du_end/du)``.

    ``u = P_x / m_x`` (momentum form, see the module notes): ``du/dt = F_x(t)/m_x -
    (1/2 rho S_A C_D / m_x) V |V|`` with ``V = u - w_x(t)/m_x`` (body drag eqs 20, 26 with
    ``V_y = omega = 0`` and the ``sgn(V_x)`` resolution of :func:`labriform.body.body_loads`).
    Classical RK4 on the table's stages, exactly as the coupled march advances the body.
    """
    kap = 0.5 * prm[P_RHO] * prm[P_SA] * prm[P_CD] / prm[P_MX]
    X = 0.0
    du = 1.0
    for r in range(st.shape[0]):
        h = st[r, 0]
        hh = 0.5 * h
        V1 = u - st[r, 5]
        k1 = st[r, 1] - kap * V1 * abs(V1)
        V2 = (u + hh * k1) - st[r, 6]
        k2 = st[r, 2] - kap * V2 * abs(V2)
        V3 = (u + hh * k2) - st[r, 7]
        k3 = st[r, 3] - kap * V3 * abs(V3)
        V4 = (u + h * k3) - st[r, 8]
        k4 = st[r, 4] - kap * V4 * abs(V4)
        if want_deriv:
            # exact derivative of this discrete step
            d1 = -2.0 * kap * abs(V1)
            d2 = -2.0 * kap * abs(V2) * (1.0 + hh * d1)
            d3 = -2.0 * kap * abs(V3) * (1.0 + hh * d2)
            d4 = -2.0 * kap * abs(V4) * (1.0 + h * d3)
            du = du * (1.0 + h / 6.0 * (d1 + 2.0 * d2 + 2.0 * d3 + d4))
        X += h / 6.0 * (V1 + 2.0 * V2 + 2.0 * V3 + V4)
        u = u + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return u, X, du


@kernel(_nrt=False)
def speed_margin(u, st, prm):
    """One cycle of :func:`replay_1d` from ``u``: the smallest ``|V|`` [m/s] of its stages.

    Every state whose stages' ``V`` stay within that margin of these has the same signs of
    ``V`` at every stage, so the discrete cycle map (the drag ``V |V|`` at each stage) is one
    smooth function there -- which the extrapolated transient needs (a ``V`` crossing zero
    inside the cycle is fine; a stage at ``V = 0`` is not)."""
    kap = 0.5 * prm[P_RHO] * prm[P_SA] * prm[P_CD] / prm[P_MX]
    vmin = math.inf
    for r in range(st.shape[0]):
        h = st[r, 0]
        hh = 0.5 * h
        V1 = u - st[r, 5]
        k1 = st[r, 1] - kap * V1 * abs(V1)
        V2 = (u + hh * k1) - st[r, 6]
        k2 = st[r, 2] - kap * V2 * abs(V2)
        V3 = (u + hh * k2) - st[r, 7]
        k3 = st[r, 3] - kap * V3 * abs(V3)
        V4 = (u + h * k3) - st[r, 8]
        k4 = st[r, 4] - kap * V4 * abs(V4)
        vmin = min(vmin, abs(V1), abs(V2), abs(V3), abs(V4))
        u = u + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return vmin


@kernel
def forward_periodic(prm, opts, Q, coef_p, coef_r, out):
    tab, ns, work, thrust, lmax = fin_cycle_table(prm, opts, Q, 1, 2.0, coef_p, coef_r)
    out[R_WORK] = work
    out[R_THRUST] = thrust / prm[P_T0]
    out[R_LMAX] = lmax
    if ns < 0:
        out[R_PATH] = PATH_INVALID
        out[R_SPEED] = np.nan
        return
    st = surge_table(tab, ns, prm)
    # the body starts at rest: P_x = w_x(0), i.e. u = w_x(0) / m_x
    forward_body(st, prm, opts, st[0, 5], int(prm[P_K]), out, False)


@kernel
def forward_body(st, prm, opts, u_start, K, out, extrapolate):
    """Surge over the periodic table ``st`` (:func:`surge_table`) from ``u = u_start`` with
    ``K`` settling cycles left before the window: the steady state by Newton on the cycle map
    where the transient has provably died, the protocol replayed cycle by cycle where not
    (with ``extrapolate``, only until the linearised map predicts the window start, module
    notes). ``out[R_REPLAY]``: the settling cycles replayed."""
    T0 = prm[P_T0]
    N = opts[O_NCYCLES]
    ns = st.shape[0]
    kap = 0.5 * prm[P_RHO] * prm[P_SA] * prm[P_CD] / prm[P_MX]
    u0 = st[0, 5]           # w_x / m_x at the cycle start: V = u - u0 there
    # Newton on the cycle map u -> u(T0), from the mean-force estimate of the steady speed
    Fm = 0.0
    for r in range(ns):
        Fm += st[r, 0] / 6.0 * (st[r, 1] + 2.0 * st[r, 2] + 2.0 * st[r, 3] + st[r, 4])
    Fm /= T0
    V0 = math.copysign(math.sqrt(abs(Fm) / kap), Fm) if kap > 0.0 else 0.0
    u = V0 + u0
    ok = False
    lam = 1.0
    it = 0
    X = 0.0
    for it in range(1, NEWTON_MAXIT + 1):
        u1, X, du = replay_1d(u, st, prm, True)
        lam = du
        if not (du < 1.0) or not math.isfinite(u1):
            break
        step = (u1 - u) / (1.0 - du)
        u = u + step
        if abs(step) <= 1e-13 * (abs(u - u0) + 1e-9):
            u1, X, du = replay_1d(u, st, prm, True)
            lam = du
            ok = abs(u1 - u) <= 1e-11 * (abs(u - u0) + 1e-9)
            break
    out[R_NEWTON] = it
    out[R_LAMC] = lam
    # has the 30-s transient from rest died? remainder ~ 2 |V*| lam^K for quadratic drag
    if ok and 0.0 <= lam < 1.0 and K * math.log(max(lam, 1e-300)) < math.log(TRANSIENT_TOL / 2.0):
        out[R_SPEED] = X / T0
        out[R_PATH] = PATH_STEADY
        out[R_REPLAY] = 0
        return
    # plain integration of the reference protocol over the periodic forcing
    # the prediction's scale: the smaller of the speed at the cycle start and the mean speed
    # (the metric), so that a design of almost no net speed is held to its own size
    ustar = u
    sc = max(min(abs(ustar - u0), abs(X) / T0), 1e-12)
    u = u_start
    k = 0
    extrap = extrapolate and ok and 0.0 <= lam < 1.0
    # ... only where the map is smooth around the orbit (every stage's V of the same sign as
    # the orbit's): a stage's V moves by at most the cycle-start deviation (a contracting map),
    # so the transient is extrapolated only once |u_k - u*| is below half the orbit's margin
    vm = speed_margin(ustar, st, prm) if extrap else 0.0
    p1 = ustar + lam ** K * (u - ustar) if extrap else 0.0
    d1 = math.inf
    d2 = math.inf
    while k < K:
        u, X, du = replay_1d(u, st, prm, False)
        k += 1
        if extrap and k < K:
            # the window start predicted by the linearised map (module notes)
            p = ustar + lam ** (K - k) * (u - ustar)
            d = (p - p1) / sc
            if abs(u - ustar) < 0.5 * vm and accept_prediction(d, d1, d2):
                u = p
                break
            p1 = p
            d2 = d1
            d1 = d
    out[R_REPLAY] = k
    Xs = 0.0
    for _ in range(N):
        u, X, du = replay_1d(u, st, prm, False)
        Xs += X
    out[R_SPEED] = Xs / (N * T0)
    out[R_PATH] = PATH_TRANSIENT


@kernel
def anchored_periodic(prm, opts, Q, coef_p, coef_r, out):
    tab, ns, work, thrust, lmax = fin_cycle_table(prm, opts, Q, 1, 2.0, coef_p, coef_r)
    out[R_LMAX] = lmax
    out[R_THRUST] = thrust / prm[P_T0]
    out[R_WORK] = work
    out[R_PATH] = PATH_STEADY if ns >= 0 else PATH_INVALID

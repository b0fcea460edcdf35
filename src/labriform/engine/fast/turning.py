"""The periodic shortcut for turning: the planar body (surge, sway, yaw) over the forcing table.

The left fin beats, the right one rests (DESIGN §3 item 15); the fin's forcing table is one
cycle (:func:`.periodic.fin_cycle_table`). The body's periodic orbit is found by Newton's method
on the cycle map of ``(P_x, P_y, H)`` (Jacobian exact for the discrete map, by a tangent-linear
replay) where the transient from rest has provably died by the metric window
(:data:`.periodic.TRANSIENT_TOL`); elsewhere the reference protocol is replayed cycle by cycle.
Only the momenta, the heading and the arc length are replayed (:func:`replay_turn`): nothing in
the cycle map depends on the position. Where the transient has not died it is replayed only
until the linearised map ``x* + J^(K-k) (x_k - x*)`` predicts the window start to
:data:`.periodic.EXTRAP_TOL` (the extrapolated transient of :mod:`.periodic`), then the window
is replayed from that state -- or, where that state is within :data:`WINDOW_LIN_TOL` of the
orbit, the window is the orbit's N cycles plus their first-order change (the tangent-linear
cycle's derivatives of the heading change and the arc), one cycle instead of N.
"""

from __future__ import annotations

import math

import numpy as np

from .etd import matmul
from .jit import kernel
from .layout import (B_H, B_PX, B_PY, F_FX, F_FY, F_M, F_PW, F_TH, F_WH, F_WX, F_WY,
                     METHOD_AUTO, N_BODY, O_METHOD,
                     N_TAB_CH, O_NCYCLES, PATH_INVALID, PATH_STEADY, PATH_TRANSIENT, P_CD, P_CL,
                     P_CM, P_JZ, P_K, P_MX, P_MY, P_RHO, P_SA, P_T0, R_ARC, R_DPSI, R_DUR, R_LAMC,
                     R_LMAX, R_NEWTON, R_PATH, R_REPLAY, R_THRUST, R_WORK, W_F, W_G, W_Y)
from .periodic import NEWTON_MAXIT, TRANSIENT_TOL, accept_prediction, fin_cycle_table
from .step import body_rhs

#: the turning Newton starts from the state after this many of the protocol's cycles (fewer
#: where the protocol has fewer; 3 at least): 4-5 iterations instead of 6-7 from 3 cycles
NEWTON_WARM = 15
#: the window is linearised about the orbit (:func:`turn_body`) where every momentum at its
#: start is within this fraction of its steady value
WINDOW_LIN_TOL = 1e-5

__all__ = ["NEWTON_WARM", "WINDOW_LIN_TOL", "replay_3d", "replay_turn", "solve3", "turn_periodic", "turn_body", "transient_turn",
           "turn_margins"]


@kernel(_nrt=False)
def replay_3d(Y, tab, ns, prm, w):
    """One cycle of the planar body (eqs 23-31, momentum form) over a forcing table; in place."""
    Gst = w[W_G]
    Ys = w[W_Y][0]
    F = w[W_F]
    for r in range(ns):
        h = tab[r, 0]
        for st in range(4):
            if st == 0:
                for k in range(N_BODY):
                    Ys[k] = Y[k]
            else:
                fac = h if st == 3 else 0.5 * h
                for k in range(N_BODY):
                    Ys[k] = Y[k] + fac * Gst[st - 1, k]
            for c in range(N_TAB_CH):
                F[0, c] = tab[r, 1 + N_TAB_CH * st + c]
            F[0, F_PW] = 0.0
            F[0, F_TH] = 0.0
            body_rhs(Ys, F, 0, prm, Gst, st)
        for k in range(N_BODY):
            Y[k] = Y[k] + h / 6.0 * (Gst[0, k] + 2.0 * Gst[1, k] + 2.0 * Gst[2, k] + Gst[3, k])


@kernel(_nrt=False, literals=("want_jac",))
def replay_turn(x, tab, ns, prm, want_jac, Jc, Ds, A, Gc):
    """One cycle of the planar body over a forcing table, reduced to what the turning metrics
    read: the momenta ``x = (P_x, P_y, H)`` (in place), returning ``(int omega dt, int |V| dt)``.

    The same RK4 over the same stages as :func:`replay_3d` (eqs 23-28, momentum form); the
    world position, work and thrust are not carried (nothing in the cycle map depends on
    them), and the drag's ``cos beta, sin beta`` of ``beta = atan(V_y / V_x)`` are written as
    ``|V_x| / |V|, sgn(V_x) V_y / |V|`` (the same numbers to roundoff). With ``want_jac`` the
    exact derivative of this discrete map, ``d x_end / d x``, is carried along (tangent-linear
    RK4) into ``Jc`` (3 x 3), and those of the two integrals, ``d (int omega dt, int |V| dt) /
    d x``, into ``Gc`` (2 x 3); ``Ds`` (4 x 3 x 3) and ``A`` (3 x 3) are scratch.
    """
    mx = prm[P_MX]
    my = prm[P_MY]
    jz = prm[P_JZ]
    cD = 0.5 * prm[P_RHO] * prm[P_SA] * prm[P_CD]
    cL = 0.5 * prm[P_RHO] * prm[P_SA] * prm[P_CL]
    cM = prm[P_CM]
    imx = 1.0 / mx
    imy = 1.0 / my
    ijz = 1.0 / jz
    px = x[0]
    py = x[1]
    hh_ = x[2]
    psi = 0.0
    arc = 0.0
    if want_jac:
        for a in range(3):
            for b in range(3):
                Jc[a, b] = 1.0 if a == b else 0.0
        for b in range(3):
            Gc[0, b] = 0.0
            Gc[1, b] = 0.0
    for r in range(ns):
        h = tab[r, 0]
        sx0 = 0.0
        sy0 = 0.0
        sh0 = 0.0
        kx = 0.0
        ky = 0.0
        kh = 0.0
        om_sum = 0.0
        v_sum = 0.0
        for st in range(4):
            if st == 0:
                ysx = px
                ysy = py
                ysh = hh_
            else:
                fac = h if st == 3 else 0.5 * h
                ysx = px + fac * kx
                ysy = py + fac * ky
                ysh = hh_ + fac * kh
            base = 1 + N_TAB_CH * st
            # reciprocals and one division on the way to atan: this loop is bound by the
            # latency of its chain of divisions, sqrt and atan, stage after stage
            qx = ysx - tab[r, base + F_WX]
            qy = ysy - tab[r, base + F_WY]
            Vx = qx * imx
            Vy = qy * imy
            om = (ysh - tab[r, base + F_WH]) * ijz
            V2 = Vx * Vx + Vy * Vy
            V = math.sqrt(V2)
            if Vy == 0.0:
                beta = 0.0
            elif Vx == 0.0:
                beta = math.copysign(0.5 * math.pi, Vy)
            else:
                beta = math.atan((qy * mx) / (qx * my))
            dx = -cD * V * Vx + cL * beta * V * Vy
            dy = -cD * V * Vy - cL * beta * V * Vx
            md = -cM * om * abs(om)
            kx = my * Vy * om + tab[r, base + F_FX] + dx
            ky = -mx * Vx * om + tab[r, base + F_FY] + dy
            kh = tab[r, base + F_M] + md
            wgt = 1.0 if (st == 0 or st == 3) else 2.0
            sx0 += wgt * kx
            sy0 += wgt * ky
            sh0 += wgt * kh
            om_sum += wgt * om
            v_sum += wgt * V
            if want_jac:
                # A = d(k)/d(V_x, V_y, omega)
                if V > 0.0:
                    iv = 1.0 / V
                    b2 = iv * iv
                    dVVx_x = V + Vx * Vx * iv
                    dVVx_y = Vx * Vy * iv
                    dVVy_y = V + Vy * Vy * iv
                    db_x = -Vy * b2
                    db_y = Vx * b2
                    A[0, 0] = -cD * dVVx_x + cL * (db_x * V * Vy + beta * dVVx_y)
                    A[0, 1] = -cD * dVVx_y + cL * (db_y * V * Vy + beta * dVVy_y) + my * om
                    A[1, 0] = -cD * dVVx_y - cL * (db_x * V * Vx + beta * dVVx_x) - mx * om
                    A[1, 1] = -cD * dVVy_y - cL * (db_y * V * Vx + beta * dVVx_y)
                else:
                    A[0, 0] = 0.0
                    A[0, 1] = my * om
                    A[1, 0] = -mx * om
                    A[1, 1] = 0.0
                A[0, 2] = my * Vy
                A[1, 2] = -mx * Vx
                A[2, 0] = 0.0
                A[2, 1] = 0.0
                A[2, 2] = -2.0 * cM * abs(om)
                fac = 0.0 if st == 0 else (h if st == 3 else 0.5 * h)
                for b in range(3):
                    t0 = Jc[0, b] + (fac * Ds[st - 1, 0, b] if st > 0 else 0.0)
                    t1 = Jc[1, b] + (fac * Ds[st - 1, 1, b] if st > 0 else 0.0)
                    t2 = Jc[2, b] + (fac * Ds[st - 1, 2, b] if st > 0 else 0.0)
                    u0 = t0 * imx
                    u1 = t1 * imy
                    u2 = t2 * ijz
                    for a in range(3):
                        Ds[st, a, b] = A[a, 0] * u0 + A[a, 1] * u1 + A[a, 2] * u2
                    # the integrals' weights, as psi and arc below
                    Gc[0, b] += h / 6.0 * wgt * u2
                    if V > 0.0:
                        Gc[1, b] += h / 6.0 * wgt * (Vx * u0 + Vy * u1) / V
        px = px + h / 6.0 * sx0
        py = py + h / 6.0 * sy0
        hh_ = hh_ + h / 6.0 * sh0
        psi += h / 6.0 * om_sum
        arc += h / 6.0 * v_sum
        if want_jac:
            for a in range(3):
                for b in range(3):
                    Jc[a, b] += h / 6.0 * (Ds[0, a, b] + 2.0 * Ds[1, a, b] + 2.0 * Ds[2, a, b]
                                           + Ds[3, a, b])
    x[0] = px
    x[1] = py
    x[2] = hh_
    return psi, arc


@kernel(_nrt=False)
def turn_margins(x, tab, ns, prm):
    """One cycle of :func:`replay_turn` from ``x`` (not changed): ``(m_u, m_w)``, the smallest
    ``|V_x|`` [m/s] and ``|omega|`` [rad/s] of its stages. States whose stages stay within
    those margins have the same signs of ``V_x`` and ``omega`` at every stage, so the discrete
    cycle map is one smooth function there (``atan(V_y / V_x)`` and the yaw damping
    ``omega |omega|`` change branch at zero), which the extrapolated transient needs."""
    mx = prm[P_MX]
    my = prm[P_MY]
    jz = prm[P_JZ]
    cD = 0.5 * prm[P_RHO] * prm[P_SA] * prm[P_CD]
    cL = 0.5 * prm[P_RHO] * prm[P_SA] * prm[P_CL]
    cM = prm[P_CM]
    px = x[0]
    py = x[1]
    hh_ = x[2]
    mu = math.inf
    mw = math.inf
    for r in range(ns):
        h = tab[r, 0]
        kx = 0.0
        ky = 0.0
        kh = 0.0
        sx0 = 0.0
        sy0 = 0.0
        sh0 = 0.0
        for st in range(4):
            fac = 0.0 if st == 0 else (h if st == 3 else 0.5 * h)
            base = 1 + N_TAB_CH * st
            Vx = (px + fac * kx - tab[r, base + F_WX]) / mx
            Vy = (py + fac * ky - tab[r, base + F_WY]) / my
            om = (hh_ + fac * kh - tab[r, base + F_WH]) / jz
            mu = min(mu, abs(Vx))
            mw = min(mw, abs(om))
            V = math.sqrt(Vx * Vx + Vy * Vy)
            beta = 0.0 if (Vy == 0.0 or Vx == 0.0) else math.atan(Vy / Vx)
            kx = my * Vy * om + tab[r, base + F_FX] - cD * V * Vx + cL * beta * V * Vy
            ky = -mx * Vx * om + tab[r, base + F_FY] - cD * V * Vy - cL * beta * V * Vx
            kh = tab[r, base + F_M] - cM * om * abs(om)
            wgt = 1.0 if (st == 0 or st == 3) else 2.0
            sx0 += wgt * kx
            sy0 += wgt * ky
            sh0 += wgt * kh
        px = px + h / 6.0 * sx0
        py = py + h / 6.0 * sy0
        hh_ = hh_ + h / 6.0 * sh0
    return mu, mw


@kernel
def solve3(M, b):
    """Solve the 3x3 system ``M x = b`` by Cramer's rule (NaN if singular)."""
    det = (M[0, 0] * (M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1])
           - M[0, 1] * (M[1, 0] * M[2, 2] - M[1, 2] * M[2, 0])
           + M[0, 2] * (M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0]))
    x = np.empty(3)
    for c in range(3):
        A = M.copy()
        for r in range(3):
            A[r, c] = b[r]
        x[c] = (A[0, 0] * (A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1])
                - A[0, 1] * (A[1, 0] * A[2, 2] - A[1, 2] * A[2, 0])
                + A[0, 2] * (A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0])) / det
    return x


@kernel
def turn_periodic(prm, opts, Q, coef_p, coef_r, out):
    tab, ns, work, thrust, lmax = fin_cycle_table(prm, opts, Q, 1, 1.0, coef_p, coef_r)
    out[R_LMAX] = lmax
    out[R_WORK] = work
    out[R_THRUST] = thrust / prm[P_T0]
    if ns < 0:
        out[R_PATH] = PATH_INVALID
        out[R_DPSI] = np.nan
        return
    Y0 = np.zeros(N_BODY)
    Y0[B_PX] = tab[0, 1 + F_WX]      # stage 0 of the first step: the fins' momenta at t = 0
    Y0[B_PY] = tab[0, 1 + F_WY]
    Y0[B_H] = tab[0, 1 + F_WH]
    turn_body(tab, ns, prm, opts, Y0, int(prm[P_K]), out, opts[O_METHOD] == METHOD_AUTO)


@kernel
def turn_body(tab, ns, prm, opts, Y0, K, out, extrapolate):
    """The planar body over the periodic table from ``Y0`` with ``K`` settling cycles left:
    Newton on the cycle map of ``(P_x, P_y, H)`` where the transient has provably died
    (``||J^K||`` below :data:`TRANSIENT_TOL`), the protocol replayed where not (with
    ``extrapolate``, only until the linearised map predicts the window start, module notes).
    ``out[R_REPLAY]``: the settling cycles replayed.

    The cycle map and its exact Jacobian ``J`` come from one tangent-linear replay
    (:func:`replay_turn`) per Newton iteration; the heading and the arc length are the only
    parts of the state the metrics read, and nothing in the map depends on them."""
    T0 = prm[P_T0]
    N = opts[O_NCYCLES]
    Ds = np.empty((4, 3, 3))
    A = np.empty((3, 3))
    G = np.zeros((2, 3))
    x = Y0[:3].copy()
    y = x.copy()
    J = np.zeros((3, 3))
    # the initial guess: the state after a few cycles from the start -- up to NEWTON_WARM of
    # the protocol's own (the transient replay below starts from there: they cost nothing more
    # where the transient is replayed), at least 3
    nw = max(3, min(NEWTON_WARM, K))
    for _ in range(nw):
        replay_turn(x, tab, ns, prm, False, J, Ds, A, G)
    xw = x.copy()
    scale = np.array([prm[P_MX] * 1e-3, prm[P_MY] * 1e-3, prm[P_JZ] * 1e-2])
    ok = False
    it = 0
    fx = np.zeros(3)
    for it in range(1, NEWTON_MAXIT + 1):
        y[:] = x
        replay_turn(y, tab, ns, prm, True, J, Ds, A, G)
        for k in range(3):
            fx[k] = y[k] - x[k]
        # solve (J - I) dx = -f, i.e. (I - J) dx = f
        M = np.eye(3) - J
        dx = solve3(M, fx)
        if not (math.isfinite(dx[0]) and math.isfinite(dx[1]) and math.isfinite(dx[2])):
            break
        small = True
        for k in range(3):
            x[k] += dx[k]
            if abs(dx[k]) > 1e-12 * (abs(x[k]) + scale[k]):
                small = False
        if small:
            ok = True
            break
    out[R_NEWTON] = it
    # contraction over the settling cycles: ||J^K|| (J at the fixed point)
    decayed = False
    if ok:
        res = np.eye(3)
        base = J.copy()
        tmp3 = np.empty((3, 3))
        e = K
        while e > 0:               # J^K by repeated squaring
            if e & 1:
                matmul(res, base, 3, tmp3)
                res[:, :] = tmp3
            matmul(base, base, 3, tmp3)
            base[:, :] = tmp3
            e >>= 1
        Jk = res
        nrm = 0.0
        for a in range(3):
            for b in range(3):
                nrm = max(nrm, abs(Jk[a, b]) * scale[b] / scale[a])
        out[R_LAMC] = nrm
        decayed = nrm < TRANSIENT_TOL / 10.0
    if decayed:
        y[:] = x
        dpsi, arc = replay_turn(y, tab, ns, prm, False, J, Ds, A, G)
        out[R_DPSI] = N * dpsi
        out[R_ARC] = N * arc
        out[R_DUR] = N * T0
        out[R_PATH] = PATH_STEADY
        out[R_REPLAY] = 0
        return
    k = transient_turn(y, Y0, xw, nw, x, J, ok and extrapolate, tab, ns, prm, K, scale, Ds, A)
    out[R_REPLAY] = k
    if ok and extrapolate and k < K:
        # an extrapolated window start within WINDOW_LIN_TOL of the orbit: the window's sums are the
        # orbit's N cycles plus their first-order change, d(psi, arc)/dx . sum_j J^j e (their
        # second-order change is below WINDOW_LIN_TOL^2 of them): one tangent-linear cycle
        # instead of the window's N
        small = True
        e = np.empty(3)
        for a in range(3):
            e[a] = y[a] - x[a]
            small &= abs(e[a]) <= WINDOW_LIN_TOL * max(abs(x[a]), 1e-3 * scale[a])
        if small:
            z = x.copy()
            Jz = np.zeros((3, 3))
            dpsi, arc = replay_turn(z, tab, ns, prm, True, Jz, Ds, A, G)
            psi_w = N * dpsi
            arc_w = N * arc
            v = e.copy()
            w3 = np.empty(3)
            for _ in range(N):
                psi_w += G[0, 0] * v[0] + G[0, 1] * v[1] + G[0, 2] * v[2]
                arc_w += G[1, 0] * v[0] + G[1, 1] * v[1] + G[1, 2] * v[2]
                for a in range(3):
                    w3[a] = Jz[a, 0] * v[0] + Jz[a, 1] * v[1] + Jz[a, 2] * v[2]
                v[:] = w3
            out[R_DPSI] = psi_w
            out[R_ARC] = arc_w
            out[R_DUR] = N * T0
            out[R_PATH] = PATH_TRANSIENT
            return
    psi_w = 0.0
    arc_w = 0.0
    for _ in range(N):
        dpsi, arc = replay_turn(y, tab, ns, prm, False, J, Ds, A, G)
        psi_w += dpsi
        arc_w += arc
    out[R_DPSI] = psi_w
    out[R_ARC] = arc_w
    out[R_DUR] = N * T0
    out[R_PATH] = PATH_TRANSIENT


@kernel
def transient_turn(y, Y0, xw, nw, xs, J, extrap, tab, ns, prm, K, scale, Ds, A):
    """The momenta at the window start, into ``y``, from rest (``Y0``; ``xw``: after ``nw``
    cycles)
    over ``K`` cycles: replayed, or with ``extrap`` predicted by the linearised map at the fixed
    point ``xs`` (Jacobian ``J``) once the prediction has converged (:mod:`.periodic` notes).
    Returns the cycles replayed."""
    G = np.zeros((2, 3))
    y[:] = Y0[:3]
    k = 0
    if K >= nw:
        y[:] = xw                # the same cycles, bitwise
        k = nw
    if not extrap or k >= K:
        while k < K:
            replay_turn(y, tab, ns, prm, False, J, Ds, A, G)
            k += 1
        return k
    # J^m, m = 0 .. K - k, and the scale of the steady state
    Jp = np.empty((K - k + 1, 3, 3))
    Jp[0] = np.eye(3)
    for m in range(1, K - k + 1):
        matmul(J, Jp[m - 1], 3, Jp[m])
    # each momentum relative to its own steady value (floors: 1 um/s, 1e-5 rad/s of scale)
    sx = np.empty(3)
    for a in range(3):
        sx[a] = max(abs(xs[a]), 1e-3 * scale[a])
    p = np.empty(3)
    p1 = np.empty(3)
    e = np.empty(3)
    for a in range(3):
        e[a] = y[a] - xs[a]
    for a in range(3):
        p1[a] = xs[a] + Jp[K - k, a, 0] * e[0] + Jp[K - k, a, 1] * e[1] + Jp[K - k, a, 2] * e[2]
    Jt = np.zeros((3, 3))        # (the plain replay writes no Jacobian)
    # extrapolated only within half the orbit's margins (:func:`turn_margins`: the same signs
    # at every stage; a contracting map moves a stage's V_x and omega by about the cycle-start
    # deviation)
    mu, mw = turn_margins(xs, tab, ns, prm)
    d1 = math.inf
    d2 = math.inf
    while k < K:
        replay_turn(y, tab, ns, prm, False, Jt, Ds, A, G)
        k += 1
        if k == K:
            break
        for a in range(3):
            e[a] = y[a] - xs[a]
        d = 0.0
        for a in range(3):
            p[a] = xs[a] + Jp[K - k, a, 0] * e[0] + Jp[K - k, a, 1] * e[1] + Jp[K - k, a, 2] * e[2]
            d = max(d, abs(p[a] - p1[a]) / sx[a])
        if (abs(e[0]) / prm[P_MX] < 0.5 * mu and abs(e[2]) / prm[P_JZ] < 0.5 * mw
                and accept_prediction(d, d1, d2)):
            y[:] = p
            break
        p1[:] = p
        d2 = d1
        d1 = d
    return k

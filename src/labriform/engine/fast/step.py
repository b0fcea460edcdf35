"""One step of the coupled fins + body: ETDRK4 (fins) and RK4 (body), with events.

*Body.* The fin's inertial load ``-m_p a_c`` and the impulses ``-m_p Δv_c`` at resets and
impacts (DESIGN §3 item 7) are folded into momentum variables that are continuous across every
jump::

    P_x = m_x V_x + sum m_p v_cx,   P_y = m_y V_y + sum m_p v_cy,   H = J_z omega + sum w_h,

with ``w_h = -(±c_p) m_p v_cx`` (eq 19) or ``(rho_c x m_p v_c)_z`` (option ``body_moment=
"full"``, ``rho_c`` the fin centre's position from the centre of mass), so that
``dP_x/dt = m_y V_y omega + sum F_hp,x + drag_x`` etc. need no fin accelerations
(:func:`body_rhs`, from :func:`labriform.body.inertial_rates`, :func:`~labriform.body.drag_loads`
and :func:`~labriform.body.world_velocity`). The body is advanced by classical RK4 on the same
stages as the fin's ETDRK4 (stage times 0, 1/2, 1/2, 1; :mod:`.etd`).

*Performance notes.* Functions on the hot path that allocate nothing are compiled with
``_nrt=False``: numba otherwise increfs and decrefs every array argument of every call
(atomic operations), which cost more than the physics of a stage. Scratch arrays are
allocated once per design (:func:`new_work`) and passed down.
"""

from __future__ import annotations

import math

import numpy as np

from ...joint import AT_LIMIT, AT_STOP, FREE
from .etd import (C_B1, C_B4, C_B23, C_E, C_EH, C_PHI1H, EXPM_SCRATCH, N_COEF,
                  etd_coefficients)
from .events import hermite_cross, hermite_max, liftoff_time
from .jit import drag_loads, held, inertial_rates, kernel, world_velocity
from .layout import (B_ARC, B_H, B_PSI, B_PSIINT, B_PX, B_PY, B_THRUST, B_WORK, B_X, B_Y, F_FX,
                     F_FY, F_M, F_PW, F_TH, F_WH, F_WX, F_WY, J_G, N_BODY, N_CH, N_TAB_CH, N_TMP,
                     P_CD, P_CL, P_CM, P_FLEX, P_IP, P_JZ, P_KD, P_KS, P_LIFT, P_LMAX, P_MX,
                     P_MY, P_NP, P_NR, P_RHO, P_SA, P_TP, P_TR, P_UX, P_UY, POWER, RECOVERY,
                     T_A, T_KIN, T_LAM, T_LD,
                     T_YS, W_COEF, W_EXPM, W_F, W_FY, W_G, W_N, W_TMP, W_Y)
from .loads import stage, stop_moment, store_fin_kin

__all__ = ["MAX_EVENTS_PER_STEP", "body_rhs", "step", "advance", "segment", "new_work"]

MAX_EVENTS_PER_STEP = 40


@kernel(_nrt=False)
def body_rhs(Y, F, fr, prm, G, gr):
    """Time derivative ``G[gr]`` of the momentum-form body state ``Y`` under forcing ``F[fr]``.

    Eqs 23-31 with the fins' momenta ``w`` (channels ``F_W*``) folded in (module notes): the
    velocities are ``V = (P - w) / m``; the momentum rates are eqs 23-25's right-hand sides
    with the fins' hydrodynamic loads plus the body's drag, lift and yaw damping (eqs 20-22),
    with eq 21's lift in the design's ``body_lift`` reading (column ``lift_crossflow``).

    Ambient current ``U`` (columns ``current_x, current_y``, world frame; DESIGN §7 item 5):
    the momenta are those of the velocity relative to the water, so ``V`` above is ``v_r`` and
    eqs 23-25 are unchanged (:func:`labriform.body.current_transport`); the kinematics add the
    current, ``d(X, Y)/dt = R(psi) v_r + U``, and the arc length is the path over ground.
    """
    mx = prm[P_MX]
    my = prm[P_MY]
    Vx = (Y[B_PX] - F[fr, F_WX]) / mx
    Vy = (Y[B_PY] - F[fr, F_WY]) / my
    om = (Y[B_H] - F[fr, F_WH]) / prm[P_JZ]
    dx, dy, md = drag_loads(Vx, Vy, om, prm[P_RHO], prm[P_SA], prm[P_CD], prm[P_CL], prm[P_CM],
                            prm[P_LIFT] != 0.0)
    gx, gy, gh = inertial_rates(Vx, Vy, om, F[fr, F_FX], F[fr, F_FY], F[fr, F_M], mx, my)
    G[gr, B_PX] = gx + dx                              # eq 23, momentum form
    G[gr, B_PY] = gy + dy                              # eq 24
    G[gr, B_H] = gh + md                               # eq 25
    psi = Y[B_PSI]
    dX, dY, dpsi = world_velocity(Vx, Vy, om, psi)     # eqs 29-31
    Ux = prm[P_UX]
    Uy = prm[P_UY]
    if Ux != 0.0 or Uy != 0.0:
        dX += Ux                                       # over ground: R(psi) v_r + U
        dY += Uy
        G[gr, B_ARC] = math.sqrt(dX * dX + dY * dY)
    else:
        G[gr, B_ARC] = math.sqrt(Vx * Vx + Vy * Vy)
    G[gr, B_X] = dX
    G[gr, B_Y] = dY
    G[gr, B_PSI] = dpsi
    G[gr, B_WORK] = F[fr, F_PW]
    G[gr, B_THRUST] = F[fr, F_TH]
    G[gr, B_PSIINT] = psi


@kernel(_nrt=False, literals=("coupled",))
def step(ctx, opts, prm, Q, strokes, tau, h, coef, fy, modes, Y, coupled,
          fy_new, Y_new, Fst, Nst, tmp, Gst):
    """One ETDRK4 (fins) / RK4 (body) step of length h from ``tau``; no event handling.

    Held fins stay at their stop. Writes the new fin states ``fy_new[nf, 2]``, body ``Y_new``,
    the stage forcing ``Fst[4, N_CH]`` and the fins' stage hydro terms ``Nst[4, nf]``.
    """
    nf = int(ctx[0])
    lam = tmp[T_LAM:T_LAM + 2]
    ld = tmp[T_LD:T_LD + 2]
    Ys = tmp[T_YS:T_YS + N_BODY]
    # stage 1
    for i in range(nf):
        if modes[i] == FREE:
            lam[i] = fy[i, 0]
            ld[i] = fy[i, 1]
        else:
            lam[i] = prm[P_LMAX] if modes[i] == AT_LIMIT else 0.0
            ld[i] = 0.0
    for k in range(N_BODY):
        Ys[k] = Y[k]
    stage(ctx, opts, prm, Q, strokes, tau, lam, ld, Ys, coupled, Fst, Nst, 0, tmp)
    if coupled:
        body_rhs(Ys, Fst, 0, prm, Gst, 0)
    # stages 2..4: a, b at tau + h/2; c at tau + h
    for st in range(1, 4):
        for i in range(nf):
            if modes[i] != FREE:
                continue
            y0 = fy[i, 0]
            y1 = fy[i, 1]
            if st == 1:
                nn = Nst[0, i]
                b0 = coef[C_EH + 0] * y0 + coef[C_EH + 1] * y1
                b1 = coef[C_EH + 2] * y0 + coef[C_EH + 3] * y1
            elif st == 2:
                nn = Nst[1, i]
                b0 = coef[C_EH + 0] * y0 + coef[C_EH + 1] * y1
                b1 = coef[C_EH + 2] * y0 + coef[C_EH + 3] * y1
            else:
                nn = 2.0 * Nst[2, i] - Nst[0, i]
                # a = the stage-2 state, kept in tmp[T_A + 2 i : T_A + 2 i + 2]
                a0 = tmp[T_A + 2 * i]
                a1 = tmp[T_A + 2 * i + 1]
                b0 = coef[C_EH + 0] * a0 + coef[C_EH + 1] * a1
                b1 = coef[C_EH + 2] * a0 + coef[C_EH + 3] * a1
            lam[i] = b0 + 0.5 * h * coef[C_PHI1H + 0] * nn
            ld[i] = b1 + 0.5 * h * coef[C_PHI1H + 1] * nn
            if st == 1:
                tmp[T_A + 2 * i] = lam[i]
                tmp[T_A + 2 * i + 1] = ld[i]
        if coupled:
            fac = h if st == 3 else 0.5 * h
            for k in range(N_BODY):
                Ys[k] = Y[k] + fac * Gst[st - 1, k]
        ts = tau + (h if st == 3 else 0.5 * h)
        stage(ctx, opts, prm, Q, strokes, ts, lam, ld, Ys, coupled, Fst, Nst, st, tmp)
        if coupled:
            body_rhs(Ys, Fst, st, prm, Gst, st)
    for i in range(nf):
        if modes[i] != FREE:
            fy_new[i, 0] = prm[P_LMAX] if modes[i] == AT_LIMIT else 0.0
            fy_new[i, 1] = 0.0
            continue
        y0 = fy[i, 0]
        y1 = fy[i, 1]
        n1 = Nst[0, i]
        n23 = Nst[1, i] + Nst[2, i]
        n4 = Nst[3, i]
        fy_new[i, 0] = (coef[C_E + 0] * y0 + coef[C_E + 1] * y1
                        + h * (coef[C_B1 + 0] * n1 + 2.0 * coef[C_B23 + 0] * n23
                               + coef[C_B4 + 0] * n4))
        fy_new[i, 1] = (coef[C_E + 2] * y0 + coef[C_E + 3] * y1
                        + h * (coef[C_B1 + 1] * n1 + 2.0 * coef[C_B23 + 1] * n23
                               + coef[C_B4 + 1] * n4))
    h6 = h / 6.0
    if coupled:
        for k in range(N_BODY):
            Y_new[k] = Y[k] + h6 * (Gst[0, k] + 2.0 * Gst[1, k] + 2.0 * Gst[2, k] + Gst[3, k])
    else:
        for k in range(N_BODY):
            Y_new[k] = Y[k]
        Y_new[B_WORK] = Y[B_WORK] + h6 * (Fst[0, F_PW] + 2.0 * Fst[1, F_PW] + 2.0 * Fst[2, F_PW]
                                          + Fst[3, F_PW])
        Y_new[B_THRUST] = Y[B_THRUST] + h6 * (Fst[0, F_TH] + 2.0 * Fst[1, F_TH]
                                              + 2.0 * Fst[2, F_TH] + Fst[3, F_TH])


@kernel(_nrt=False, literals=("coupled",))
def advance(ctx, opts, prm, Q, strokes, forced, tau0, H, coef_reg, fy, modes, Y,
             coupled, track, w, tab, ntab):
    """Advance one regular step [tau0, tau0 + H] of a stroke, handling every event inside.

    ``forced[i]``: fin i is held on its stopper whatever the moment (reset stopper, power
    stroke). ``fy``, ``modes``, ``Y`` are updated in place. ``track[0]`` accumulates the
    largest Lambda while ``track[1]`` is set. When ``tab`` has rows, every sub-step's ``h`` and
    stage forcing are appended to it at row ``ntab[0]``. ``w`` is :func:`new_work`'s scratch.
    """
    nf = int(ctx[0])
    fy_new = w[W_FY]
    Y_new = w[W_Y][0]
    Fst = w[W_F]
    Nst = w[W_N]
    tmp = w[W_TMP][0]
    Gst = w[W_G]
    coef = w[W_COEF][0]
    flex = prm[P_FLEX] != 0.0
    done = 0.0
    it = 0
    while True:
        it += 1
        h = H - done
        if h <= 1e-14 * H:
            break
        tau = tau0 + done
        last = it > MAX_EVENTS_PER_STEP   # chattering guard: finish the step without events
        # a held fin whose moment has turned lifts off now
        if flex:
            for i in range(nf):
                if modes[i] != FREE and not forced[i]:
                    for k in range(nf):
                        tmp[T_KIN + 4 * k + J_G] = 0.0
                    store_fin_kin(prm, strokes, tau, fy, modes, nf, tmp)
                    m = stop_moment(ctx, opts, prm, Q, strokes[i], tau, i, modes[i], Y,
                                     coupled, tmp)
                    if not held(modes[i], m):
                        fy[i, 0] = prm[P_LMAX] if modes[i] == AT_LIMIT else 0.0
                        fy[i, 1] = 0.0
                        modes[i] = FREE
        full_step = done == 0.0
        if full_step:
            cf = coef_reg
        else:
            etd_coefficients(-prm[P_KS] / prm[P_IP], -prm[P_KD] / prm[P_IP], h, coef, w[W_EXPM])
            cf = coef
        step(ctx, opts, prm, Q, strokes, tau, h, cf, fy, modes, Y, coupled, fy_new,
              Y_new, Fst, Nst, tmp, Gst)
        # earliest event in the step
        th_ev = 2.0
        ev_fin = -1
        ev_kind = 0
        if flex and not last:
            for i in range(nf):
                if modes[i] == FREE:
                    l0 = fy[i, 0]
                    d0 = fy[i, 1]
                    l1 = fy_new[i, 0]
                    d1 = fy_new[i, 1]
                    if l1 < 0.0:
                        th = hermite_cross(l0, d0, l1, d1, h, 0.0, 1.0)
                        if th < th_ev:
                            th_ev, ev_fin, ev_kind = th, i, AT_STOP
                    elif l1 > prm[P_LMAX]:
                        th = hermite_cross(l0, d0, l1, d1, h, prm[P_LMAX], -1.0)
                        if th < th_ev:
                            th_ev, ev_fin, ev_kind = th, i, AT_LIMIT
                elif not forced[i]:
                    store_fin_kin(prm, strokes, tau + h, fy_new, modes, nf, tmp)
                    m1 = stop_moment(ctx, opts, prm, Q, strokes[i], tau + h, i,
                                      modes[i], Y_new, coupled, tmp)
                    if not held(modes[i], m1):
                        th = liftoff_time(ctx, opts, prm, Q, strokes, tau, h, i,
                                           modes[i], Y, Y_new, fy, fy_new, modes, coupled, tmp)
                        if th < th_ev:
                            th_ev, ev_fin, ev_kind = th, i, FREE
        if ev_fin >= 0 and th_ev * h < 1e-13 * H:
            th_ev = 0.0
        if ev_fin >= 0 and th_ev > 0.0:
            # redo the step up to the event
            h = th_ev * h
            etd_coefficients(-prm[P_KS] / prm[P_IP], -prm[P_KD] / prm[P_IP], h, coef, w[W_EXPM])
            step(ctx, opts, prm, Q, strokes, tau, h, coef, fy, modes, Y, coupled, fy_new,
                  Y_new, Fst, Nst, tmp, Gst)
        if ev_fin < 0 or th_ev > 0.0:
            # accept (fy_new, Y_new)
            if track[1] != 0.0:
                for i in range(nf):
                    if modes[i] == FREE:
                        lm = hermite_max(fy[i, 0], fy[i, 1], fy_new[i, 0], fy_new[i, 1], h)
                        if lm > track[0]:
                            track[0] = lm
                    elif modes[i] == AT_LIMIT and prm[P_LMAX] > track[0]:
                        track[0] = prm[P_LMAX]
            for i in range(nf):
                fy[i, 0] = fy_new[i, 0]
                fy[i, 1] = fy_new[i, 1]
            for k in range(N_BODY):
                Y[k] = Y_new[k]
            if tab.shape[0] > 0:
                r = ntab[0]
                if r < tab.shape[0]:
                    tab[r, 0] = h
                    for s in range(4):
                        for c in range(N_TAB_CH):
                            tab[r, 1 + N_TAB_CH * s + c] = Fst[s, c]
                ntab[0] = r + 1
            done += h
        if ev_fin >= 0:
            i = ev_fin
            if ev_kind == FREE:
                fy[i, 0] = prm[P_LMAX] if modes[i] == AT_LIMIT else 0.0
                fy[i, 1] = 0.0
                modes[i] = FREE
            else:
                fy[i, 0] = prm[P_LMAX] if ev_kind == AT_LIMIT else 0.0
                fy[i, 1] = 0.0
                # perfectly inelastic impact (DESIGN §3 item 6); stays while pushed on
                store_fin_kin(prm, strokes, tau0 + done, fy, modes, nf, tmp)
                m = stop_moment(ctx, opts, prm, Q, strokes[i], tau0 + done, i, ev_kind,
                                 Y, coupled, tmp)
                if held(ev_kind, m) or forced[i]:
                    modes[i] = ev_kind
                else:
                    modes[i] = FREE
        if ev_fin < 0:
            break


@kernel(_nrt=False)
def segment(prm, seg):
    """Segment ``seg`` of a cycle [k T0, (k+1) T0]: (stroke, tau0, duration, n_steps, offset).

    A cycle starts at mid power stroke (t = 0, DESIGN §2): second half of the power stroke,
    the recovery, then the first half of the next power stroke.
    """
    Tp = prm[P_TP]
    TR = prm[P_TR]
    n_p = int(prm[P_NP])
    n_r = int(prm[P_NR])
    if seg == 0:
        return POWER, 0.5 * Tp, 0.5 * Tp, n_p // 2, 0.0
    if seg == 1:
        return RECOVERY, 0.0, TR, n_r, 0.5 * Tp
    return POWER, 0.0, 0.5 * Tp, n_p // 2, 0.5 * Tp + TR


@kernel
def new_work(nf):
    """Scratch of one design, indexed by the ``W_*`` names of :mod:`.layout`: ``(fin states
    [2, 2], body state [1, N_BODY], stage forcing [4, N_CH], stage hydro terms [4, 2],
    temporaries [1, N_TMP] (offsets ``T_*``), body stage derivatives [4, N_BODY], ETD
    coefficients [1, N_COEF], matrix-exponential scratch EXPM_SCRATCH)``."""
    return (np.zeros((2, 2)), np.zeros((1, N_BODY)), np.zeros((4, N_CH)), np.zeros((4, 2)),
            np.zeros((1, N_TMP)), np.zeros((4, N_BODY)), np.zeros((1, N_COEF)),
            np.zeros(EXPM_SCRATCH))


@kernel
def new_state():
    """Fresh state of one design at t = 0 (DESIGN §2): scratch (:func:`new_work`), fin states
    ``fy [2, 2]`` at rest, both fins held on the stopper (``modes``), the body at rest
    (``Y [N_BODY]``), stroke indices and the forced-reset flags of both fins."""
    return (new_work(2), np.zeros((2, 2)), np.full(2, AT_STOP, dtype=np.int64),
            np.zeros(N_BODY), np.zeros(2, dtype=np.int64), np.zeros(2, dtype=np.bool_))


@kernel
def start_momenta(ctx, opts, prm, Q, strokes, Y, w):
    """Momenta of the body state ``Y`` at t = 0: the body at rest (V = 0) with the fins moving
    at the middle of their first power stroke, so ``P = sum m_p v_c`` and ``H = sum w_h``
    (the momentum form of :func:`body_rhs`, DESIGN §3 item 7). ``strokes`` says which fins
    beat. In an ambient current the body at rest over ground moves at ``v_r = -U`` relative
    to the water (heading 0): ``P = -m U + sum m_p v_c``."""
    F0 = w[W_F]
    lam0 = np.zeros(2)
    stage(ctx, opts, prm, Q, strokes, 0.5 * prm[P_TP], lam0, lam0, Y, False, F0, w[W_N], 0,
          w[W_TMP][0])
    Y[B_PX] = F0[0, F_WX]
    Y[B_PY] = F0[0, F_WY]
    Y[B_H] = F0[0, F_WH]
    if prm[P_UX] != 0.0 or prm[P_UY] != 0.0:
        Y[B_PX] -= prm[P_MX] * prm[P_UX]
        Y[B_PY] -= prm[P_MY] * prm[P_UY]


@kernel(_nrt=False)
def reset_fin(fy, modes, i):
    """The stopper reset of DESIGN §3 item 6 at a power stroke's start: fin ``i`` back on its
    stopper at rest (Lambda = Lambda_dot = 0). The body's momentum variables are continuous
    across it (the impulse is folded into them, see :func:`body_rhs`)."""
    fy[i, 0] = 0.0
    fy[i, 1] = 0.0
    modes[i] = AT_STOP


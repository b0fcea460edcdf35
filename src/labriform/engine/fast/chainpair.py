"""The relative flow with segmented fins, marched whole: fins and body together (issue 10).

Under ``flow = "relative"`` (DESIGN §3 item 12) the fins see the body's motion through the
water, so no orbit of the fin alone exists and the chains and the body are marched together,
stage by stage, through the whole protocol (the rigid engine's :func:`.march.march`): the
body's classical RK4 at the chains' ETDRK4 stage times (:func:`.chainstep.body_stage`,
:func:`.step.body_rhs`), the body's velocity through the water from its momenta less the
fins' (the momentum form, :func:`.step.body_rhs`: ``V = (P - w) / m``) added to every blade
element (:func:`.chain.chain_forces`).

- :func:`.chainmarch.relative_march`: the forward run in still water. The two fins mirror each other, so
  one chain is marched and counted twice, and the body's state is its surge alone.
- :func:`pair_march`: a turn (the left fin beats, the right one rests at 90 deg and feels the
  water) or an ambient current (it breaks the mirror symmetry). The two fins' flows differ:
  both chains are marched, the right one as the mirror image of a left fin that sees the
  body's velocity ``(V_x, -V_y)`` and yaw ``-omega`` (the rigid engine's
  :func:`.loads.stage`), with the planar body (eqs 23-31). An event of either chain -- an
  impact on a stop, a lift-off -- splits the step of both and of the body (the first one in
  the step is taken, then the step goes on). The anchored experiment in a current holds the
  body (heading 0), so both fins see ``-U`` (the rigid engine's reading).

Both are the reference protocol of :mod:`.march` (rest over ground at t = 0 in the middle of
the first power stroke, the fins straight and on their stoppers; the metrics over ``[K T0,
(K + N) T0]``, or the anchored experiment's last cycle from its recovery start).
"""

from __future__ import annotations

import math

import numpy as np

from ...joint import AT_LIMIT, AT_STOP, FREE, HOLD_TOL
from . import layout as K
from .chain import G_N, chain_forces, chain_momenta, mass_matrix
from .chainmarch import (
    IMPACT,
    LIFT,
    MAX_EVENTS,
    R_TIP,
    accumulate,
    falsi_point,
    falsi_update,
    reset_chain,
    tip_of,
    track_step,
    window_start,
)
from .chainstep import (
    add_channels,
    body_end,
    body_stage,
    modal_coefficients,
    modal_end,
    modal_in,
    modal_rates,
    modal_stage,
    new_chain,
    solve_active,
    stop_impulse,
    stop_reaction,
)
from .chainstep import _from_modal as from_modal
from .events import hermite_cross, hermite_state
from .jit import held, kernel, stroke_servo
from .layout import (
    B_H,
    B_PX,
    B_PY,
    EXP_ANCHORED,
    EXP_TURN,
    IDLE,
    MOMENT_FULL,
    N_BODY,
    N_CH,
    O_AOA,
    O_EXPERIMENT,
    O_MOMENT,
    O_NCYCLES,
    O_STOPPER,
    P_AMP,
    P_CP,
    P_FLEX,
    P_JZ,
    P_K,
    P_L1,
    P_LMAX,
    P_MX,
    P_MY,
    P_T0,
    P_TP,
    P_TR,
    P_UX,
    P_UY,
    PATH_MARCH,
    POWER,
    R_LMAX,
    R_THRUST,
    R_WORK,
    STOPPER_RESET,
)
from .march import body_window
from .step import body_rhs, segment

__all__ = ["pair_advance", "pair_march", "pair_momenta", "pair_stage", "pair_step",
           "pair_velocity"]


# ----------------------------------------------------------------------------------------------
# both fins' chains

@kernel(_nrt=False)
def pair_momenta(G, prm, opts, strokes, t, qa, qda, qb, qdb, wsa, wsb):
    """Both fins' momenta along the body's x and y [kg m/s] and their angular momentum about
    the body's centre of mass [kg m^2/s] at time ``t`` into the strokes ``strokes`` (the
    channels ``F_WX, F_WY, F_WH`` of :mod:`.layout`, by :func:`.chain.chain_momenta`; the right
    fin, ``b``, as the left fin's mirror image). Leaves each chain's mass matrix at its ``q`` in
    its scratch ``ws``."""
    cp = prm[P_CP]
    full = opts[O_MOMENT] == MOMENT_FULL
    wx = 0.0
    wy = 0.0
    wh = 0.0
    for i in range(2):
        ws = wsa if i == 0 else wsb
        q = qa if i == 0 else qb
        qd = qda if i == 0 else qdb
        sgn = 1.0 if i == 0 else -1.0
        g, gd, _gdd = stroke_servo(strokes[i], t, prm[P_AMP], prm[P_TP], prm[P_TR])
        mass_matrix(G, prm[P_L1], q, ws[0], ws[4], ws[5])
        px, py, hz = chain_momenta(G, prm, math.cos(g), math.sin(g), gd, q, qd, ws[4])
        wx += px
        wy += sgn * py
        if full:
            wh += sgn * (hz - cp * px)       # about the centre of mass: + (c_p j x P)_z
        else:
            wh += -sgn * cp * px
    return wx, wy, wh


@kernel(_nrt=False)
def pair_velocity(G, prm, opts, strokes, t, qa, qda, qb, qdb, wsa, wsb, Y, coupled):
    """The body's velocity through the water ``(V_x, V_y)`` [m/s] and yaw rate [rad/s] that the
    fins see (body frame): from the body's momenta ``Y`` less the fins' (``coupled``: the
    momentum form of :func:`.step.body_rhs`, the current already in them), else the held body
    (heading 0) in the ambient current, ``(-U_x, -U_y, 0)``. Leaves each chain's mass matrix
    in its scratch (:func:`pair_momenta`)."""
    wx, wy, wh = pair_momenta(G, prm, opts, strokes, t, qa, qda, qb, qdb, wsa, wsb)
    if coupled:
        return ((Y[B_PX] - wx) / prm[P_MX], (Y[B_PY] - wy) / prm[P_MY],
                (Y[B_H] - wh) / prm[P_JZ])
    return -prm[P_UX], -prm[P_UY], 0.0


@kernel(_nrt=False)
def _fin_forces(G, prm, opts, stroke, t, q, qd, ws, sgn, Vx, Vy, om):
    """One chain's :func:`.chain.chain_forces` with the water at the body's velocity as this
    fin sees it (the right fin, ``sgn = -1``, mirrored); its mass matrix must be at ``q``."""
    f, wk, sums, ch = ws[1], ws[4], ws[6], ws[7]
    g, gd, gdd = stroke_servo(stroke, t, prm[P_AMP], prm[P_TP], prm[P_TR])
    chain_forces(G, prm, opts[O_AOA], -1.0 if stroke == POWER else 1.0, math.cos(g),
                 math.sin(g), gd, gdd, q, qd, f, ch, wk, sums, True, Vx, sgn * Vy, sgn * om)


@kernel(_nrt=False)
def pair_stage(G, prm, opts, strokes, t, mode2, wsa, wsb, F, r, Y, coupled):
    """Both chains at one stage (their stage states ``ws[10], ws[11]``): the accelerations
    ``ws[2]`` of each (its active block: Lambda held where the fin is on a stop) and the
    summed body forcing channels ``F[r, :]``."""
    N = int(G[G_N])
    Vx, Vy, om = pair_velocity(G, prm, opts, strokes, t, wsa[10], wsa[11], wsb[10], wsb[11],
                               wsa, wsb, Y, coupled)
    for j in range(N_CH):
        F[r, j] = 0.0
    for i in range(2):
        ws = wsa if i == 0 else wsb
        sgn = 1.0 if i == 0 else -1.0
        _fin_forces(G, prm, opts, strokes[i], t, ws[10], ws[11], ws, sgn, Vx, Vy, om)
        off = 0 if mode2[i] == FREE else 1
        solve_active(ws[0], ws[1], off, N + 1 - off, ws[2], ws[3])
        add_channels(G, opts, prm[P_CP], ws[7], sgn, 1.0, F, r)


@kernel(_nrt=False)
def _system(sysd, free, N):
    """The modal system ``(Phi, Psi, mu, c, off, n)`` of a chain free or held on a stop."""
    if free:
        return sysd[4], sysd[5], sysd[6], sysd[7], 0, N + 1
    return sysd[0], sysd[1], sysd[2], sysd[3], 1, N


@kernel(_nrt=False)
def pair_step(G, prm, opts, strokes, tau, h, mode2, sysd, cfa, cfb, q2, qd2, q12, qd12, Fst,
              wsa, wsb, bd, coupled):
    """One step of length ``h`` from ``tau`` of both chains (ETDRK4 in each one's modal
    coordinates, :func:`.chainstep.chain_step`) and, where ``coupled``, of the body (RK4 at
    the same stage times, ``bd`` as :func:`.chainstep.chain_step`'s); writes ``q12, qd12``
    (rows: left, right fin), ``bd[1]`` and the stage forcing ``Fst[4, N_CH]``. ``cfa, cfb``:
    each chain's ETDRK4 coefficients for ``h`` in its mode."""
    N = int(G[G_N])
    for i in range(2):
        ws = wsa if i == 0 else wsb
        Phi, Psi, mu, cd, off, n = _system(sysd, mode2[i] == FREE, N)
        modal_in(Psi, q2[i], qd2[i], off, n, ws[8])
    for st in range(4):
        for i in range(2):
            ws = wsa if i == 0 else wsb
            Phi, Psi, mu, cd, off, n = _system(sysd, mode2[i] == FREE, N)
            modal_stage(st, h, cfa if i == 0 else cfb, ws[8], ws[9], n)
            from_modal(Phi, ws[8][4], ws[8][5], off, n, q2[i, 0], ws[10], ws[11])
        ts = tau if st == 0 else (tau + h if st == 3 else tau + 0.5 * h)
        if coupled:
            body_stage(bd, st, h)
        pair_stage(G, prm, opts, strokes, ts, mode2, wsa, wsb, Fst, st, bd[6], coupled)
        if coupled:
            body_rhs(bd[6], Fst, st, prm, bd[2:6], st)
        for i in range(2):
            ws = wsa if i == 0 else wsb
            Phi, Psi, mu, cd, off, n = _system(sysd, mode2[i] == FREE, N)
            modal_rates(Psi, ws[2], mu, cd, off, n, ws[8], ws[9], st)
    for i in range(2):
        ws = wsa if i == 0 else wsb
        Phi, Psi, mu, cd, off, n = _system(sysd, mode2[i] == FREE, N)
        modal_end(h, cfa if i == 0 else cfb, ws[8], ws[9], n)
        from_modal(Phi, ws[8][4], ws[8][5], off, n, q2[i, 0], q12[i], qd12[i])
    if coupled:
        body_end(bd, h)


@kernel(_nrt=False)
def _held_moment(G, prm, opts, strokes, t, i, q2, qd2, wsa, wsb, Y, coupled):
    """Net moment on Lambda of chain ``i`` held on its stop [N m] (:func:`.chainmarch.
    held_moment`), the body's velocity from both fins' states ``q2, qd2`` and the body's
    ``Y``."""
    N = int(G[G_N])
    Vx, Vy, om = pair_velocity(G, prm, opts, strokes, t, q2[0], qd2[0], q2[1], qd2[1], wsa,
                               wsb, Y, coupled)
    ws = wsa if i == 0 else wsb
    _fin_forces(G, prm, opts, strokes[i], t, q2[i], qd2[i], ws, 1.0 if i == 0 else -1.0, Vx,
                Vy, om)
    solve_active(ws[0], ws[1], 1, N, ws[2], ws[3])
    return stop_reaction(ws[0], ws[1], ws[2], N + 1)


@kernel
def _liftoff_fraction(G, prm, opts, strokes, tau, h, i, mode, m0, m1, q2, qd2, q12, qd12, wsa,
                      wsb, bd, coupled):
    """Fraction of the step at which held chain ``i``'s net moment at its stop crosses the
    hold threshold (``HOLD_TOL``; ``-HOLD_TOL`` on the upper stop), from ``m0`` (held) at the
    step's start to ``m1`` (not held) at its end: regula falsi (Illinois) on the moment of
    both chains' states on their steps' cubic Hermite interpolants and the body's state
    interpolated linearly (:func:`.chainmarch.liftoff_fraction` for both chains)."""
    N = int(G[G_N])
    sg = 1.0 if mode == AT_STOP else -1.0
    thr = HOLD_TOL if mode == AT_STOP else -HOLD_TOL
    ga = sg * (m0 - thr)
    gb = sg * (m1 - thr)
    if ga > 0.0:
        return 0.0
    qi = np.zeros((2, N + 1))
    qdi = np.zeros((2, N + 1))
    Yi = np.zeros(N_BODY)
    a = 0.0
    b = 1.0
    side = 0
    for _ in range(60):
        c = falsi_point(a, b, ga, gb)
        for r in range(2):
            for j in range(N + 1):
                qi[r, j], qdi[r, j] = hermite_state(q2[r, j], qd2[r, j], q12[r, j], qd12[r, j],
                                                    h, c)
        for k in range(N_BODY):
            Yi[k] = (1.0 - c) * bd[0, k] + c * bd[1, k]
        gc = sg * (_held_moment(G, prm, opts, strokes, tau + c * h, i, qi, qdi, wsa, wsb, Yi,
                                coupled) - thr)
        a, b, ga, gb, side = falsi_update(a, b, ga, gb, side, c, gc)
        if b - a < 1e-12:
            break
    return b


@kernel
def _coefficients(sysd, free, h, N):
    """The ETDRK4 coefficients of a chain free or held for a step ``h`` cut short."""
    if free:
        return modal_coefficients(sysd[6], sysd[7], h, N + 1)
    return modal_coefficients(sysd[2], sysd[3], h, N)


@kernel
def pair_advance(G, prm, opts, strokes, forced2, tau0, H, sysd, cH, cF, q2, qd2, q12, qd12,
                 mode2, acc, track, wsa, wsb, Fst, bd, coupled):
    """Advance both chains (and the body) over one regular step ``[tau0, tau0 + H]`` with
    every event of either chain inside it, as :func:`.chainmarch.chain_advance` does for one:
    the step is cut at the first event in it (an impact of a free fin on a stop, a lift-off
    of a held one), the event applied to its chain, and the step goes on. ``cH, cF``: the
    coefficients of the regular step, held and free; ``forced2``: each fin held whatever the
    moment."""
    N = int(G[G_N])
    flex = prm[P_FLEX] != 0.0
    ev = np.zeros(2, dtype=np.int64)
    tv = np.zeros(2)
    sv = np.zeros(2, dtype=np.int64)
    done = 0.0
    it = 0
    while True:
        it += 1
        h = H - done
        if h <= 1e-14 * H:
            break
        tau = tau0 + done
        last = it > MAX_EVENTS
        for i in range(2):
            if (flex and mode2[i] != FREE and not forced2[i]
                    and not held(mode2[i], _held_moment(G, prm, opts, strokes, tau, i, q2, qd2,
                                                        wsa, wsb, bd[0], coupled))):
                mode2[i] = FREE
        fa = mode2[0] == FREE
        fb = mode2[1] == FREE
        if done == 0.0:
            cfa = cF if fa else cH
            cfb = cF if fb else cH
        else:
            cfa = _coefficients(sysd, fa, h, N)
            cfb = _coefficients(sysd, fb, h, N)
        pair_step(G, prm, opts, strokes, tau, h, mode2, sysd, cfa, cfb, q2, qd2, q12, qd12, Fst,
                  wsa, wsb, bd, coupled)
        # each chain's first event in the step (0: none), at the fraction tv of it
        for i in range(2):
            ev[i] = 0
            tv[i] = 2.0
            sv[i] = AT_STOP
            if not flex or last:
                continue
            if mode2[i] == FREE:
                if q12[i, 0] < 0.0:
                    tv[i] = hermite_cross(q2[i, 0], qd2[i, 0], q12[i, 0], qd12[i, 0], h, 0.0, 1.0)
                    ev[i] = IMPACT
                elif q12[i, 0] > prm[P_LMAX]:
                    tv[i] = hermite_cross(q2[i, 0], qd2[i, 0], q12[i, 0], qd12[i, 0], h,
                                          prm[P_LMAX], -1.0)
                    ev[i] = IMPACT
                    sv[i] = AT_LIMIT
            elif not forced2[i]:
                m1 = _held_moment(G, prm, opts, strokes, tau + h, i, q12, qd12, wsa, wsb, bd[1],
                                  coupled)
                if not held(mode2[i], m1):
                    m0 = _held_moment(G, prm, opts, strokes, tau, i, q2, qd2, wsa, wsb, bd[0],
                                      coupled)
                    tv[i] = _liftoff_fraction(G, prm, opts, strokes, tau, h, i, mode2[i], m0, m1,
                                              q2, qd2, q12, qd12, wsa, wsb, bd, coupled)
                    ev[i] = LIFT
        th = min(tv[0], tv[1])
        any_event = th <= 1.0
        # the events at the first one's time (the mirrored fins' fall together: both are
        # applied, so the two chains stay each other's mirror image to round-off)
        for i in range(2):
            if ev[i] != 0 and tv[i] > th + 1e-12:
                ev[i] = 0
        if any_event and th * h < 1e-13 * H:
            th = 0.0
        if any_event and th > 0.0:
            h = th * h
            cfa = _coefficients(sysd, fa, h, N)
            cfb = _coefficients(sysd, fb, h, N)
            pair_step(G, prm, opts, strokes, tau, h, mode2, sysd, cfa, cfb, q2, qd2, q12, qd12,
                      Fst, wsa, wsb, bd, coupled)
            for i in range(2):
                if ev[i] == IMPACT:
                    q12[i, 0] = 0.0 if sv[i] == AT_STOP else prm[P_LMAX]  # the located crossing
        if not any_event or th > 0.0:
            for i in range(2):
                track_step(G, track, mode2[i], q2[i], qd2[i], q12[i], qd12[i], h)
            accumulate(acc, Fst, h)
            for i in range(2):
                for j in range(N + 1):
                    q2[i, j] = q12[i, j]
                    qd2[i, j] = qd12[i, j]
            if coupled:
                for k in range(N_BODY):
                    bd[0, k] = bd[1, k]
            done += h
        # perfectly inelastic impacts along Lambda, the bending momenta conserved
        # (.chainmarch), then whether each fin stays on its stop (with both impulses applied)
        for i in range(2):
            if ev[i] == IMPACT:
                ws = wsa if i == 0 else wsb
                q2[i, 0] = 0.0 if sv[i] == AT_STOP else prm[P_LMAX]
                mass_matrix(G, prm[P_L1], q2[i], ws[0], ws[4], ws[5])
                acc[2] += stop_impulse(ws[0], qd2[i], N + 1, ws[12], ws[13], ws[3])
        for i in range(2):
            if ev[i] == IMPACT:
                if ((forced2[i] and sv[i] == AT_STOP)
                        or held(sv[i], _held_moment(G, prm, opts, strokes, tau0 + done, i, q2,
                                                    qd2, wsa, wsb, bd[0], coupled))):
                    mode2[i] = sv[i]
                else:
                    mode2[i] = FREE
            elif ev[i] == LIFT:
                mode2[i] = FREE
        if not any_event:
            break


@kernel
def _pair_segment(G, prm, opts, turn, seg, sysd, coefs, q2, qd2, q12, qd12, mode2, acc, track,
                  wsa, wsb, Fst, bd, coupled, strokes, forced2):
    """Segment ``seg`` (:func:`.step.segment`) of a cycle for both fins: the left fin's stroke,
    the right fin's too or, in a turn, its rest at 90 deg (``IDLE``); the reset stopper's
    reset of each beating fin at a power stroke's start."""
    flex = prm[P_FLEX] != 0.0
    reset = opts[O_STOPPER] == STOPPER_RESET
    stroke, tau0, dur, nst, _ = segment(prm, seg)
    for i in range(2):
        strokes[i] = IDLE if (turn and i == 1) else stroke
        forced2[i] = (reset and strokes[i] == POWER) or not flex
        if seg == 2 and reset and flex and strokes[i] == POWER:
            ws = wsa if i == 0 else wsb
            reset_chain(G, prm, q2[i], qd2[i], mode2[i:i + 1], acc, ws)
    H = dur / nst
    cH = coefs[0] if stroke == POWER else coefs[1]
    cF = coefs[2] if stroke == POWER else coefs[3]
    for j in range(nst):
        pair_advance(G, prm, opts, strokes, forced2, tau0 + j * H, H, sysd, cH, cF, q2, qd2,
                     q12, qd12, mode2, acc, track, wsa, wsb, Fst, bd, coupled)


@kernel(_nrt=False)
def _pair_window(G, q2, qd2, mode2, acc, track):
    """:func:`.chainmarch.window_start` over both fins."""
    a0, a1 = window_start(G, q2[0], qd2[0], mode2[0:1], acc, track)
    d, _ = tip_of(G, q2[1], qd2[1])
    track[0] = max(track[0], q2[1, 0])
    track[1] = max(track[1], abs(d))
    return a0, a1


@kernel
def pair_march(G, prm, opts, ws, sysd, coefs, out):
    """Both fins' chains marched with the body over the whole protocol (module notes): a turn
    or a current under ``flow = "relative"``, or the anchored experiment in a current (the
    body held). ``out``: :data:`.layout.OUT_NAMES` plus the tip deflection
    (:data:`.chainmarch.R_TIP`), as :func:`.flexfin.run_design`."""
    N = int(G[G_N])
    exp = opts[O_EXPERIMENT]
    turn = exp == EXP_TURN
    anchored = exp == EXP_ANCHORED
    T0 = prm[P_T0]
    Nw = opts[O_NCYCLES]
    Kc = int(prm[P_K])
    wsb = new_chain(N)
    q2 = np.zeros((2, N + 1))
    qd2 = np.zeros((2, N + 1))
    q12 = np.zeros((2, N + 1))
    qd12 = np.zeros((2, N + 1))
    mode2 = np.full(2, AT_STOP, dtype=np.int64)
    acc = np.zeros(3)
    track = np.zeros(3)
    Fst = np.zeros((4, N_CH))
    strokes = np.zeros(2, dtype=np.int64)
    forced2 = np.zeros(2, dtype=np.bool_)
    bd = np.zeros((7, N_BODY))
    if anchored:
        # the reference protocol: Nw cycles from rest, the last one from its recovery start
        a0 = 0.0
        a1 = 0.0
        for c in range(Nw + 1):
            for seg in range(3):
                if c == Nw and seg == 1:
                    break
                if c == Nw - 1 and seg == 1:
                    a0, a1 = _pair_window(G, q2, qd2, mode2, acc, track)
                _pair_segment(G, prm, opts, False, seg, sysd, coefs, q2, qd2, q12, qd12, mode2,
                              acc, track, ws, wsb, Fst, bd, False, strokes, forced2)
        out[R_LMAX] = track[0]
        out[R_THRUST] = (acc[1] - a1) / T0
        out[R_WORK] = acc[0] - a0
        out[R_TIP] = track[1]
        out[K.R_PATH] = PATH_MARCH
        return
    # at rest over ground (V = 0 through the ground, so -U through the water, heading 0) with
    # the fins moving at mid power stroke (the idle fin at rest): P = w - m U, H = w_h
    # (.step.start_momenta)
    strokes[0] = POWER
    strokes[1] = IDLE if turn else POWER
    wx, wy, wh = pair_momenta(G, prm, opts, strokes, 0.5 * prm[P_TP], q2[0], qd2[0], q2[1],
                              qd2[1], ws, wsb)
    bd[0, B_PX] = wx - prm[P_MX] * prm[P_UX]
    bd[0, B_PY] = wy - prm[P_MY] * prm[P_UY]
    bd[0, B_H] = wh
    Yw0 = np.zeros(N_BODY)
    a0 = 0.0
    a1 = 0.0
    for c in range(Kc + Nw):
        if c == Kc:
            Yw0[:] = bd[0]
            a0, a1 = _pair_window(G, q2, qd2, mode2, acc, track)
        for seg in range(3):
            _pair_segment(G, prm, opts, turn, seg, sysd, coefs, q2, qd2, q12, qd12, mode2, acc,
                          track, ws, wsb, Fst, bd, True, strokes, forced2)
    out[R_LMAX] = track[0]
    out[R_TIP] = track[1]
    out[R_WORK] = (acc[0] - a0) / Nw
    out[R_THRUST] = (acc[1] - a1) / (Nw * T0)
    body_window(bd[0], Yw0, Nw * T0, out)
    out[K.R_PATH] = PATH_MARCH

"""The stepped simulation's kernel: many fish advanced by a control period under commands.

DESIGN §7 item 6. Each fish keeps its whole state between calls; :func:`advance_batch`
advances every fish of a batch by ``duration`` [s] in one call, a ``prange`` over fish with
no work shared between them (a fish's result is bitwise the same whatever the batch;
:func:`advance_serial` is the same on the calling thread).

*Step grid.* A fish's time is cut at each fin's stroke reversals (the two fins follow
independent servo schedules, :mod:`labriform.servo`, whose rules the kernel calls compiled
from the same source); every piece between two cuts is split into equal steps no longer than
the finer of the two fins' steps (:func:`piece_step`: the resolution of
``table.STEP_SETTINGS``; ``max_step`` while both fins rest), and each step is
:func:`.step.advance` (ETDRK4 fins, RK4 body in momentum form, stopper events). The state is
kept on that grid: at an advance's end the fish is observed from a copy carried over the rest
of the step, so the numbers do not depend on how time is cut into advances (one advance of
2 s is bitwise four of 0.5 s). Commands take effect at reversals, which are on the grid; only
a resting fin's start (at the advance's start) cuts it. Both fins are integrated (nf = 2),
except while both rest, held, in the anchored flow (inert: nf = 0, the same numbers).

State layout, per fish ``f`` (arrays of the caller, :class:`labriform.control.Simulation`):

``sv[f, i, :]``
    fin i's servo state (:data:`labriform.servo.SV_NAMES`: current piece, gait, pending
    command, rate-limit record); ``i = 0`` left, ``1`` right.
``fy[f, i, :]``, ``modes[f, i]``
    (Lambda [rad], Lambda_dot [rad/s]) of a free fin, and its contact mode
    (:data:`labriform.joint.FREE`, ``AT_STOP``, ``AT_LIMIT``), at the grid time.
``Y[f, :]``
    the momentum-form body state of :mod:`.step` at the grid time (``B_PX, B_PY, B_H``
    [kg m/s, kg m^2/s], ``B_X, B_Y`` [m], ``B_PSI`` [rad]) and running integrals, where in this
    kernel ``B_WORK`` and ``B_THRUST`` hold the left and right servo's work on its fin [J]
    (:data:`.loads.T_SERVO`), ``B_ARC`` the path length over ground [m], ``B_PSIINT``
    int psi dt [rad s]. With an ambient current the momenta are those of the velocity relative
    to the water (``v_r``, :mod:`.layout`); the caller sets them at a reset (a body at rest
    over ground has ``v_r = -R(psi)^T U``) and adds the current back to the observed velocity.
``clock[f, :]``
    (:data:`N_CLOCK` floats, ``CL_*``) the fish's time since its reset [s], the grid time of
    the state [s], and the current piece of grid (start, end, step [s], steps, steps done).
``fresh[f]``
    1 until the fish's first advance: a fin started then starts as the experiments do at
    t = 0 (body at rest, fins moving, :func:`.step.start_momenta`'s convention); any later
    start conserves momentum (the body takes ``-m_p Δv_c``, DESIGN §3 item 7).
``nreset[f, i]``
    stopper resets of fin i (cumulative).
``obs[f, :]``
    after each call, at the fish's time (:data:`N_OBS` floats, ``O_*``): ``V_x, V_y`` [m/s]
    (relative to the water), omega [rad/s]; gamma_L, gamma_R [rad] and their rates [rad/s]
    (each fin's angle in its own, mirrored, convention); X, Y [m], psi [rad]; Lambda_L,
    Lambda_R [rad]; the left and right servo work [J]; the path length [m].

The scratch (:func:`new_scratch`, one slice per fish, allocated once by the caller) is
:func:`.step.new_work`'s, with ``tmp`` extended by the servo block of :data:`.loads.T_SERVO`,
and a small cache of regular-step ETD coefficients.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from ...joint import AT_LIMIT, AT_STOP, FREE
from .etd import EXPM_SCRATCH, N_COEF, etd_coefficients
from .jit import kernel, piece_end, reversal, wake
from .layout import (B_ARC, B_H, B_PSI, B_PX, B_PY, B_THRUST, B_WORK, B_X, B_Y, F_WH, F_WX, F_WY,
                     FLOW_RELATIVE, IDLE, N_BODY, N_CH, N_TAB, O_FLOW, O_NCHORD, O_NSPAN,
                     O_STOPPER, P_FLEX, P_IP, P_JZ, P_KD, P_KS, P_LMAX, P_MX, P_MY, POWER,
                     RECOVERY, STOPPER_RESET)
from .loads import N_SERVO, T_SERVO, fin_servo, stage
from .step import advance, reset_fin

__all__ = ["CL_T", "N_CACHE", "N_CLOCK", "N_OBS", "O_G", "O_GD", "O_OM", "O_VX", "O_VY",
           "advance_batch", "advance_serial", "new_scratch", "piece_step", "warmup"]

#: the observation row (``obs[f]``, at the fish's time): velocity ``V_x, V_y`` [m/s] (relative
#: to the water), omega [rad/s]; the fins' angles gamma [rad] and rates [rad/s]; the pose X, Y
#: [m], psi [rad]; the feathering angles [rad]; each servo's work [J]; the path length [m]
O_VX, O_VY, O_OM, O_G, O_GD, O_X, O_Y, O_PSI, O_LAM, O_W, O_ARC = 0, 1, 2, 3, 5, 7, 8, 9, 10, 12, 14
N_OBS = 15
#: the clock row (``clock[f]``): the fish's time [s]; the time of the committed state, on the
#: step grid [s]; the current piece of grid (start, end [s], step [s], steps, steps done)
CL_T, CL_TG, CL_A, CL_B, CL_H, CL_M, CL_J = range(7)
N_CLOCK = 7

#: regular-step ETD coefficients cached per fish (a constant command has two or three steps)
N_CACHE = 4

# servo-state offsets (labriform.servo.SV_NAMES), read as compile-time constants
_SV_T0, _SV_MID, _SV_AMP, _SV_T, _SV_PH, _SV_KIND = 0, 2, 3, 4, 5, 6
_SV_PEND, _SV_PREST = 12, 13


@kernel(_nrt=False)
def piece_step(kind, T, n_power, n_recovery, max_step):
    """The regular step [s] of a piece of half-period ``T`` [s]: ``table.STEP_SETTINGS``'s
    resolution (a power stroke of ``T`` in ``max(n_power, 2 ceil(T / (2 max_step)))`` steps,
    made even; a recovery in ``max(n_recovery, ceil(T / max_step))``; ``max_step`` at rest)."""
    if kind == POWER:
        n = max(n_power, 2.0 * math.ceil(T / (2.0 * max_step)))
        n = 2.0 * math.ceil(n / 2.0)
        return T / n
    if kind == RECOVERY:
        return T / max(n_recovery, math.ceil(T / max_step))
    return max_step


@kernel(_nrt=False)
def _piece_start(sv, i, tmp, strokes, forced, fy, modes, nreset, reset, flex, start,
                 relative):
    """Fin ``i``'s current piece: the servo block of ``tmp``, its stroke code, whether the
    stopper holds it and, where the piece ``start``s now, the reset stopper's reset at a power
    stroke's start (DESIGN §3 item 6; the body's momentum is continuous across it).

    A resting fin in the anchored flow feels no load (gamma_dot = 0): its net moment on the
    stop is exactly 0, so it is held whatever, and is marked so (no lift-off checks)."""
    o = T_SERVO + N_SERVO * i
    tmp[o] = sv[i, _SV_T0]
    tmp[o + 1] = sv[i, _SV_MID]
    tmp[o + 2] = sv[i, _SV_AMP]
    tmp[o + 3] = sv[i, _SV_T]
    tmp[o + 4] = sv[i, _SV_PH]
    kind = int(sv[i, _SV_KIND])
    strokes[i] = kind
    forced[i] = (reset and kind == POWER) or not flex or (kind == IDLE and not relative)
    if start and reset and kind == POWER and modes[i] != AT_STOP:
        reset_fin(fy, modes, i)
        nreset[i] += 1.0


@kernel
def _observe(ctx, opts, prm, Q, strokes, t, fy, modes, Y, w, obs):
    """``obs`` at time ``t`` from the state ``(fy, modes, Y)`` (:data:`N_OBS` layout): the body
    velocity ``V = (P - w) / m`` (the fins' momenta ``w`` of one stage evaluation), each fin's
    servo angle and rate, the pose, feathering angles, servo work and path length."""
    F = w[2]
    tmp = w[4][0]
    lam = np.zeros(2)
    ld = np.zeros(2)
    for i in range(2):
        if modes[i] == FREE:
            lam[i] = fy[i, 0]
            ld[i] = fy[i, 1]
        elif modes[i] == AT_LIMIT:
            lam[i] = prm[P_LMAX]
    stage(ctx, opts, prm, Q, strokes, t, lam, ld, Y, False, F, w[3], 0, tmp)
    obs[O_VX] = (Y[B_PX] - F[0, F_WX]) / prm[P_MX]
    obs[O_VY] = (Y[B_PY] - F[0, F_WY]) / prm[P_MY]
    obs[O_OM] = (Y[B_H] - F[0, F_WH]) / prm[P_JZ]
    for i in range(2):
        g, gd, _ = fin_servo(prm, strokes[i], i, t, tmp)
        obs[O_G + i] = g
        obs[O_GD + i] = gd
        obs[O_LAM + i] = lam[i]
    obs[O_X] = Y[B_X]
    obs[O_Y] = Y[B_Y]
    obs[O_PSI] = Y[B_PSI]
    obs[O_W] = Y[B_WORK]
    obs[O_W + 1] = Y[B_THRUST]
    obs[O_ARC] = Y[B_ARC]


@kernel
def advance_fish(prm, opts, Q, duration, limit, steps, sv, fy, modes, Y, clock, fresh, nreset,
                 obs, w, coef, lastH):
    """Advance one fish by ``duration`` [s] (module notes); ``w`` its scratch tuple; ``coef``
    ``[N_CACHE, N_COEF]`` a cache of regular-step ETD coefficients, for the steps ``lastH[:N_CACHE]``
    (``lastH[N_CACHE]``: the slot to fill next; a pure function of the step, so the cache never
    changes a number)."""
    relative = opts[O_FLOW] == FLOW_RELATIVE
    reset = opts[O_STOPPER] == STOPPER_RESET
    flex = prm[P_FLEX] != 0.0
    ctx = np.array([2.0, 1.0, 1.0 if relative else 0.0])
    strokes = np.zeros(2, dtype=np.int64)
    forced = np.zeros(2, dtype=np.bool_)
    track = np.zeros(2)
    notab = np.zeros((0, N_TAB))
    ntab = np.zeros(1, dtype=np.int64)
    tmp = w[4][0]
    a21 = -prm[P_KS] / prm[P_IP]
    a22 = -prm[P_KD] / prm[P_IP]
    t = clock[CL_T]
    t_end = t + duration
    tol = 1e-12 * max(1.0, abs(t_end))
    for i in range(2):
        _piece_start(sv, i, tmp, strokes, forced, fy, modes, nreset, reset, flex, False,
                     relative)
    if sv[0, _SV_KIND] == IDLE or sv[1, _SV_KIND] == IDLE:
        woke = False
        for i in range(2):
            if sv[i, _SV_KIND] == IDLE and sv[i, _SV_PEND] != 0.0 and sv[i, _SV_PREST] == 0.0:
                woke = True
        if woke:
            # a fin starts now, at t: the state committed at the grid time is carried to t
            # (a command's cut of the step grid), and the grid restarts from t
            hp = t - clock[CL_TG]
            if hp > tol:
                etd_coefficients(a21, a22, hp, w[6][0], w[7])
                advance(ctx, opts, prm, Q, strokes, forced, clock[CL_TG], hp, w[6][0], fy,
                        modes, Y, True, track, w, notab, ntab)
            clock[CL_TG] = t
            clock[CL_J] = clock[CL_M]
        started = False
        for i in range(2):
            st = wake(sv[i], t)
            started = started or st
            _piece_start(sv, i, tmp, strokes, forced, fy, modes, nreset, reset, flex, st,
                         relative)
        if started and fresh[0] != 0:
            # the experiments' start (DESIGN §2): the body keeps its velocity (at rest) with
            # the fins moving, P += w (the resting fins carried no momentum before)
            lam0 = np.zeros(2)
            stage(ctx, opts, prm, Q, strokes, t, lam0, lam0, Y, False, w[2], w[3], 0, tmp)
            Y[B_PX] += w[2][0, F_WX]
            Y[B_PY] += w[2][0, F_WY]
            Y[B_H] += w[2][0, F_WH]
    fresh[0] = 0
    while True:
        if clock[CL_J] >= clock[CL_M]:
            # at the end of a piece of the grid (a breakpoint): the reversals there, then the
            # next piece of grid, to the next reversal of either fin (one step at rest)
            tg = clock[CL_TG]
            for i in range(2):
                if piece_end(sv[i]) <= tg + 1e-12 * max(1.0, abs(tg)):
                    reversal(sv[i], limit)
                    _piece_start(sv, i, tmp, strokes, forced, fy, modes, nreset, reset, flex,
                                 True, relative)
            h = steps[2]
            for i in range(2):
                hi = piece_step(strokes[i], sv[i, _SV_T], steps[0], steps[1], steps[2])
                h = min(h, hi)
            b = min(piece_end(sv[0]), piece_end(sv[1]))
            if b == math.inf:
                b = tg + h
            m = max(1, int(math.ceil((b - tg) / h - 1e-9)))  # noqa: RUF046 (numba)
            clock[CL_A] = tg
            clock[CL_B] = b
            clock[CL_H] = (b - tg) / m
            clock[CL_M] = m
            clock[CL_J] = 0
        # both fins resting, held, in the anchored flow: inert (no load, no momentum), so the
        # body coasts alone (the same numbers: their terms are exact zeros)
        idle = (not relative and strokes[0] == IDLE and strokes[1] == IDLE
                and modes[0] == AT_STOP and modes[1] == AT_STOP)
        ctx[0] = 0.0 if idle else 2.0
        H = clock[CL_H]
        j = clock[CL_J]
        tn = clock[CL_B] if j + 1 >= clock[CL_M] else clock[CL_A] + (j + 1) * H
        if tn > t_end + tol:
            break
        c = -1
        for q in range(N_CACHE):
            if lastH[q] == H:
                c = q
        if c < 0:
            c = int(lastH[N_CACHE])
            etd_coefficients(a21, a22, H, coef[c], w[7])
            lastH[c] = H
            lastH[N_CACHE] = (c + 1) % N_CACHE
        advance(ctx, opts, prm, Q, strokes, forced, clock[CL_A] + j * H, H, coef[c], fy, modes,
                Y, True, track, w, notab, ntab)
        clock[CL_J] = j + 1
        clock[CL_TG] = tn
    clock[CL_T] = t_end
    hp = t_end - clock[CL_TG]
    if hp > tol:
        # observed at t_end from a copy carried over the rest of the step: the committed state
        # stays on the grid, so the numbers do not depend on how time is cut into advances
        fyc = fy.copy()
        mc = modes.copy()
        Yc = Y.copy()
        etd_coefficients(a21, a22, hp, w[6][0], w[7])
        advance(ctx, opts, prm, Q, strokes, forced, clock[CL_TG], hp, w[6][0], fyc, mc, Yc,
                True, track, w, notab, ntab)
        _observe(ctx, opts, prm, Q, strokes, t_end, fyc, mc, Yc, w, obs)
    else:
        _observe(ctx, opts, prm, Q, strokes, t_end, fy, modes, Y, w, obs)


@kernel(parallel=True)
def advance_batch(prm, opts, Q, duration, limit, steps, sv, fy, modes, Y, clock, fresh, nreset,
                  obs, FY, YN, FST, NST, TMP, GST, COEFW, EXPM, COEF, LASTH):
    """Advance every fish of the batch by ``duration`` [s], in parallel (module notes).

    ``prm`` the design row shared by all fish (``table.design_table``), ``opts`` its option
    vector, ``Q`` its quadrature table; ``limit`` the servo rate limit [rad/s] (0: none);
    ``steps = (n_power, n_recovery, max_step)``. The upper-case arrays are the fish's scratch
    (first index the fish): :func:`.step.new_work`'s parts, ``COEF[f]`` the cache of
    regular-step coefficients and ``LASTH[f]`` the steps they are for (:func:`advance_fish`).
    """
    for f in prange(sv.shape[0]):
        w = (FY[f], YN[f], FST[f], NST[f], TMP[f], GST[f], COEFW[f], EXPM[f])
        advance_fish(prm, opts, Q, duration, limit, steps, sv[f], fy[f], modes[f], Y[f],
                     clock[f], fresh[f:f + 1], nreset[f], obs[f], w, COEF[f], LASTH[f])


@kernel
def advance_serial(prm, opts, Q, duration, limit, steps, sv, fy, modes, Y, clock, fresh, nreset,
                   obs, FY, YN, FST, NST, TMP, GST, COEFW, EXPM, COEF, LASTH):
    """:func:`advance_batch` on the calling thread (small batches: no thread start-up cost;
    the same numbers)."""
    for f in range(sv.shape[0]):
        w = (FY[f], YN[f], FST[f], NST[f], TMP[f], GST[f], COEFW[f], EXPM[f])
        advance_fish(prm, opts, Q, duration, limit, steps, sv[f], fy[f], modes[f], Y[f],
                     clock[f], fresh[f:f + 1], nreset[f], obs[f], w, COEF[f], LASTH[f])


def new_scratch(n: int) -> tuple[np.ndarray, ...]:
    """The scratch of ``n`` fish for :func:`advance_batch`: ``(FY, YN, FST, NST, TMP, GST,
    COEFW, EXPM, COEF, LASTH)`` (module notes), allocated once per batch."""
    return (np.zeros((n, 2, 2)), np.zeros((n, 1, N_BODY)), np.zeros((n, 4, N_CH)),
            np.zeros((n, 4, 2)), np.zeros((n, 1, T_SERVO + 2 * N_SERVO)),
            np.zeros((n, 4, N_BODY)), np.zeros((n, 1, N_COEF)), np.zeros((n,) + EXPM_SCRATCH),
            np.zeros((n, N_CACHE, N_COEF)), np.zeros((n, N_CACHE + 1)))


def warmup() -> None:
    """Compile (or load) both entry points: one short advance of one fish at rest on each
    (:mod:`.warm` runs this in a child process, entry ``"stepping"``)."""
    from ...params import Fish, Gait, ModelOptions
    from ...servo import N_SV, rest_state
    from .loads import quad_nodes
    from .table import _leggauss, design_table
    P, opts = design_table({}, 1, fish=Fish(), gait=Gait(), options=ModelOptions(),
                           experiment="forward")
    prm = np.ascontiguousarray(P[0])
    xs, ws = _leggauss(int(opts[O_NSPAN]))
    xc, wc = _leggauss(int(opts[O_NCHORD]))
    Q = quad_nodes(prm, xs, ws, xc, wc)
    for run in (advance_serial, advance_batch):
        sv = np.zeros((1, 2, N_SV))
        rest_state(sv[0, 0], 0.0)
        rest_state(sv[0, 1], 0.0)
        run(prm, opts, Q, 0.01, 0.0, np.array([24.0, 48.0, 0.01]), sv, np.zeros((1, 2, 2)),
            np.full((1, 2), AT_STOP, dtype=np.int64), np.zeros((1, N_BODY)),
            np.zeros((1, N_CLOCK)),
            np.ones(1, dtype=np.int64), np.zeros((1, 2)), np.zeros((1, N_OBS)),
            *new_scratch(1))

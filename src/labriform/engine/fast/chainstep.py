"""The segmented flexible fin's numerics, compiled: one step of the chain's equations of motion.

The equations (Lagrange in Kane's form, the water, the stopper) are :mod:`.chain`'s; the
driver that marches the chain to its periodic orbit and drives the body is :mod:`.flexfin`.

Numerics
--------
The bending modes are stiff (the paper's fin's first one near 14 Hz, the highest of N
segments growing as ~N^2) and the hinge dampers of the high modes stiffer still. The step is
ETDRK4 (Cox & Matthews, as :mod:`.etd` for the rigid joint) in the modal coordinates of the
chain straight, ``q = Phi x`` with ``Phi^T M_0 Phi = 1``, ``Phi^T K Phi = diag(mu)`` (``M_0 =
M(theta = 0)``, ``K = diag(K_S, k_1 .. k_N)``): each mode's linear part ``x_ddot = -mu x -
c x_dot`` (``c`` the diagonal of ``Phi^T D Phi``, exact for the bending dampers, whose matrix is
``kappa_f`` times the bending stiffness) is integrated exactly by :func:`.etd.etd_coefficients`,
and the rest -- the mass matrix's change with the bending, the water, the servo-driven
inertia, the off-diagonal damping -- is the nonlinear term, evaluated from the full equations
at each stage. With the stopper holding Lambda the same is done for the bending block alone.

The stage's kernels here and in :mod:`.chain` are compiled with :data:`.jit.FASTMATH`
(reassociation, fused multiply-adds, no signed zeros; NaNs and infinities kept): deterministic for a
given build, as the blade-element sums that first used it, and ~3.5 % off an N = 4 map's time
(measured A/B in one process; results moved by <= 4e-14 relative). The rigid fin's kernels,
whose results the regression corpus fixes bitwise, keep strict arithmetic.
"""

from __future__ import annotations

import math

import numpy as np

from .chain import (
    B_K,
    C_FX,
    C_FY,
    C_HZ,
    C_MST,
    C_PW,
    C_TZ,
    C_WX,
    C_WY,
    G_N,
    G_SEG,
    G_STRIP,
    N_CC,
    N_WK,
    SB,
    chain_forces,
    chain_momenta,
    mass_matrix,
)
from .etd import (
    C_B1,
    C_B4,
    C_B23,
    C_E,
    C_EH,
    C_PHI1H,
    EXPM_SCRATCH,
    N_COEF,
    etd_coefficients,
)
from .jit import FASTMATH, kernel, stroke_servo
from .layout import (
    B_PX,
    F_FX,
    F_FY,
    F_M,
    F_PW,
    F_TH,
    F_WH,
    F_WX,
    F_WY,
    MOMENT_FULL,
    N_BODY,
    N_CH,
    O_AOA,
    O_MOMENT,
    P_AMP,
    P_CP,
    P_KS,
    P_L1,
    P_MX,
    P_TP,
    P_TR,
)
from .step import body_rhs

__all__ = [
    "add_channels",
    "body_end",
    "body_stage",
    "body_surge",
    "chain_step",
    "energy",
    "eval_stage",
    "modal_coefficients",
    "modal_end",
    "modal_in",
    "modal_rates",
    "modal_stage",
    "modal_system",
    "new_chain",
    "solve_active",
    "stop_impulse",
    "stop_reaction",
]


# ----------------------------------------------------------------------------------------------
# linear algebra on the active block (no allocation)

@kernel(fastmath=FASTMATH, _nrt=False)
def solve_active(Mm, f, off, n, x, Lw):
    """Solve ``Mm[off:, off:] x[off:] = f[off:]`` (``n`` unknowns, Cholesky in ``Lw``); ``x[:off]
    = 0``. ``off = 1`` is the chain held on its stopper (Lambda fixed), ``0`` the free one.

    ``Lw``'s diagonal holds the reciprocals of the factor's: ``n`` divisions instead of
    ``n (n + 3) / 2``, which the solve waits on one after another (N = 4, in a loop: 58 ns
    against 165, measured)."""
    for i in range(off):
        x[i] = 0.0
    for i in range(n):
        for j in range(i + 1):
            s = Mm[off + i, off + j]
            for k in range(j):
                s -= Lw[i, k] * Lw[j, k]
            if i == j:
                Lw[i, i] = 1.0 / math.sqrt(s) if s > 0.0 else 1e300
            else:
                Lw[i, j] = s * Lw[j, j]
    for i in range(n):
        s = f[off + i]
        for k in range(i):
            s -= Lw[i, k] * x[off + k]
        x[off + i] = s * Lw[i, i]
    for i in range(n - 1, -1, -1):
        s = x[off + i]
        for k in range(i + 1, n):
            s -= Lw[k, i] * x[off + k]
        x[off + i] = s * Lw[i, i]


@kernel(_nrt=False)
def stop_reaction(Mm, f, qdd, n1):
    """Net moment pushing a held chain off its stopper [N m] (``-`` the stop's reaction),
    ``f_Lambda - sum_j M_Lambda,j theta_ddot_j`` with the held accelerations ``qdd``; the fin
    stays while it is ``<= HOLD_TOL`` (:func:`labriform.joint.held`)."""
    r = f[0]
    for j in range(1, n1):
        r -= Mm[0, j] * qdd[j]
    return r


@kernel(_nrt=False)
def stop_impulse(Mm, qd, n1, rhs, dx, Lw):
    """An impulse along Lambda only (reset or impact, DESIGN §7 item 4): ``Lambda_dot := 0``
    with the bending momenta conserved, ``theta_dot += M_thth^-1 M_thLambda Lambda_dot``.
    Returns the kinetic energy removed, ``1/2 Lambda_dot^2 (M_LL - M_Lth M_thth^-1 M_thL)``."""
    Ld = qd[0]
    if Ld == 0.0:
        return 0.0
    rhs[0] = 0.0
    for j in range(1, n1):
        rhs[j] = Mm[j, 0] * Ld
    solve_active(Mm, rhs, 1, n1 - 1, dx, Lw)
    schur = Mm[0, 0]
    for j in range(1, n1):
        qd[j] += dx[j]
        schur -= Mm[0, j] * dx[j] / Ld
    qd[0] = 0.0
    return 0.5 * Ld * Ld * schur


@kernel
def modal_system(M0, Kd, Dd, off, n):
    """Modal coordinates of the straight chain's active block (module notes): ``(Phi, Psi,
    mu, c)`` with ``q = Phi x``, ``x = Psi q`` (``Psi = Phi^T M_0``), ``Phi^T M_0 Phi = 1``,
    ``Phi^T K Phi = diag(mu)`` and ``c`` the diagonal of ``Phi^T D Phi``. ``Kd, Dd``: the
    diagonal stiffness and damping of all N + 1 coordinates."""
    Ms = np.ascontiguousarray(M0[off:off + n, off:off + n])
    Lc = np.linalg.cholesky(Ms)
    Li = np.linalg.inv(Lc)
    A = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += Li[i, k] * Kd[off + k] * Li[j, k]
            A[i, j] = s
    mu, U = np.linalg.eigh(A)
    Phi = np.ascontiguousarray(Li.T) @ np.ascontiguousarray(U)
    Psi = np.ascontiguousarray(Phi.T) @ Ms
    cd = np.zeros(n)
    for i in range(n):
        mu[i] = max(mu[i], 0.0)
        s = 0.0
        for j in range(n):
            s += Phi[j, i] * Phi[j, i] * Dd[off + j]
        cd[i] = s
    return Phi, Psi, mu, cd


@kernel
def modal_coefficients(mu, cd, h, n):
    """ETDRK4 coefficients (:func:`.etd.etd_coefficients`) of each mode for the step ``h``."""
    coef = np.zeros((max(n, 1), N_COEF))
    scratch = np.zeros(EXPM_SCRATCH)
    for i in range(n):
        etd_coefficients(-mu[i], -cd[i], h, coef[i], scratch)
    return coef


@kernel
def new_chain(N):
    """Scratch of one chain: ``(Mm, f, qdd, Lw, wk, eg, sums, ch, X, Nst, qs, qds, rhs, dx)``."""
    n1 = N + 1
    return (np.zeros((n1, n1)), np.zeros(n1), np.zeros(n1), np.zeros((n1, n1)),
            np.zeros((max(N, 1), N_WK)), np.zeros((n1, 6)), np.zeros(8), np.zeros(N_CC),
            np.zeros((6, n1)), np.zeros((4, n1)), np.zeros(n1), np.zeros(n1), np.zeros(n1),
            np.zeros(n1))


@kernel(_nrt=False)
def body_surge(G, prm, cg, sg, gd, q, qd, wk, mult, coupled, pxb):
    """The body's surge velocity through the water [m/s] that the fins see: ``(P_x - w_x) /
    m_x`` (the momentum form of :func:`.step.body_rhs`, ``w_x`` both fins' momenta, ``mult``
    times the left one's) where ``coupled`` (``flow = "relative"``), else 0."""
    if not coupled:
        return 0.0
    return (pxb - mult * chain_momenta(G, prm, cg, sg, gd, q, qd, wk)[0]) / prm[P_MX]


@kernel(fastmath=FASTMATH, _nrt=False, inline="always")
def add_channels(G, opts, cp, ch, sgn, mult, F, r):
    """Add one fin's body forcing channels to ``F[r, :]`` (:mod:`.layout`) from its
    :func:`.chain.chain_forces` channels ``ch``: ``mult = 2`` is the mirrored pair (one fin
    counted twice; the lateral and yaw channels cancel and are left alone), else ``sgn`` is
    +1 for the left fin and -1 for the right one (its mirror image: lateral components and z
    moments change sign)."""
    Fx = ch[C_FX]
    F[r, F_FX] += mult * Fx
    F[r, F_WX] += mult * ch[C_WX]
    F[r, F_PW] += mult * max(0.0, ch[C_PW])
    F[r, F_TH] += mult * Fx
    if mult != 2.0:
        F[r, F_FY] += sgn * ch[C_FY]
        F[r, F_WY] += sgn * ch[C_WY]
        if opts[O_MOMENT] == MOMENT_FULL:
            F[r, F_M] += sgn * (ch[C_TZ] - cp * Fx)
            if G[G_STRIP] != 0.0:
                F[r, F_M] += sgn * ch[C_MST]
            F[r, F_WH] += sgn * (ch[C_HZ] - cp * ch[C_WX])
        else:
            F[r, F_M] += -sgn * cp * Fx
            F[r, F_WH] += -sgn * cp * ch[C_WX]


@kernel(fastmath=FASTMATH, _nrt=False)
def eval_stage(G, prm, opts, stroke, gd, gdd, cg, sg, free, qs, qds, ws, F, r, mult, coupled,
               pxb):
    """Everything at one stage: the accelerations ``qdd`` (in ``ws``) and the body forcing
    channels ``F[r, :]`` (:mod:`.layout`; ``mult = 2``: the mirrored pair, one fin counted
    twice). The servo at the stage's time: its rate and acceleration ``gd, gdd`` [rad/s,
    rad/s^2], ``cg, sg`` the cosine and sine of its angle. ``coupled``: the fins see the
    body's surge, from its momentum ``pxb`` [kg m/s] at this stage (:func:`body_surge`)."""
    Mm, f, qdd, Lw, wk, eg, sums, ch, _X, _Nst, _qa, _qb, _rhs, _dx = ws
    N = int(G[G_N])
    mass_matrix(G, prm[P_L1], qs, Mm, wk, eg)
    ssign = -1.0 if stroke == 0 else 1.0
    ub = body_surge(G, prm, cg, sg, gd, qs, qds, wk, mult, coupled, pxb)
    chain_forces(G, prm, opts[O_AOA], ssign, cg, sg, gd, gdd, qs, qds, f, ch, wk, sums, True,
                 ub, 0.0, 0.0)
    off = 0 if free else 1
    solve_active(Mm, f, off, N + 1 - off, qdd, Lw)
    for j in range(N_CH):
        F[r, j] = 0.0
    add_channels(G, opts, prm[P_CP], ch, 1.0, mult, F, r)


@kernel(fastmath=FASTMATH, _nrt=False)
def _from_modal(Phi, xs, vs, off, n, lam_held, q, qd):
    """``q = Phi x``, ``qd = Phi v`` on the active block; ``q[0] = lam_held``, ``qd[0] = 0``
    first (overwritten where Lambda is active, ``off = 0``)."""
    q[0] = lam_held
    qd[0] = 0.0
    for j in range(n):
        s0 = 0.0
        s1 = 0.0
        for i in range(n):
            s0 += Phi[j, i] * xs[i]
            s1 += Phi[j, i] * vs[i]
        q[off + j] = s0
        qd[off + j] = s1


# the ETDRK4 step's pieces, shared by one chain's step and the two chains' (.chainpair); inlined
# into their callers by numba (as calls the default map was ~15 % slower, measured)
@kernel(fastmath=FASTMATH, _nrt=False, inline="always")
def modal_in(Psi, q, qd, off, n, X):
    """The step's start in modal coordinates, ``X[0] = Psi q``, ``X[1] = Psi qd`` (the active
    block from ``off``)."""
    x0 = X[0]
    v0 = X[1]
    for i in range(n):
        s0 = 0.0
        s1 = 0.0
        for j in range(n):
            s0 += Psi[i, j] * q[off + j]
            s1 += Psi[i, j] * qd[off + j]
        x0[i] = s0
        v0[i] = s1


@kernel(fastmath=FASTMATH, _nrt=False, inline="always")
def modal_stage(st, h, coef, X, Nst, n):
    """ETDRK4's stage ``st`` (0..3) state ``X[4], X[5]`` from the step's start ``X[0:2]``,
    the first stage's ``X[2:4]`` and the nonlinear terms ``Nst`` of the stages before."""
    x0 = X[0]
    v0 = X[1]
    xa = X[2]
    va = X[3]
    xs = X[4]
    vs = X[5]
    if st == 0:
        for i in range(n):
            xs[i] = x0[i]
            vs[i] = v0[i]
        return
    for i in range(n):
        c = coef[i]
        if st < 3:
            nn = Nst[st - 1, i]
            b0 = c[C_EH + 0] * x0[i] + c[C_EH + 1] * v0[i]
            b1 = c[C_EH + 2] * x0[i] + c[C_EH + 3] * v0[i]
        else:
            nn = 2.0 * Nst[2, i] - Nst[0, i]
            b0 = c[C_EH + 0] * xa[i] + c[C_EH + 1] * va[i]
            b1 = c[C_EH + 2] * xa[i] + c[C_EH + 3] * va[i]
        xs[i] = b0 + 0.5 * h * c[C_PHI1H + 0] * nn
        vs[i] = b1 + 0.5 * h * c[C_PHI1H + 1] * nn
        if st == 1:
            xa[i] = xs[i]
            va[i] = vs[i]


@kernel(fastmath=FASTMATH, _nrt=False, inline="always")
def modal_rates(Psi, qdd, mu, cd, off, n, X, Nst, st):
    """Stage ``st``'s nonlinear term ``Nst[st] = Psi qdd + mu x + c v`` (the full
    accelerations less the modes' linear part) at the stage state ``X[4], X[5]``."""
    xs = X[4]
    vs = X[5]
    for i in range(n):
        s0 = 0.0
        for j in range(n):
            s0 += Psi[i, j] * qdd[off + j]
        Nst[st, i] = s0 + mu[i] * xs[i] + cd[i] * vs[i]


@kernel(fastmath=FASTMATH, _nrt=False, inline="always")
def modal_end(h, coef, X, Nst, n):
    """ETDRK4's end of step into ``X[4], X[5]``."""
    x0 = X[0]
    v0 = X[1]
    xs = X[4]
    vs = X[5]
    for i in range(n):
        c = coef[i]
        n1_ = Nst[0, i]
        n23 = Nst[1, i] + Nst[2, i]
        n4 = Nst[3, i]
        xs[i] = (c[C_E + 0] * x0[i] + c[C_E + 1] * v0[i]
                 + h * (c[C_B1 + 0] * n1_ + 2.0 * c[C_B23 + 0] * n23 + c[C_B4 + 0] * n4))
        vs[i] = (c[C_E + 2] * x0[i] + c[C_E + 3] * v0[i]
                 + h * (c[C_B1 + 1] * n1_ + 2.0 * c[C_B23 + 1] * n23 + c[C_B4 + 1] * n4))


@kernel(_nrt=False, inline="always")
def body_stage(bd, st, h):
    """The body's RK4 stage state ``bd[6]`` from ``bd[0]`` and the stage derivatives
    ``bd[2:6]`` (:func:`chain_step`)."""
    fb = 0.0 if st == 0 else (h if st == 3 else 0.5 * h)
    for k in range(N_BODY):
        bd[6, k] = bd[0, k] + (fb * bd[1 + st, k] if st > 0 else 0.0)


@kernel(_nrt=False, inline="always")
def body_end(bd, h):
    """The body's RK4 step into ``bd[1]``."""
    for k in range(N_BODY):
        bd[1, k] = bd[0, k] + h / 6.0 * (bd[2, k] + 2.0 * bd[3, k] + 2.0 * bd[4, k] + bd[5, k])


@kernel(fastmath=FASTMATH, _nrt=False)
def chain_step(G, prm, opts, stroke, tau, h, free, Phi, Psi, mu, cd, coef, q, qd, q1, qd1,
               Fst, mult, ws, bd):
    """One ETDRK4 step of length ``h`` from ``tau`` into stroke ``stroke`` in the modal
    coordinates of the active block (module notes); writes ``q1, qd1`` and the stage forcing
    ``Fst[4, N_CH]``. ``free``: Lambda is a coordinate; else it is held at ``q[0]`` (a stop's
    angle).

    ``bd`` (7, N_BODY): the body marched with the chain (``flow = "relative"``; no rows: not
    coupled): ``bd[0]`` its state at ``tau``, ``bd[1]`` written at ``tau + h``, ``bd[2:6]``
    its stage derivatives, ``bd[6]`` the stage state. Its classical RK4 takes the chain's
    stage times (``tau``, two at ``tau + h/2``, ``tau + h``) and forcing, as the rigid
    engine's coupled march does (:func:`.step.step`)."""
    coupled = bd.shape[0] > 0
    _Mm, _f, qdd, _Lw, _wk, _eg, _sums, _ch, X, Nst, qs, qds, _rhs, _dx = ws
    N = int(G[G_N])
    off = 0 if free else 1
    n = N + 1 - off
    modal_in(Psi, q, qd, off, n, X)
    gd = 0.0
    gdd = 0.0
    cg = 1.0
    sg = 0.0
    for st in range(4):
        modal_stage(st, h, coef, X, Nst, n)
        # held: Lambda at the stop's angle (0 or max_feathering); free: from the modes
        _from_modal(Phi, X[4], X[5], off, n, q[0], qs, qds)
        if st != 2:
            # (stages 1 and 2 share their time, tau + h/2, and so the servo)
            ts = tau if st == 0 else (tau + h if st == 3 else tau + 0.5 * h)
            g, gd, gdd = stroke_servo(stroke, ts, prm[P_AMP], prm[P_TP], prm[P_TR])
            cg = math.cos(g)
            sg = math.sin(g)
        pxb = 0.0
        if coupled:
            body_stage(bd, st, h)
            pxb = bd[6, B_PX]
        eval_stage(G, prm, opts, stroke, gd, gdd, cg, sg, free, qs, qds, ws, Fst, st, mult,
                   coupled, pxb)
        if coupled:
            body_rhs(bd[6], Fst, st, prm, bd[2:6], st)
        modal_rates(Psi, qdd, mu, cd, off, n, X, Nst, st)
    modal_end(h, coef, X, Nst, n)
    if coupled:
        body_end(bd, h)
    _from_modal(Phi, X[4], X[5], off, n, q[0], q1, qd1)


@kernel(_nrt=False)
def energy(G, prm, q, qd, ws):
    """Kinetic plus spring energy [J] of the chain with the servo at rest (free-vibration
    tests): ``1/2 qd^T M qd + 1/2 K_S Lambda^2 + sum 1/2 k theta^2``."""
    Mm, _f, _qdd, _Lw, wk, eg, _sums, _ch, _X, _Nst, _qs, _qds, _rhs, _dx = ws
    N = int(G[G_N])
    mass_matrix(G, prm[P_L1], q, Mm, wk, eg)
    e = 0.5 * prm[P_KS] * q[0] * q[0]
    for i in range(N + 1):
        for j in range(N + 1):
            e += 0.5 * qd[i] * Mm[i, j] * qd[j]
    for s in range(N):
        e += 0.5 * G[G_SEG + SB * s + B_K] * q[s + 1] * q[s + 1]
    return e

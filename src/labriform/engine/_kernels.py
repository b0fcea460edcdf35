"""Compiled (numba) kernels of the fast batched engine; see :mod:`labriform.engine.fast`.

Everything here takes flat float arrays (SI) so that numba can compile it once and cache it
(``cache=True``). One design is one row of a parameter table (:data:`PARAM_NAMES`); a batch is
evaluated by :func:`run_batch`, a ``prange`` loop over designs with no work shared between
designs, so a design's result is bitwise the same whatever batch or chunk it is part of.

Numerics (DESIGN §4)
--------------------
*Fin.* The feathering equation (eq 17, DESIGN §3 item 5) is split into its linear part and the
hydrodynamic moment::

    d/dt (Lambda, Lambda_dot) = A (Lambda, Lambda_dot) + (0, m.M_hp / I_p),
    A = [[0, 1], [-K_S / I_p, -K_D / I_p]].

The linear part is integrated exactly by the exponential Runge-Kutta scheme ETDRK4 of Cox &
Matthews (2002, J. Comput. Phys. 176, 430), with ``phi``-functions of ``A h`` from one 5x5
matrix exponential (Al-Mohy & Higham's augmented matrix). The damper of a stiff joint (JF4 as
printed: ``I_p / K_D`` ~ 0.5 ms) then costs nothing in step size: the step is set by the
stroke, not by the joint. With ``A = 0`` ETDRK4 is the classical RK4.

*Body.* The fin's inertial load ``-m_p a_c`` and the impulses ``-m_p Δv_c`` at resets and
impacts (DESIGN §3 item 7) are folded into momentum variables that are continuous across every
jump::

    P_x = m_x V_x + sum m_p v_cx,   P_y = m_y V_y + sum m_p v_cy,   H = J_z omega + sum w_h,

with ``w_h = -(±c_p) m_p v_cx`` (eq 19) or ``(rho_c x m_p v_c)_z`` (option ``body_moment=
"full"``, ``rho_c`` the fin centre's position from the centre of mass), so that
``dP_x/dt = m_y V_y omega + sum F_hp,x + drag_x`` etc. need no fin accelerations. The body is
advanced by classical RK4 on the same stages as the fin's ETDRK4 (stage times 0, 1/2, 1/2, 1).

*Events.* Steps end on every stroke change. Within a step, an impact on a stop (Lambda = 0
moving down, or the optional upper stop) is located on the step's cubic Hermite interpolant
and the step is redone up to it; a held fin's lift-off (the net moment at the stop crossing
``HOLD_TOL``) is located by bisection. Local maxima of Lambda are taken from the Hermite
interpolant.

*Periodic shortcut.* In the anchored flow with the reset stopper the fin restarts from rest at
every power stroke, so its loads are an exactly periodic function of time: one cycle is
integrated per design (:func:`_fin_cycle_table`), storing the four stage values of the body
forcing per step, and the body's RK4 is then replayed over that table for as many cycles as
needed, or its periodic orbit is found by Newton's method on the cycle map. Replaying the
table is the same discrete scheme as marching fins and body together (tested to roundoff).

*Transient.* The reference protocol starts from rest and measures after ``ceil(30 s / T0)``
cycles; a slow design has not settled by then. The steady state is used only when the
contraction of the cycle map at its fixed point, ``lambda``, makes the remainder of the
transient, ``~2 |V*| lambda^K`` for quadratic drag, smaller than :data:`TRANSIENT_TOL`;
otherwise the protocol is integrated cycle by cycle over the table.

*Blade elements.* The element velocity is affine in the span and chord coordinates, so the
eq-11 sums reduce to eight scalar quadrature sums (:func:`_quad_sums`, vectorised with
``fastmath`` reassociation: deterministic for a given build, independent of the batch).
The ``aoa="signed"`` reading takes ``sin(alpha) = v.n' / |v_mn|`` (``alpha = atan2``, the
branch continuous in the velocity), as :mod:`labriform.hydro` does.

*Performance notes.* Functions on the hot path that allocate nothing are compiled with
``_nrt=False``: numba otherwise increfs and decrefs every array argument of every call
(atomic operations), which cost more than the physics of a stage. Scratch arrays are
allocated once per design (:func:`_new_work`) and passed down.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..joint import AT_LIMIT, AT_STOP, FREE, HOLD_TOL

# ----------------------------------------------------------------------------------------------
# layout of the per-design parameter row
PARAM_NAMES = ("rho", "C_n_max", "S", "C", "l1", "m_p", "I_p", "K_S", "K_D", "lam_max",
               "flexible", "m_x", "m_y", "J_z", "S_A", "C_D", "C_L", "C_M", "c_p", "mass",
               "freq", "amplitude", "pr", "T0", "T_p", "T_R", "valid", "k_settle", "n_p", "n_r")
(P_RHO, P_CN, P_S, P_C, P_L1, P_MP, P_IP, P_KS, P_KD, P_LMAX, P_FLEX, P_MX, P_MY, P_JZ, P_SA,
 P_CD, P_CL, P_CM, P_CP, P_MASS, P_FREQ, P_AMP, P_PR, P_T0, P_TP, P_TR, P_OK, P_K, P_NP,
 P_NR) = range(len(PARAM_NAMES))
N_PARAM = len(PARAM_NAMES)

# layout of the integer option vector
(O_STOPPER, O_AOA, O_FLOW, O_MOMENT, O_EXPERIMENT, O_NCYCLES, O_NSPAN, O_NCHORD,
 O_METHOD) = range(9)
N_OPT = 9
STOPPER_RESET, STOPPER_CONTACT = 0, 1
AOA_PAPER, AOA_SIGNED, AOA_3D = 0, 1, 2
FLOW_ANCHORED, FLOW_RELATIVE = 0, 1
MOMENT_PAPER, MOMENT_FULL = 0, 1
EXP_FORWARD, EXP_TURN, EXP_ANCHORED = 0, 1, 2
METHOD_AUTO, METHOD_INTEGRATE = 0, 1  # auto: periodic shortcut where exact; integrate: always march

# layout of the output row
OUT_NAMES = ("speed", "fin_work", "thrust", "max_lambda", "dpsi", "arc", "duration", "path",
             "lambda_cycle", "newton_iters")
(R_SPEED, R_WORK, R_THRUST, R_LMAX, R_DPSI, R_ARC, R_DUR, R_PATH, R_LAMC, R_NEWTON) = range(
    len(OUT_NAMES))
N_OUT = len(OUT_NAMES)
#: how a design was computed (output ``path``)
PATH_STEADY, PATH_TRANSIENT, PATH_MARCH, PATH_INVALID = 0.0, 1.0, 2.0, 3.0

# strokes
POWER, RECOVERY, IDLE = 0, 1, 2

# forcing channels of one stage (summed over fins, body frame)
F_FX, F_FY, F_M, F_WX, F_WY, F_WH, F_PW, F_TH = range(8)
N_CH = 8
# body state (momentum form) and running integrals
B_PX, B_PY, B_H, B_X, B_Y, B_PSI, B_WORK, B_THRUST, B_ARC, B_PSIINT = range(10)
N_BODY = 10

#: a transient counts as decayed when its estimated remainder at the window start is below this
#: fraction of the steady state (the metrics' tolerances are 1e-3 and coarser)
TRANSIENT_TOL = 1e-8
NEWTON_MAXIT = 30
MAX_EVENTS_PER_STEP = 40
_CACHE = True


# ----------------------------------------------------------------------------------------------
# ETDRK4 coefficients from the augmented matrix exponential

@njit(cache=_CACHE, _nrt=False)
def _matmul(A, B, n, C):
    """``C = A B`` for n x n matrices (C distinct from A and B)."""
    for i in range(n):
        for j in range(n):
            C[i, j] = 0.0
        for k in range(n):
            a = A[i, k]
            if a != 0.0:
                for j in range(n):
                    C[i, j] += a * B[k, j]


@njit(cache=_CACHE, _nrt=False)
def _expm(W, n, work):
    """exp(W) of an n x n matrix (n <= 5) by scaling and squaring with a degree-14 Taylor
    polynomial; ``work`` is a (20, 5) scratch array; the result is left in ``work[5:5 + n, :n]``.
    """
    nrm = 0.0
    for j in range(n):
        s = 0.0
        for i in range(n):
            s += abs(W[i, j])
        nrm = max(nrm, s)
    sq = 0
    while nrm > 0.25:
        nrm *= 0.5
        sq += 1
    scale = 0.5 ** sq
    X = work[0:n, :n]
    E = work[5:5 + n, :n]
    T = work[10:10 + n, :n]
    U = work[15:15 + n, :n]
    for i in range(n):
        for j in range(n):
            X[i, j] = W[i, j] * scale
            E[i, j] = 1.0 if i == j else 0.0
            T[i, j] = E[i, j]
    for k in range(1, 15):
        _matmul(T, X, n, U)
        inv = 1.0 / k
        for i in range(n):
            for j in range(n):
                T[i, j] = U[i, j] * inv
                E[i, j] += T[i, j]
    for _ in range(sq):
        _matmul(E, E, n, U)
        for i in range(n):
            for j in range(n):
                E[i, j] = U[i, j]


@njit(cache=_CACHE, _nrt=False)
def etd_coefficients(a21, a22, h, out, work):
    """ETDRK4 coefficients for ``A = [[0, 1], [a21, a22]]`` and step ``h`` into ``out[16]``.

    ``out[0:4]`` = exp(A h) (row-major), ``out[4:8]`` = exp(A h / 2), ``out[8:10]`` =
    ``phi1(A h/2) e2``, ``out[10:12]`` = ``(phi1 - 3 phi2 + 4 phi3)(A h) e2``, ``out[12:14]`` =
    ``(phi2 - 2 phi3)(A h) e2``, ``out[14:16]`` = ``(-phi2 + 4 phi3)(A h) e2``: the nonlinear
    term of the fin equation is ``(0, n)``, so only the phi-functions' second columns matter.
    The phi-functions come from one exponential of the augmented matrix
    ``[[A h, e2, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [0, 0, 0, 0]]`` (Al-Mohy & Higham 2011).
    ``work`` is a (25, 5) scratch array.
    """
    W = work[20:25, :]
    for i in range(5):
        for j in range(5):
            W[i, j] = 0.0
    W[0, 1] = h
    W[1, 0] = a21 * h
    W[1, 1] = a22 * h
    W[1, 2] = 1.0
    W[2, 3] = 1.0
    W[3, 4] = 1.0
    _expm(W, 5, work[0:20, :])
    E = work[5:10, :]
    out[0] = E[0, 0]
    out[1] = E[0, 1]
    out[2] = E[1, 0]
    out[3] = E[1, 1]
    for r in range(2):
        p1, p2, p3 = E[r, 2], E[r, 3], E[r, 4]
        out[10 + r] = p1 - 3.0 * p2 + 4.0 * p3
        out[12 + r] = p2 - 2.0 * p3
        out[14 + r] = -p2 + 4.0 * p3
    for i in range(5):
        for j in range(5):
            W[i, j] = 0.0
    W[0, 1] = 0.5 * h
    W[1, 0] = a21 * 0.5 * h
    W[1, 1] = a22 * 0.5 * h
    W[1, 2] = 1.0
    _expm(W, 3, work[0:20, :])
    E2 = work[5:8, 0:3]
    out[4] = E2[0, 0]
    out[5] = E2[0, 1]
    out[6] = E2[1, 0]
    out[7] = E2[1, 1]
    out[8] = E2[0, 2]
    out[9] = E2[1, 2]


# ----------------------------------------------------------------------------------------------
# servo, fin loads, body loads

@njit(cache=_CACHE, _nrt=False)
def servo(stroke, tau, A, T_p, T_R):
    """``(gamma, gamma_dot, gamma_ddot)`` at time ``tau`` into a stroke (DESIGN §3 item 14)."""
    if stroke == POWER:
        w = math.pi / T_p
        c = math.cos(w * tau)
        s = math.sin(w * tau)
        return 0.5 * math.pi - A * c, A * w * s, A * w * w * c
    if stroke == RECOVERY:
        w = math.pi / T_R
        c = math.cos(w * tau)
        s = math.sin(w * tau)
        return 0.5 * math.pi + A * c, -A * w * s, -A * w * w * c
    return 0.5 * math.pi, 0.0, 0.0


_FASTMATH = {"reassoc", "contract", "nsz"}  # lets LLVM vectorise the quadrature sums


@njit(cache=_CACHE, fastmath=_FASTMATH, _nrt=False)
def _quad_sums(Q, An, Bn, Un, Am, Bm, Um, AA, BB, UU, AB2, AU2, BU2, aoa, ssign, S, o):
    """Blade-element sums over the quadrature points for an element velocity ``R A + c B + U``.

    With ``kk = sin(alpha) |v| w`` (the eq-11 weight without ``-rho C_n_max / 2``), writes
    ``S = [sum kk, sum kk R, sum kk c, sum kk R^2, sum kk R c, sum kk c^2, sum kk c v.n,
    sum kk |v|^2]`` at ``S[o:o + 8]``. ``Q`` rows: ``R = l1 + s``, ``c``, ``R^2``, ``R c``,
    ``c^2``, ``w``.
    """
    S1 = 0.0
    SR = 0.0
    Sc = 0.0
    SRR = 0.0
    SRc = 0.0
    Scc = 0.0
    Scn = 0.0
    Sv2 = 0.0
    n = Q.shape[1]
    for k in range(n):
        R = Q[0, k]
        c = Q[1, k]
        vn = R * An + c * Bn + Un
        vm = R * Am + c * Bm + Um
        v2 = max(0.0, Q[2, k] * AA + Q[4, k] * BB + UU + Q[3, k] * AB2 + R * AU2 + c * BU2)
        h2 = vn * vn + vm * vm
        if aoa == AOA_3D:
            kk = Q[5, k] * abs(vn)                       # sin(alpha) = |v.n| / |v|
        elif aoa == AOA_PAPER:
            kk = Q[5, k] * abs(vn) * math.sqrt(v2 / h2) if h2 > 0.0 else 0.0
        else:
            # signed: sin(atan2(v.n', v.m)) = ssign v.n / |v_mn| (labriform.hydro._sin_alpha)
            kk = Q[5, k] * ssign * vn * math.sqrt(v2 / h2) if h2 > 0.0 else 0.0
        S1 += kk
        SR += kk * R
        Sc += kk * c
        SRR += kk * Q[2, k]
        SRc += kk * Q[3, k]
        Scc += kk * Q[4, k]
        Scn += kk * c * vn
        Sv2 += kk * v2
    S[o + 0] = S1
    S[o + 1] = SR
    S[o + 2] = Sc
    S[o + 3] = SRR
    S[o + 4] = SRc
    S[o + 5] = Scc
    S[o + 6] = Scn
    S[o + 7] = Sv2


@njit(cache=_CACHE, _nrt=False)
def fin_loads(cg, sg, gd, cL, sL, ld, locked, vbx, vby, om, moving, ssign, prm, Q, aoa, buf,
              o):
    """Loads on a left fin, as :func:`labriform.hydro.fin_loads` (eqs 11-15, DESIGN §3 1-5).

    ``buf[o:o + 5]`` receives ``(F_x, F_y, m.M_hp, P_water, moment_cm)``; ``buf[o + 5:o + 13]``
    is scratch for the quadrature sums. ``(cg, sg)``: cos, sin of
    gamma; ``(cL, sL)`` of Lambda; ``locked``: Lambda = Lambda_dot = 0. ``(vbx, vby, om)`` is
    the body motion seen in the left fin's frame (flow="relative"; ``moving`` False is the
    anchored flow). A fin at rest on its stopper in the anchored flow takes the closed form of
    :func:`labriform.hydro.locked_loads` (any ``aoa`` reading: alpha = 90 deg there).

    Notes
    -----
    The element velocity of eq 12 (with DESIGN §3 item 4), plus the body's in the relative
    flow, is affine in the element's span and chord coordinates: with ``R = l1 + s``,
    ``v = R A + c B + U``, ``A = (gd + om) dm/dgamma``, ``B = (gd + om) dp/dgamma +
    Lambda_dot dp/dLambda``, ``U = (V_x - om c_p, V_y, 0)``. So the total force, the
    feathering moment (eq 15), the power and the moment about the servo axis are fixed
    combinations of eight scalar quadrature sums (:func:`_quad_sums`) -- the same integrals as
    the reference, summed in another order.
    """
    rho = prm[P_RHO]
    cn = prm[P_CN]
    cp = prm[P_CP]
    if locked and not moving:
        a = prm[P_L1]
        b = a + prm[P_S]
        Q2 = (b * b * b - a * a * a) / 3.0
        Q3 = (b * b * b * b - a * a * a * a) / 4.0
        k = 0.5 * rho * cn * prm[P_C] * gd * abs(gd)
        Fx = k * Q2 * sg
        tz = -k * Q3
        buf[o + 0] = Fx
        buf[o + 1] = -k * Q2 * cg
        buf[o + 2] = -0.5 * prm[P_C] * k * Q2
        buf[o + 3] = -gd * tz
        buf[o + 4] = tz - cp * Fx
        return
    ge = gd + om if moving else gd
    # frame (eqs 8-10) and derivatives
    nx, ny, nz = sg * cL, -cg * cL, -sL
    mgx, mgy = -sg, cg                              # dm/dgamma
    pgx, pgy = -cg * sL, -sg * sL                   # dp/dgamma
    plx, ply, plz = -sg * cL, cg * cL, sL           # dp/dLambda = -n
    Ax, Ay = ge * mgx, ge * mgy
    Bx, By, Bz = ge * pgx + ld * plx, ge * pgy + ld * ply, ld * plz
    if moving:
        Ux, Uy = vbx - om * cp, vby
    else:
        Ux, Uy = 0.0, 0.0
    An = Ax * nx + Ay * ny
    Bn = Bx * nx + By * ny + Bz * nz
    Un = Ux * nx + Uy * ny
    Am = Ax * cg + Ay * sg
    Bm = Bx * cg + By * sg
    Um = Ux * cg + Uy * sg
    AA = Ax * Ax + Ay * Ay
    BB = Bx * Bx + By * By + Bz * Bz
    UU = Ux * Ux + Uy * Uy
    AB2 = 2.0 * (Ax * Bx + Ay * By)
    AU2 = 2.0 * (Ax * Ux + Ay * Uy)
    BU2 = 2.0 * (Bx * Ux + By * Uy)
    _quad_sums(Q, An, Bn, Un, Am, Bm, Um, AA, BB, UU, AB2, AU2, BU2, aoa, ssign, buf, o + 5)
    K0 = -0.5 * rho * cn
    Fx = K0 * (Ax * buf[o + 6] + Bx * buf[o + 7] + Ux * buf[o + 5])
    Fy = K0 * (Ay * buf[o + 6] + By * buf[o + 7] + Uy * buf[o + 5])
    # r = R m + c p: z moment of r x v about the servo axis, term by term
    px, py = -sg * sL, cg * sL
    mA = cg * Ay - sg * Ax
    mB = cg * By - sg * Bx
    pA = px * Ay - py * Ax
    pB = px * By - py * Bx
    mU = cg * Uy - sg * Ux
    pU = px * Uy - py * Ux
    tz = K0 * (mA * buf[o + 8] + (mB + pA) * buf[o + 9] + pB * buf[o + 10] + mU * buf[o + 6] + pU * buf[o + 7])
    buf[o + 0] = Fx
    buf[o + 1] = Fy
    buf[o + 2] = -K0 * buf[o + 11]
    buf[o + 3] = -K0 * buf[o + 12]
    buf[o + 4] = tz - cp * Fx


@njit(cache=_CACHE, _nrt=False)
def body_loads(Vx, Vy, om, prm):
    """Body drag, lift and yaw damping ``(f_x, f_y, M_D)``, as :func:`labriform.body.body_loads`."""
    V2 = Vx * Vx + Vy * Vy
    q = 0.5 * prm[P_RHO] * V2 * prm[P_SA]
    MD = -prm[P_CM] * om * abs(om)
    sgn = -1.0 if Vx < 0.0 else 1.0
    if Vy == 0.0:
        return sgn * (-q * prm[P_CD]), 0.0, MD
    if Vx == 0.0:
        beta = math.copysign(0.5 * math.pi, Vy)
    else:
        beta = math.atan(Vy / Vx)
    FD = q * prm[P_CD]
    FL = q * prm[P_CL] * beta
    cb = math.cos(beta)
    sb = math.sin(beta)
    return sgn * (-FD * cb + FL * sb), sgn * (-FD * sb - FL * cb), MD


@njit(cache=_CACHE, _nrt=False)
def body_rhs(Y, F, fr, prm, G, gr):
    """Time derivative ``G[gr]`` of the momentum-form body state ``Y`` under forcing ``F[fr]``."""
    mx = prm[P_MX]
    my = prm[P_MY]
    Vx = (Y[B_PX] - F[fr, F_WX]) / mx
    Vy = (Y[B_PY] - F[fr, F_WY]) / my
    om = (Y[B_H] - F[fr, F_WH]) / prm[P_JZ]
    dx, dy, md = body_loads(Vx, Vy, om, prm)
    G[gr, B_PX] = my * Vy * om + F[fr, F_FX] + dx      # eq 23, momentum form
    G[gr, B_PY] = -mx * Vx * om + F[fr, F_FY] + dy     # eq 24
    G[gr, B_H] = F[fr, F_M] + md                       # eq 25
    psi = Y[B_PSI]
    if psi == 0.0:
        c, s = 1.0, 0.0
    else:
        c = math.cos(psi)
        s = math.sin(psi)
    G[gr, B_X] = Vx * c - Vy * s                   # eqs 29-31
    G[gr, B_Y] = Vy * c + Vx * s
    G[gr, B_PSI] = om
    G[gr, B_WORK] = F[fr, F_PW]
    G[gr, B_THRUST] = F[fr, F_TH]
    G[gr, B_ARC] = math.sqrt(Vx * Vx + Vy * Vy)
    G[gr, B_PSIINT] = psi


# ----------------------------------------------------------------------------------------------
# one design: the fins' stage evaluation and a step with events

@njit(cache=_CACHE, _nrt=False)
def _fin_centre(cg, sg, gd, cL, sL, ld, prm):
    """Velocity and position ``(v_cx, v_cy, r_cx, r_cy)`` of the fin centre (s=S/2, c=C/2)."""
    Rc = prm[P_L1] + 0.5 * prm[P_S]
    cc = 0.5 * prm[P_C]
    vcx = -Rc * gd * sg + cc * (-gd * cg * sL - ld * sg * cL)
    vcy = Rc * gd * cg + cc * (-gd * sg * sL + ld * cg * cL)
    return vcx, vcy, Rc * cg - cc * sg * sL, Rc * sg + cc * cg * sL


@njit(cache=_CACHE, _nrt=False)
def _trig(lam):
    if lam == 0.0:
        return 1.0, 0.0
    return math.cos(lam), math.sin(lam)


@njit(cache=_CACHE, _nrt=False)
def _stage(ctx, opts, prm, Q, strokes, tau, lam, ld, Y, coupled, F, Nn, r, tmp):
    """Evaluate all fins at one stage: forcing channels ``F[r]``, hydro terms ``Nn[r] = M/I_p``.

    ``ctx``: ``[nf, mult, relative]``; fin ``i`` has stroke ``strokes[i]`` at time ``tau`` into
    it and stage state ``(lam[i], ld[i])``; ``Y`` the body's stage state (used only when
    ``coupled``). Fin 0 is the left fin, fin 1 the right (mirror image). ``mult = 2`` stands
    for a mirror-symmetric pair (one fin computed, counted twice): the lateral force, the yaw
    moment and their momenta cancel exactly and are left at 0.
    """
    nf = int(ctx[0])
    mult = ctx[1]
    sym = mult == 2.0
    relative = ctx[2] != 0.0
    mp = prm[P_MP]
    cp = prm[P_CP]
    full = opts[O_MOMENT] == MOMENT_FULL
    A = prm[P_AMP]
    for j in range(N_CH):
        F[r, j] = 0.0
    # fin-centre kinematics first: the body velocity needs them
    for i in range(nf):
        g, gd, _ = servo(strokes[i], tau, A, prm[P_TP], prm[P_TR])
        cg = math.cos(g)
        sg = math.sin(g)
        cL, sL = _trig(lam[i])
        vcx, vcy, rcx, rcy = _fin_centre(cg, sg, gd, cL, sL, ld[i], prm)
        tmp[4 * i + 0] = cg
        tmp[4 * i + 1] = sg
        tmp[4 * i + 2] = cL
        tmp[4 * i + 3] = sL
        tmp[24 + i] = gd
        F[r, F_WX] += mult * mp * vcx
        if sym:
            continue
        sgn = 1.0 if i == 0 else -1.0
        F[r, F_WY] += sgn * mp * vcy
        if full:
            F[r, F_WH] += sgn * mp * (rcx * vcy - (cp + rcy) * vcx)
        else:
            F[r, F_WH] += -sgn * cp * mp * vcx
    Vx = 0.0
    Vy = 0.0
    om = 0.0
    moving = False
    if relative and coupled:
        Vx = (Y[B_PX] - F[r, F_WX]) / prm[P_MX]
        Vy = (Y[B_PY] - F[r, F_WY]) / prm[P_MY]
        om = (Y[B_H] - F[r, F_WH]) / prm[P_JZ]
        moving = Vx != 0.0 or Vy != 0.0 or om != 0.0
    for i in range(nf):
        sgn = 1.0 if i == 0 else -1.0
        ssign = -1.0 if strokes[i] == POWER else 1.0
        fin_loads(tmp[4 * i], tmp[4 * i + 1], tmp[24 + i], tmp[4 * i + 2], tmp[4 * i + 3], ld[i],
                  lam[i] == 0.0 and ld[i] == 0.0, Vx, sgn * Vy, sgn * om, moving, ssign, prm, Q,
                  opts[O_AOA], tmp, 80)
        Nn[r, i] = tmp[82] / prm[P_IP]
        F[r, F_FX] += mult * tmp[80]
        F[r, F_PW] += mult * max(0.0, tmp[83])
        F[r, F_TH] += mult * tmp[80]
        if sym:
            continue
        F[r, F_FY] += sgn * tmp[81]
        if full:
            F[r, F_M] += sgn * tmp[84]
        else:
            F[r, F_M] += -sgn * cp * tmp[80]


@njit(cache=_CACHE, _nrt=False)
def _stop_moment(ctx, opts, prm, Q, stroke, tau, i, mode, Y, coupled, tmp):
    """Net feathering moment on fin ``i`` at rest on the stop of ``mode`` (N m).

    In the relative flow the body velocity is formed with this fin at rest on the stop and the
    other fins as stored by :func:`_store_fin_kin`.
    """
    lam_s = prm[P_LMAX] if mode == AT_LIMIT else 0.0
    g, gd, _ = servo(stroke, tau, prm[P_AMP], prm[P_TP], prm[P_TR])
    cg = math.cos(g)
    sg = math.sin(g)
    cL, sL = _trig(lam_s)
    relative = ctx[2] != 0.0
    Vx = 0.0
    Vy = 0.0
    om = 0.0
    moving = False
    if relative and coupled:
        wx = 0.0
        wy = 0.0
        wh = 0.0
        mult = ctx[1]
        for k in range(int(ctx[0])):
            if k == i:
                gk, gdk, lk, ldk = g, gd, lam_s, 0.0
            else:
                gk, gdk, lk, ldk = tmp[16 + 4 * k], tmp[17 + 4 * k], tmp[18 + 4 * k], tmp[19 + 4 * k]
            cgk = math.cos(gk)
            sgk = math.sin(gk)
            cLk, sLk = _trig(lk)
            vcx, vcy, rcx, rcy = _fin_centre(cgk, sgk, gdk, cLk, sLk, ldk, prm)
            sgn = 1.0 if k == 0 else -1.0
            wx += mult * prm[P_MP] * vcx
            if mult == 2.0:
                continue
            wy += sgn * prm[P_MP] * vcy
            if opts[O_MOMENT] == MOMENT_FULL:
                wh += sgn * prm[P_MP] * (rcx * vcy - (prm[P_CP] + rcy) * vcx)
            else:
                wh += -sgn * prm[P_CP] * prm[P_MP] * vcx
        Vx = (Y[B_PX] - wx) / prm[P_MX]
        Vy = (Y[B_PY] - wy) / prm[P_MY]
        om = (Y[B_H] - wh) / prm[P_JZ]
        moving = Vx != 0.0 or Vy != 0.0 or om != 0.0
    sgn = 1.0 if i == 0 else -1.0
    fin_loads(cg, sg, gd, cL, sL, 0.0, lam_s == 0.0, Vx, sgn * Vy, sgn * om, moving,
              -1.0 if stroke == POWER else 1.0, prm, Q, opts[O_AOA], tmp, 80)
    return tmp[82] - prm[P_KS] * lam_s


@njit(cache=_CACHE, _nrt=False)
def _held(mode, m):
    if mode == AT_STOP:
        return m <= HOLD_TOL
    return m >= -HOLD_TOL


@njit(cache=_CACHE, _nrt=False)
def _hermite(y0, d0, y1, d1, h, th):
    t2 = th * th
    t3 = t2 * th
    return ((2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + th) * h * d0 + (-2 * t3 + 3 * t2) * y1
            + (t3 - t2) * h * d1)


@njit(cache=_CACHE, _nrt=False)
def _hermite_cross(y0, d0, y1, d1, h, level, sgn):
    """First theta in (0, 1] where the Hermite cubic passes ``level``.

    ``sgn = +1``: going below it (impact on the stopper); ``-1``: going above it (upper stop).
    The cubic is at or on the near side of ``level`` at 0 and past it at 1.
    """
    lo = 0.0
    hi = 1.0
    for k in range(1, 9):        # the first of possibly several crossings
        th = k / 8.0
        if sgn * (_hermite(y0, d0, y1, d1, h, th) - level) < 0.0:
            hi = th
            lo = (k - 1) / 8.0
            break
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if sgn * (_hermite(y0, d0, y1, d1, h, mid) - level) < 0.0:
            hi = mid
        else:
            lo = mid
        if hi - lo < 1e-15:
            break
    return 0.5 * (lo + hi)


@njit(cache=_CACHE, _nrt=False)
def _hermite_max(y0, d0, y1, d1, h):
    """Largest value of the Hermite cubic on [0, 1] where its slope turns from + to -."""
    # derivative (per unit theta): a th^2 + b th + c
    a = 6 * y0 + 3 * h * d0 - 6 * y1 + 3 * h * d1
    b = -6 * y0 - 4 * h * d0 + 6 * y1 - 2 * h * d1
    c = h * d0
    best = max(y0, y1)
    if a == 0.0:
        if b != 0.0:
            th = -c / b
            if 0.0 < th < 1.0:
                best = max(best, _hermite(y0, d0, y1, d1, h, th))
        return best
    disc = b * b - 4 * a * c
    if disc < 0.0:
        return best
    sq = math.sqrt(disc)
    for th in ((-b - sq) / (2 * a), (-b + sq) / (2 * a)):
        if 0.0 < th < 1.0:
            best = max(best, _hermite(y0, d0, y1, d1, h, th))
    return best


@njit(cache=_CACHE, _nrt=False)
def _step(ctx, opts, prm, Q, strokes, tau, h, coef, fy, modes, Y, coupled,
          fy_new, Y_new, Fst, Nst, tmp, Gst):
    """One ETDRK4 (fins) / RK4 (body) step of length h from ``tau``; no event handling.

    Held fins stay at their stop. Writes the new fin states ``fy_new[nf, 2]``, body ``Y_new``,
    the stage forcing ``Fst[4, N_CH]`` and the fins' stage hydro terms ``Nst[4, nf]``.
    """
    nf = int(ctx[0])
    lam = tmp[40:42]
    ld = tmp[42:44]
    Ys = tmp[44:44 + N_BODY]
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
    _stage(ctx, opts, prm, Q, strokes, tau, lam, ld, Ys, coupled, Fst, Nst, 0, tmp)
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
                b0 = coef[4] * y0 + coef[5] * y1
                b1 = coef[6] * y0 + coef[7] * y1
            elif st == 2:
                nn = Nst[1, i]
                b0 = coef[4] * y0 + coef[5] * y1
                b1 = coef[6] * y0 + coef[7] * y1
            else:
                nn = 2.0 * Nst[2, i] - Nst[0, i]
                # a = the stage-2 state, kept in tmp[54 + 2 i : 56 + 2 i]
                a0 = tmp[54 + 2 * i]
                a1 = tmp[55 + 2 * i]
                b0 = coef[4] * a0 + coef[5] * a1
                b1 = coef[6] * a0 + coef[7] * a1
            lam[i] = b0 + 0.5 * h * coef[8] * nn
            ld[i] = b1 + 0.5 * h * coef[9] * nn
            if st == 1:
                tmp[54 + 2 * i] = lam[i]
                tmp[55 + 2 * i] = ld[i]
        if coupled:
            fac = h if st == 3 else 0.5 * h
            for k in range(N_BODY):
                Ys[k] = Y[k] + fac * Gst[st - 1, k]
        ts = tau + (h if st == 3 else 0.5 * h)
        _stage(ctx, opts, prm, Q, strokes, ts, lam, ld, Ys, coupled, Fst, Nst, st, tmp)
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
        fy_new[i, 0] = coef[0] * y0 + coef[1] * y1 + h * (coef[10] * n1 + 2.0 * coef[12] * n23
                                                          + coef[14] * n4)
        fy_new[i, 1] = coef[2] * y0 + coef[3] * y1 + h * (coef[11] * n1 + 2.0 * coef[13] * n23
                                                          + coef[15] * n4)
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


@njit(cache=_CACHE, _nrt=False)
def _advance(ctx, opts, prm, Q, strokes, forced, tau0, H, coef_reg, fy, modes, Y,
             coupled, track, w, tab, ntab):
    """Advance one regular step [tau0, tau0 + H] of a stroke, handling every event inside.

    ``forced[i]``: fin i is held on its stopper whatever the moment (reset stopper, power
    stroke). ``fy``, ``modes``, ``Y`` are updated in place. ``track[0]`` accumulates the
    largest Lambda while ``track[1]`` is set. When ``tab`` has rows, every sub-step's ``h`` and
    stage forcing are appended to it at row ``ntab[0]``. ``w`` is :func:`_new_work`'s scratch.
    """
    nf = int(ctx[0])
    fy_new = w[0]
    Y_new = w[1][0]
    Fst = w[2]
    Nst = w[3]
    tmp = w[4][0]
    Gst = w[5]
    coef = w[6][0]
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
                        tmp[16 + 4 * k] = 0.0
                    _store_fin_kin(prm, strokes, tau, fy, modes, nf, tmp)
                    m = _stop_moment(ctx, opts, prm, Q, strokes[i], tau, i, modes[i], Y,
                                     coupled, tmp)
                    if not _held(modes[i], m):
                        fy[i, 0] = prm[P_LMAX] if modes[i] == AT_LIMIT else 0.0
                        fy[i, 1] = 0.0
                        modes[i] = FREE
        full_step = done == 0.0
        if full_step:
            cf = coef_reg
        else:
            etd_coefficients(-prm[P_KS] / prm[P_IP], -prm[P_KD] / prm[P_IP], h, coef, w[7])
            cf = coef
        _step(ctx, opts, prm, Q, strokes, tau, h, cf, fy, modes, Y, coupled, fy_new,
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
                        th = _hermite_cross(l0, d0, l1, d1, h, 0.0, 1.0)
                        if th < th_ev:
                            th_ev, ev_fin, ev_kind = th, i, AT_STOP
                    elif l1 > prm[P_LMAX]:
                        th = _hermite_cross(l0, d0, l1, d1, h, prm[P_LMAX], -1.0)
                        if th < th_ev:
                            th_ev, ev_fin, ev_kind = th, i, AT_LIMIT
                elif not forced[i]:
                    _store_fin_kin(prm, strokes, tau + h, fy_new, modes, nf, tmp)
                    m1 = _stop_moment(ctx, opts, prm, Q, strokes[i], tau + h, i,
                                      modes[i], Y_new, coupled, tmp)
                    if not _held(modes[i], m1):
                        th = _liftoff_time(ctx, opts, prm, Q, strokes, tau, h, i,
                                           modes[i], Y, Y_new, fy, fy_new, modes, coupled, tmp)
                        if th < th_ev:
                            th_ev, ev_fin, ev_kind = th, i, FREE
        if ev_fin >= 0 and th_ev * h < 1e-13 * H:
            th_ev = 0.0
        if ev_fin >= 0 and th_ev > 0.0:
            # redo the step up to the event
            h = th_ev * h
            etd_coefficients(-prm[P_KS] / prm[P_IP], -prm[P_KD] / prm[P_IP], h, coef, w[7])
            _step(ctx, opts, prm, Q, strokes, tau, h, coef, fy, modes, Y, coupled, fy_new,
                  Y_new, Fst, Nst, tmp, Gst)
        if ev_fin < 0 or th_ev > 0.0:
            # accept (fy_new, Y_new)
            if track[1] != 0.0:
                for i in range(nf):
                    if modes[i] == FREE:
                        lm = _hermite_max(fy[i, 0], fy[i, 1], fy_new[i, 0], fy_new[i, 1], h)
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
                        for c in range(6):
                            tab[r, 1 + 6 * s + c] = Fst[s, c]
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
                _store_fin_kin(prm, strokes, tau0 + done, fy, modes, nf, tmp)
                m = _stop_moment(ctx, opts, prm, Q, strokes[i], tau0 + done, i, ev_kind,
                                 Y, coupled, tmp)
                if _held(ev_kind, m) or forced[i]:
                    modes[i] = ev_kind
                else:
                    modes[i] = FREE
        if ev_fin < 0:
            break


@njit(cache=_CACHE, _nrt=False)
def _store_fin_kin(prm, strokes, tau, fy, modes, nf, tmp):
    """Store each fin's (gamma, gamma_dot, Lambda, Lambda_dot) at ``tau`` in ``tmp[16:24]``."""
    for k in range(nf):
        g, gd, _ = servo(strokes[k], tau, prm[P_AMP], prm[P_TP], prm[P_TR])
        tmp[16 + 4 * k] = g
        tmp[17 + 4 * k] = gd
        if modes[k] == FREE:
            tmp[18 + 4 * k] = fy[k, 0]
            tmp[19 + 4 * k] = fy[k, 1]
        else:
            tmp[18 + 4 * k] = prm[P_LMAX] if modes[k] == AT_LIMIT else 0.0
            tmp[19 + 4 * k] = 0.0


@njit(cache=_CACHE, _nrt=False)
def _liftoff_time(ctx, opts, prm, Q, strokes, tau, h, i, mode, Y0, Y1, fy0, fy1,
                  modes, coupled, tmp):
    """Fraction of the step at which held fin ``i``'s net moment crosses ``HOLD_TOL`` (bisection).

    The body state inside the step is interpolated linearly (it enters only in the relative
    flow); the other fins are frozen at the step start.
    """
    Yi = tmp[64:64 + N_BODY]
    lo = 0.0
    hi = 1.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        for k in range(N_BODY):
            Yi[k] = (1.0 - mid) * Y0[k] + mid * Y1[k]
        _store_fin_kin(prm, strokes, tau + mid * h, fy0, modes, int(ctx[0]), tmp)
        m = _stop_moment(ctx, opts, prm, Q, strokes[i], tau + mid * h, i, mode, Yi,
                         coupled, tmp)
        if _held(mode, m):
            lo = mid
        else:
            hi = mid
        if (hi - lo) * h < 1e-15:
            break
    return hi


# ----------------------------------------------------------------------------------------------
# stroke schedule

@njit(cache=_CACHE, _nrt=False)
def _segment(prm, seg):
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


@njit(cache=_CACHE)
def _new_work(nf):
    """Scratch of one design: ``(fin states, body state, stage forcing [4, N_CH], stage hydro
    terms [4, 2], temporaries [112], body stage derivatives [4, N_BODY], ETD coefficients [16],
    matrix-exponential scratch [25, 5])``; see :func:`_stage` and :func:`_step` for ``tmp``'s
    layout (0-7 fin trig, 16-23 fin kinematics, 24-25 servo rates, 40-57 stage states,
    64-73 interpolated body state, 80-92 fin loads)."""
    return (np.zeros((2, 2)), np.zeros((1, N_BODY)), np.zeros((4, N_CH)), np.zeros((4, 2)),
            np.zeros((1, 112)), np.zeros((4, N_BODY)), np.zeros((1, 16)), np.zeros((25, 5)))


@njit(cache=_CACHE)
def _quad_nodes(prm, xs, ws, xc, wc):
    """Per-design Gauss-Legendre table ``Q`` (6, n): ``R = l1 + s, c, R^2, R c, c^2, w``.

    The nodes and weights of :func:`labriform.hydro.quadrature` on ``[0, S] x [0, C]``.
    """
    ns = xs.size
    nc = xc.size
    Q = np.empty((6, ns * nc))
    S = prm[P_S]
    C = prm[P_C]
    for a in range(ns):
        for b in range(nc):
            k = a * nc + b
            R = prm[P_L1] + 0.5 * S * (xs[a] + 1.0)
            c = 0.5 * C * (xc[b] + 1.0)
            Q[0, k] = R
            Q[1, k] = c
            Q[2, k] = R * R
            Q[3, k] = R * c
            Q[4, k] = c * c
            Q[5, k] = (0.5 * S * ws[a]) * (0.5 * C * wc[b])
    return Q


# ----------------------------------------------------------------------------------------------
# the periodic shortcut: one fin cycle, then the body over the table

@njit(cache=_CACHE)
def _fin_cycle_table(prm, opts, Q, nf_active, mult, coef_p, coef_r):
    """One cycle of the (anchored, reset) fin from rest at t = 0, as a forcing table.

    Returns ``(tab, ns, work, thrust, lmax)``: rows ``[h, F(stage 0..3, channels 0..5)]``, the
    cycle's positive fin work [J] and thrust impulse [N s] (all fins), the largest Lambda [rad].
    """
    ctx = np.array([float(nf_active), mult, 0.0])
    n_p = int(prm[P_NP])
    n_r = int(prm[P_NR])
    cap = n_p + n_r + 16 * MAX_EVENTS_PER_STEP   # room for event sub-steps
    tab = np.zeros((cap, 25))
    ntab = np.zeros(1, dtype=np.int64)
    w = _new_work(2)
    fy = np.zeros((2, 2))
    modes = np.full(2, AT_STOP, dtype=np.int64)
    Y = np.zeros(N_BODY)
    strokes = np.zeros(2, dtype=np.int64)
    forced = np.zeros(2, dtype=np.bool_)
    track = np.array([0.0, 1.0])
    flex = prm[P_FLEX] != 0.0
    for seg in range(3):
        stroke, tau0, dur, nst, _ = _segment(prm, seg)
        for i in range(2):
            strokes[i] = stroke
            forced[i] = (stroke == POWER) or not flex
        if seg == 2:
            for i in range(2):
                if modes[i] != AT_STOP:      # reset at the power stroke's start (item 6)
                    fy[i, 0] = 0.0
                    fy[i, 1] = 0.0
                    modes[i] = AT_STOP
        H = dur / nst
        cf = coef_p if stroke == POWER else coef_r
        for j in range(nst):
            _advance(ctx, opts, prm, Q, strokes, forced, tau0 + j * H, H, cf, fy, modes,
                     Y, False, track, w, tab, ntab)
    ns = ntab[0]
    if ns > cap:
        ns = -1
    return tab, ns, Y[B_WORK], Y[B_THRUST], track[0]


@njit(cache=_CACHE)
def _surge_table(tab, ns, prm):
    """Compact forcing table of the surge equation in velocity units: rows
    ``[h, F_1/m_x .. F_4/m_x, w_1/m_x .. w_4/m_x]`` (stages 1-4)."""
    mx = prm[P_MX]
    out = np.empty((ns, 9))
    for r in range(ns):
        out[r, 0] = tab[r, 0]
        for st in range(4):
            out[r, 1 + st] = tab[r, 1 + 6 * st + F_FX] / mx
            out[r, 5 + st] = tab[r, 1 + 6 * st + F_WX] / mx
    return out


@njit(cache=_CACHE, _nrt=False)
def _replay_1d(u, st, prm, want_deriv):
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


@njit(cache=_CACHE, _nrt=False)
def _replay_3d(Y, tab, ns, prm, w):
    """One cycle of the planar body (eqs 23-31, momentum form) over a forcing table; in place."""
    Gst = w[5]
    Ys = w[1][0]
    F = w[2]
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
            for c in range(6):
                F[0, c] = tab[r, 1 + 6 * st + c]
            F[0, F_PW] = 0.0
            F[0, F_TH] = 0.0
            body_rhs(Ys, F, 0, prm, Gst, st)
        for k in range(N_BODY):
            Y[k] = Y[k] + h / 6.0 * (Gst[0, k] + 2.0 * Gst[1, k] + 2.0 * Gst[2, k] + Gst[3, k])


@njit(cache=_CACHE)
def _forward_periodic(prm, opts, Q, coef_p, coef_r, out):
    tab, ns, work, thrust, lmax = _fin_cycle_table(prm, opts, Q, 1, 2.0, coef_p, coef_r)
    T0 = prm[P_T0]
    N = opts[O_NCYCLES]
    K = int(prm[P_K])
    out[R_WORK] = work
    out[R_THRUST] = thrust / T0
    out[R_LMAX] = lmax
    if ns < 0:
        out[R_PATH] = PATH_INVALID
        out[R_SPEED] = np.nan
        return
    st = _surge_table(tab, ns, prm)
    kap = 0.5 * prm[P_RHO] * prm[P_SA] * prm[P_CD] / prm[P_MX]
    u0 = st[0, 5]           # w_x / m_x at t = 0: the body starts at rest, V = 0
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
        u1, X, du = _replay_1d(u, st, prm, True)
        lam = du
        if not (du < 1.0) or not math.isfinite(u1):
            break
        step = (u1 - u) / (1.0 - du)
        u = u + step
        if abs(step) <= 1e-13 * (abs(u - u0) + 1e-9):
            u1, X, du = _replay_1d(u, st, prm, True)
            lam = du
            ok = abs(u1 - u) <= 1e-11 * (abs(u - u0) + 1e-9)
            break
    out[R_NEWTON] = it
    out[R_LAMC] = lam
    # has the 30-s transient from rest died? remainder ~ 2 |V*| lam^K for quadratic drag
    if ok and 0.0 <= lam < 1.0 and K * math.log(max(lam, 1e-300)) < math.log(TRANSIENT_TOL / 2.0):
        out[R_SPEED] = X / T0
        out[R_PATH] = PATH_STEADY
        return
    # plain integration of the reference protocol over the periodic forcing
    u = u0
    for _ in range(K):
        u, X, du = _replay_1d(u, st, prm, False)
    Xs = 0.0
    for _ in range(N):
        u, X, du = _replay_1d(u, st, prm, False)
        Xs += X
    out[R_SPEED] = Xs / (N * T0)
    out[R_PATH] = PATH_TRANSIENT


@njit(cache=_CACHE)
def _solve3(M, b):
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


@njit(cache=_CACHE)
def _turn_periodic(prm, opts, Q, coef_p, coef_r, out):
    tab, ns, work, thrust, lmax = _fin_cycle_table(prm, opts, Q, 1, 1.0, coef_p, coef_r)
    T0 = prm[P_T0]
    N = opts[O_NCYCLES]
    K = int(prm[P_K])
    out[R_LMAX] = lmax
    out[R_WORK] = work
    out[R_THRUST] = thrust / T0
    if ns < 0:
        out[R_PATH] = PATH_INVALID
        out[R_DPSI] = np.nan
        return
    w = _new_work(2)
    Y0 = np.zeros(N_BODY)
    Y0[B_PX] = tab[0, 4]
    Y0[B_PY] = tab[0, 5]
    Y0[B_H] = tab[0, 6]
    # Newton on the cycle map of (P_x, P_y, H), with a finite-difference Jacobian
    x = Y0[:3].copy()
    Y = Y0.copy()
    for _ in range(3):           # a few cycles from rest for the initial guess
        Y[3:] = 0.0
        _replay_3d(Y, tab, ns, prm, w)
    x[:] = Y[:3]
    scale = np.array([prm[P_MX] * 1e-3, prm[P_MY] * 1e-3, prm[P_JZ] * 1e-2])
    J = np.zeros((3, 3))
    ok = False
    it = 0
    fx = np.zeros(3)
    for it in range(1, NEWTON_MAXIT + 1):
        Y[:3] = x
        Y[3:] = 0.0
        _replay_3d(Y, tab, ns, prm, w)
        for k in range(3):
            fx[k] = Y[k] - x[k]
        for c in range(3):
            eps = 1e-7 * (abs(x[c]) + scale[c])
            Y[:3] = x
            Y[c] += eps
            Y[3:] = 0.0
            _replay_3d(Y, tab, ns, prm, w)
            for k in range(3):
                J[k, c] = (Y[k] - x[k] - fx[k]) / eps
        # solve (J - I) dx = -f, i.e. (I - J) dx = f
        M = np.eye(3) - J
        dx = _solve3(M, fx)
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
                _matmul(res, base, 3, tmp3)
                res[:, :] = tmp3
            _matmul(base, base, 3, tmp3)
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
        Y[:3] = x
        Y[3:] = 0.0
        _replay_3d(Y, tab, ns, prm, w)
        out[R_DPSI] = N * Y[B_PSI]
        out[R_ARC] = N * Y[B_ARC]
        out[R_DUR] = N * T0
        out[R_PATH] = PATH_STEADY
        return
    Y[:] = Y0
    for _ in range(K):
        _replay_3d(Y, tab, ns, prm, w)
    psi1 = Y[B_PSI]
    arc1 = Y[B_ARC]
    for _ in range(N):
        _replay_3d(Y, tab, ns, prm, w)
    out[R_DPSI] = Y[B_PSI] - psi1
    out[R_ARC] = Y[B_ARC] - arc1
    out[R_DUR] = N * T0
    out[R_PATH] = PATH_TRANSIENT


@njit(cache=_CACHE)
def _anchored_periodic(prm, opts, Q, coef_p, coef_r, out):
    tab, ns, work, thrust, lmax = _fin_cycle_table(prm, opts, Q, 1, 2.0, coef_p, coef_r)
    out[R_LMAX] = lmax
    out[R_THRUST] = thrust / prm[P_T0]
    out[R_WORK] = work
    out[R_PATH] = PATH_STEADY if ns >= 0 else PATH_INVALID


# ----------------------------------------------------------------------------------------------
# the general path: march the coupled fins + body through the whole protocol

@njit(cache=_CACHE)
def _march(prm, opts, Q, coef_p, coef_r, out):
    """Integrate fins and body together from rest over the experiment's whole protocol.

    Used where the periodic shortcut is not exact: the ``relative`` flow (fin loads depend on
    the body's motion) and the ``contact`` stopper (no reset, the fin's cycle is not
    restarted), or on request (``O_METHOD``).
    """
    exp = opts[O_EXPERIMENT]
    relative = opts[O_FLOW] == FLOW_RELATIVE and exp != EXP_ANCHORED
    T0 = prm[P_T0]
    N = opts[O_NCYCLES]
    K = int(prm[P_K])
    flex = prm[P_FLEX] != 0.0
    reset = opts[O_STOPPER] == STOPPER_RESET
    if exp == EXP_TURN:
        nf = 2 if relative else 1     # anchored: the resting fin feels nothing, stays held
        mult = 1.0
    else:
        nf = 1                        # mirror symmetry: one fin, counted twice
        mult = 2.0
    ctx = np.array([float(nf), mult, 1.0 if relative else 0.0])
    coupled = exp != EXP_ANCHORED
    w = _new_work(2)
    fy = np.zeros((2, 2))
    modes = np.full(2, AT_STOP, dtype=np.int64)
    Y = np.zeros(N_BODY)
    strokes = np.zeros(2, dtype=np.int64)
    forced = np.zeros(2, dtype=np.bool_)
    track = np.array([0.0, 0.0])
    notab = np.zeros((0, 25))
    ntab = np.zeros(1, dtype=np.int64)
    # window: forward/turn [K T0, (K+N) T0]; anchored: the last of N cycles from recovery starts
    if exp == EXP_ANCHORED:
        kw0, sw0 = N - 1, 1
        kw1, sw1 = N, 1
    else:
        kw0, sw0 = K, 0
        kw1, sw1 = K + N, 0
    Yw0 = np.zeros(N_BODY)
    # initial momenta: body at rest with the fins moving (V = 0)
    F0 = w[2]
    strokes[0] = POWER
    strokes[1] = POWER if exp != EXP_TURN else IDLE
    lam0 = np.zeros(2)
    _stage(ctx, opts, prm, Q, strokes, 0.5 * prm[P_TP], lam0, lam0, Y, False, F0, w[3], 0,
           w[4][0])
    Y[B_PX] = F0[0, F_WX]
    Y[B_PY] = F0[0, F_WY]
    Y[B_H] = F0[0, F_WH]
    k = 0
    seg = 0
    while True:
        if k == kw0 and seg == sw0:
            for q in range(N_BODY):
                Yw0[q] = Y[q]
            track[1] = 1.0
            track[0] = 0.0
            for i in range(nf):
                v = fy[i, 0] if modes[i] == FREE else (prm[P_LMAX] if modes[i] == AT_LIMIT else 0.0)
                track[0] = max(track[0], v)
        if k == kw1 and seg == sw1:
            break
        stroke, tau0, dur, nst, _ = _segment(prm, seg)
        for i in range(nf):
            if exp == EXP_TURN and i == 1:
                strokes[i] = IDLE
                forced[i] = not flex
            else:
                strokes[i] = stroke
                forced[i] = (reset and stroke == POWER) or not flex
            if seg == 2 and reset and strokes[i] == POWER and modes[i] != AT_STOP:
                fy[i, 0] = 0.0      # reset (DESIGN §3 item 6); P is continuous across it
                fy[i, 1] = 0.0
                modes[i] = AT_STOP
        H = dur / nst
        cf = coef_p if stroke == POWER else coef_r
        for j in range(nst):
            _advance(ctx, opts, prm, Q, strokes, forced, tau0 + j * H, H, cf, fy, modes,
                     Y, coupled, track, w, notab, ntab)
        seg += 1
        if seg == 3:
            seg = 0
            k += 1
    dur = (N * T0) if exp != EXP_ANCHORED else T0
    out[R_LMAX] = track[0]
    out[R_WORK] = (Y[B_WORK] - Yw0[B_WORK]) / N if exp != EXP_ANCHORED else Y[B_WORK] - Yw0[B_WORK]
    out[R_THRUST] = (Y[B_THRUST] - Yw0[B_THRUST]) / dur
    out[R_DPSI] = Y[B_PSI] - Yw0[B_PSI]
    out[R_ARC] = Y[B_ARC] - Yw0[B_ARC]
    out[R_DUR] = dur
    psi_mean = (Y[B_PSIINT] - Yw0[B_PSIINT]) / dur
    dX = Y[B_X] - Yw0[B_X]
    dY = Y[B_Y] - Yw0[B_Y]
    out[R_SPEED] = (dX * math.cos(psi_mean) + dY * math.sin(psi_mean)) / dur
    out[R_PATH] = PATH_MARCH


# ----------------------------------------------------------------------------------------------
# batch driver

@njit(cache=_CACHE)
def run_design(prm, opts, xs, ws, xc, wc, out):
    """Evaluate one design (a parameter row) into ``out`` (:data:`OUT_NAMES`)."""
    for k in range(N_OUT):
        out[k] = np.nan
    if prm[P_OK] == 0.0:
        out[R_PATH] = PATH_INVALID
        return
    Q = _quad_nodes(prm, xs, ws, xc, wc)
    a21 = -prm[P_KS] / prm[P_IP]
    a22 = -prm[P_KD] / prm[P_IP]
    coef_p = np.zeros(16)
    coef_r = np.zeros(16)
    scratch = np.zeros((25, 5))
    etd_coefficients(a21, a22, 0.5 * prm[P_TP] / (int(prm[P_NP]) // 2), coef_p, scratch)
    etd_coefficients(a21, a22, prm[P_TR] / int(prm[P_NR]), coef_r, scratch)
    exp = opts[O_EXPERIMENT]
    periodic = (opts[O_METHOD] == METHOD_AUTO and opts[O_STOPPER] == STOPPER_RESET
                and (opts[O_FLOW] == FLOW_ANCHORED or exp == EXP_ANCHORED))
    if not periodic:
        _march(prm, opts, Q, coef_p, coef_r, out)
    elif exp == EXP_FORWARD:
        _forward_periodic(prm, opts, Q, coef_p, coef_r, out)
    elif exp == EXP_TURN:
        _turn_periodic(prm, opts, Q, coef_p, coef_r, out)
    else:
        _anchored_periodic(prm, opts, Q, coef_p, coef_r, out)


@njit(cache=_CACHE, parallel=True)
def run_batch(params, opts, xs, ws, xc, wc, out):
    """Evaluate every design (row of ``params``) into the rows of ``out``, in parallel.

    Each design's work is independent and deterministic: the result of a design does not
    depend on the batch, the chunking or the number of threads.
    """
    for d in prange(params.shape[0]):
        run_design(params[d], opts, xs, ws, xc, wc, out[d])


@njit(cache=_CACHE)
def run_serial(params, opts, xs, ws, xc, wc, out):
    """:func:`run_batch` on the calling thread (small batches: no thread start-up cost)."""
    for d in range(params.shape[0]):
        run_design(params[d], opts, xs, ws, xc, wc, out[d])

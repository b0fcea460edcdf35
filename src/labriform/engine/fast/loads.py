"""Fin loads at one integration stage: blade-element sums, the fins' momenta, stop moments.

The physics is the physics layer's, compiled (:mod:`.jit`): servo kinematics
(:func:`labriform.kinematics.stroke_servo`), the fin frame and eq 12
(:func:`~labriform.kinematics.frame_derivatives`,
:func:`~labriform.kinematics.velocity_coefficients`,
:func:`~labriform.kinematics.point_position`), the power stroke's closed form
(:func:`labriform.hydro.locked_terms`), the Gauss-Legendre mapping
(:func:`~labriform.hydro.gauss_node`) and the net feathering moment
(:func:`labriform.joint.feathering_moment`). What is the kernel's own is the blade-element sum
of eq 11 in its affine form (:func:`fin_loads`, :func:`quad_sums`), held equal to
:func:`labriform.hydro.fin_loads` by ``tests/core/test_physics_twins.py``.

*Blade elements.* The element velocity is affine in the span and chord coordinates, so the
eq-11 sums reduce to eight scalar quadrature sums (:func:`quad_sums`, vectorised with
``fastmath`` reassociation: deterministic for a given build, independent of the batch).
The ``aoa="signed"`` reading takes ``sin(alpha) = v.n' / |v_mn|`` (``alpha = atan2``, the
branch continuous in the velocity), as :mod:`labriform.hydro` does.
"""

from __future__ import annotations

import math

import numpy as np

from ...joint import AT_LIMIT, FREE
from .jit import (FASTMATH, feathering_moment, fin_frame, gauss_node, gauss_weight, kernel,
                  locked_terms, locked_terms_of, piece_servo, span_moments_of, stroke_servo,
                  velocity_coefficients)
from .jit import fin_centre as fin_centre_
from .layout import (AOA_3D, AOA_PAPER, B_H, B_PX, B_PY, F_FX, F_FY, F_M, F_PW, F_TH, F_WH, F_WX,
                     F_WY, J_G, J_GD, J_L, J_LD, K_CG, K_CL, K_SG, K_SL, L_FEATHER, L_FX, L_FY,
                     L_MCM, L_POWER, MOMENT_FULL, N_CH, N_LOADS, O_AOA, O_MOMENT, P_AMP, P_C,
                     P_CN, P_CP, P_IP, P_JZ, P_KD, P_KS, P_L1, P_LMAX, P_MP, P_MX, P_MY, P_RHO,
                     P_S, P_TP, P_TR, P_UX, P_UY, POWER, S_1, S_C, S_CC, S_CN, S_R, S_RC,
                     S_RR, S_V2, T_GD, T_KIN, T_LOADS, T_TRIG, N_TMP, FINADD_STRIP,
                     FININ_FULL, N_PARAM, O_FINADD, O_FININERTIA, P_CC2, P_CROOT, P_CTIP,
                     P_GD, P_GJ, P_NTABLE, P_PLAN, P_Q2CCF, P_Q2F, P_Q3F, P_SA1, P_SA2H, P_SC2,
                     P_SB4, P_SD, P_SE, P_JCC, P_JSC, P_JSS, PLAN_ELLIPSE, PLAN_RECTANGLE,
                     PLAN_TABLE, PLAN_TRAPEZOID, T_GDD)

__all__ = ["quad_nodes", "quad_nodes_fin", "axis_moment", "strip_momentum",
           "strip_moment_correction", "plate_spin", "quad_sums", "fin_loads", "fin_centre",
           "trig", "stage",
           "store_fin_kin", "stop_moment", "fin_servo", "T_SERVO", "N_SERVO"]

#: the stepped simulation's hook (:mod:`.stepping`, DESIGN §7 item 6): a scratch ``tmp`` longer
#: than :data:`N_TMP` carries each fin's current servo piece at ``tmp[T_SERVO + N_SERVO i + k]``,
#: k = (t0, mid, amp, T, ph) (:func:`labriform.servo.piece_servo`), and then :func:`fin_servo`
#: follows it instead of the design row's gait, and :func:`stage` integrates each fin's servo
#: power in the channels ``F_PW`` (left fin) and ``F_TH`` (right fin). Every other kernel's
#: ``tmp`` is exactly ``N_TMP`` long: its numbers are unchanged.
T_SERVO = N_TMP
N_SERVO = 5


@kernel
def quad_nodes(prm, xs, ws, xc, wc):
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
            R = prm[P_L1] + gauss_node(xs[a], S)
            c = gauss_node(xc[b], C)
            Q[0, k] = R
            Q[1, k] = c
            Q[2, k] = R * R
            Q[3, k] = R * c
            Q[4, k] = c * c
            Q[5, k] = gauss_weight(ws[a], S) * gauss_weight(wc[b], C)
    return Q


@kernel
def quad_nodes_fin(prm, xs, ws, xc, wc):
    """Per-design blade-element table ``Q`` (6, n) over the design's planform (DESIGN §7 item 1).

    The rule of :func:`labriform.planform.quadrature`, built from the design row: the
    rectangle's is :func:`quad_nodes` itself (the paper's fin, bitwise); otherwise span nodes on
    the planform's span rule (:func:`labriform.planform.span_rule`: Gauss-Legendre on
    ``[0, S]`` for the trapezoid, in ``theta`` with ``s = S sin(theta)`` for the ellipse,
    ``n_span`` points per piece for a table), chord nodes ``c = c(s) (x + 1) / 2`` and weights
    ``w_s c(s) w_c / 2`` [m^2]; rows ``R = l1 + s, c, R^2, R c, c^2, w``. The chord ``c(s)`` is
    :func:`labriform.planform.chord` from the columns ``C_root, C_tip`` or the table's points
    (:mod:`.layout`).
    """
    code = int(prm[P_PLAN])
    if code == PLAN_RECTANGLE:
        return quad_nodes(prm, xs, ws, xc, wc)
    ns = xs.size
    nc = xc.size
    npc = int(prm[P_NTABLE]) - 1 if code == PLAN_TABLE else 1
    Q = np.empty((6, npc * ns * nc))
    S = prm[P_S]
    l1 = prm[P_L1]
    cr = prm[P_CROOT]
    ct = prm[P_CTIP]
    k = 0
    for piece in range(npc):
        for a in range(ns):
            if code == PLAN_TRAPEZOID:
                s = 0.5 * S * (xs[a] + 1.0)
                wsp = 0.5 * S * ws[a]
                cs = cr + (ct - cr) * (s / S)
            elif code == PLAN_ELLIPSE:
                th = 0.25 * math.pi * (xs[a] + 1.0)
                s = S * math.sin(th)
                wsp = 0.25 * math.pi * ws[a] * S * math.cos(th)
                x = min(max(s / S, 0.0), 1.0)
                cs = cr * math.sqrt(1.0 - x * x)
            else:
                o = N_PARAM + 2 * piece
                s0 = prm[o]
                c0 = prm[o + 1]
                s1 = prm[o + 2]
                c1 = prm[o + 3]
                s = 0.5 * (s1 - s0) * (xs[a] + 1.0) + s0
                wsp = 0.5 * (s1 - s0) * ws[a]
                cs = c0 + (c1 - c0) * ((s - s0) / (s1 - s0))
            R = l1 + s
            for b in range(nc):
                c = 0.5 * cs * (xc[b] + 1.0)
                Q[0, k] = R
                Q[1, k] = c
                Q[2, k] = R * R
                Q[3, k] = R * c
                Q[4, k] = c * c
                Q[5, k] = (wsp * 0.5 * cs) * wc[b]
                k += 1
    return Q


@kernel(_nrt=False)
def axis_moment(prm, gd, gdd, cL, sL):
    """Moment about the feathering axis m [N m] that the turning servo axis adds to eq 17:
    ``-gam_D gamma_ddot cos(Lambda) + gam_J gamma_dot^2 sin(Lambda) cos(Lambda)``.

    ``gd, gdd``: servo rate [rad/s] and acceleration [rad/s^2]; ``(cL, sL)``: cos, sin of
    Lambda; the columns ``gam_D``, ``gam_J`` [kg m^2] (:mod:`.layout`) gather the solid fin's
    part (``fin_inertia = "full"``, DESIGN §7 item 3) and the strip water's
    (``fin_added_mass = "strip"``, item 2), derived below; both are 0 for the paper's eq 17.

    Notes
    -----
    *The solid fin* (``fin_inertia = "full"``). The fin turns about the servo axis k at
    ``gamma_dot`` and about its span axis m at ``Lambda_dot``: ``omega = gamma_dot k +
    Lambda_dot m`` with k perpendicular to m (``m_z = 0``). The servo base O is on the span axis
    (``r = R m + c p``, ``R = l1 + s``) and held (the body's motion is not in the fin's dynamics,
    as in eq 17). The joint transmits every force and every moment but the one along m, so the
    fin obeys ``m . dH_O/dt = m . M_O`` = ``m . M_hp - K_S Lambda - K_D Lambda_dot`` (eq 17's
    right-hand side, DESIGN §3 item 5). For a mass element ``dm`` at ``r`` with
    ``a = omega_dot x r + omega x (omega x r)`` and ``omega_dot = gamma_ddot k + Lambda_ddot m
    + Lambda_dot gamma_dot (k x m)``, using the frame of eqs 8-10 (``p_z = -cos L``,
    ``n_z = -sin L``, ``(k x m) . p = sin L``, ``m x p = -n``)::

        m . (r x omega_dot x r) = c^2 Lambda_ddot - R c gamma_ddot p_z
                                  - R c Lambda_dot gamma_dot ((k x m) . p)
        m . (r x omega x (omega x r)) = (m . (r x omega)) (omega . r)
                                  = (-c gamma_dot n_z) (gamma_dot c p_z + Lambda_dot R)

    whose ``Lambda_dot gamma_dot`` terms cancel, leaving per element
    ``c^2 Lambda_ddot + R c cos(L) gamma_ddot - c^2 sin(L) cos(L) gamma_dot^2``. (The same from
    Lagrange with gamma prescribed: ``T = 1/2 int [(R gamma_dot)^2 + c^2 (Lambda_dot^2 +
    gamma_dot^2 sin^2 L) + 2 R c gamma_dot Lambda_dot cos L] dm``.) Integrated over a plate of
    areal density ``sigma`` (:func:`labriform.planform.plate_distribution`) plus the inertia
    ``I_axis`` on the feathering axis (axisymmetric about m: no gamma terms), the inertia about m
    is ``sigma int c^3/3 ds + I_axis = I`` and eq 17 becomes::

        I Lambda_ddot = m.M_hp - K_S Lambda - K_D Lambda_dot
                        - D_s gamma_ddot cos L + J_s gamma_dot^2 sin L cos L,
        D_s = sigma int (l1 + s) c^2/2 ds,   J_s = sigma int c^3/3 ds.

    ``D_s gamma_ddot`` is the Euler (angular-acceleration) load of the chord's first moment
    (``m_p (C/2) (l1 + S/2) gamma_ddot`` for the rectangle, DESIGN §7 item 3's 3e-4 N m at
    2 Hz); ``J_s gamma_dot^2 sin L cos L`` is the centrifugal load, which swings the free edge
    outward (toward Lambda = 90 deg).

    *The strip water* (``fin_added_mass = "strip"``). Per unit span the plate carries the
    2-D added mass ``m' = rho pi c^2/4`` with the normal velocity of its mid-chord,
    ``w = v_n - c/2 Lambda_dot``, ``v_n = n . (R gamma_dot dm/dgamma) = -R gamma_dot cos L``, and
    the pitch inertia ``rho pi c^4/128`` about mid-chord (Theodorsen's non-circulatory terms):
    ``T_a = 1/2 int [m' w^2 + rho pi c^4/128 Lambda_dot^2] ds``, whose ``Lambda_dot^2`` part is
    ``1/2 I_a Lambda_dot^2`` with ``I_a = int 9 rho pi c^4/128 ds``. Lagrange's term with gamma
    prescribed, ``d/dt dT_a/dLambda_dot - dT_a/dLambda``, is::

        I_a Lambda_ddot + D_a gamma_ddot cos L + E_a gamma_dot^2 sin L cos L,
        D_a = int m' (l1 + s) c/2 ds,   E_a = int m' (l1 + s)^2 ds

    (the ``gamma_dot Lambda_dot sin L`` terms cancel again). With the solid fin's inertia
    ``I_p - I_a`` (:func:`labriform.planform.solid_mass`) the total is ``I_p``, so the
    exponential integrator's linear part is unchanged and the rest is this forcing:
    ``gam_D = D_s + D_a`` and ``gam_J = J_s - E_a`` (``D_s = J_s = 0`` under the paper's
    inertia). ``E_a``'s moment is Munk's: the water turns the plate broadside to its motion.
    """
    return -prm[P_GD] * gdd * cL + prm[P_GJ] * (gd * gd) * (sL * cL)


@kernel(_nrt=False)
def strip_momentum(prm, gd, cL, ld):
    """The strip water's momentum of a (left) fin, ``(P_a, L_a)``: ``P_a n`` [kg m/s] its
    linear momentum (along the fin normal n) and ``L_a`` [kg m^2/s] the z component of its
    moment about the servo axis (DESIGN §7 item 2; body frame, relative to the body).

    Per unit span the water carries ``m' w n`` with ``m' = rho pi c^2/4`` and ``w`` the
    mid-chord's normal velocity (:func:`axis_moment` notes), so, with ``r_mid = R m + c/2 p``
    and ``(r_mid x n)_z = -R cos L``::

        P_a = int m' w ds = -(gamma_dot cos L A_1 + Lambda_dot A_2 / 2),
        L_a = int m' w (r_mid x n)_z ds = cos L (gamma_dot cos L E_a + Lambda_dot D_a),
        A_1 = int m' (l1 + s) ds,  A_2 = int m' c ds

    (columns ``strip_A1, strip_A2h = A_2/2, strip_E, strip_D``). The water's reaction on the
    fin, ``-d(P_a n)/dt``, goes to the arm; the engine folds it into the body's momentum
    variables with the fin's own (:mod:`.step` notes), so a jump of ``P_a`` at a reset or an
    impact is the impulse on the body of DESIGN §3 item 7. On a fin held broadside
    (Lambda = 0) the mid-chord moves along n, so ``P_a n = int m' v_mid ds``: for the
    rectangle ``m_a`` times the fin centre's velocity, the lumped reading's momentum.
    """
    Pa = -(gd * cL * prm[P_SA1] + ld * prm[P_SA2H])
    La = cL * (gd * cL * prm[P_SE] + ld * prm[P_SD])
    return Pa, La


@kernel(_nrt=False)
def strip_moment_correction(prm, gd, cL, sL, ld):
    """The strip water's z moment on the body [N m] that its folded angular impulse misses
    (``body_moment = "full"``; a left fin).

    The water acts on the fin with ``-d(P n)/dt`` at each strip's mid-chord ``r_mid``, whose
    moment is ``-d/dt (r_mid x P n) + v_mid x P n``. The momentum form folds
    ``L_a = int (r_mid x m' w n)_z ds`` into the body's angular momentum
    (:func:`strip_momentum`), which accounts for the first term only; unlike a mass point's
    (``v x m v = 0``), the water's momentum is not along its point's velocity once the fin
    feathers: with ``v_mid = R gamma_dot (-cos L n + sin L p) - c/2 (gamma_dot sin L m +
    Lambda_dot n)``, ``(v_mid x n)_z = c/2 gamma_dot sin L cos L``, so the moment adds::

        int m' w (c/2) gamma_dot sin L cos L ds
            = -gamma_dot sin L cos L (gamma_dot cos L D_a + Lambda_dot B_4),
        B_4 = int m' c^2/4 ds = int rho pi c^4/16 ds   (column ``strip_B4``).

    Zero on the stopper (Lambda = 0) and under the paper's body moment (``-c_p F_x``, whose
    momentum form is exact).
    """
    return -gd * (sL * cL) * (gd * cL * prm[P_SD] + ld * prm[P_SB4])


@kernel(_nrt=False)
def plate_spin(prm, gd, cL, sL, ld):
    """The z component [kg m^2/s] (body frame, a left fin) of the solid plate's angular
    momentum about its centre of mass (``fin_inertia = "full"``, DESIGN §7 item 3), which the
    fin centre's ``r_c x m v_c`` leaves out.

    The plate lies in the fin's (m, p) plane and turns at ``omega = gamma_dot k + Lambda_dot
    m`` with ``k = -sin L n - cos L p`` (:func:`labriform.kinematics.fin_frame`); about its
    centre its inertia is ``I_pp = J_ss``, ``I_mm = J_cc``, ``I_nn = J_ss + J_cc``, ``I_mp =
    -J_sc`` (columns ``spin_ss, spin_cc, spin_sc``), so::

        k . I omega = gamma_dot (J_ss + sin^2 L J_cc) + cos L Lambda_dot J_sc.

    The reference path's mass points (:mod:`labriform.fin`) carry it by their own moments; the
    axis inertia ``I_ex`` turns about m, which has no z component.
    """
    return gd * (prm[P_JSS] + sL * sL * prm[P_JCC]) + cL * ld * prm[P_JSC]


@kernel(fastmath=FASTMATH, _nrt=False)
def quad_sums(Q, An, Bn, Un, Am, Bm, Um, AA, BB, UU, AB2, AU2, BU2, aoa, ssign, S, o):
    """Blade-element sums over the quadrature points for an element velocity ``R A + c B + U``.

    With ``kk = sin(alpha) |v| w`` (the eq-11 weight without ``-rho C_n_max / 2``), writes
    ``[sum kk, sum kk R, sum kk c, sum kk R^2, sum kk R c, sum kk c^2, sum kk c v.n,
    sum kk |v|^2]`` at ``S[o + S_1] .. S[o + S_V2]`` (:mod:`.layout`). ``Q`` rows: ``R = l1 + s``, ``c``, ``R^2``, ``R c``,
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
    S[o + S_1] = S1
    S[o + S_R] = SR
    S[o + S_C] = Sc
    S[o + S_RR] = SRR
    S[o + S_RC] = SRc
    S[o + S_CC] = Scc
    S[o + S_CN] = Scn
    S[o + S_V2] = Sv2


@kernel(_nrt=False)
def fin_loads(cg, sg, gd, cL, sL, ld, locked, vbx, vby, om, moving, ssign, prm, Q, aoa, buf,
              o):
    """Loads on a left fin, as :func:`labriform.hydro.fin_loads` (eqs 11-15, DESIGN §3 1-5).

    ``buf[o + L_FX .. o + L_MCM]`` receives ``(F_x, F_y, m.M_hp, P_water, moment_cm)``;
    ``buf[o + N_LOADS:o + N_LOADS + N_SUMS]`` is scratch for the quadrature sums (the kernels
    pass ``o = T_LOADS``, so the sums land at ``T_SUMS``). ``(cg, sg)``: cos, sin of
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
    combinations of eight scalar quadrature sums (:func:`quad_sums`) -- the same integrals as
    the reference, summed in another order.
    """
    rho = prm[P_RHO]
    cn = prm[P_CN]
    cp = prm[P_CP]
    if locked and not moving:
        if prm[P_PLAN] == PLAN_RECTANGLE:
            # eqs 4-7 in closed form (labriform.hydro.locked_terms)
            Q2, Q3 = span_moments_of(prm[P_L1], prm[P_S])
            Fx, Fy, fm, pw, mcm = locked_terms(cg, sg, gd, rho, cn, prm[P_C], Q2, Q3, cp)
        else:
            # any planform (labriform.planform.locked_terms_of, DESIGN §7 item 1)
            Fx, Fy, fm, pw, mcm = locked_terms_of(cg, sg, gd, rho, cn, prm[P_Q2F], prm[P_Q3F],
                                                  prm[P_Q2CCF], cp)
        buf[o + L_FX] = Fx
        buf[o + L_FY] = Fy
        buf[o + L_FEATHER] = fm
        buf[o + L_POWER] = pw
        buf[o + L_MCM] = mcm
        return
    ge = gd + om if moving else gd
    # frame (eqs 8-10) and eq 12's v = R A + c B (labriform.kinematics)
    _, _, nx, ny, nz, px, py, _ = fin_frame(cg, sg, cL, sL)
    Ax, Ay, Bx, By, Bz = velocity_coefficients(cg, sg, cL, sL, ge, ld)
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
    t = o + N_LOADS
    quad_sums(Q, An, Bn, Un, Am, Bm, Um, AA, BB, UU, AB2, AU2, BU2, aoa, ssign, buf, t)
    K0 = -0.5 * rho * cn
    Fx = K0 * (Ax * buf[t + S_R] + Bx * buf[t + S_C] + Ux * buf[t + S_1])
    Fy = K0 * (Ay * buf[t + S_R] + By * buf[t + S_C] + Uy * buf[t + S_1])
    # r = R m + c p: z moment of r x v about the servo axis, term by term
    mA = cg * Ay - sg * Ax
    mB = cg * By - sg * Bx
    pA = px * Ay - py * Ax
    pB = px * By - py * Bx
    mU = cg * Uy - sg * Ux
    pU = px * Uy - py * Ux
    tz = K0 * (mA * buf[t + S_RR] + (mB + pA) * buf[t + S_RC] + pB * buf[t + S_CC]
               + mU * buf[t + S_R] + pU * buf[t + S_C])
    buf[o + L_FX] = Fx
    buf[o + L_FY] = Fy
    buf[o + L_FEATHER] = -K0 * buf[t + S_CN]
    buf[o + L_POWER] = -K0 * buf[t + S_V2]
    buf[o + L_MCM] = tz - cp * Fx


@kernel(_nrt=False)
def fin_centre(cg, sg, gd, cL, sL, ld, prm):
    """Velocity and position ``(v_cx, v_cy, r_cx, r_cy)`` of the fin centre (s=S/2, c=C/2),
    by :func:`labriform.kinematics.fin_centre` (eq 12, DESIGN §3 item 7): for any planform the
    area centroid (:func:`labriform.planform.fin_centre`, DESIGN §7 item 1), given as twice its
    coordinates (columns ``s_cen2, c_cen2``: ``S, C`` for the rectangle, the same numbers)."""
    return fin_centre_(cg, sg, gd, cL, sL, ld, prm[P_L1], prm[P_SC2], prm[P_CC2])


@kernel(_nrt=False)
def trig(lam):
    """``(cos, sin)`` of a feathering angle; exactly ``(1, 0)`` at rest on the stopper."""
    if lam == 0.0:
        return 1.0, 0.0
    return math.cos(lam), math.sin(lam)


@kernel(_nrt=False)
def fin_servo(prm, stroke, i, tau, tmp):
    """``(gamma, gamma_dot, gamma_ddot)`` of fin ``i`` at ``tau`` [s]: the design row's gait
    (:func:`labriform.kinematics.stroke_servo`, ``tau`` into stroke ``stroke``) or, in a
    stepped simulation, the fin's servo piece (``tau`` the fish's time; :data:`T_SERVO`)."""
    if tmp.shape[0] > N_TMP:
        o = T_SERVO + N_SERVO * i
        return piece_servo(tau - tmp[o], tmp[o + 1], tmp[o + 2], tmp[o + 3], tmp[o + 4])
    return stroke_servo(stroke, tau, prm[P_AMP], prm[P_TP], prm[P_TR])


@kernel(_nrt=False, literals=("coupled",))
def stage(ctx, opts, prm, Q, strokes, tau, lam, ld, Y, coupled, F, Nn, r, tmp):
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
    sched = tmp.shape[0] > N_TMP
    strip = opts[O_FINADD] == FINADD_STRIP
    axis = strip or opts[O_FININERTIA] == FININ_FULL
    spin = full and opts[O_FININERTIA] == FININ_FULL
    for j in range(N_CH):
        F[r, j] = 0.0
    # fin-centre kinematics first: the body velocity needs them
    for i in range(nf):
        g, gd, gdd = fin_servo(prm, strokes[i], i, tau, tmp)
        cg = math.cos(g)
        sg = math.sin(g)
        cL, sL = trig(lam[i])
        vcx, vcy, rcx, rcy = fin_centre(cg, sg, gd, cL, sL, ld[i], prm)
        tmp[T_TRIG + 4 * i + K_CG] = cg
        tmp[T_TRIG + 4 * i + K_SG] = sg
        tmp[T_TRIG + 4 * i + K_CL] = cL
        tmp[T_TRIG + 4 * i + K_SL] = sL
        tmp[T_GD + i] = gd
        tmp[T_GDD + i] = gdd
        F[r, F_WX] += mult * mp * vcx
        if strip:
            # the strip water's momentum P_a n (DESIGN §7 item 2), n = (sg cL, -cg cL, -sL)
            Pa, La = strip_momentum(prm, gd, cL, ld[i])
            F[r, F_WX] += mult * Pa * (sg * cL)
        if sym:
            continue
        sgn = 1.0 if i == 0 else -1.0
        F[r, F_WY] += sgn * mp * vcy
        if full:
            F[r, F_WH] += sgn * mp * (rcx * vcy - (cp + rcy) * vcx)
            if spin:
                F[r, F_WH] += sgn * plate_spin(prm, gd, cL, sL, ld[i])
        else:
            F[r, F_WH] += -sgn * cp * mp * vcx
        if strip:
            F[r, F_WY] += sgn * Pa * (-cg * cL)
            if full:
                # about the centre of mass: (c_p j x P_a n)_z = -c_p n_x P_a, plus L_a
                F[r, F_WH] += sgn * (La - cp * (sg * cL) * Pa)
            else:
                F[r, F_WH] += -sgn * cp * Pa * (sg * cL)
    Vx = 0.0
    Vy = 0.0
    om = 0.0
    moving = False
    if relative and coupled:
        # the body's momenta are relative to the water (an ambient current is in them already)
        Vx = (Y[B_PX] - F[r, F_WX]) / prm[P_MX]
        Vy = (Y[B_PY] - F[r, F_WY]) / prm[P_MY]
        om = (Y[B_H] - F[r, F_WH]) / prm[P_JZ]
        moving = Vx != 0.0 or Vy != 0.0 or om != 0.0
    elif relative:
        # a held body (heading 0) in an ambient current: it moves at -U relative to the water
        Vx = -prm[P_UX]
        Vy = -prm[P_UY]
        moving = Vx != 0.0 or Vy != 0.0
    for i in range(nf):
        sgn = 1.0 if i == 0 else -1.0
        ssign = -1.0 if strokes[i] == POWER else 1.0
        f = T_TRIG + 4 * i
        fin_loads(tmp[f + K_CG], tmp[f + K_SG], tmp[T_GD + i], tmp[f + K_CL], tmp[f + K_SL],
                  ld[i], lam[i] == 0.0 and ld[i] == 0.0, Vx, sgn * Vy, sgn * om, moving, ssign,
                  prm, Q, opts[O_AOA], tmp, T_LOADS)
        Fx = tmp[T_LOADS + L_FX]
        if axis:
            # the turning servo axis's moments (DESIGN §7 items 2-3, axis_moment)
            Nn[r, i] = (tmp[T_LOADS + L_FEATHER]
                        + axis_moment(prm, tmp[T_GD + i], tmp[T_GDD + i], tmp[f + K_CL],
                                      tmp[f + K_SL])) / prm[P_IP]
        else:
            Nn[r, i] = tmp[T_LOADS + L_FEATHER] / prm[P_IP]
        F[r, F_FX] += mult * Fx
        if sched:
            # the servo's power on fin i, -gamma_dot tau_z (labriform.hydro.fin_loads), with
            # tau_z = moment_cm + c_p F_x about the servo axis
            F[r, F_PW if i == 0 else F_TH] += -tmp[T_GD + i] * (tmp[T_LOADS + L_MCM] + cp * Fx)
        else:
            F[r, F_PW] += mult * max(0.0, tmp[T_LOADS + L_POWER])
            F[r, F_TH] += mult * Fx
        if sym:
            continue
        F[r, F_FY] += sgn * tmp[T_LOADS + L_FY]
        if full:
            F[r, F_M] += sgn * tmp[T_LOADS + L_MCM]
            if strip:
                F[r, F_M] += sgn * strip_moment_correction(prm, tmp[T_GD + i], tmp[f + K_CL],
                                                           tmp[f + K_SL], ld[i])
        else:
            F[r, F_M] += -sgn * cp * Fx


@kernel(_nrt=False)
def store_fin_kin(prm, strokes, tau, fy, modes, nf, tmp):
    """Store each fin's (gamma, gamma_dot, Lambda, Lambda_dot) at ``tau`` in ``tmp[T_KIN:]``."""
    for k in range(nf):
        g, gd, _ = fin_servo(prm, strokes[k], k, tau, tmp)
        f = T_KIN + 4 * k
        tmp[f + J_G] = g
        tmp[f + J_GD] = gd
        if modes[k] == FREE:
            tmp[f + J_L] = fy[k, 0]
            tmp[f + J_LD] = fy[k, 1]
        else:
            tmp[f + J_L] = prm[P_LMAX] if modes[k] == AT_LIMIT else 0.0
            tmp[f + J_LD] = 0.0


@kernel(_nrt=False)
def stop_moment(ctx, opts, prm, Q, stroke, tau, i, mode, Y, coupled, tmp):
    """Net feathering moment on fin ``i`` at rest on the stop of ``mode`` (N m).

    In the relative flow the body velocity is formed with this fin at rest on the stop and the
    other fins as stored by :func:`store_fin_kin`.
    """
    lam_s = prm[P_LMAX] if mode == AT_LIMIT else 0.0
    g, gd, gdd = fin_servo(prm, stroke, i, tau, tmp)
    strip = opts[O_FINADD] == FINADD_STRIP
    cg = math.cos(g)
    sg = math.sin(g)
    cL, sL = trig(lam_s)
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
                f = T_KIN + 4 * k
                gk, gdk, lk, ldk = tmp[f + J_G], tmp[f + J_GD], tmp[f + J_L], tmp[f + J_LD]
            cgk = math.cos(gk)
            sgk = math.sin(gk)
            cLk, sLk = trig(lk)
            vcx, vcy, rcx, rcy = fin_centre(cgk, sgk, gdk, cLk, sLk, ldk, prm)
            sgn = 1.0 if k == 0 else -1.0
            wx += mult * prm[P_MP] * vcx
            if strip:
                Pa, La = strip_momentum(prm, gdk, cLk, ldk)
                wx += mult * Pa * (sgk * cLk)
            if mult == 2.0:
                continue
            wy += sgn * prm[P_MP] * vcy
            if opts[O_MOMENT] == MOMENT_FULL:
                wh += sgn * prm[P_MP] * (rcx * vcy - (prm[P_CP] + rcy) * vcx)
                if opts[O_FININERTIA] == FININ_FULL:
                    wh += sgn * plate_spin(prm, gdk, cLk, sLk, ldk)
            else:
                wh += -sgn * prm[P_CP] * prm[P_MP] * vcx
            if strip:
                wy += sgn * Pa * (-cgk * cLk)
                if opts[O_MOMENT] == MOMENT_FULL:
                    wh += sgn * (La - prm[P_CP] * (sgk * cLk) * Pa)
                else:
                    wh += -sgn * prm[P_CP] * Pa * (sgk * cLk)
        Vx = (Y[B_PX] - wx) / prm[P_MX]
        Vy = (Y[B_PY] - wy) / prm[P_MY]
        om = (Y[B_H] - wh) / prm[P_JZ]
        moving = Vx != 0.0 or Vy != 0.0 or om != 0.0
    elif relative:
        Vx = -prm[P_UX]           # a held body in an ambient current (as in stage)
        Vy = -prm[P_UY]
        moving = Vx != 0.0 or Vy != 0.0
    sgn = 1.0 if i == 0 else -1.0
    fin_loads(cg, sg, gd, cL, sL, 0.0, lam_s == 0.0, Vx, sgn * Vy, sgn * om, moving,
              -1.0 if stroke == POWER else 1.0, prm, Q, opts[O_AOA], tmp, T_LOADS)
    # eq 17's net moment at rest (labriform.joint.feathering_moment)
    m = feathering_moment(tmp[T_LOADS + L_FEATHER], lam_s, 0.0, prm[P_KS], prm[P_KD])
    if strip or opts[O_FININERTIA] == FININ_FULL:
        # ... with the turning servo axis's moments at rest on the stop (axis_moment)
        m += axis_moment(prm, gd, gdd, cL, sL)
    return m

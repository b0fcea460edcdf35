"""The segmented flexible fin, compiled: the chain's equations of motion and one step of them.

DESIGN §7 item 4 (with items 1-3): a pseudo-rigid-body chain of N equal segments on the
feathering joint, the servo angle prescribed, its base fixed in the body. The drivers that
march it to its periodic orbit and drive the body are :mod:`.flexfin` and, where the relative
flow couples the fins to the body's motion, :mod:`.chainpair`.

Derivation (Lagrange, written with the partial velocities of Kane's form)
-------------------------------------------------------------------------
*Frames.* (m, n, p) is the rigid fin frame of eqs 8-10 at (gamma, Lambda)
(:func:`labriform.kinematics.fin_frame`); it is right-handed (``m x n = p``), ``dn/dLambda =
p``, ``dp/dLambda = -n``, and it turns with the angular velocity ``omega = gamma_dot k +
Lambda_dot m``. Every vector below is written by its components in (m, n, p), where
``k = -sin(Lambda) n - cos(Lambda) p``, so::

    omega     = (Lambda_dot, -gamma_dot sL, -gamma_dot cL),
    omega_dot = (Lambda_ddot, -gamma_ddot sL - gamma_dot Lambda_dot cL,
                 -gamma_ddot cL + gamma_dot Lambda_dot sL)

(the inertial derivative of ``omega`` equals the derivative of its components, since
``omega x omega = 0``). The servo base is the origin (it is fixed: anchored flow).

*Chain.* Generalised coordinates ``q = (Lambda, theta_1 .. theta_N)``; ``Theta_k = theta_1 +
.. + theta_k``; segment k's span direction ``m_k = (cos Theta_k, sin Theta_k, 0)``, its normal
``n_k = (-sin Theta_k, cos Theta_k, 0)``, the chord direction ``p = (0, 0, 1)`` shared by all;
``ds = S / N``; hinge k at ``r_k = l1 m + sum_{j<k} ds m_j``; a point of segment k at local
span ``u`` in ``[0, ds]`` and depth ``c`` in ``[0, c(s_k + u)]`` is ``r = r_k + u m_k + c p``
(the shared conventions of issue 10). Segment k is a rigid body with the angular velocity
``omega_k = omega + Theta_dot_k p``, so a point of it moves with ``v = V_k + omega_k x (u m_k
+ c p)``, with the hinge velocities ``V_1 = omega x r_1``, ``V_{k+1} = V_k + omega_k x ds
m_k``, and accelerates with ``a = A_k + alpha_k x r' + omega_k x (omega_k x r')`` (``r' = u
m_k + c p``), ``alpha_k = omega_dot + Theta_ddot_k p + Theta_dot_k omega x p``, ``A_1 =
omega_dot x r_1 + omega x (omega x r_1)``, ``A_{k+1} = A_k + alpha_k x d_k + omega_k x
(omega_k x d_k)``, ``d_k = ds m_k``.

*Mass* (DESIGN §7 items 3-4): segment k is the uniform plate piece of areal density ``sigma``
over its part of the planform (:func:`labriform.planform.plate_distribution`), with the mass
``m_k = sigma int c ds``, the first moment about its hinge ``s_k = sigma int int r' dA = Su m_k
+ Sc p`` (``Su = sigma int u c du``, ``Sc = sigma int c^2/2 du``) and the inertia tensor about
its hinge ``I_k = (Juu + Jcc) 1 - E``, ``E = Juu m_k m_k + Juc (m_k p + p m_k) + Jcc p p``
(``Juu = sigma int u^2 c du``, ``Juc = sigma int u c^2/2 du``, ``Jcc = sigma int c^3/3 du``;
a plate of no thickness). The excess ``I_ex`` of the fin's inertia over the plate's sits on
the feathering axis: its kinetic energy is ``1/2 I_ex (omega . m)^2 = 1/2 I_ex Lambda_dot^2``.
So ``T = sum_k 1/2 int sigma |v|^2 dA + 1/2 I_ex Lambda_dot^2``.

*Springs and dampers.* ``V = 1/2 K_S Lambda^2 + sum_k 1/2 k_k theta_k^2`` with ``k_k = E_f I_k /
ds``, ``I_k = c(s_k) h_f^3 / 12`` (the root's doubled, ``2 E_f I_1 / ds``: Hencky's bar-chain,
DESIGN §7 item 4), and the Rayleigh function ``R = 1/2 K_D Lambda_dot^2 + sum_k 1/2 kappa_f k_k
theta_dot_k^2``.

*Equations.* For coordinate i the partial velocities of segment k are
``g_i = d omega_k / d qdot_i`` and ``e_i = d V_k / d qdot_i``:
``g_Lambda = m``, ``e_Lambda = m x r_k``; ``g_theta_j = p`` and ``e_theta_j = p x (r_k - r_j)``
for ``j <= k`` (0 for ``j > k``). Lagrange's equations ``d/dt dT/dqdot_i - dT/dq_i = Q_i -
dV/dq_i - dR/dqdot_i`` for a system of rigid bodies read (Kane's identity)::

    sum_k [ e_i . (m_k A_k + alpha_k x s_k + omega_k x (omega_k x s_k))          (1)
          + g_i . (s_k x A_k + I_k alpha_k + omega_k x I_k omega_k) ]
          + I_ex Lambda_ddot delta_{i,Lambda} = Q_i - dV/dq_i - dR/dqdot_i,

and since ``A_k``, ``alpha_k`` are affine in ``q_ddot``, (1) is ``M(q) q_ddot + b(q, q_dot,
t) = Q + f_s`` with the mass matrix ``M_il = sum_k [m_k e_i . e_l + e_i . (g_l x s_k) + e_l .
(g_i x s_k) + g_i . I_k g_l] + I_ex delta`` (:func:`mass_matrix`; it depends on the bending
angles only: the chain turned about m by Lambda is the same body) and ``b`` the same sums at
``q_ddot = 0`` (the Coriolis, centrifugal and servo-driven terms: ``gamma_ddot`` and
``gamma_dot^2``, the ``full`` inertia of item 3). A load ``F`` at a point ``r`` of segment k
and a couple ``T`` give ``Q_Lambda = m . (r x F + T)`` and ``Q_theta_j = p . ((r - r_j) x F
+ T)`` for ``j <= k``: the moments about each joint's axis of everything outboard, summed by
one backward recursion (:func:`chain_forces`), the inertial terms of ``b`` folded in as
d'Alembert loads (``-m_k a_Gk`` at the hinge with its couple).

*Water* (DESIGN §3 items 1-3, §7 item 1 per segment): the blade elements of segment k take its
own frame ``(m_k, n_k, p)`` and their own velocities; ``dF = -1/2 rho C_n |v| v dA`` with
``C_n = C_n_max sin(alpha)`` in the ``aoa`` reading of :func:`labriform.hydro.fin_loads`
(``tan(alpha) = (v . n_k) / (v . m_k)``, ``|v . n_k| / |v|`` for ``3d``, signed by the stroke
for ``signed``). The velocity is affine in ``(u, c)``, ``v = V_k + u (omega_k x m_k) + c
(omega_k x p)``, so the segment's force and its moment about the hinge are fixed combinations
of seven quadrature sums (:func:`seg_sums2`). On the stopper (``Lambda = Lambda_dot = 0``)
``omega_k x p = 0``: the velocity does not depend on the depth, and the chord integrals are
done exactly (:func:`seg_sums1`, the same numbers as the 2-D rule to round-off). Under
``flow = "relative"`` the water sees the body's motion too: the body point's velocity
``U + omega_b k x r`` (``U`` at the servo base, ``omega_b`` the yaw rate) is added to every
element's, still affine in ``(u, c)``: ``V`` gains ``U + omega_b k x r_k`` and ``omega_k``
gains ``omega_b k`` in ``A`` and ``B`` (:func:`chain_forces`); on the stopper ``k x p = 0``
keeps ``B = 0``.

*Water of the strips* (``fin_added_mass = "strip"``, DESIGN §7 item 2; the reference's
Lagrange terms of ``T_strip``, :mod:`labriform.fin`, in Kirchhoff's form). A span strip of
segment k at local span ``u``, chord ``c``, is a 2-D plate rigid with the segment: its water
has the momentum ``P = mu2 w n_k`` at the mid-chord point ``r' = u m_k + c/2 p`` and the
angular momentum ``H = mu4 varpi m_k`` about it (``mu2 = rho pi c^2/4 ds_i``, ``mu4 = rho pi
c^4/128 ds_i``), with ``w = n_k . v_mid`` and the pitch rate ``varpi = omega_k . m_k``. For a
kinetic energy quadratic in a rigid body's (v_mid, omega_k) with constant body-frame
coefficients, Lagrange's terms ``d/dt dT/dqdot_i - dT/dq_i`` are the partial velocities times
Kirchhoff's ``dP/dt`` and ``dH/dt + v_mid x P`` (DESIGN §7 item 2's water acts on the fin
with ``-dP/dt`` at mid-chord and the couple ``-(dH/dt + v_mid x P)``, Munk's included): so the
water enters (1) as one more load and couple per strip. In the segment's basis
``(m_k, n_k, p)``, with ``omega_k = (varpi, omega_n, Omega)``, ``alpha_k = (alpha_m, ., alpha_p)``
and the hinge's ``V_k = (V_m, V_n, V_p)``, ``A_k``::

    w = V_n + u Omega - c/2 varpi,
    w_dot = D0 + u alpha_p - c/2 alpha_m,   D0 = n_k . A_k - Omega V_m + varpi V_p,
    dP/dt = mu2 (-w Omega, w_dot, w varpi),   dH/dt = mu4 (alpha_m, varpi Omega, -varpi omega_n),

so, per segment, a few moments ``sum mu2 (1, u, c/2, u^2, u c/2, c^2/4)`` and ``sum mu4``
(:data:`B_A0` .. :data:`B_J4`, on the strips at the blade elements' span nodes, the
reference's, :func:`labriform.fin.geometry`) carry every sum. Their
``q_ddot`` parts add ``sum mu2 g_i g_l + mu4 h_i h_l`` to the mass matrix (``g_i = dw/dqdot_i``:
``-c/2 cos Theta_k`` for Lambda, ``n_k . e_j + u`` for ``theta_j``, j <= k; ``h_i =
dvarpi/dqdot_i``: ``cos Theta_k`` for Lambda, 0 for the bending angles); it still depends on
the bending angles only. The water's momentum ``sum P`` joins the fins' momenta (``C_WX``,
``C_WY``; so its jumps at resets and impacts are impulses on the body, as the rigid engine's
:func:`.loads.strip_momentum`), ``sum r_mid x P + H`` their angular momentum (``C_HZ``; H has a
z component where a bent segment feathers), and
``sum (v_mid x P)_z`` is the moment on the body that this folding misses (``C_MST``; the
reference's and the rigid engine's reading, :func:`.loads.strip_moment_correction`, the
arm loaded by ``-dP/dt`` at each mid-chord). Velocities are the fin's relative to the body.

*Stopper* (DESIGN §3 item 6 on Lambda only): held on the stop, ``Lambda = Lambda_dot =
Lambda_ddot = 0`` and the chain moves in its bending coordinates with the ``theta`` block of
(1); the stop's reaction is ``r = (M q_ddot + b - Q - f_s)_Lambda``, and the fin stays while
``-r <= HOLD_TOL`` (the net moment pushing it off, :func:`labriform.joint.held`). On the
optional upper stop (``max_feathering``) the same holds at ``Lambda = max_feathering``: the mass
matrix does not depend on Lambda, so the held block and its modal system are the stopper's,
the loads are evaluated at the stop's angle, and the fin stays while ``-r >= -HOLD_TOL``. At a reset
or an impact ``Lambda_dot := 0`` with the bending momenta ``p_theta = M_thth theta_dot +
M_thLambda Lambda_dot`` conserved (an impulse along Lambda only): ``theta_dot+ = theta_dot- +
M_thth^-1 M_thLambda Lambda_dot-`` (:func:`.chainstep.stop_impulse`); the kinetic energy removed,
``1/2 Lambda_dot^2 / (M^-1)_LambdaLambda``, is >= 0.

The numerics (the modal ETDRK4 step, the stopper's impulse, the active block's linear
algebra) are :mod:`.chainstep`'s.
"""

from __future__ import annotations

import math


from .jit import FASTMATH, fin_frame, kernel
from .layout import (
    AOA_3D,
    AOA_PAPER,
    P_CN,
    P_CP,
    P_KD,
    P_KS,
    P_L1,
    P_RHO,
)

__all__ = [
    "G_DS",
    "G_IEX",
    "G_N",
    "G_NQ1",
    "G_NQ2",
    "G_QTEST",
    "G_SEG",
    "G_STRIP",
    "N_MAX",
    "SB",
    "chain_forces",
    "chain_momenta",
    "fin_rotation",
    "mass_matrix",
    "row_size",
]

# ----------------------------------------------------------------------------------------------
# the chain's row: per-design geometry, mass, springs and quadrature (built by .flexfin)
#: number of segments, segment length [m], inertia on the feathering axis [kg m^2],
#: quadrature points per segment of the 2-D rule and of the span rule, a test-only uniform
#: load per unit span along each segment's normal [N/m] (0 in every experiment), 1.0 where
#: the strip water is on (``fin_added_mass = "strip"``, else 0.0)
G_N, G_DS, G_IEX, G_NQ2, G_NQ1, G_QTEST, G_STRIP = range(7)
#: first segment block; each block holds SB floats:
#: m, Su, Sc, Juu, Juc, Jcc (kg, kg m, kg m, kg m^2 x3), hinge stiffness [N m], damping
#: [N m s], the chord at the hinge c(s_k) [m]; then the strip water's moments over the
#: segment (module notes, Water of the strips): ``sum mu2 (1, u, c/2, u^2, u c/2, c^2/4)``
#: [kg, kg m, kg m, kg m^2 x3] and ``sum mu4`` [kg m^2] (zeros without ``strip``)
G_SEG = 8
SB = 16
(B_M, B_SU, B_SC, B_JUU, B_JUC, B_JCC, B_K, B_D, B_CR,
 B_A0, B_AU, B_AC, B_AUU, B_AUC, B_ACC, B_J4) = range(SB)
#: the most segments the fast engine takes (ParameterError beyond, see .flexfin)
N_MAX = 64


def row_size(N: int, nq2: int, nq1: int) -> int:
    """Length of a chain row for N segments with ``nq2`` 2-D and ``nq1`` span points each."""
    return G_SEG + SB * N + 3 * nq2 * N + 4 * nq1 * N


# scratch columns of the per-segment kinematics ``wk[s, :]``
(W_C, W_S, W_A, W_B, W_VX, W_VY, W_VZ, W_AX, W_AY, W_AZ, W_OX, W_OY, W_OZ, W_LX, W_LY, W_LZ,
 W_FX, W_FY, W_FZ, W_MX, W_MY, W_MZ) = range(22)
N_WK = 24
#: output channels of :func:`chain_forces` (left fin, body frame): water force x, y [N],
#: water power [W], momentum sum m_k v_Gk x, y [kg m/s], water moment about the servo axis z
#: [N m], angular momentum of the segments about the servo base z [kg m^2/s], tip
#: deflection along n [m] and its rate [m/s], the strip water's moment on the body that the
#: momentum form misses (z, [N m]; module notes)
C_FX, C_FY, C_PW, C_WX, C_WY, C_TZ, C_HZ, C_TIP, C_TIPD, C_MST = range(10)
N_CC = 10


@kernel(fastmath=FASTMATH, _nrt=False)
def _cross(ax, ay, az, bx, by, bz):
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@kernel(_nrt=False)
def _strip_moments(G, o):
    """The strip water's moments of the segment block at ``G[o:]`` (:data:`B_A0` ..
    :data:`B_J4`)."""
    return (G[o + B_A0], G[o + B_AU], G[o + B_AC], G[o + B_AUU], G[o + B_AUC], G[o + B_ACC],
            G[o + B_J4])


@kernel(fastmath=FASTMATH, _nrt=False)
def mass_matrix(G, l1, q, Mm, wk, eg):
    """Mass matrix ``Mm[(N+1), (N+1)]`` of the chain at ``q`` (module notes, eq 1); writes the
    segments' ``cos, sin`` of ``Theta_k`` and hinge positions into ``wk``. ``eg`` is an
    ``(N+1, 6)`` scratch of partial velocities."""
    N = int(G[G_N])
    ds = G[G_DS]
    n = N + 1
    for i in range(n):
        for j in range(n):
            Mm[i, j] = 0.0
    Mm[0, 0] = G[G_IEX]
    strip = G[G_STRIP] != 0.0
    Th = 0.0
    a = l1
    b = 0.0
    for s in range(N):
        Th += q[s + 1]
        C = math.cos(Th)
        S = math.sin(Th)
        wk[s, W_C] = C
        wk[s, W_S] = S
        wk[s, W_A] = a
        wk[s, W_B] = b
        a += ds * C
        b += ds * S
    # the partial velocities of segment s (module notes): Lambda: g = m = e1, e = e1 x r_s =
    # (0, 0, b_s); theta_j (j <= s): g = p = e3, e = e3 x (r_s - r_j), in the chain's plane.
    # With s = (sx, sy, sz), I the inertia about the hinge, the terms
    # m e_i.e_l + e_i.(g_l x s) + e_l.(g_i x s) + g_i.I g_l reduce to:
    #   theta-theta: m (e_i.e_l) + (ex_i + ex_l)(-sy) + (ey_i + ey_l) sx + I_pp (I_pp = Juu)
    #   Lambda-theta: -ey_l sz + I_mp                      (I_mp = -Juc cos Theta)
    #   Lambda-Lambda: m b^2 + 2 b sy + I_mm              (I_mm = Juu sin^2 Theta + Jcc)
    for s in range(N):
        o = G_SEG + SB * s
        m = G[o + B_M]
        Su = G[o + B_SU]
        Sc = G[o + B_SC]
        Juu = G[o + B_JUU]
        Juc = G[o + B_JUC]
        Jcc = G[o + B_JCC]
        C = wk[s, W_C]
        S = wk[s, W_S]
        a_s = wk[s, W_A]
        b_s = wk[s, W_B]
        sx = Su * C
        sy = Su * S
        Mm[0, 0] += m * b_s * b_s + 2.0 * b_s * sy + Juu * S * S + Jcc
        Imp = -Juc * C
        for j in range(s + 1):
            eg[j, 0] = -(b_s - wk[j, W_B])
            eg[j, 1] = a_s - wk[j, W_A]
        if strip:
            # the strip water (module notes): sum mu2 g_i g_l + mu4 h_i h_l, g_Lambda =
            # -c/2 C, g_theta_j = n_k . e_j + u, h_Lambda = C
            A0, Au, Ac, Auu, Auc, Acc, J4 = _strip_moments(G, o)
            Mm[0, 0] += (Acc + J4) * C * C
            for i in range(s + 1):
                ni = -S * eg[i, 0] + C * eg[i, 1]
                Mm[0, i + 1] += -C * (Ac * ni + Auc)
                for l in range(i, s + 1):
                    nl = -S * eg[l, 0] + C * eg[l, 1]
                    Mm[i + 1, l + 1] += A0 * ni * nl + Au * (ni + nl) + Auu
        for i in range(s + 1):
            exi = eg[i, 0]
            eyi = eg[i, 1]
            Mm[0, i + 1] += -eyi * Sc + Imp
            for l in range(i, s + 1):
                exl = eg[l, 0]
                eyl = eg[l, 1]
                Mm[i + 1, l + 1] += (m * (exi * exl + eyi * eyl) - (exi + exl) * sy
                                     + (eyi + eyl) * sx + Juu)
    for i in range(n):
        for j in range(i + 1, n):
            Mm[j, i] = Mm[i, j]


@kernel(fastmath=FASTMATH, _nrt=False, inline="always")
def seg_sums2(G, o, nq, Vn, An, Bn, Vm, Am, Bm, VV, AA, BB, VA2, VB2, AB2, aoa, ssign, out):
    """Blade-element sums of one segment on its 2-D rule for the velocity ``v = V + u A + c
    B``: ``out[0:7] = sum kk (1, u, c, u^2, u c, c^2, |v|^2)``, ``kk = w sin(alpha) |v|``
    (eq 11's weight without ``-rho C_n_max / 2``).

    The rule's columns ``u, c, w`` of the segment's ``nq`` points lie one after another at
    ``G[o:]``: contiguous loads for the vectorised loop (with the points interleaved, one call
    of 16 points took 59 ns against 25, measured). Inlined into :func:`chain_forces` by numba:
    as a call, passing the row and ``out`` as array structs, the N = 4 map took 7 % longer
    (measured A/B in one process); it has that one caller, so the compile holds one copy.
    (Inlining the mass matrix, the loads and the solve into the stage as well made a free step
    1.3x faster but the segmented fin's compile ~20 s longer on a 2-core machine, where the
    report already waits for it: not done.)"""
    S1 = 0.0
    Su = 0.0
    Sc = 0.0
    Suu = 0.0
    Suc = 0.0
    Scc = 0.0
    Sv2 = 0.0
    for k in range(nq):
        u = G[o + k]
        c = G[o + nq + k]
        w = G[o + 2 * nq + k]
        vn = Vn + u * An + c * Bn
        vm = Vm + u * Am + c * Bm
        v2 = max(0.0, VV + u * u * AA + c * c * BB + u * VA2 + c * VB2 + u * c * AB2)
        h2 = vn * vn + vm * vm
        if aoa == AOA_3D:
            kk = w * abs(vn)
        elif aoa == AOA_PAPER:
            kk = w * abs(vn) * math.sqrt(v2 / h2) if h2 > 0.0 else 0.0
        else:
            kk = w * ssign * vn * math.sqrt(v2 / h2) if h2 > 0.0 else 0.0
        S1 += kk
        Su += kk * u
        Sc += kk * c
        Suu += kk * u * u
        Suc += kk * u * c
        Scc += kk * c * c
        Sv2 += kk * v2
    out[0] = S1
    out[1] = Su
    out[2] = Sc
    out[3] = Suu
    out[4] = Suc
    out[5] = Scc
    out[6] = Sv2


@kernel(fastmath=FASTMATH, _nrt=False, inline="always")
def seg_sums1(G, o, nq, Vn, An, Vm, Am, VV, AA, VA2, aoa, ssign, out):
    """:func:`seg_sums2` for a velocity that does not depend on the depth (``B = 0``: the fin
    on its stopper), on the span rule (``(u, w0, w1, w2)`` at ``G[o:]``, ``w_j`` the span
    weight times ``int c^j dc`` over the local chord): the chord integrals exactly."""
    S1 = 0.0
    Su = 0.0
    Sc = 0.0
    Suu = 0.0
    Suc = 0.0
    Scc = 0.0
    Sv2 = 0.0
    for k in range(nq):
        u = G[o + 4 * k]
        w0 = G[o + 4 * k + 1]
        w1 = G[o + 4 * k + 2]
        w2 = G[o + 4 * k + 3]
        vn = Vn + u * An
        vm = Vm + u * Am
        v2 = max(0.0, VV + u * u * AA + u * VA2)
        h2 = vn * vn + vm * vm
        if aoa == AOA_3D:
            kk = abs(vn)
        elif aoa == AOA_PAPER:
            kk = abs(vn) * math.sqrt(v2 / h2) if h2 > 0.0 else 0.0
        else:
            kk = ssign * vn * math.sqrt(v2 / h2) if h2 > 0.0 else 0.0
        S1 += kk * w0
        Su += kk * u * w0
        Sc += kk * w1
        Suu += kk * u * u * w0
        Suc += kk * u * w1
        Scc += kk * w2
        Sv2 += kk * v2 * w0
    out[0] = S1
    out[1] = Su
    out[2] = Sc
    out[3] = Suu
    out[4] = Suc
    out[5] = Scc
    out[6] = Sv2


@kernel(fastmath=FASTMATH, _nrt=False)
def fin_rotation(q, qd, gd):
    """``(cos Lambda, sin Lambda)`` (exactly ``(1, 0)`` on the stopper) and the fin frame's
    angular velocity ``omega = gamma_dot k + Lambda_dot m`` in (m, n, p) [rad/s] (module
    notes)."""
    Lam = q[0]
    if Lam == 0.0:
        cL = 1.0
        sL = 0.0
    else:
        cL = math.cos(Lam)
        sL = math.sin(Lam)
    return cL, sL, qd[0], -gd * sL, -gd * cL


@kernel(fastmath=FASTMATH, _nrt=False)
def chain_forces(G, prm, aoa, ssign, cg, sg, gd, gdd, q, qd, f, ch, wk, sums, water, ubx,
                 uby, om):
    """The right-hand side of eq 1 at ``q_ddot = 0``: ``f = Q - b + f_s`` (water, d'Alembert
    loads of the motion at zero ``q_ddot``, springs and dampers), generalised, into
    ``f[0:N+1]``; the left fin's body-frame channels ``ch[C_*]``.

    :func:`mass_matrix` must have been called at the same ``q`` (it leaves the segment
    geometry in ``wk``). ``cg, sg``: cos, sin of the servo angle; ``gd, gdd``: its rate and
    acceleration [rad/s, rad/s^2]; ``water`` False leaves the water out (free vibration
    tests). ``(ubx, uby)`` [m/s] and ``om`` [rad/s]: the body's velocity through the water
    (its centre of mass, body frame) and yaw rate as the left fin sees them (the right fin
    is computed as its mirror image, with ``uby`` and ``om`` negated), all 0 under the
    anchored flow. Under ``flow = "relative"`` (DESIGN §3 item 12) every blade element at
    ``r`` from the servo base (at ``c_p j``) moves through the water with the body point's
    velocity ``U + om k x r`` added, ``U = (ubx - om c_p, uby)`` (the reference's
    :func:`labriform.fin._hydro`, the rigid engine's :func:`.loads.fin_loads`): the water's
    loads and power see it. The fin's own dynamics stay those of a base fixed in the body
    (the reference's reading); so does the strip water's reactive load (the rigid engine's).
    """
    N = int(G[G_N])
    ds = G[G_DS]
    l1 = prm[P_L1]
    rho = prm[P_RHO]
    K0 = -0.5 * rho * prm[P_CN]
    qt = G[G_QTEST]
    Lam = q[0]
    Ld = qd[0]
    cL, sL, w1, w2, w3 = fin_rotation(q, qd, gd)
    dw1 = 0.0
    dw2 = -gdd * sL - gd * Ld * cL
    dw3 = -gdd * cL + gd * Ld * sL
    # the body point's velocity U at the servo base in the fin frame (m, n, p) of eqs 8-10:
    # m = (cg, sg, 0), n = (sg cL, -cg cL, -sL), p = (-sg sL, cg sL, -cL)
    yaw = om != 0.0
    Ux = ubx - om * prm[P_CP] if yaw else ubx
    Ubm = Ux * cg + uby * sg
    Ubn = (Ux * sg - uby * cg) * cL
    Ubp = (uby * cg - Ux * sg) * sL
    # hinge 1 at r_1 = l1 m: V = omega x r_1, A = omega_dot x r_1 + omega x (omega x r_1)
    Vx, Vy, Vz = _cross(w1, w2, w3, l1, 0.0, 0.0)
    ax_, ay_, az_ = _cross(dw1, dw2, dw3, l1, 0.0, 0.0)
    bx_, by_, bz_ = _cross(w1, w2, w3, Vx, Vy, Vz)
    Ax = ax_ + bx_
    Ay = ay_ + by_
    Az = az_ + bz_
    Thd = 0.0
    Fwx = 0.0
    Fwy = 0.0
    Fwz = 0.0
    Mbx = 0.0
    Mby = 0.0
    Mbz = 0.0
    Pw = 0.0
    Px = 0.0
    Py = 0.0
    Pz = 0.0
    Hx = 0.0
    Hy = 0.0
    Hz = 0.0
    tip_d = 0.0
    Cy = 0.0
    Cz = 0.0
    strip = G[G_STRIP] != 0.0
    held = Lam == 0.0 and Ld == 0.0
    o2 = G_SEG + SB * N
    nq2 = int(G[G_NQ2])
    nq1 = int(G[G_NQ1])
    o1 = o2 + 3 * nq2 * N
    for s in range(N):
        Thd += qd[s + 1]
        C = wk[s, W_C]
        S = wk[s, W_S]
        ox = w1
        oy = w2
        oz = w3 + Thd
        # alpha_k at q_ddot = 0: omega_dot + Theta_dot omega x p
        lx = dw1 + w2 * Thd
        ly = dw2 - w1 * Thd
        lz = dw3
        o = G_SEG + SB * s
        m = G[o + B_M]
        Su = G[o + B_SU]
        Sc = G[o + B_SC]
        Juu = G[o + B_JUU]
        Juc = G[o + B_JUC]
        Jcc = G[o + B_JCC]
        sx = Su * C
        sy = Su * S
        sz = Sc
        I00 = Juu + Jcc - Juu * C * C
        I01 = -Juu * C * S
        I02 = -Juc * C
        I11 = Juu + Jcc - Juu * S * S
        I12 = -Juc * S
        I22 = Juu
        # d'Alembert load of the segment at q_ddot = 0: -(m A + alpha x s + w x (w x s)) and
        # the couple about its hinge -(s x A + I alpha + w x I w)
        t1x, t1y, t1z = _cross(lx, ly, lz, sx, sy, sz)
        u1x, u1y, u1z = _cross(ox, oy, oz, sx, sy, sz)
        u2x, u2y, u2z = _cross(ox, oy, oz, u1x, u1y, u1z)
        Fx = -(m * Ax + t1x + u2x)
        Fy = -(m * Ay + t1y + u2y)
        Fz = -(m * Az + t1z + u2z)
        c1x, c1y, c1z = _cross(sx, sy, sz, Ax, Ay, Az)
        iax = I00 * lx + I01 * ly + I02 * lz
        iay = I01 * lx + I11 * ly + I12 * lz
        iaz = I02 * lx + I12 * ly + I22 * lz
        iox = I00 * ox + I01 * oy + I02 * oz
        ioy = I01 * ox + I11 * oy + I12 * oz
        ioz = I02 * ox + I12 * oy + I22 * oz
        c2x, c2y, c2z = _cross(ox, oy, oz, iox, ioy, ioz)
        Mx = -(c1x + iax + c2x)
        My = -(c1y + iay + c2y)
        Mz = -(c1z + iaz + c2z)
        # the segment's momentum m v_G = m V + w x s, about the base r_k x m V + ...
        pmx = m * Vx + u1x
        pmy = m * Vy + u1y
        pmz = m * Vz + u1z
        Px += pmx
        Py += pmy
        Pz += pmz
        a_s = wk[s, W_A]
        b_s = wk[s, W_B]
        # its angular momentum about the servo base, r_k x m v_G + s x V + I omega_k (the
        # segment's spin included: the reference's mass points, labriform.fin)
        hx, hy, hz = _cross(a_s, b_s, 0.0, pmx, pmy, pmz)
        h2x, h2y, h2z = _cross(sx, sy, sz, Vx, Vy, Vz)
        Hx += hx + h2x + iox
        Hy += hy + h2y + ioy
        Hz += hz + h2z + ioz
        if strip:
            # the strip water's load and couple about the hinge (module notes), in the
            # segment's basis (m_k, n_k, p), then turned into (m, n, p)
            A0, Au, Ac, Auu, Auc, Acc, J4 = _strip_moments(G, o)
            vw = ox * C + oy * S
            wn = -ox * S + oy * C
            am = lx * C + ly * S
            Vm_ = Vx * C + Vy * S
            Vn_ = -Vx * S + Vy * C
            D0 = -Ax * S + Ay * C - oz * Vm_ + vw * Vz
            Sw = Vn_ * A0 + oz * Au - vw * Ac
            Swu = Vn_ * Au + oz * Auu - vw * Auc
            Swc = Vn_ * Ac + oz * Auc - vw * Acc
            Sd = D0 * A0 + lz * Au - am * Ac
            Sdu = D0 * Au + lz * Auu - am * Auc
            Sdc = D0 * Ac + lz * Auc - am * Acc
            # -dP/dt at the mid-chords, its moment about the hinge and the couple
            # -(dH/dt + v_mid x P)
            fm = oz * Sw
            fn = -Sd
            Fx += fm * C - fn * S
            Fy += fm * S + fn * C
            Fz += -vw * Sw
            tm = Sdc - J4 * am + Vz * Sw - wn * Swu
            tn = oz * Swc + vw * Swu - J4 * vw * oz
            Mx += tm * C - tn * S
            My += tm * S + tn * C
            Mz += -Sdu + J4 * vw * wn - Vm_ * Sw - wn * Swc
            # the water's momentum sum P = Sw n_k, about the servo base r_k x n_k Sw + p Swu
            # - m_k Swc plus the pitch water's J4 varpi m_k, and the moment its folding
            # misses, sum v_mid x P
            Px += -S * Sw
            Py += C * Sw
            Hy += -S * Swc + J4 * vw * S
            Hz += (a_s * C + b_s * S) * Sw + Swu
            xm = wn * Swu - Vz * Sw
            xz = Vm_ * Sw + wn * Swc
            Cy += xm * S
            Cz += xz
        if water and rho > 0.0:
            # v = V + u A + c B with A = w_k x m_k, B = w_k x p (module notes); through the
            # water V + U (the body point's velocity at the servo base) and, with a yaw, om k x
            # r: the velocity of the segment turning at w_k + om k (k is fixed in the fin
            # frame, so the hinge adds om k x r_k)
            Wx = Vx + Ubm
            Wy = Vy + Ubn
            Wz = Vz + Ubp
            oyw = oy
            ozw = oz
            if yaw:
                # om k in (m, n, p), k = (0, -sin Lambda, -cos Lambda); om k x r_k
                oyw = oy - om * sL
                ozw = oz - om * cL
                Wx += om * cL * b_s
                Wy -= om * cL * a_s
                Wz += om * sL * a_s
            Avx, Avy, Avz = _cross(ox, oyw, ozw, C, S, 0.0)
            Bvx = oyw
            Bvy = -ox
            Vn = -S * Wx + C * Wy
            Vm = C * Wx + S * Wy
            An = -S * Avx + C * Avy
            Am = C * Avx + S * Avy
            VV = Wx * Wx + Wy * Wy + Wz * Wz
            AA = Avx * Avx + Avy * Avy + Avz * Avz
            VA2 = 2.0 * (Wx * Avx + Wy * Avy + Wz * Avz)
            if held:
                seg_sums1(G, o1 + 4 * nq1 * s, nq1, Vn, An, Vm, Am, VV, AA, VA2, aoa, ssign,
                          sums)
            else:
                Bn = -S * Bvx + C * Bvy
                Bm = C * Bvx + S * Bvy
                BB = Bvx * Bvx + Bvy * Bvy
                VB2 = 2.0 * (Wx * Bvx + Wy * Bvy)
                AB2 = 2.0 * (Avx * Bvx + Avy * Bvy)
                seg_sums2(G, o2 + 3 * nq2 * s, nq2, Vn, An, Bn, Vm, Am, Bm, VV, AA, BB, VA2,
                          VB2, AB2, aoa, ssign, sums)
                # (B has no p component)
            S1 = sums[0]
            Su_ = sums[1]
            Sc_ = sums[2]
            Suu = sums[3]
            Suc = sums[4]
            Scc = sums[5]
            Bx_ = oyw
            By_ = -ox
            fwx = K0 * (Wx * S1 + Avx * Su_ + Bx_ * Sc_)
            fwy = K0 * (Wy * S1 + Avy * Su_ + By_ * Sc_)
            fwz = K0 * (Wz * S1 + Avz * Su_)
            # moment about the hinge: m_k x (V Su + A Suu + B Suc) + p x (V Sc + A Suc + B Scc)
            qx = Wx * Su_ + Avx * Suu + Bx_ * Suc
            qy = Wy * Su_ + Avy * Suu + By_ * Suc
            qz = Wz * Su_ + Avz * Suu
            rx = Wx * Sc_ + Avx * Suc + Bx_ * Scc
            ry = Wy * Sc_ + Avy * Suc + By_ * Scc
            m1x, m1y, m1z = _cross(C, S, 0.0, qx, qy, qz)
            mwx = K0 * (m1x - ry)
            mwy = K0 * (m1y + rx)
            mwz = K0 * m1z
            Pw += -K0 * sums[6]
            Fwx += fwx
            Fwy += fwy
            Fwz += fwz
            bmx, bmy, bmz = _cross(a_s, b_s, 0.0, fwx, fwy, fwz)
            Mbx += bmx + mwx
            Mby += bmy + mwy
            Mbz += bmz + mwz
            Fx += fwx
            Fy += fwy
            Fz += fwz
            Mx += mwx
            My += mwy
            Mz += mwz
        if qt != 0.0:
            # test-only load: q_test per unit span along n_k, uniform over the segment
            Fx += -qt * ds * S
            Fy += qt * ds * C
            Mz += 0.5 * qt * ds * ds
        wk[s, W_FX] = Fx
        wk[s, W_FY] = Fy
        wk[s, W_FZ] = Fz
        wk[s, W_MX] = Mx
        wk[s, W_MY] = My
        wk[s, W_MZ] = Mz
        tip_d += ds * C * Thd
        # next hinge
        dx = ds * C
        dy = ds * S
        vx_, vy_, vz_ = _cross(ox, oy, oz, dx, dy, 0.0)
        e1x, e1y, e1z = _cross(lx, ly, lz, dx, dy, 0.0)
        e2x, e2y, e2z = _cross(ox, oy, oz, vx_, vy_, vz_)
        Vx += vx_
        Vy += vy_
        Vz += vz_
        Ax += e1x + e2x
        Ay += e1y + e2y
        Az += e1z + e2z
    # backward: the moments about each hinge of everything outboard (module notes)
    FAx = 0.0
    FAy = 0.0
    FAz = 0.0
    MAx = 0.0
    MAy = 0.0
    MAz = 0.0
    for s in range(N - 1, -1, -1):
        if s < N - 1:
            dx = wk[s + 1, W_A] - wk[s, W_A]
            dy = wk[s + 1, W_B] - wk[s, W_B]
            tx, ty, tz = _cross(dx, dy, 0.0, FAx, FAy, FAz)
            MAx += tx
            MAy += ty
            MAz += tz
        MAx += wk[s, W_MX]
        MAy += wk[s, W_MY]
        MAz += wk[s, W_MZ]
        FAx += wk[s, W_FX]
        FAy += wk[s, W_FY]
        FAz += wk[s, W_FZ]
        o = G_SEG + SB * s
        f[s + 1] = MAz - G[o + B_K] * q[s + 1] - G[o + B_D] * qd[s + 1]
    # Lambda: m . (r_1 x F + M) about the base, r_1 on the axis
    f[0] = MAx - prm[P_KS] * Lam - prm[P_KD] * Ld
    # channels in the body frame (left fin): a vector (v1, v2, v3) in (m, n, p)
    mx_, my_, nx_, ny_, _nz, px_, py_, _pz = fin_frame(cg, sg, cL, sL)
    ch[C_FX] = Fwx * mx_ + Fwy * nx_ + Fwz * px_
    ch[C_FY] = Fwx * my_ + Fwy * ny_ + Fwz * py_
    ch[C_PW] = Pw
    ch[C_WX] = Px * mx_ + Py * nx_ + Pz * px_
    ch[C_WY] = Px * my_ + Py * ny_ + Pz * py_
    ch[C_TZ] = -sL * Mby - cL * Mbz          # k = -sin(L) n - cos(L) p
    ch[C_HZ] = -sL * Hy - cL * Hz
    ch[C_TIP] = wk[N - 1, W_B] + ds * wk[N - 1, W_S]
    ch[C_TIPD] = tip_d
    ch[C_MST] = -sL * Cy - cL * Cz


@kernel(fastmath=FASTMATH, _nrt=False)
def chain_momenta(G, prm, cg, sg, gd, q, qd, wk):
    """The left fin's momentum ``sum_k m_k v_Gk`` (with its strip water's) along the body's x
    and y [kg m/s] and its angular momentum about the servo base along the body's z [kg m^2/s]
    (the channels ``C_WX``, ``C_WY``, ``C_HZ`` of :func:`chain_forces`, by the same
    recursion without the loads); :func:`mass_matrix` must have left the segment geometry of
    ``q`` in ``wk``. Relative to the body, as the fin's own dynamics."""
    N = int(G[G_N])
    ds = G[G_DS]
    strip = G[G_STRIP] != 0.0
    cL, sL, w1, w2, w3 = fin_rotation(q, qd, gd)
    Vx, Vy, Vz = _cross(w1, w2, w3, prm[P_L1], 0.0, 0.0)
    Thd = 0.0
    Px = 0.0
    Py = 0.0
    Pz = 0.0
    Hy = 0.0
    Hz = 0.0
    for s in range(N):
        Thd += qd[s + 1]
        C = wk[s, W_C]
        S = wk[s, W_S]
        a_s = wk[s, W_A]
        b_s = wk[s, W_B]
        o = G_SEG + SB * s
        m = G[o + B_M]
        Su = G[o + B_SU]
        Juu = G[o + B_JUU]
        Juc = G[o + B_JUC]
        Jcc = G[o + B_JCC]
        oz = w3 + Thd
        sx = Su * C
        sy = Su * S
        sz = G[o + B_SC]
        u1x, u1y, u1z = _cross(w1, w2, oz, sx, sy, sz)
        pmx = m * Vx + u1x
        pmy = m * Vy + u1y
        pmz = m * Vz + u1z
        Px += pmx
        Py += pmy
        Pz += pmz
        # about the servo base: r_k x m v_G + s x V + I omega_k (chain_forces)
        _hx, hy, hz = _cross(a_s, b_s, 0.0, pmx, pmy, pmz)
        _h2x, h2y, h2z = _cross(sx, sy, sz, Vx, Vy, Vz)
        ioy = -Juu * C * S * w1 + (Juu + Jcc - Juu * S * S) * w2 - Juc * S * oz
        ioz = -Juc * C * w1 - Juc * S * w2 + Juu * oz
        Hy += hy + h2y + ioy
        Hz += hz + h2z + ioz
        if strip:
            # the strip water's sum P = Sw n_k and its angular momentum (:func:`chain_forces`)
            A0, Au, Ac, Auu, Auc, Acc, J4 = _strip_moments(G, o)
            vw = w1 * C + w2 * S
            Vn_ = -Vx * S + Vy * C
            Sw = Vn_ * A0 + oz * Au - vw * Ac
            Swu = Vn_ * Au + oz * Auu - vw * Auc
            Swc = Vn_ * Ac + oz * Auc - vw * Acc
            Px += -S * Sw
            Py += C * Sw
            Hy += -S * Swc + J4 * vw * S
            Hz += (a_s * C + b_s * S) * Sw + Swu
        vx_, vy_, vz_ = _cross(w1, w2, oz, ds * C, ds * S, 0.0)
        Vx += vx_
        Vy += vy_
        Vz += vz_
    mx_, my_, nx_, ny_, _nz, px_, py_, _pz = fin_frame(cg, sg, cL, sL)
    return (Px * mx_ + Py * nx_ + Pz * px_, Px * my_ + Py * ny_ + Pz * py_,
            -sL * Hy - cL * Hz)

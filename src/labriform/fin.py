r"""The fin's own dynamics beyond eq 17: strip added mass, the full rigid-fin inertia and the
segmented flexible fin (DESIGN §7 items 2-4), as one Lagrangian formulation.

Public API
----------
:class:`Geometry`, :func:`geometry`
    The fin discretised once per design: blade-element / mass points, strips, hinges.
:func:`evaluate`
    At one instant: the generalised accelerations ``qdd`` (or, given ``qdd``, the loads that
    go with them), the force and z moment on the arm, the powers and the energies
    (:class:`FinState`).
:func:`momenta`
    Mass matrix, generalised momenta, linear momentum and energy at one instant (for the
    stopper's impulses).
:func:`stopper_jump`
    The velocity jump of a reset or an impact (DESIGN §7 item 4) with the energy it removes.
:func:`point_kinematics`
    Positions, velocities, velocity-product accelerations and Jacobians of chain points
    (plain arrays; the fast engine may compile it).
:func:`tip_deflection`
    The bent tip's distance from the rigid fin's tip along ``n`` [m].
:func:`hinge_stiffness`
    The Hencky bar-chain stiffnesses (DESIGN §7 item 4).
:func:`span_nodes`
    The Gauss rule on a span interval (``theta``-substituted for the ellipse).

Coordinates and frames (DESIGN §7 item 4, common conventions)
------------------------------------------------------------
The servo angle gamma(t) is prescribed; the generalised coordinates are
``q = (Lambda, theta_1..theta_N)`` (N = 0: the rigid fin, ``q = (Lambda,)``). ``(m, n, p)`` is
the rigid fin frame of eqs 8-10 at ``(gamma, Lambda)``; ``k`` the body's z axis. Segment k
(k = 1..N) has ``Theta_k = theta_1 + ... + theta_k``, span direction
``m_k = cos Theta_k m + sin Theta_k n``, normal ``n_k = -sin Theta_k m + cos Theta_k n``, chord
direction ``p``. The hinge k sits at ``r_k = l1 m + sum_{j<k} ds m_j`` (ds = S / N) and a point
of segment k at local span ``u`` and chord depth ``c`` is ``r = r_k + u m_k + c p``. Writing
``r = a m + b n + c p`` (the in-plane coordinates ``a, b`` of the chain, with hinge
coordinates ``(A_k, B_k)``)::

    a = A_k + u cos Theta_k,   b = B_k + u sin Theta_k,   A_1 = l1, B_1 = 0,
    A_{k+1} = A_k + ds cos Theta_k, B_{k+1} = B_k + ds sin Theta_k.

For the rigid fin (N = 0), ``a = l1 + s, b = 0``.

Kinematics
----------
The frame turns at ``omega = gamma_dot k + Lambda_dot m`` (``dm/dt = gamma_dot k x m``,
``dp/dLambda = -n``), so, with ``rel = a_dot m + b_dot n``::

    v = rel + omega x r
    acc = a_ddot m + b_ddot n + 2 omega x rel + omega_dot x r + omega x (omega x r)
    omega_dot = gamma_ddot k + Lambda_ddot m + Lambda_dot gamma_dot (k x m).

The Jacobian ``J = dv/d(q_dot, gamma_dot)`` (equal to ``dr/d(q, gamma)``) has the columns
``dr/dLambda = m x r``, ``dr/dtheta_j = p x (r - r_j)`` for the hinges ``j <= k`` inboard of
the point (0 outboard; in-plane ``(-(b - B_j), a - A_j)``) and ``dr/dgamma = k x r``. The
acceleration is ``acc = a0 + J_q q_ddot`` with the velocity-product part ``a0`` (``gamma_ddot``
included): in-plane ``a_ddot0 = -sum_l L_l Theta_dot_l^2 cos Theta_l`` (and ``sin`` for b),
``L_l = ds`` inboard of the point's segment and ``u`` on it.

Equations of motion (Lagrange, DESIGN §7 items 2-4)
---------------------------------------------------
``L = T_solid + T_water - V`` with the Rayleigh function ``R`` and the generalised forces
``Q`` of the blade-element loads, gamma prescribed::

    d/dt dT/dq_dot - dT/dq + dV/dq + dR/dq_dot = Q.

*Solid, ``fin_inertia = "full"``* (items 3-4): the mass ``m`` of
:func:`labriform.planform.plate_distribution` spread as a uniform plate over the planform (the
points of the blade-element rule, mass ``sigma w_i``; segment k then carries ``m A_k / A``),
plus the inertia ``I_axis`` on the feathering axis (``T = 1/2 I_axis Lambda_dot^2``), so the
inertia about ``m`` is the fin's ``I``. For mass points d'Alembert's form of Lagrange gives::

    M_s = sum_i m_i J_q,i^T J_q,i + I_axis e_L e_L^T,   rhs_s = -sum_i m_i J_q,i^T a0_i,

i.e. ``M_s q_ddot + sum_i m_i J_q,i^T a0_i``: ``a0`` holds the Coriolis and centrifugal
terms of the turning servo axis (``gamma_dot^2``) and its angular acceleration
(``gamma_ddot``) that eq 17 leaves out (DESIGN §7 item 3).

*Solid, ``fin_inertia = "paper"``* (N = 0 only): eq 17, ``M_s = I_s`` (the solid or the effective
feathering inertia), no velocity terms; the solid's inertial load on the arm is
``-m_s a_c`` at the area centroid (eq 14, DESIGN §7 item 1).

*Water, ``fin_added_mass = "strip"``* (item 2). A span strip (width ``ds_i``, chord ``c``) of
segment k is a 2-D flat plate in the plane ``(p, n_k)``. Its chord point at depth ``c'``
moves along ``n_k`` at ``v_n - c' varpi`` with ``v_n`` the axis point's normal velocity and
the pitch rate ``varpi = -(dp/dt) . n_k = Lambda_dot cos Theta_k - gamma_dot sin Theta_k
sin Lambda`` (``= Lambda_dot`` for the rigid fin: the servo's turn does not pitch the plate).
The potential-flow kinetic energy of a plate of chord ``c`` heaving at the mid-chord normal
velocity ``w`` and pitching at ``varpi`` about its mid-chord is (Theodorsen's non-circulatory
terms)::

    T_strip = 1/2 mu2 w^2 + 1/2 mu4 varpi^2,   mu2 = rho pi c^2/4 ds_i,  mu4 = rho pi c^4/128 ds_i,
    w = n_k . v_mid = v_n - c/2 varpi      (v_mid: the velocity of the mid-chord point).

About the edge (the feathering axis) the pitch inertia is ``mu2 c^2/4 + mu4 = 9 rho pi c^4 /
128 ds_i``. The water's linear momentum is ``P = mu2 w n_k`` (at mid-chord; a strip whose
mid-chord is at rest carries none). With ``g = J^T n_k`` (``w = g . (q_dot, gamma_dot)``), and
using ``d/dt dr/dq = dv/dq``, the Lagrange terms of the heave part are::

    d/dt dT/dq_dot - dT/dq = J^T P_dot - mu2 w (dn_k/dq)^T v_mid
                           = mu2 [g w_dot + w (J^T n_k_dot - (dn_k/dq)^T v_mid)],
    w_dot = n_k . acc_mid + n_k_dot . v_mid,  n_k_dot = (omega + Theta_dot_k p) x n_k,
    dn_k/dLambda = m x n_k, dn_k/dtheta_j = -m_k (j <= k), dn_k/dgamma = k x n_k;

and of the pitch part, with ``varpi = h . (q_dot, gamma_dot)``, ``h = (cos Theta_k, 0.., 0 |
-sin Theta_k sin Lambda)``::

    mu4 [h varpi_dot + varpi (h_dot - dvarpi/dq)],
    h_dot_L = -sin Theta_k Theta_dot_k,  h_dot_gamma = -cos Theta_k Theta_dot_k sin Lambda
        - sin Theta_k cos Lambda Lambda_dot,
    dvarpi/dLambda = -gamma_dot sin Theta_k cos Lambda,
    dvarpi/dtheta_j = -Lambda_dot sin Theta_k - gamma_dot cos Theta_k sin Lambda (j <= k).

Their ``q_ddot`` parts add ``sum mu2 g_q g_q^T + mu4 h_q h_q^T`` to the mass matrix. On the
rectangle held broadside (Lambda = 0, rigid) ``w = -(l1 + s) gamma_dot`` and the water's force
``-P_dot`` summed over the span is ``-m_a a_c`` with the lumped ``m_a = rho pi C^2 S / 4``
(DESIGN §7 item 2); with ``strip`` the solid is ``m_p - m_a``, ``I_p - I_a``
(:func:`labriform.planform.solid_mass`). So the paper inertia with ``strip`` is eq 17 with the
solid ``I_p - I_a`` plus these strip terms, and ``-(m_p - m_a) a_c - sum P_dot`` on the arm.

*Potential and dissipation*: ``V = 1/2 K_S Lambda^2 + 1/2 sum k_j theta_j^2``,
``R = 1/2 K_D Lambda_dot^2 + 1/2 sum kappa_f k_j theta_dot_j^2``, with the Hencky stiffnesses
``k_j = E_f I_j / ds`` (root: ``2 E_f I_1 / ds``), ``I_j = c(s_j) h_f^3 / 12`` (item 4).

*Blade-element loads* (eq 11, DESIGN §3 items 1-4): at each point of segment k,
``dF = -1/2 rho C_n |v| v dA`` with the element velocity ``v`` (bending rates included; plus the
body point's velocity under ``flow="relative"``), ``C_n = C_n_max sin(alpha)`` read as in
:func:`labriform.hydro.fin_loads` with the segment's own ``m_k, n_k``
(``tan alpha = v.n_k / v.m_k``), ``Q = sum J_q^T dF``; ``Q_Lambda = m . sum r x dF`` is eq 15's
moment.

Altogether ``M(q) q_ddot = rhs(q, q_dot, t)``. Where Lambda is held (a rigid joint, a fin on
its stop) the row and column of Lambda are dropped and ``Lambda_ddot = 0``; the constraint
moment (the net moment along Lambda that the stop absorbs, ``rhs_L - M_Lq q_ddot``) decides
whether the fin stays held (:func:`labriform.joint.held`).

Outputs
-------
Force on the arm (DESIGN §3 item 7 generalised): ``F_A1 = F_hp - sum m_i acc_i - sum P_dot``
(paper inertia: ``-m_s a_c``); its z moment on the body about the centre of mass with the lever
``+-c_p j + r`` of each load (option ``body_moment="full"``; the paper's reading ``-c_p F_x`` is
taken by the model). The servo torque is the Lagrange equation of gamma,
``tau = sum m_i (k x r_i) . acc_i + E_gamma(water) - Q_gamma`` (full; the paper inertia keeps
only the water and the hydrodynamic parts, as eq 17's fixed axis does), servo power
``gamma_dot tau``. Then (T homogeneous quadratic in ``(q_dot, gamma_dot)``, the positions not
explicitly time dependent) ``d(T + V)/dt = P_servo - P_water - P_dampers`` exactly in the
anchored flow: the fin's energy audit (DESIGN §6).

Stopper jumps (DESIGN §7 item 4): at a reset ``Lambda := 0``; at a reset or an impact
``Lambda_dot := 0`` while the bending momenta ``p_theta = dT/dtheta_dot`` are conserved. The
body receives ``-(jump of sum m_i v_i + sum mu2 w n_k)``, the servo does the impulsive work
``gamma_dot (jump of p_gamma)``, and the energy removed is ``E- - E+ + gamma_dot jump(p_gamma)``
(Carnot's ``1/2 dq^T M dq >= 0`` at an impact).

Quadrature: the rigid fin's points are :func:`labriform.planform.quadrature`'s (``n_span x
n_chord``); a chain's are ``max(2, ceil(n_span / N))`` Gauss points along each segment (and
each piece of a table inside it; ``theta``-substituted for the ellipse) times ``n_chord``
across, so about as many as the rigid fin's. The same points carry the blade-element loads and
the solid's mass; the strips are the span nodes (:func:`geometry`).

Implementation: numpy arrays over the points, no Python objects in the arithmetic (the
:class:`Geometry` is a bag of arrays), but ``einsum`` and broadcasting, which numba does not
compile as written: a compiled kernel needs its own loops, held equal to :func:`evaluate` by
a twin test.

Units: SI throughout (m, s, rad, kg, N, N m, W, J). Vectors are in the body frame of the left
fin (the model mirrors the right one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import planform
from .hydro import _sin_alpha
from .kinematics import fin_frame
from .params import Fin, ParameterError

__all__ = ["Geometry", "geometry", "FinState", "evaluate", "momenta", "stopper_jump",
           "point_kinematics", "tip_deflection", "hinge_stiffness", "span_nodes"]

_K = np.array([0.0, 0.0, 1.0])


def _cross(a, b):
    """``a x b`` over the last axis (3) of broadcast arrays (numpy's ``cross`` without its
    axis handling, which dominated the cost here)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(np.shape(a), np.shape(b)))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def span_nodes(fin: Fin, a: float, b: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights [m] on the span interval ``[a, b]`` (``n`` points),
    in ``s`` for smooth chords and in ``theta`` (``s = S sin theta``) for the ellipse, whose
    chord has a square-root zero at the tip (as :func:`labriform.planform.span_rule`)."""
    x, w = np.polynomial.legendre.leggauss(n)
    if fin.planform == "ellipse":
        ta, tb = math.asin(min(1.0, a / fin.S)), math.asin(min(1.0, b / fin.S))
        th = ta + 0.5 * (tb - ta) * (x + 1.0)
        return fin.S * np.sin(th), 0.5 * (tb - ta) * w * fin.S * np.cos(th)
    return a + 0.5 * (b - a) * (x + 1.0), 0.5 * (b - a) * w


def hinge_stiffness(fin: Fin, N: int) -> np.ndarray:
    """The hinge stiffnesses ``k_j`` [N m/rad] of the N-segment chain (DESIGN §7 item 4):
    ``E_f I_j / ds`` with ``I_j = c(s_j) h_f^3 / 12`` at ``s_j = (j - 1) ds``, doubled at the
    root (Hencky's bar-chain: the static tip deflection then converges as 1/N^2)."""
    if N <= 0:
        return np.zeros(0)
    ds = fin.S / N
    s = np.arange(N) * ds
    c = np.asarray(planform.chord(fin, s), dtype=float) * np.ones(N)
    k = fin.E_f * c * fin.h_f ** 3 / 12.0 / ds
    k[0] *= 2.0
    return k


@dataclass(frozen=True, eq=False)
class Geometry:
    """A fin discretised for :func:`evaluate` (plain arrays; built by :func:`geometry`).

    N : segments (0: rigid); ds : segment length [m]; l1 : servo arm [m]
    seg, u, c, w : (P,) blade-element points: segment index (0-based; 0 for the rigid fin),
        span within the segment [m], chord depth [m], area weight [m^2]
    mass : (P,) point masses [kg] (``fin_inertia="full"``; zeros under the paper inertia)
    I_axis : inertia on the feathering axis [kg m^2] (full) or the whole eq-17 inertia (paper)
    paper : True for eq 17's inertia (``fin_inertia="paper"``)
    m_solid : the solid's mass [kg] (its inertial load at the centroid under the paper inertia)
    centre : (s, c) [m] of the area centroid
    sseg, su, sc, mu2, mu4 : (Q,) strips: segment, span within it [m], chord [m], and the
        strip's ``rho pi c^2/4 ds`` [kg], ``rho pi c^4/128 ds`` [kg m^2] (zeros without
        ``strip``)
    k_h, d_h : (N,) hinge stiffness [N m/rad] and damping [N m s/rad]
    S : span [m]; tip_chord : c(S) [m]; strip : whether the strip water is on
    """

    N: int
    ds: float
    l1: float
    seg: np.ndarray
    u: np.ndarray
    c: np.ndarray
    w: np.ndarray
    mass: np.ndarray
    I_axis: float
    paper: bool
    m_solid: float
    centre: tuple[float, float]
    sseg: np.ndarray
    su: np.ndarray
    sc: np.ndarray
    mu2: np.ndarray
    mu4: np.ndarray
    k_h: np.ndarray
    d_h: np.ndarray
    S: float
    tip_chord: float
    strip: bool


@lru_cache(maxsize=128)
def geometry(fin: Fin, rho: float, n_span: int, n_chord: int, N: int = 0,
             inertia: str = "full", added_mass: str = "none", split: int | None = None
             ) -> Geometry:
    """Discretise ``fin`` for the Lagrangian fin (see the module docstring).

    Span rule: the rigid fin (N = 0) uses :func:`labriform.planform.quadrature` (``n_span x
    n_chord`` points; the rectangle's is the paper's own rule). A chain of N segments uses,
    on each segment (and each piece of a table's chord inside it), ``max(2, ceil(n_span / N))``
    Gauss points along the span, so about ``n_span`` in all, and ``n_chord`` across the
    chord (nodes mapped to ``c / c(s)``). ``split`` (tests only) gives the rigid fin the rule of
    a ``split``-segment chain, to compare the two with the same nodes. The strips are the
    span nodes, the mass points the blade-element points.

    Parameters
    ----------
    fin : Fin
    rho : float
        Water density [kg/m^3] (the strip added mass and the effective mass).
    n_span, n_chord : int
        Quadrature points (:class:`labriform.params.ModelOptions`).
    N : int
        Segments (0: rigid).
    inertia : {"full", "paper"}
        DESIGN §7 item 3 (``"paper"`` only with N = 0).
    added_mass : {"none", "strip"}
        DESIGN §7 item 2.
    """
    if N > 0 and inertia == "paper":
        raise ParameterError("fin_inertia = 'paper' is invalid with fin_segments = "
                             f"{N}: a segmented fin uses the full inertia (valid: auto, full)")
    xc, wc = np.polynomial.legendre.leggauss(n_chord)
    nseg = N if N > 0 else (split or 0)
    if nseg == 0:
        q = planform.quadrature(fin, n_span, n_chord)
        s_pts = q.s.ravel()
        seg = np.zeros(s_pts.size, dtype=np.int64)
        u, c, w = s_pts.copy(), q.c.ravel().copy(), q.w.ravel().copy()
        s_strip = q.s[:, 0].copy()
        ws_strip = q.w.sum(axis=1) / np.asarray(planform.chord(fin, s_strip), dtype=float)
        sseg = np.zeros(s_strip.size, dtype=np.int64)
        su = s_strip
        ds = fin.S
    else:
        ds = fin.S / nseg
        npts = max(2, -(-n_span // nseg))
        cuts = sorted({0.0, fin.S} | {k * ds for k in range(1, nseg)}
                      | {p[0] for p in (fin.chord_table if fin.planform == "table" else ())})
        ss, ws, kk = [], [], []
        for a, b in zip(cuts[:-1], cuts[1:]):
            if b - a <= 1e-15 * fin.S:
                continue
            k = min(nseg - 1, int(math.floor((0.5 * (a + b)) / ds)))
            sn, wn = span_nodes(fin, a, b, npts)
            ss.append(sn)
            ws.append(wn)
            kk.append(np.full(npts, k, dtype=np.int64))
        s_strip, ws_strip, sseg = np.concatenate(ss), np.concatenate(ws), np.concatenate(kk)
        su = s_strip - sseg * ds
        cs = np.asarray(planform.chord(fin, s_strip), dtype=float)
        seg = np.repeat(sseg, n_chord)
        u = np.repeat(su, n_chord)
        c = (0.5 * cs[:, None] * (xc[None, :] + 1.0)).ravel()
        w = ((ws_strip * 0.5 * cs)[:, None] * wc[None, :]).ravel()
        if N == 0:   # a rigid fin on a split rule: one segment
            seg[:] = 0
            u = np.repeat(s_strip, n_chord)
            sseg = np.zeros_like(sseg)
            su = s_strip
            ds = fin.S
    chord_s = np.asarray(planform.chord(fin, s_strip), dtype=float) * np.ones(s_strip.size)
    strip = added_mass == "strip"
    if strip:
        mu2 = rho * math.pi * chord_s ** 2 / 4.0 * ws_strip
        mu4 = rho * math.pi * chord_s ** 4 / 128.0 * ws_strip
    else:
        mu2 = np.zeros(s_strip.size)
        mu4 = np.zeros(s_strip.size)
    m_s, I_s = planform.solid_mass(fin, rho, added_mass)
    if inertia == "paper":
        mass = np.zeros(u.size)
        I_axis = I_s
    else:
        sigma, I_axis = planform.plate_distribution(fin, rho, added_mass, segments=N)
        mass = sigma * w
    k_h = hinge_stiffness(fin, N)
    tip = float(planform.chord(fin, np.array([fin.S]))[0])
    arrays = (seg, u, c, w, mass, sseg, su, chord_s, mu2, mu4, k_h)
    for arr in arrays:
        arr.setflags(write=False)
    d_h = fin.kappa_f * k_h
    d_h.setflags(write=False)
    return Geometry(N, ds, fin.l1, seg, u, c, w, mass, float(I_axis), inertia == "paper",
                    float(m_s), planform.fin_centre(fin), sseg, su, chord_s, mu2, mu4, k_h, d_h,
                    float(fin.S), tip, strip)


def _chain(N: int, ds: float, l1: float, theta: np.ndarray, thetad: np.ndarray):
    """Per segment (0-based, ``max(N, 1)`` of them): ``Theta``, ``Theta_dot`` and the hinge's
    in-plane ``(A, B)``, their rates and velocity-product accelerations."""
    ns = max(N, 1)
    if N == 0:
        z = np.zeros(1)
        return z, z, np.full(1, l1), z, z, z, z, z
    Th = np.cumsum(theta)
    Thd = np.cumsum(thetad)
    cT, sT = np.cos(Th), np.sin(Th)
    A = np.empty(ns)
    B = np.empty(ns)
    Ad = np.empty(ns)
    Bd = np.empty(ns)
    Add = np.empty(ns)
    Bdd = np.empty(ns)
    A[0], B[0], Ad[0], Bd[0], Add[0], Bdd[0] = l1, 0.0, 0.0, 0.0, 0.0, 0.0
    for k in range(1, ns):
        A[k] = A[k - 1] + ds * cT[k - 1]
        B[k] = B[k - 1] + ds * sT[k - 1]
        Ad[k] = Ad[k - 1] - ds * Thd[k - 1] * sT[k - 1]
        Bd[k] = Bd[k - 1] + ds * Thd[k - 1] * cT[k - 1]
        Add[k] = Add[k - 1] - ds * Thd[k - 1] ** 2 * cT[k - 1]
        Bdd[k] = Bdd[k - 1] - ds * Thd[k - 1] ** 2 * sT[k - 1]
    return Th, Thd, A, B, Ad, Bd, Add, Bdd


def point_kinematics(N: int, ds: float, l1: float, seg: np.ndarray, u: np.ndarray,
                     c: np.ndarray, gamma: float, gdot: float, gddot: float, Lam: float,
                     Ldot: float, theta: np.ndarray, thetad: np.ndarray):
    """Kinematics of chain points (module docstring), body frame of the left fin.

    Parameters: ``seg, u, c`` (P,) segment index, local span [m], chord depth [m]; servo angle,
    rate, acceleration; Lambda [rad], Lambda_dot [rad/s]; ``theta, thetad`` (N,) [rad, rad/s].

    Returns ``(r, v, a0, J, Th, frame)``: positions [m] (P, 3), velocities [m/s] (P, 3),
    velocity-product accelerations [m/s^2] (P, 3) (``acc = a0 + J[..., :-1] q_ddot``), the
    Jacobian (P, 3, N + 2) with columns ``(Lambda, theta_1..theta_N, gamma)``, each point's
    ``Theta`` (P,), and ``(m, n, p, Thd)`` (the frame vectors and per-segment Theta_dot).
    """
    cg, sg, cL, sL = math.cos(gamma), math.sin(gamma), math.cos(Lam), math.sin(Lam)
    mx, my, nx, ny, nz, px, py, pz = fin_frame(cg, sg, cL, sL)
    m = np.array([mx, my, 0.0])
    n = np.array([nx, ny, nz])
    p = np.array([px, py, pz])
    Th, Thd, A, B, Ad, Bd, Add, Bdd = _chain(N, ds, l1, theta, thetad)
    T = Th[seg]
    Td = Thd[seg]
    cT, sT = np.cos(T), np.sin(T)
    a = A[seg] + u * cT
    b = B[seg] + u * sT
    ad = Ad[seg] - u * Td * sT
    bd = Bd[seg] + u * Td * cT
    add = Add[seg] - u * Td * Td * cT
    bdd = Bdd[seg] - u * Td * Td * sT
    # every vector is a combination of the frame (m, n, p): r = X @ F with X = (a, b, c) and
    # F the frame's rows; a cross product with m or k is X @ (m x F) (products of the frame
    # vectors, computed once), which saves the per-point cross products
    Fr = np.array([m, n, p])
    Cm = np.array([np.zeros(3), p, -n])                   # m x (m, n, p)
    Ck = _cross(_K, Fr)                                   # k x (m, n, p)
    km = Ck[0]
    Ckm = _cross(km, Fr)                                  # (k x m) x (m, n, p)
    X = np.empty((a.size, 3))
    X[:, 0], X[:, 1], X[:, 2] = a, b, c
    Xd = np.zeros((a.size, 3))
    Xd[:, 0], Xd[:, 1] = ad, bd
    r = X @ Fr
    rel = Xd @ Fr
    mxr = X @ Cm
    kxr = X @ Ck
    om = gdot * _K + Ldot * m
    v = rel + gdot * kxr + Ldot * mxr                     # rel + omega x r
    om_rel = gdot * (Xd @ Ck) + Ldot * (Xd @ Cm)          # omega x rel
    omd0_r = gddot * kxr + (Ldot * gdot) * (X @ Ckm)      # omega_dot0 x r
    omr = r @ om
    om_om_r = omr[:, None] * om[None, :] - (om @ om) * r  # omega x (omega x r)
    a0 = (add[:, None] * m + bdd[:, None] * n + 2.0 * om_rel + omd0_r + om_om_r)
    P = r.shape[0]
    J = np.zeros((P, 3, N + 2))
    J[:, :, 0] = mxr
    if N > 0:
        inb = np.arange(N)[None, :] <= seg[:, None]           # hinge j inboard of the point
        dA = np.where(inb, -(b[:, None] - B[None, :]), 0.0)
        dB = np.where(inb, a[:, None] - A[None, :], 0.0)
        J[:, :, 1:N + 1] = dA[:, None, :] * m[None, :, None] + dB[:, None, :] * n[None, :, None]
    J[:, :, N + 1] = kxr
    return r, v, a0, J, T, (m, n, p, Thd)


@dataclass(frozen=True)
class FinState:
    """One fin at one instant (left-fin body frame, SI), from :func:`evaluate`.

    qdd : (N+1,) generalised accelerations (Lambda_ddot 0 where held)
    constraint : the net moment along Lambda the stop absorbs where held [N m] (0 if free)
    F_hp : (3,) hydrodynamic force [N]; feather_moment : ``m . M_hp`` [N m]
    inertial : (3,) the solid's inertial load on the arm, ``-sum m_i acc_i`` [N]
    water_force : (3,) the strip water's reaction ``-sum P_dot`` [N] (0 without strip)
    transmitted : (3,) ``F_A1`` [N]; moment_cm : its z moment about the centre of mass with
        the true lever arms [N m]
    water_power : ``-sum dF . v`` [W]; servo_power : ``gamma_dot tau`` [W];
    hydro_servo_power : ``-gamma_dot Q_gamma`` [W] (the servo's work against the blade loads)
    damper_power : ``K_D Lambda_dot^2 + sum d_j theta_dot_j^2`` [W]
    kinetic : solid + water kinetic energy [J]; water_kinetic [J]; spring : ``V`` [J]
    joint_moment : ``Q_Lambda - K_S Lambda - K_D Lambda_dot`` [N m]
    r_c : (3,) the solid's centre of mass [m] (the area centroid)
    added_power : the power the fin delivers to the strip water, ``E . (q_dot, gamma_dot)``
        = ``dT_water/dt`` [W] (reactive: zero mean over a periodic motion)
    water_Q : (N+1,) the strip water's generalised force on the fin, ``-E_q`` [N m]
    """

    qdd: np.ndarray
    constraint: float
    F_hp: np.ndarray
    feather_moment: float
    inertial: np.ndarray
    water_force: np.ndarray
    transmitted: np.ndarray
    moment_cm: float
    water_power: float
    servo_power: float
    hydro_servo_power: float
    damper_power: float
    kinetic: float
    water_kinetic: float
    spring: float
    joint_moment: float
    r_c: np.ndarray
    added_power: float = 0.0
    water_Q: np.ndarray | None = None


def _strip_parts(g: Geometry, gamma, gdot, gddot, Lam, Ldot, theta, thetad):
    """Kinematics of the strips' mid-chord points and their heave / pitch quantities."""
    N = g.N
    r, v, a0, J, T, (m, n, p, Thd) = point_kinematics(
        N, g.ds, g.l1, g.sseg, g.su, 0.5 * g.sc, gamma, gdot, gddot, Lam, Ldot, theta, thetad)
    cT, sT = np.cos(T), np.sin(T)
    nk = -sT[:, None] * m + cT[:, None] * n
    mk = cT[:, None] * m + sT[:, None] * n
    Td = Thd[g.sseg] if N > 0 else np.zeros(T.size)
    omk = gdot * _K + Ldot * m + Td[:, None] * p
    nkd = _cross(omk, nk)
    w = np.einsum("qi,qi->q", nk, v)
    gg = np.einsum("qi,qia->qa", nk, J)                          # g = J^T n_k
    dn = np.zeros_like(J)                                        # dn_k / d(q, gamma)
    dn[:, :, 0] = _cross(m, nk)
    if N > 0:
        inb = np.arange(N)[None, :] <= g.sseg[:, None]
        dn[:, :, 1:N + 1] = np.where(inb[:, None, :], -mk[:, :, None], 0.0)
    dn[:, :, N + 1] = _cross(_K, nk)
    T1 = np.einsum("qia,qi->qa", J, nkd) - np.einsum("qia,qi->qa", dn, v)
    wd0 = np.einsum("qi,qi->q", nk, a0) + np.einsum("qi,qi->q", nkd, v)
    cLam, sLam = math.cos(Lam), math.sin(Lam)
    h = np.zeros((T.size, N + 2))
    h[:, 0] = cT
    h[:, N + 1] = -sT * sLam
    hd = np.zeros_like(h)
    hd[:, 0] = -sT * Td
    hd[:, N + 1] = -cT * Td * sLam - sT * cLam * Ldot
    dvp = np.zeros_like(h)
    dvp[:, 0] = -gdot * sT * cLam
    if N > 0:
        inb = np.arange(N)[None, :] <= g.sseg[:, None]
        dvp[:, 1:N + 1] = np.where(inb, (-Ldot * sT - gdot * cT * sLam)[:, None], 0.0)
    vp = h[:, 0] * Ldot + h[:, N + 1] * gdot
    return dict(r=r, v=v, a0=a0, J=J, nk=nk, mk=mk, nkd=nkd, omk=omk, w=w, g=gg, T1=T1,
                wd0=wd0, h=h, hd=hd, dvp=dvp, vp=vp)


def _split(q, qd, N):
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    return float(q[0]), float(qd[0]), q[1:N + 1], qd[1:N + 1]


def _mass_terms(g: Geometry, pts, st, gdot, gddot, qd_ext):
    """Mass matrix (N+1, N+1), velocity-product rhs (N+1,), and the gamma couplings."""
    N = g.N
    nq = N + 1
    M = np.zeros((nq, nq))
    f = np.zeros(nq)
    Mqg = np.zeros(nq)
    if g.paper:
        M[0, 0] = g.I_axis
    else:
        r, v, a0, J = pts
        Jq = J[:, :, :nq]
        mJ = g.mass[:, None, None] * Jq
        M += np.einsum("pia,pib->ab", mJ, Jq)
        M[0, 0] += g.I_axis
        f -= np.einsum("pia,pi->a", mJ, a0)
        Mqg += np.einsum("pia,pi->a", mJ, J[:, :, N + 1])
    if g.strip:
        mu2, mu4 = g.mu2, g.mu4
        gq, gga = st["g"][:, :nq], st["g"][:, N + 1]
        hq, hga = st["h"][:, :nq], st["h"][:, N + 1]
        M += np.einsum("q,qa,qb->ab", mu2, gq, gq) + np.einsum("q,qa,qb->ab", mu4, hq, hq)
        Mqg += np.einsum("q,qa->a", mu2 * gga, gq) + np.einsum("q,qa->a", mu4 * hga, hq)
        hdq = np.einsum("qa,a->q", st["hd"], qd_ext)
        f -= np.einsum("q,qa->a", mu2 * st["wd0"], gq) + np.einsum("q,qa->a", mu2 * st["w"],
                                                                    st["T1"][:, :nq])
        f -= (np.einsum("q,qa->a", mu4 * (hga * gddot + hdq), hq)
              + np.einsum("q,qa->a", mu4 * st["vp"], st["hd"][:, :nq] - st["dvp"][:, :nq]))
    return M, f, Mqg


def _hydro(g: Geometry, pts, T, frame, rho, C_n_max, aoa, stroke_sign, base, yaw, c_p):
    r, v, a0, J = pts
    m, n = frame[0], frame[1]
    cT, sT = np.cos(T), np.sin(T)
    nk = -sT[:, None] * m + cT[:, None] * n
    mk = cT[:, None] * m + sT[:, None] * n
    vw = v
    if base[0] != 0.0 or base[1] != 0.0 or yaw != 0.0:
        # flow="relative": the body point's velocity V + omega k x (c_p j + r)
        vw = v.copy()
        vw[:, 0] += base[0] - yaw * (c_p + r[:, 1])
        vw[:, 1] += base[1] + yaw * r[:, 0]
    vn = np.einsum("pi,pi->p", vw, nk)
    vm = np.einsum("pi,pi->p", vw, mk)
    vabs = np.sqrt(np.einsum("pi,pi->p", vw, vw))
    Cn = C_n_max * _sin_alpha(vn, vm, vabs, aoa, stroke_sign)
    dF = (-0.5 * rho * Cn * vabs * g.w)[:, None] * vw            # eq 11
    Q = np.einsum("pi,pia->a", dF, J)
    water = -float(np.sum(dF * vw))
    mom = float(np.sum(r[:, 0] * dF[:, 1] - (c_p + r[:, 1]) * dF[:, 0]))
    return dF.sum(axis=0), Q, water, mom


def evaluate(g: Geometry, gamma: float, gdot: float, gddot: float, q, qd, *, rho: float,
             C_n_max: float, aoa: str = "paper", stroke_sign: float = 1.0,
             base: tuple[float, float] = (0.0, 0.0), yaw: float = 0.0, c_p: float = 0.0,
             K_S: float = 0.0, K_D: float = 0.0, lam_free: bool = True, qdd=None,
             hydro: bool = True, extra_Q=None) -> FinState:
    """The fin at one instant (module docstring): solve ``M q_ddot = rhs`` (or take ``qdd``)
    and return the loads, powers and energies (:class:`FinState`).

    Parameters
    ----------
    g : Geometry
    gamma, gdot, gddot : float
        Servo angle [rad], rate [rad/s], acceleration [rad/s^2] (left fin).
    q, qd : (N+1,) arrays
        ``(Lambda, theta_1..theta_N)`` [rad] and rates [rad/s].
    rho, C_n_max, aoa, stroke_sign, base, yaw, c_p
        As :func:`labriform.hydro.fin_loads` (``base``, ``yaw``: the body's velocity relative to
        the water and yaw rate under ``flow="relative"``; zero for the anchored flow).
    K_S, K_D : float
        Feathering spring [N m/rad] and damper [N m s/rad] (0 for a rigid joint).
    lam_free : bool
        Whether Lambda is free (False: held, Lambda_ddot = 0, the constraint moment returned).
    qdd : array, optional
        Prescribed accelerations (then nothing is solved; for tests of prescribed motion).
    hydro : bool
        Include the blade-element loads (False: in vacuo or added mass only; tests).
    extra_Q : (N+1,) array, optional
        A test-only generalised force added to the right-hand side.
    """
    N = g.N
    nq = N + 1
    Lam, Ldot, th, thd = _split(q, qd, N)
    r, v, a0, J, T, frame = point_kinematics(N, g.ds, g.l1, g.seg, g.u, g.c, gamma, gdot,
                                             gddot, Lam, Ldot, th, thd)
    pts = (r, v, a0, J)
    qd_ext = np.concatenate((np.asarray(qd, dtype=float), [gdot]))
    st = _strip_parts(g, gamma, gdot, gddot, Lam, Ldot, th, thd) if g.strip else None
    M, f, _ = _mass_terms(g, pts, st, gdot, gddot, qd_ext)
    if hydro:
        F_hp, Q, water, mom_h = _hydro(g, pts, T, frame, rho, C_n_max, aoa, stroke_sign, base,
                                       yaw, c_p)
    else:
        F_hp, Q, water, mom_h = np.zeros(3), np.zeros(N + 2), 0.0, 0.0
    kvec = np.concatenate(([K_S], g.k_h))
    dvec = np.concatenate(([K_D], g.d_h))
    qv = np.asarray(q, dtype=float)
    qdv = np.asarray(qd, dtype=float)
    f = f + Q[:nq] - kvec * qv - dvec * qdv
    if extra_Q is not None:
        f = f + np.asarray(extra_Q, dtype=float)
    constraint = 0.0
    if qdd is None:
        qdd = np.zeros(nq)
        if lam_free:
            qdd = np.linalg.solve(M, f)
        else:
            if N > 0:
                qdd[1:] = np.linalg.solve(M[1:, 1:], f[1:])
            constraint = float(f[0] - M[0, 1:] @ qdd[1:])
    qdd = np.asarray(qdd, dtype=float)
    # the solid's inertial load and its servo torque
    if g.paper:
        s_c, c_c = g.centre
        rc, _, ac0, Jc, _, _ = point_kinematics(0, g.ds, g.l1, np.zeros(1, dtype=np.int64),
                                                np.array([s_c]), np.array([c_c]), gamma, gdot,
                                                gddot, Lam, Ldot, np.zeros(0), np.zeros(0))
        acc_c = ac0[0] + Jc[0, :, 0] * qdd[0]
        inertial = -g.m_solid * acc_c
        mom_i = float(rc[0, 0] * inertial[1] - (c_p + rc[0, 1]) * inertial[0])
        tau_s = 0.0
        T_s = 0.5 * g.I_axis * Ldot * Ldot
        r_c = rc[0]
    else:
        acc = a0 + np.einsum("pia,a->pi", J[:, :, :nq], qdd)
        fi = -g.mass[:, None] * acc
        inertial = fi.sum(axis=0)
        mom_i = float(np.sum(r[:, 0] * fi[:, 1] - (c_p + r[:, 1]) * fi[:, 0]))
        tau_s = -float(np.sum(fi * J[:, :, N + 1]))
        T_s = 0.5 * float(np.sum(g.mass * np.einsum("pi,pi->p", v, v))) \
            + 0.5 * g.I_axis * Ldot * Ldot
        r_c = np.sum(g.mass[:, None] * r, axis=0) / max(np.sum(g.mass), 1e-300)
    # the strip water's reaction, its servo torque and energy
    water_force = np.zeros(3)
    E_w = np.zeros(N + 2)
    mom_w, tau_w, T_w = 0.0, 0.0, 0.0
    if g.strip:
        mu2, mu4 = g.mu2, g.mu4
        wd = st["wd0"] + st["g"][:, :nq] @ qdd
        Pd = mu2[:, None] * (wd[:, None] * st["nk"] + st["w"][:, None] * st["nkd"])
        water_force = -Pd.sum(axis=0)
        rm = st["r"]
        mom_w = float(np.sum(-rm[:, 0] * Pd[:, 1] + (c_p + rm[:, 1]) * Pd[:, 0]))
        vpd = st["h"][:, :nq] @ qdd + st["h"][:, N + 1] * gddot + st["hd"] @ qd_ext
        # the pitch water's angular momentum mu4 varpi m_k: its z rate
        mkd = _cross(st["omk"], st["mk"])
        mom_w -= float(np.sum(mu4 * (vpd * st["mk"][:, 2] + st["vp"] * mkd[:, 2])))
        # the Lagrange terms of the water (the generalised force the fin exerts on it)
        E_w = ((mu2 * wd) @ st["g"] + (mu2 * st["w"]) @ st["T1"]
               + (mu4 * vpd) @ st["h"] + (mu4 * st["vp"]) @ (st["hd"] - st["dvp"]))
        tau_w = float(E_w[N + 1])
        T_w = 0.5 * float(np.sum(mu2 * st["w"] ** 2) + np.sum(mu4 * st["vp"] ** 2))
    tau = tau_s + tau_w - float(Q[N + 1])
    transmitted = F_hp + inertial + water_force
    spring = 0.5 * float(np.sum(kvec * qv * qv))
    damper = float(np.sum(dvec * qdv * qdv))
    jm = float(Q[0]) - K_S * Lam - K_D * Ldot
    return FinState(qdd, constraint, F_hp, float(Q[0]), inertial, water_force, transmitted,
                    mom_h + mom_i + mom_w, water, gdot * tau, -gdot * float(Q[N + 1]), damper,
                    T_s + T_w, T_w, spring, jm, r_c, float(E_w @ qd_ext), -E_w[:nq])


def momenta(g: Geometry, gamma: float, gdot: float, q, qd) -> dict:
    """Mass matrix ``M`` (N+1, N+1), its gamma coupling ``Mqg`` (N+1,), the generalised
    momenta ``p_q = M qd + Mqg gdot``, the servo's ``p_gamma = dT/dgamma_dot``, the linear
    momentum of the fin and its water ``P`` (3,) [N s], its z moment about the servo base
    ``Lz`` [N m s] (lever ``r``; the model adds ``c_p j x P``), and the kinetic energy ``T`` [J]
    (velocities relative to the body)."""
    N = g.N
    nq = N + 1
    Lam, Ldot, th, thd = _split(q, qd, N)
    r, v, a0, J, T, frame = point_kinematics(N, g.ds, g.l1, g.seg, g.u, g.c, gamma, gdot, 0.0,
                                             Lam, Ldot, th, thd)
    qd_ext = np.concatenate((np.asarray(qd, dtype=float), [gdot]))
    st = _strip_parts(g, gamma, gdot, 0.0, Lam, Ldot, th, thd) if g.strip else None
    M, _, Mqg = _mass_terms(g, (r, v, a0, J), st, gdot, 0.0, qd_ext)
    if g.paper:
        s_c, c_c = g.centre
        rc, vc, _, _, _, _ = point_kinematics(0, g.ds, g.l1, np.zeros(1, dtype=np.int64),
                                              np.array([s_c]), np.array([c_c]), gamma, gdot,
                                              0.0, Lam, Ldot, np.zeros(0), np.zeros(0))
        P = g.m_solid * vc[0]
        Lz = float(g.m_solid * (rc[0, 0] * vc[0, 1] - rc[0, 1] * vc[0, 0]))
        p_gamma = 0.0
        T_kin = 0.5 * g.I_axis * Ldot * Ldot
    else:
        P = np.sum(g.mass[:, None] * v, axis=0)
        Lz = float(np.sum(g.mass * (r[:, 0] * v[:, 1] - r[:, 1] * v[:, 0])))
        p_gamma = float(np.sum(g.mass[:, None] * v * J[:, :, N + 1]))
        T_kin = 0.5 * float(np.sum(g.mass * np.einsum("pi,pi->p", v, v))) \
            + 0.5 * g.I_axis * Ldot * Ldot
    if g.strip:
        Pw = (g.mu2 * st["w"])[:, None] * st["nk"]
        P = P + Pw.sum(axis=0)
        rm = st["r"]
        Lz += float(np.sum(rm[:, 0] * Pw[:, 1] - rm[:, 1] * Pw[:, 0])
                    + np.sum(g.mu4 * st["vp"] * st["mk"][:, 2]))
        p_gamma += float(np.sum(g.mu2 * st["w"] * st["g"][:, N + 1])
                         + np.sum(g.mu4 * st["vp"] * st["h"][:, N + 1]))
        T_kin += 0.5 * float(np.sum(g.mu2 * st["w"] ** 2) + np.sum(g.mu4 * st["vp"] ** 2))
    p_q = M @ np.asarray(qd, dtype=float) + Mqg * gdot
    return dict(M=M, Mqg=Mqg, p_q=p_q, p_gamma=p_gamma, P=P, Lz=Lz, T=T_kin)


def stopper_jump(g: Geometry, gamma: float, gdot: float, q, qd, lam_after: float,
                 K_S: float = 0.0) -> dict:
    """A reset or an impact (DESIGN §7 item 4): ``Lambda := lam_after``, ``Lambda_dot := 0``,
    the bending momenta ``p_theta`` conserved (positions of the bending coordinates kept).

    Returns ``q, qd`` after, the jump of the linear momentum ``dP`` (3,) [N s] and of its
    moment about the servo base ``dLz`` [N m s] (the body takes minus these), the servo's
    impulsive work ``gdot (jump of p_gamma)`` [J] and the energy removed
    ``E- - E+ + servo work`` [J] (kinetic + spring)."""
    N = g.N
    q0 = np.asarray(q, dtype=float)
    qd0 = np.asarray(qd, dtype=float)
    before = momenta(g, gamma, gdot, q0, qd0)
    q1 = q0.copy()
    q1[0] = lam_after
    qd1 = np.zeros(N + 1)
    if N > 0:
        after0 = momenta(g, gamma, gdot, q1, np.zeros(N + 1))
        M1 = after0["M"]
        qd1[1:] = np.linalg.solve(M1[1:, 1:], before["p_q"][1:] - after0["Mqg"][1:] * gdot)
    after = momenta(g, gamma, gdot, q1, qd1)
    kvec = np.concatenate(([K_S], g.k_h))
    V0 = 0.5 * float(np.sum(kvec * q0 * q0))
    V1 = 0.5 * float(np.sum(kvec * q1 * q1))
    servo = gdot * (after["p_gamma"] - before["p_gamma"])
    removed = before["T"] + V0 - after["T"] - V1 + servo
    return dict(q=q1, qd=qd1, dP=after["P"] - before["P"], dLz=after["Lz"] - before["Lz"],
                servo_work=servo, energy_removed=removed)


def tip_deflection(g: Geometry, theta) -> float:
    """The bent tip's (s = S, mid-chord) distance from the rigid fin's tip along the fin
    normal ``n`` [m], signed (positive toward +n): the chain's in-plane ``b`` at the tip,
    ``sum_k ds sin Theta_k`` (the chord offset ``c(S)/2 p`` is common to both tips)."""
    if g.N == 0:
        return 0.0
    return float(g.ds * np.sum(np.sin(np.cumsum(np.asarray(theta, dtype=float)))))
